"""The extended model's tensile fit beside Table 7's: Johnson–Cook refitted with the network
in the loop, in-sample and held-out RMSE on the bundled data.

    python bench/network_tensile.py [--json] [--data DIR] [--max-strain 1.0]
                                    [--mesh coarse] [--fe-iterations 1] [--workers 2]

For each base set (table7: Johnson–Cook alone; table7_network: Johnson–Cook plus the transient
network of the preset, its values held) runs the diagnosis's baseline (calibration.diagnosis):
Johnson–Cook (A, B, n, C, m, theta_trans) fitted with the FE model in the loop
(--fe-iterations FE passes, each one FE run per curve), then jointly on the material point
along each curve's FE defect path; its in-sample RMSE and its held-out RMSE (each condition
predicted by a fit to the others, 5 folds). Prints both sets' values, RMSEs, FE RMSE and wall
time; the network is part of every FE run, bar and point.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # the workers inherit it

from calibration import workflows  # noqa: E402
from calibration.data.tensile import read_tensile_dataset  # noqa: E402
from calibration.diagnosis.fe_baseline import FEBaseline, fe_check  # noqa: E402
from calibration.diagnosis.point_fit import ModelSpec  # noqa: E402
from calibration.diagnosis.select import DEFAULT_FOLDS, Diagnoser  # noqa: E402
from calibration.fe_fit import FEFitOptions  # noqa: E402
from calibration.forward import ForwardRunner  # noqa: E402
from ionoheal.paper import REFERENCE_DATA  # noqa: E402
from material import params  # noqa: E402

SETS = ("table7", "table7_network")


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
    parser.add_argument("--max-strain", type=float, default=1.0)
    parser.add_argument("--mesh", default="coarse", choices=("coarse", "default", "fine"))
    parser.add_argument("--fe-iterations", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    dataset = workflows.cut_at_strain(read_tensile_dataset(args.data), args.max_strain)
    with tempfile.TemporaryDirectory() as tmp, ForwardRunner(
            Path(tmp) / "cache", n_workers=args.workers, progress=False) as runner:
        report = {"data": str(args.data), "max_strain": args.max_strain, "mesh": args.mesh,
                  "fe_iterations": args.fe_iterations, "curves": len(dataset.curves),
                  "fits": [fit(dataset, base, runner, args.mesh, args.fe_iterations)
                           for base in SETS]}
    if args.json:
        print(json.dumps(report))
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
