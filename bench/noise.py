"""Benchmark: how well the noise model whitens SYNTHETIC noise of each kind
(docs/diagnose.md, "Noise model").

    python bench/noise.py [--json] [--seeds 3]

For each noise kind and point count, the `diagnose` conditions (15 curves, pure Table 7) are
made with noise and without; the noise models are estimated from the noisy curves (one
correlation for the dataset, as the diagnosis does) and each curve's true residual (noisy
minus clean) standardized and whitened. Printed: the mean square of the whitened residuals,
and the variance of their sums over blocks of an eighth of a curve per point (what the
structure tests assume to be 1; below 1 is conservative).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from calibration.data.conditions import CONDITION_SETS
from calibration.noise import estimate_shared
from calibration.synth import synthesize
from material import params

KINDS = {
    "independent": {},
    "floor 0.03 MPa": {"noise_floor_MPa": 0.03},
    "floor 0.1 MPa": {"noise_floor_MPa": 0.1},
    "AR(1) 0.3": {"noise_correlation": 0.3},
    "AR(1) 0.6": {"noise_correlation": 0.6},
    "AR(1) 0.9": {"noise_correlation": 0.9},
    "MA lag-1 0.5": {"noise_correlation": 0.5, "noise_process": "ma"},
    "MA lag-1 0.9": {"noise_correlation": 0.9, "noise_process": "ma"},
}
POINTS = (50, 200, 2000)


def whitened(kind: dict, points: int, seed: int) -> tuple[list[float], list[float]]:
    table7 = params.load("table7")
    clean = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.0, seed=seed,
                       n_points=points)
    noisy = synthesize(table7, CONDITION_SETS["diagnose"], noise=0.01, seed=seed,
                       n_points=points, **kind)
    squares, blocks = [], []
    models = estimate_shared([(c.stress_MPa, c.strain) for c in noisy])
    for c, t, model in zip(noisy, clean, models, strict=True):
        w = model.whiten((c.stress_MPa - t.stress_MPa) / model.sigma_MPa(c.stress_MPa))
        squares.append(float(np.mean(w**2)))
        size = max(5, w.size // 8)
        blocks.append(float(np.mean([w[i:i + size].sum() ** 2 / size
                                     for i in range(0, w.size - size + 1, size)])))
    return squares, blocks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--seeds", type=int, default=3)
    args = parser.parse_args()
    rows = []
    for name, kind in KINDS.items():
        for points in POINTS:
            sq, bl = [], []
            for seed in range(args.seeds):
                a, b = whitened(kind, points, seed)
                sq += a
                bl += b
            rows.append({"noise": name, "points": points,
                         "mean_square": round(float(np.mean(sq)), 3),
                         "block_variance": round(float(np.mean(bl)), 3)})
    if args.json:
        print(json.dumps({"benchmark": "noise", "seeds": args.seeds, "rows": rows}))
        return
    print(f"{'noise':16s} {'points':>6s} {'mean w^2':>9s} {'block var':>9s}")
    for r in rows:
        print(f"{r['noise']:16s} {r['points']:6d} {r['mean_square']:9.3f} "
              f"{r['block_variance']:9.3f}")


if __name__ == "__main__":
    main()
