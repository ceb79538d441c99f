"""Benchmark: the default dog-bone mesh at 10 mm/min to 200 % engineering strain.

    python bench/tensile.py [--json] [--mesh default] [--crosshead-mm-per-min 10]

Prints wall time, load steps, quasi-Newton iterations (each a residual evaluation and a
solve) and tangent factorizations (target: under 60 s on 2 cores). The first
call compiles the Numba kernels (cached on disk): a warm-up run on the bar comes first and is
not counted.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numba

from fem_tensile import TensileCondition, TensileOptions, run_tensile
from material import params


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--mesh", default="default")
    parser.add_argument("--crosshead-mm-per-min", type=float, default=10.0)
    parser.add_argument("--max-strain", type=float, default=2.0)
    args = parser.parse_args()
    mat = params.load("table7")
    run_tensile(mat, TensileCondition(23.0, 10.0, 0.05, "adiabatic"),
                TensileOptions(specimen="bar"))  # compile / load the kernels
    t0 = time.perf_counter()
    r = run_tensile(mat, TensileCondition(23.0, args.crosshead_mm_per_min, args.max_strain,
                                          "adiabatic"), TensileOptions(mesh=args.mesh))
    wall = time.perf_counter() - t0
    out = {
        "benchmark": "tensile", "mesh": args.mesh,
        "crosshead_mm_per_min": args.crosshead_mm_per_min, "max_strain": args.max_strain,
        "completed": r.completed, "strain_reached": float(r.strain_eng[-1]),
        "wall_s": round(wall, 2), "load_steps": r.steps, "newton_iterations": r.newton_iterations,
        "tangent_factorizations": r.tangent_factorizations,
        "s_per_newton_iteration": round(wall / max(r.newton_iterations, 1), 4),
        "threads": numba.get_num_threads(), "cpus": os.cpu_count(), "target_wall_s": 60,
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:24s} {v}")


if __name__ == "__main__":
    main()
