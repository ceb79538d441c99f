"""Benchmark: diagnose a 15-curve SYNTHETIC material-point dataset (target: under 2 min on
2 cores).

    python bench/diagnose.py [--json] [--extension NAME:coef=value,...] [--folds 5]
                             [--differences]

The dataset is the "diagnose" condition set of calibration/synth.py (15 curves, 201 points
each, to true strain 1.0, 1 % noise, seed 7) made from Table 7 with the hidden extensions
given (default: rate_dependent_modulus with k_E = 0.03, so the selection runs two rounds;
`--extension none` for pure Johnson–Cook). The Numba kernels are compiled (or loaded from
the cache) by a warm-up evaluation that is not counted. `--differences`: the fits' Jacobians
by forward differences, not from the material point's sensitivities (docs/diagnose.md,
"Cost").
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from calibration.data.conditions import CONDITION_SETS
from calibration.data.tensile import TensileDataset
from calibration.diagnosis.select import Diagnoser
from calibration.synth import synthesize
from material import params


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--extension", action="append",
                        help="hidden effect(s); 'none' for pure Johnson–Cook")
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--differences", action="store_true",
                        help="Jacobians by forward differences")
    args = parser.parse_args()
    hidden = args.extension or ["rate_dependent_modulus:k_E=0.03"]
    hidden = [] if hidden == ["none"] else hidden
    truth = params.load("table7", hidden)
    curves = synthesize(truth, CONDITION_SETS["diagnose"], noise=0.01, seed=7)
    data = TensileDataset(Path("bench-synthetic"), tuple(curves), "SYNTHETIC (bench)")
    diagnoser = Diagnoser(data, params.load("table7"), args.folds)
    diagnoser.model.sensitivities = not args.differences
    diagnoser.model.run(truth, [0])  # compile / load the kernels
    diagnoser.model.evaluations = diagnoser.model.sensitivity_runs = 0
    t0 = time.perf_counter()
    d = diagnoser.run()
    wall = time.perf_counter() - t0
    out = {
        "benchmark": "diagnose", "curves": len(curves),
        "points": sum(c.strain.size for c in curves), "hidden": hidden,
        "findings": [[f.effect, round(f.gain, 3)] for f in d.findings],
        "wall_s": round(wall, 2),
        "jacobian": "differences" if args.differences else "sensitivities",
        "fits": sum(e["event"] == "fit" for e in d.log),
        "heldout_models": sum(e["event"] == "heldout" for e in d.log),
        "curve_evaluations": diagnoser.model.evaluations,
        "sensitivity_runs": diagnoser.model.sensitivity_runs,
        "fallback_runs": diagnoser.model.fallback_runs,
        "ms_per_curve_evaluation": round(1e3 * wall / diagnoser.model.evaluations, 3),
        "threads": diagnoser.model.threads, "cpus": os.cpu_count(),
        "target_wall_s": 120,
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:26s} {v}")


if __name__ == "__main__":
    main()
