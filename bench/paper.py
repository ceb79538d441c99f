"""Benchmark: ``ionoheal paper`` in a fresh folder, every step computed (target of
``make demo``, which runs it with --quick: under 10 minutes on 2 cores from a fresh clone,
the virtual environment's creation included; that whole figure is
``../shared/tools/fresh-clone-check demo``'s).

    python bench/paper.py [--json] [--quick | --settings FILE] [--workers 2] [--out DIR]

Prints the wall time of the whole run and of each step (OUT/paper.json), with the Numba
kernels as they are in this environment's cache (compiled once they have been used).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
import time
from pathlib import Path

from ionoheal.cli import main as ionoheal


def run(out: Path, settings: list[str], workers: int | None) -> dict:
    t0 = time.perf_counter()
    extra = [] if workers is None else ["--workers", str(workers)]
    with contextlib.redirect_stdout(io.StringIO()):
        code = ionoheal(["paper", *settings, *extra, "--quiet", "--out", str(out)])
    wall = time.perf_counter() - t0
    if code != 0:
        raise SystemExit(code)
    manifest = json.loads((out / "paper.json").read_text())
    return {"settings": manifest["settings"]["name"], "wall_s": wall,
            "steps_s": {k: v.get("wall_s") for k, v in manifest["steps"].items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--quick", action="store_true")
    group.add_argument("--settings", default=None)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", type=Path, default=None, help="a fresh folder (default: temporary)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    settings = ["--quick"] if args.quick else (["--settings", args.settings] if args.settings
                                               else [])
    with tempfile.TemporaryDirectory() as tmp:
        result = run(args.out or Path(tmp) / "paper", settings, args.workers)
    if args.json:
        print(json.dumps(result))
        return
    print(f"ionoheal paper ({result['settings']}): {result['wall_s']:.0f} s")
    for step, wall in result["steps_s"].items():
        print(f"  {step:10s} {wall:8.1f} s")


if __name__ == "__main__":
    main()
