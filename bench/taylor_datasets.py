"""The Johnson–Cook copper model against every room-temperature OFHC copper Taylor test in
sph_impact/data/taylor_ofhc_copper.csv, by the axisymmetric FE of sph_impact/axisym_fe.py.

    .venv/bin/python bench/taylor_datasets.py --png docs/figures/taylor_datasets.png --json

Johnson & Cook's own tests (130-190 m/s) are one copper, on which the model's converged
answer is 6-9 % long (docs/validation.md). This runs the same model, same constants, same wall
friction at the geometry, temperature and speed of each test of five published series, and
prints a row a test and the mean and largest |difference| per series.

End time: 80 us (the SPH case's) scaled with the bar's length, at least 80 us. Cells: 4
across the radius by default; on Johnson & Cook's bar at 130 m/s 4 and 24 cells give final
lengths 0.1 % apart (docs/validation.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from material.fileio import InputError
from sph_impact.axisym_fe import TAYLOR_WALL_FRICTION
from sph_impact.taylor_tests import (
    PUBLISHED_TAYLOR_TESTS,
    published_png,
    read_taylor_tests,
    run_test,
    summary,
)

ROOT = Path(__file__).resolve().parents[1]
DATA = PUBLISHED_TAYLOR_TESTS


def _fail(message: str) -> None:
    print(message, file=sys.stderr)
    raise SystemExit(2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--cells", type=int, default=4, help="cells across the radius")
    ap.add_argument("--wall-friction", type=float, default=TAYLOR_WALL_FRICTION)
    ap.add_argument("--sources", default=None, help="comma-separated series (default: all)")
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--png", type=Path, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.cells < 1:
        _fail(f"--cells: expected an integer >= 1, got {args.cells}")
    if not args.wall_friction >= 0.0:
        _fail(f"--wall-friction: expected a number >= 0, got {args.wall_friction}")
    if args.processes < 1:
        _fail(f"--processes: expected an integer >= 1, got {args.processes}")
    try:
        tests = read_taylor_tests(args.data)
    except InputError as exc:
        _fail(str(exc))
    if args.sources:
        wanted = args.sources.split(",")
        unknown = sorted(set(wanted) - {t["source"] for t in tests})
        if unknown:
            _fail(f"--sources: {', '.join(unknown)}: not in {args.data}")
        tests = [t for t in tests if t["source"] in wanted]
    with ProcessPoolExecutor(args.processes) as pool:
        rows = list(pool.map(run_test, tests, [args.cells] * len(tests),
                             [args.wall_friction] * len(tests)))
    if args.png is not None:
        published_png(rows, args.png, args.cells, args.wall_friction)
    result = {"cells_radial": args.cells, "wall_friction": args.wall_friction, "tests": rows,
              "by_source": summary(rows)}
    if args.json:
        print(json.dumps(result))
        return
    for r in rows:
        print(f"{r['source']:20s} L0 {r['length_mm']:6.2f} D0 {r['diameter_mm']:5.3f} "
              f"{r['velocity_m_s']:5.0f} m/s  Lf {r['final_length_mm']:6.2f} model "
              f"{r['model_final_length_mm']:6.2f} mm  {r['difference_pct']:+6.1f} %")
    for source, s in result["by_source"].items():
        print(f"{source:20s} {s['tests']:2d} tests  mean {s['mean_difference_pct']:+5.1f} %  "
              f"largest |difference| {s['max_abs_difference_pct']:4.1f} %")


if __name__ == "__main__":
    main()
