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
    # the projectile only when it is not the default: the rigid sweeps' cache keys stay
    extra = {} if projectile == "rigid" else {"projectile": projectile}
    tasks = [ForwardTask("sph_impact.sweep:run_test", {
        "test": t.test, "out_dir": str(out), "spacing_mm": spacing_mm, "model": model,
        "end_us": end_us, "tests_file": None if tests_file is None else
        str(Path(tests_file).resolve()), **extra}) for t in tests]
    return {t.test: r for t, r in zip(tests, runner.map(tasks), strict=True)}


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
