"""Shared fixtures, and the guard that keeps the fast tiers fast.

Tiers by directory (docs/testing.md): tests/unit and tests/integration are the fast tiers,
what a plain ``pytest`` runs; tests/acceptance holds the physics checks, marked ``slow`` by
its conftest. The guard fails a fast-tier test whose setup or call takes longer than
FAST_LIMIT_S, less the time Numba spent compiling or loading kernels in it (a fresh clone
compiles on first use; that is not the test's cost).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from numba.core import event

from material import params

FAST_LIMIT_S = 15.0
REPO = Path(__file__).resolve().parents[1]


class _CompileClock(event.Listener):
    """Seconds spent in Numba compilation (outermost events only) in this process."""

    def __init__(self) -> None:
        self.depth, self.total_s, self._start = 0, 0.0, 0.0

    def on_start(self, ev) -> None:
        if self.depth == 0:
            self._start = event.timer()
        self.depth += 1

    def on_end(self, ev) -> None:
        self.depth -= 1
        if self.depth == 0:
            self.total_s += event.timer() - self._start


CLOCK = _CompileClock()
event.register("numba:compile", CLOCK)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_setup(item):
    item._compile_at_setup = CLOCK.total_s
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    item._compile_at_call = CLOCK.total_s
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.when not in ("setup", "call") or not report.passed or "slow" in item.keywords:
        return
    started = getattr(item, f"_compile_at_{report.when}", CLOCK.total_s)
    own_s = report.duration - (CLOCK.total_s - started)
    if own_s > FAST_LIMIT_S:
        report.outcome = "failed"
        report.longrepr = (f"{item.nodeid}: {report.when} took {own_s:.1f} s (compilation "
                           f"left out), over the fast tiers' limit of {FAST_LIMIT_S:g} s: make "
                           "it cheaper or move it to tests/acceptance")


@pytest.fixture(scope="session")
def table7() -> params.Material:
    return params.load("table7")


@pytest.fixture(scope="session")
def table3() -> params.Material:
    return params.load("table3")
