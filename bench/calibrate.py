"""Benchmark: the full FE calibration of ionoheal/data/reference (target: under 15 min on 2 cores).

    python bench/calibrate.py [--json] [--mesh coarse] [--workers 2] [--speedup]

"Full calibration" is stage 2 (calibration/stage2.py, the paper's §2.4 FE sequence) on the
22 SYNTHETIC engineering curves of ionoheal/data/reference, from Table 3 (the paper's stage-1
result), every FE run computed (a fresh forward cache in a temporary folder), on a Dask
LocalCluster of ``--workers`` processes, each with one Numba thread (the FE runs of a step
are independent: processes, not threads, use the cores). ``--speedup`` runs it again with
one worker and reports the ratio. Prints wall time, FE runs, the values and their
difference from Table 7.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # the workers inherit it

from calibration.data.tensile import read_tensile_dataset  # noqa: E402
from calibration.fe_fit import FEFitOptions  # noqa: E402
from calibration.forward import ForwardRunner  # noqa: E402
from calibration.stage2 import fit_stage2  # noqa: E402
from ionoheal.paper import REFERENCE_DATA  # noqa: E402
from material import params  # noqa: E402
from material.params import jc_values  # noqa: E402


def calibrate(workers: int, mesh: str) -> dict:
    dataset = read_tensile_dataset(REFERENCE_DATA)
    with tempfile.TemporaryDirectory() as tmp, ForwardRunner(
            Path(tmp) / "cache", n_workers=workers, progress=False) as runner:
        t0 = time.perf_counter()
        result = fit_stage2(dataset.curves, params.load("table3"), runner,
                            FEFitOptions(mesh=mesh))
        wall = time.perf_counter() - t0
    truth = jc_values(params.load("table7"))
    return {"workers": workers, "wall_s": round(wall, 1), "fe_runs": result.fe_runs,
            "values": {k: round(v, 6) for k, v in result.values.items()},
            "difference_from_table7_percent": {
                k: round(100 * (result.values[k] / truth[k] - 1), 3)
                for k in ("A_MPa", "B_MPa", "n", "C", "m")},
            "theta_trans_difference_K": round(result.values["theta_trans_K"]
                                              - truth["theta_trans_K"], 3),
            "converged": all(s.converged for s in result.steps)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--mesh", default="coarse", choices=("coarse", "default", "fine"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--speedup", action="store_true",
                        help="also run with one worker and report the speed-up")
    args = parser.parse_args()
    out = {"benchmark": "calibrate", "dataset": str(REFERENCE_DATA), "mesh": args.mesh,
           "cpus": os.cpu_count(), "target_wall_s": 900,
           "run": calibrate(args.workers, args.mesh)}
    if args.speedup:
        one = calibrate(1, args.mesh)
        out["one_worker"] = {"wall_s": one["wall_s"], "fe_runs": one["fe_runs"]}
        out["speedup"] = round(one["wall_s"] / out["run"]["wall_s"], 2)
    if args.json:
        print(json.dumps(out))
    else:
        print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
