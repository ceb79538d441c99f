"""The extended model's tensile fit beside Table 7's: Johnson–Cook refitted with the network
in the loop, in-sample and held-out RMSE on the bundled data.

    python bench/network_tensile.py [--json] [--data DIR] [--max-strain 0.8]
                                    [--mesh coarse] [--fe-iterations 1] [--workers 2]
                                    [--sets table7,table7_network,table7_melt_network]
                                    [--point-only]

For each base set (table7: Johnson–Cook alone; table7_network: Johnson–Cook plus the transient
network of the preset, its values held; table7_melt_network: the same network opened only
across its melt window, 333-367 K) runs the diagnosis's baseline (calibration.diagnosis):
Johnson–Cook (A, B, n, C, m, theta_trans) fitted with the FE model in the loop
(--fe-iterations FE passes, each one FE run per curve), then jointly on the material point
along each curve's FE defect path; its in-sample RMSE and its held-out RMSE (each condition
predicted by a fit to the others, 5 folds). Prints each set's values, RMSEs, FE RMSE and wall
time; the network is part of every FE run, bar and point. First, per test condition of the
data and network set, what the network at the preset values adds to Table 7's material-point
stress at true strains 0.5 and 1.0 (isothermal; --point-only: that alone, in seconds).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # the workers inherit it

from calibration import workflows  # noqa: E402
from calibration.data.tensile import read_tensile_dataset  # noqa: E402
from calibration.diagnosis.fe_baseline import FEBaseline, fe_check  # noqa: E402
from calibration.diagnosis.point_fit import ModelSpec  # noqa: E402
from calibration.diagnosis.select import DEFAULT_FOLDS, Diagnoser  # noqa: E402
from calibration.fe_fit import FEFitOptions  # noqa: E402
from calibration.forward import ForwardRunner  # noqa: E402
from calibration.stage2 import THERMAL_STEP_MAX_STRAIN  # noqa: E402
from ionoheal.paper import REFERENCE_DATA  # noqa: E402
from material import params  # noqa: E402
from material.point import strain_path, uniaxial_curve  # noqa: E402

SETS = ("table7", "table7_network", "table7_melt_network")
POINT_STRAINS = (0.5, 1.0)


def point_added(dataset, networks: dict[str, params.Material]) -> list[dict]:
    """Per test condition and network set (name -> set): the network's addition to Table 7's
    point stress [MPa, %]."""
    plain = params.load("table7")
    rows, seen = [], set()
    path = strain_path(max(POINT_STRAINS), 1000)
    for c in dataset.curves:
        key = (round(c.temperature_C, 1), round(c.strain_rate_per_s, 9))
        if key in seen:
            continue
        seen.add(key)
        a = uniaxial_curve(plain, c.temperature_K, c.strain_rate_per_s, path)
        s0 = {e: float(np.interp(e, a.strain, a.stress_Pa)) / 1e6 for e in POINT_STRAINS}
        for name, material in networks.items():
            b = uniaxial_curve(material, c.temperature_K, c.strain_rate_per_s, path)
            for e in POINT_STRAINS:
                s1 = float(np.interp(e, b.strain, b.stress_Pa)) / 1e6
                rows.append({"set": name, "temperature_C": c.temperature_C,
                             "strain_rate_per_s": c.strain_rate_per_s, "strain": e,
                             "table7_MPa": s0[e], "added_MPa": s1 - s0[e],
                             "added_pct": 100.0 * (s1 - s0[e]) / s0[e]})
    return rows


def fit(dataset, base: str, runner: ForwardRunner, mesh: str, fe_iterations: int) -> dict:
    t0 = time.perf_counter()
    fe = FEBaseline(runner, FEFitOptions(mesh=mesh, max_iterations=fe_iterations))
    d = Diagnoser(dataset, params.load(base), DEFAULT_FOLDS, fe=fe)
    ev = d.heldout(d.evaluate(ModelSpec()))
    return {"base": base, "values": ev.fit.values, "rmse_MPa": ev.rmse_MPa,
            "heldout_rmse_MPa": ev.heldout_rmse_MPa,
            "fe_rmse_MPa": fe_check(d.curves, ev.fit.material, fe),
            "points": d.n_points, "wall_s": round(time.perf_counter() - t0, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--data", type=Path, default=REFERENCE_DATA)
    # the calibration's cut: past it the 40 and 60 °C necks collapse (60 °C, 10 mm/min from
    # 0.9), and a fit to whole curves fits where the collapse falls, not the material
    parser.add_argument("--max-strain", type=float, default=THERMAL_STEP_MAX_STRAIN)
    parser.add_argument("--mesh", default="coarse", choices=("coarse", "default", "fine"))
    parser.add_argument("--fe-iterations", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sets", default=",".join(SETS),
                        help="comma-separated base sets (presets or TOML files)")
    parser.add_argument("--point-only", action="store_true",
                        help="only the network's addition on the material point")
    args = parser.parse_args()
    sets = [name.strip() for name in args.sets.split(",") if name.strip()]
    try:  # a bad name fails here, in one line, before any FE run
        materials = {name: params.load(name) for name in sets}
    except params.ParameterError as exc:
        parser.error(f"--sets: {exc}")
    data = read_tensile_dataset(args.data)
    report = {"data": str(args.data), "point": point_added(
        data, {name: m for name, m in materials.items() if m.network.active})}
    if not args.point_only:
        dataset = workflows.cut_at_strain(data, args.max_strain)
        with tempfile.TemporaryDirectory() as tmp, ForwardRunner(
                Path(tmp) / "cache", n_workers=args.workers, progress=False) as runner:
            report |= {"max_strain": args.max_strain, "mesh": args.mesh,
                       "fe_iterations": args.fe_iterations, "curves": len(dataset.curves),
                       "fits": [fit(dataset, base, runner, args.mesh, args.fe_iterations)
                                for base in sets]}
    if args.json:
        print(json.dumps(report))
        return
    for r in report["point"]:
        print(f"  point, {r['set']}: {r['temperature_C']:g} °C, "
              f"{r['strain_rate_per_s']:.4g} 1/s, strain {r['strain']:g}: "
              f"Table 7 {r['table7_MPa']:.3f} MPa, network adds {r['added_MPa']:.3f} MPa "
              f"({r['added_pct']:.1f} %)")
    if args.point_only:
        return
    print(f"{report['curves']} curves of {report['data']} up to {report['max_strain']:g}, "
          f"{report['mesh']} mesh, {report['fe_iterations']} FE iteration(s)")
    for f in report["fits"]:
        values = ", ".join(f"{k} {v:.4g}" for k, v in f["values"].items())
        print(f"  {f['base']}: rmse {f['rmse_MPa']:.4f} MPa, held out "
              f"{f['heldout_rmse_MPa']:.4f} MPa, FE {f['fe_rmse_MPa']:.4f} MPa "
              f"({f['wall_s']:.0f} s); {values}")


if __name__ == "__main__":
    main()
