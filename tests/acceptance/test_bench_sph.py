"""End to end (SPH benchmark): bench/sph.py prints its figures as JSON, its timed phases
do not overlap and cover the step, and a bad option is one line, not a traceback."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "sph.py"


def test_bench_json_has_the_figures_and_phases_that_cover_the_step() -> None:
    out = subprocess.run([sys.executable, str(BENCH), "--spacing-mm", "1.0", "--steps", "3",
                          "--warmup", "1", "--phases", "--json"],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    r = json.loads(out.stdout)
    for key in ("particles", "steps", "mean_neighbors", "wall_s", "particle_steps_per_s",
                "ns_per_pair_step_per_core", "peak_rss_mb"):
        assert r[key] > 0, key
    assert r["steps"] == 3
    ms = r["phase_ms_per_step"]
    assert set(ms) == {"lists", "sweep1", "update", "sweep2", "other"}
    assert all(ms[k] > 0 for k in ("sweep1", "update", "sweep2"))
    # "other" is the step's wall time less the timed phases: the timers must not overlap
    # (other >= 0) and must cover the step's work (other under half of it)
    assert 0 <= ms["other"] < 0.5 * r["wall_s"] / r["steps"] * 1e3
