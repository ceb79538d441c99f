"""Shared fixtures, and the guard that keeps the fast tiers fast.

Tiers by directory (docs/testing.md): tests/unit and tests/integration are the fast tiers,
what a plain ``pytest`` runs; tests/acceptance holds the physics checks, marked ``slow`` by
its conftest. The guard fails a fast-tier test whose setup or call takes longer than
FAST_LIMIT_S, less the time Numba spent compiling or loading kernels in it (a fresh clone
compiles on first use; that is not the test's cost).

`make test` and `make test-fast` run one pytest process per core (pytest-xdist). Each such
worker runs Numba's parallel loops on its share of the cores (one thread each on two cores):
two processes of two threads each on two cores spend the time in the OpenMP layer's waits
for a descheduled thread, a 1.8 s FE test took 16 s that way. The tests that check a parallel
loop against its serial answer ask for two threads (the ``two_threads`` fixture).
"""

from __future__ import annotations

import os
from pathlib import Path

import numba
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


def worker_threads() -> int:
    """Numba threads for this pytest process: all of Numba's, divided among the xdist
    workers when there are several."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    return max(1, numba.config.NUMBA_NUM_THREADS // workers)


@pytest.fixture(autouse=True)
def _numba_threads_of_this_worker():
    """Each test starts on this process's share of the cores (set per test: Numba's thread
    count belongs to the calling thread)."""
    numba.set_num_threads(worker_threads())
    yield


@pytest.fixture
def two_threads() -> int:
    """Run the test's parallel loops on two threads (one where Numba has one), whatever the
    process's share of the cores: a race between threads shows only with several."""
    n = min(2, numba.config.NUMBA_NUM_THREADS)
    numba.set_num_threads(n)
    return n


@pytest.fixture(scope="session")
def table7() -> params.Material:
    return params.load("table7")


@pytest.fixture(scope="session")
def table3() -> params.Material:
    return params.load("table3")
