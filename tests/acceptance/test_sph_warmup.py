"""The warm-up fills the kernel cache for the runs after it: with an empty cache, one
``python -m sph_impact.warmup``, then an impact of either plate model run well past
perforation into the long run (the closure measure, the departure of the debris) compiles
nothing more: the cache holds the same compiled files before and after it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# an impact that perforates and enters the long run within its window at this spacing
AFTER = """
import sys
from sph_impact.sweep import plate_material, run_test
run_test(1, sys.argv[1], spacing_mm=1.0, model=plate_material(sys.argv[2]), end_us=30.0)
"""


def _compiled(cache: Path) -> set[str]:
    return {p.relative_to(cache).as_posix() for p in cache.rglob("*.nbc")}


@pytest.fixture(scope="module")
def warmed(tmp_path_factory) -> tuple[dict, Path, set[str]]:
    """An empty kernel cache after one warm-up (module scope: the compilation once)."""
    cache = tmp_path_factory.mktemp("numba")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    subprocess.run([sys.executable, "-m", "sph_impact.warmup"], cwd=ROOT, env=env,
                   check=True, timeout=600)
    return env, cache, _compiled(cache)


@pytest.mark.parametrize("model", ["jc", "extended"])
def test_after_the_warmup_an_impact_compiles_nothing(warmed, tmp_path, model) -> None:
    env, cache, compiled = warmed
    assert len(compiled) > 10  # the solver's kernels, not an empty cache
    subprocess.run([sys.executable, "-c", AFTER, str(tmp_path), model], cwd=ROOT,
                   env=env, check=True, timeout=600)
    assert _compiled(cache) == compiled
    result = json.loads((tmp_path / "test1" / "result.json").read_text())
    assert result["perforated"]
