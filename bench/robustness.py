"""The extended model's Table 6 verdicts over its parameters' plausible ranges.

    python bench/robustness.py [--json] [--material table7_melt_network] [--spacing-mm 0.5]
                               [--end-us 300] [--workers 2] [--out DIR]

Writes each variant of sph_impact.robustness (the set, and each key of its [network.ranges]
at each end, one at a time) as DIR/sets/<variant>.toml and runs the six impact tests with
each as one map on a Dask LocalCluster of --workers processes (one Numba thread each),
every run to its stop rule or --end-us, each cached and resumable (DIR/cache, the runs'
checkpoints): a rerun with the same DIR computes only what is missing. Writes
DIR/robustness.md and DIR/robustness.png; prints the wall time, each variant's verdicts and
matches, and per test the keys that turn its verdict.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # the workers inherit it

from calibration.forward import ForwardRunner, ForwardTask  # noqa: E402
from material import params  # noqa: E402
from material.fileio import atomic_write_text  # noqa: E402
from sph_impact import robustness  # noqa: E402
from sph_impact.paper_tests import PAPER_IMPACT_TESTS, read_impact_tests  # noqa: E402
from sph_impact.sweep import PLATE_MODELS, matches_table6  # noqa: E402

DEFAULT_SPACING_MM = 0.5  # the spacing of the two models' comparison in docs/healing.md


def run(out: Path, material: str, spacing_mm: float, end_us: float | None, workers: int
        ) -> dict:
    mat = params.load(material)
    tests = read_impact_tests(PAPER_IMPACT_TESTS)
    sets = robustness.write_variants(mat, out / "sets")
    t0 = time.perf_counter()
    tasks = [(name, t.test, ForwardTask("sph_impact.sweep:run_test", {
        "test": t.test, "out_dir": str(out / name), "spacing_mm": spacing_mm,
        "model": str(path.resolve()), "end_us": end_us, "tests_file": None}))
        for name, path in sets.items() for t in tests]
    with ForwardRunner(out / "cache", n_workers=workers, progress=False,
                       log_path=out / "robustness.log") as runner:
        done = runner.map([task for *_, task in tasks])
    wall = time.perf_counter() - t0
    results: dict[str, dict[int, dict]] = {}
    for (name, test, _), result in zip(tasks, done, strict=True):
        results.setdefault(name, {})[test] = result
    source = (f"SPH at {spacing_mm:g} mm, each run to its stop rule"
              + ("" if end_us is None else f" or {end_us:g} µs"))
    atomic_write_text(out / "robustness.md",
                      robustness.robustness_markdown(mat, tests, results, source))
    robustness.robustness_png(out / "robustness.png", mat, tests, results,
                              f"{mat.name}, {source}")
    walls = {}
    for line in (out / "robustness.log").read_text().splitlines():
        entry = json.loads(line)
        kwargs = entry["kwargs"]
        walls[(Path(kwargs["out_dir"]).name, kwargs["test"])] = entry["wall_s"]
    return {
        "material": mat.name, "spacing_mm": spacing_mm, "end_us": end_us,
        "workers": workers, "wall_s": round(wall, 1), "runs": len(tasks),
        "variants": {name: {
            "matched": sum(matches_table6(t, r[t.test]) for t in tests),
            "tests": {str(t.test): {"healed": r[t.test]["healed"],
                                    "closure_time_us": r[t.test].get("closure_time_us"),
                                    "stop": r[t.test]["stop"],
                                    "end_time_us": r[t.test]["end_time_us"],
                                    "wall_s": walls.get((name, t.test))} for t in tests}}
            for name, r in results.items()},
        "per_test": robustness.verdict_rows(mat, tests, results),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--material", default=PLATE_MODELS["extended"],
                        help="a preset or TOML with a [network.ranges] table (default: the "
                             "extended model's)")
    parser.add_argument("--spacing-mm", type=float, default=DEFAULT_SPACING_MM)
    parser.add_argument("--end-us", type=float, default=None,
                        help="end every run here at the latest (default: the stop rule's)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    if args.out is not None:
        report = run(args.out, args.material, args.spacing_mm, args.end_us, args.workers)
    else:
        with tempfile.TemporaryDirectory() as tmp:
            report = run(Path(tmp), args.material, args.spacing_mm, args.end_us,
                         args.workers)
    if args.json:
        print(json.dumps(report))
        return
    print(f"{report['material']} at {report['spacing_mm']} mm: {report['runs']} runs in "
          f"{report['wall_s']} s on {report['workers']} workers")
    for name, v in report["variants"].items():
        verdicts = ", ".join(f"{k} {'healed' if r['healed'] else 'open'}"
                             for k, r in v["tests"].items())
        print(f"  {name}: {verdicts}; matched {v['matched']} of {len(v['tests'])}")
    for row in report["per_test"]:
        print(f"  test {row['test']}: base {'healed' if row['base_healed'] else 'open'}, "
              f"turned by {', '.join(row['turned_by']) or 'none'}")


if __name__ == "__main__":
    main()
