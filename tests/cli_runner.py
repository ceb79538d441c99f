"""The ``ionoheal`` command line run in this process, as a test sees a subprocess: exit
status, stdout and stderr (no interpreter start and no kernel-cache load per call)."""

from __future__ import annotations

import contextlib
import io
import os
from dataclasses import dataclass
from pathlib import Path

from ionoheal.cli import main


@dataclass(frozen=True)
class Completed:
    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str, check: bool = True, cwd: str | Path | None = None) -> Completed:
    """``ionoheal ARGS``; check: assert it exited 0. An exception the command does not turn
    into an exit status (a bug) propagates with its traceback."""
    out, err = io.StringIO(), io.StringIO()
    here = Path.cwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:  # argparse's own refusals
                code = exc.code if isinstance(exc.code, int) else 2
    finally:
        os.chdir(here)
    done = Completed(code, out.getvalue(), err.getvalue())
    if check:
        assert done.returncode == 0, done.stderr
    return done
