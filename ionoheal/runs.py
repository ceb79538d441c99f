"""The runs the app maps on Dask through the forward runner: the impact sweep and the Taylor
bars. Each run is cached (OUT/cache) and an SPH run resumes from its own checkpoint, so a
rerun after a stop or a fault recomputes nothing finished."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from calibration.forward import ForwardRunner, ForwardTask
from sph_impact.paper_tests import ImpactTest


def impact_sweep(runner: ForwardRunner, out: Path, tests: Sequence[ImpactTest],
                 spacing_mm: float, model: str, end_us: float | None,
                 tests_file: str | None, projectile: str = "rigid") -> dict[int, dict]:
    """Every test of ``tests`` into out/testN; test number -> result.json. Raises
    ForwardError (the finished runs kept) when a run fails."""
    return {test: runs[0] for test, runs in impact_ensemble(
        runner, out, tests, spacing_mm, model, end_us, tests_file, projectile, 1).items()}


def impact_ensemble(runner: ForwardRunner, out: Path, tests: Sequence[ImpactTest],
                    spacing_mm: float, model: str, end_us: float | None,
                    tests_file: str | None, projectile: str = "rigid", members: int = 1
                    ) -> dict[int, list[dict]]:
    """:func:`impact_sweep` with each test run ``members`` times, member k > 0 with the
    shot line moved against the lattice into out/testN_mK (sph_impact.sweep); test number
    -> the members' result.json, the centred run first."""
    # the projectile and the member only when not the default: the centred rigid runs'
    # cache keys stay
    extra = {} if projectile == "rigid" else {"projectile": projectile}
    keys = [(t.test, k) for t in tests for k in range(members)]
    tasks = [ForwardTask("sph_impact.sweep:run_test", {
        "test": test, "out_dir": str(out), "spacing_mm": spacing_mm, "model": model,
        "end_us": end_us, "tests_file": None if tests_file is None else
        str(Path(tests_file).resolve()), **extra, **({"member": k} if k else {})})
        for test, k in keys]
    out_runs: dict[int, list[dict]] = {t.test: [] for t in tests}
    for (test, _), r in zip(keys, runner.map(tasks), strict=True):
        out_runs[test].append(r)
    return out_runs


def taylor_sph(runner: ForwardRunner, out: Path, velocities_m_s: Sequence[float],
               spacing_mm: float | None) -> list[dict]:
    """The SPH copper bar of validation.md §C at each speed, into out/v<speed>; result.json
    each."""
    return runner.map([ForwardTask("sph_impact.taylor_tests:run_sph_bar", {
        "velocity_m_s": v, "spacing_mm": spacing_mm, "out_dir": str(out / f"v{v:g}")})
        for v in velocities_m_s])


def taylor_fe(runner: ForwardRunner, tests: Sequence[dict], cells: int, friction: float
              ) -> list[dict]:
    """The axisymmetric FE answer of the same model for each published test (its row with
    the model's final length and the difference)."""
    return runner.map([ForwardTask("sph_impact.taylor_tests:run_test", {
        "test": t, "cells": cells, "friction": friction}) for t in tests])
