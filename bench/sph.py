"""Benchmark of the SPH step: throughput, cost per neighbour pair, scaling and memory.

    .venv/bin/python bench/sph.py --json                 # the PySPH impact3d problem, 40 steps
    .venv/bin/python bench/sph.py --case FILE --spacing-mm 0.7 --steps 20 --json
    .venv/bin/python bench/sph.py --scaling --json       # 3 sizes over 8x in N, one process each
    .venv/bin/python bench/sph.py --phases --json        # + ms per step in each phase

ns_per_pair_step_per_core = wall_s x threads / (neighbour pairs x steps), a pair being an
ordered (i, j) inside the kernel support; cpu_ns_per_pair_step uses the process CPU time
instead of wall time x threads, which stays honest on a machine shared with other jobs.
Compilation is excluded (a few warm-up steps first); peak_rss_mb is the process's peak
resident memory during the timed steps (the high-water mark is reset after the warm-up, so
compilation does not count; it includes the interpreter and compiled code, ~200 MB; on a cold
Numba cache, after a source edit, the compiler's own ~200 MB stays resident: run it twice).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CASE = ROOT / "bench" / "cases" / "pysph_impact3d.toml"
# 9.5x in N (15k-130k particles on the default case). Not 1.0 mm: at 3.8k particles the plate
# is two particles thick, most particles sit on a surface (42 neighbours against 63-70 in the
# bulk), and below step.PARALLEL_MIN the step runs on one thread, so the coarsest size measured
# the surface share and the threading switch rather than the cost growth of the solver.
SCALING_SPACINGS = "0.7,0.5,0.33"


def _reset_peak_rss() -> None:
    """Linux: writing 5 to clear_refs resets VmHWM (the peak resident set)."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:
        pass


def _peak_rss_mb() -> float:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# The calls of step._step timed by --phases: (phase, module attribute that step.py calls).
PHASES = (("lists", "neighbours.update"), ("sweep1", "velocity_gradient"),
          ("update", "stress_update"), ("sweep2", "internal_forces"))


def _time_phases(step_module, totals: dict) -> None:
    """Wrap the functions the step calls so that each adds its wall time to totals [s];
    step.py itself is not touched (it stays the algorithm, line by line)."""
    for phase, attr in PHASES:
        owner, _, name = attr.rpartition(".")
        target = getattr(step_module, owner) if owner else step_module
        inner = getattr(target, name)

        def timed(*args, _inner=inner, _phase=phase, **kwargs):
            t0 = time.perf_counter()
            try:
                return _inner(*args, **kwargs)
            finally:
                totals[_phase] += time.perf_counter() - t0

        setattr(target, name, timed)


def measure(case_path: Path, spacing_mm: float | None, steps: int, warmup: int,
            phases: bool = False) -> dict:

    from sph_impact import load_case
    from sph_impact.bodies import build_state
    from sph_impact.integrator import time_step
    from sph_impact.kernels import SUPPORT
    from sph_impact.neighbours import count_within
    from sph_impact.step import initialize, step, step_threads

    case = load_case(case_path).with_overrides(spacing_mm=spacing_mm)
    state = build_state(case)
    initialize(state)
    for _ in range(warmup):
        step(state, time_step(state, state.omega_contact))
    # the pair count compiles here too, not inside the timed loop
    sc = state.scratch
    count_within(sc["offsets"], sc["nbr"], state.x, (SUPPORT * state.h) ** 2, state.period)
    totals = dict.fromkeys([phase for phase, _ in PHASES], 0.0)
    if phases:
        from sph_impact import step as step_module
        _time_phases(step_module, totals)
    _reset_peak_rss()
    pairs = 0
    rebuilds = state.scratch.get("rebuilds", 0)
    wall = cpu = 0.0
    for _ in range(steps):
        dt = time_step(state, state.omega_contact)
        t0, c0 = time.perf_counter(), time.process_time()
        step(state, dt)
        wall += time.perf_counter() - t0
        cpu += time.process_time() - c0
        sc = state.scratch
        pairs += count_within(sc["offsets"], sc["nbr"], state.x, (SUPPORT * state.h) ** 2,
                              state.period)
    n = state.n
    threads = step_threads(n)
    mean_pairs = pairs / steps
    out = {
        "case": case.name, "spacing_mm": state.dx * 1e3, "particles": n, "steps": steps,
        "threads": threads, "mean_neighbors": mean_pairs / n,
        "list_rebuilds_per_step": (state.scratch.get("rebuilds", 0) - rebuilds) / steps,
        "wall_s": wall, "cpu_s": cpu, "particle_steps_per_s": n * steps / wall,
        "ns_per_pair_step_per_core": wall * threads / (mean_pairs * steps) * 1e9,
        "cpu_ns_per_pair_step": cpu / (mean_pairs * steps) * 1e9,
        "peak_rss_mb": _peak_rss_mb(),
        "load_average": os.getloadavg()[0],
    }
    if phases:  # ms per step; "other": kick, drift, contact, the Balsara switch, bookkeeping
        ms = {k: v / steps * 1e3 for k, v in totals.items()}
        ms["other"] = wall / steps * 1e3 - sum(ms.values())
        out["phase_ms_per_step"] = ms
    return out


def scaling(case_path: Path, spacings: list[float], steps: int) -> dict:
    """One subprocess per size (peak RSS per size); exponent of wall per step in N.

    A short run first fills the Numba cache: a process that compiles keeps ~200 MB of
    compiler memory resident, which would land in the first size's peak RSS (380 MB against
    180 after a source edit) and ruin the slope."""
    subprocess.run([sys.executable, __file__, "--case", str(case_path), "--spacing-mm",
                    str(max(spacings)), "--steps", "1", "--warmup", "1", "--json"],
                   capture_output=True, text=True, check=True)
    runs = []
    for dx in spacings:
        out = subprocess.run(
            [sys.executable, __file__, "--case", str(case_path), "--spacing-mm", str(dx),
             "--steps", str(steps), "--json"], capture_output=True, text=True, check=True)
        runs.append(json.loads(out.stdout))
    n = np.array([r["particles"] for r in runs], float)
    wall = np.array([r["wall_s"] / r["steps"] for r in runs])
    cpu = np.array([r["cpu_s"] / r["steps"] for r in runs])
    rss = np.array([r["peak_rss_mb"] for r in runs])
    return {
        "runs": runs, "n_range": float(n.max() / n.min()),
        "wall_exponent": float(np.polyfit(np.log(n), np.log(wall), 1)[0]),
        "cpu_exponent": float(np.polyfit(np.log(n), np.log(cpu), 1)[0]),
        # marginal memory: the slope of peak RSS in N (the interpreter and the compiled
        # code are a fixed ~200 MB, not per particle)
        "bytes_per_particle": float(np.polyfit(n, rss * 1024 * 1024, 1)[0]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", type=Path, default=DEFAULT_CASE)
    ap.add_argument("--spacing-mm", type=float, default=None)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--scaling", action="store_true",
                    help="run the case at --spacings, one process each: exponent of wall time "
                    "in N and the marginal memory per particle")
    ap.add_argument("--spacings", default=SCALING_SPACINGS,
                    help="comma-separated spacings [mm] of --scaling (default %(default)s)")
    ap.add_argument("--phases", action="store_true",
                    help="also report the wall time per step of each phase (neighbour lists, "
                    "sweep 1, particle update, sweep 2, other) [ms]")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.scaling:
        try:
            spacings = [float(v) for v in args.spacings.split(",")]
        except ValueError:
            sys.exit(f"bench/sph.py: error: --spacings: expected comma-separated numbers [mm], "
                     f"got {args.spacings!r}")
        if len(spacings) < 2 or min(spacings) <= 0:
            sys.exit("bench/sph.py: error: --spacings: expected at least two positive spacings")
        out = scaling(args.case, spacings, args.steps)
    else:
        out = measure(args.case, args.spacing_mm, args.steps, args.warmup, args.phases)
    print(json.dumps(out, indent=None if args.json else 2))


if __name__ == "__main__":
    main()
