"""Benchmark: the six impact tests of the paper as one sweep (target: under 30 min on 2 cores).

    python bench/sweep.py [--json] [--spacing-mm 0.4] [--model jc|extended]
                          [--projectile rigid|deformable] [--ensemble K] [--workers 2]
                          [--out DIR]

Runs ``ionoheal impact --all`` (sph_impact.sweep.run_test on a Dask LocalCluster of
``--workers`` processes, one Numba thread each) in a fresh folder (a temporary one unless
--out), every run computed to its stop rule. Prints the wall time of the sweep, each test's
simulated time, steps, stop and wall time (from the runner's log), and the Table 6 matches;
with --ensemble K, each test's K verdicts (the shot line moved against the particle lattice,
sph_impact.sweep) and the matches of their majorities.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # the workers inherit it

from ionoheal.cli import main as ionoheal  # noqa: E402
from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests  # noqa: E402
from sph_impact.sweep import (  # noqa: E402
    PROJECTILES,
    SWEEP_SPACING_MM,
    matches_table6,
)


def sweep(out: Path, spacing_mm: float, workers: int, model: str = "jc",
          projectile: str = "rigid", ensemble: int = 1) -> dict:
    t0 = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):  # its table: the figures come below
        code = ionoheal(["impact", "--all", "--spacing-mm", str(spacing_mm), "--model", model,
                         "--projectile", projectile, "--ensemble", str(ensemble),
                         "--workers", str(workers), "--quiet", "--out", str(out)])
    wall = time.perf_counter() - t0
    if code != 0:
        raise SystemExit(code)
    doc = json.loads((out / "sweep.json").read_text())
    results, members = doc["results"], doc.get("ensemble", {})
    walls = {}
    for line in (out / "sweep.log").read_text().splitlines():
        entry = json.loads(line)
        if entry["kwargs"].get("member", 0) == 0:  # the centred run's
            walls[str(entry["kwargs"]["test"])] = entry["wall_s"]
    tests = {str(t.test): t for t in read_impact_tests(PAPER_IMPACT_TESTS)}
    rows = {k: {"end_time_us": r["end_time_us"], "steps": r["steps"], "stop": r["stop"],
                "perforated": r["perforated"], "healed": r["healed"],
                "measured_healed": tests[k].healed, "matches": matches_table6(tests[k], r),
                "wall_s": walls.get(k)} for k, r in results.items()}
    report = {"spacing_mm": spacing_mm, "model": model, "projectile": projectile,
              "workers": workers, "ensemble": ensemble,
              "wall_s": round(wall, 1),
              "matched": sum(r["matches"] for r in rows.values()),
              "tests": rows}
    if members:
        for k, row in rows.items():
            row["ensemble_verdicts"] = members[k]["verdicts"]
            row["ensemble_verdict"] = members[k]["verdict"]
        report["ensemble_matched"] = sum(
            r["ensemble_verdict"] == ("healed" if r["measured_healed"] else "open")
            for r in rows.values())
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--spacing-mm", type=float, default=SWEEP_SPACING_MM)
    parser.add_argument("--model", default="jc", help="the plate model: jc or extended")
    parser.add_argument("--projectile", default="rigid", choices=PROJECTILES)
    parser.add_argument("--ensemble", type=int, default=1, metavar="K",
                        help="each test K times, the shot line moved against the lattice")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    if args.out is not None:
        report = sweep(args.out, args.spacing_mm, args.workers, args.model, args.projectile,
                       args.ensemble)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            report = sweep(Path(tmp) / "sweep", args.spacing_mm, args.workers, args.model,
                           args.projectile, args.ensemble)
    if args.json:
        print(json.dumps(report))
        return
    print(f"sweep ({report['model']}) at {report['spacing_mm']} mm on {report['workers']} "
          f"workers: "
          f"{report['wall_s']} s, Table 6 outcomes matched {report['matched']} of "
          f"{len(report['tests'])}")
    for k, r in sorted(report["tests"].items()):
        print(f"  test {k}: {r['end_time_us']:.1f} us, {r['steps']} steps, {r['stop']}, "
              f"healed {r['healed']} (measured {r['measured_healed']}), {r['wall_s']:.0f} s"
              + (f"; ensemble {r['ensemble_verdicts']} -> {r['ensemble_verdict']}"
                 if "ensemble_verdict" in r else ""))
    if "ensemble_matched" in report:
        print(f"by the ensembles' verdicts: {report['ensemble_matched']} of "
              f"{len(report['tests'])}")


if __name__ == "__main__":
    main()
