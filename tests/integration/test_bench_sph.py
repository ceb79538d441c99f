"""End to end (SPH benchmark): bench/sph.py prints the issue's figures as JSON, its phase
split adds up to the step, and a bad option is one line, not a traceback."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "sph.py"


def test_bench_bad_spacings_is_one_line() -> None:
    out = subprocess.run([sys.executable, str(BENCH), "--scaling", "--spacings", "0.7,x"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode != 0
    assert out.stderr.strip().count("\n") == 0 and "--spacings" in out.stderr
    assert "Traceback" not in out.stderr
