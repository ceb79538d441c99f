"""bench/point.py, the material point's cost with and without sensitivities, on two repeats:
it prints one row per thermal mode and direction count, in JSON, and its directions are
the packed change per unit of each value."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from material import params

BENCH = Path(__file__).resolve().parents[2] / "bench" / "point.py"


def _bench_module():
    """The script as a module, in this process (the conftest leaves its kernels'
    compilation out of the test's time)."""
    spec = importlib.util.spec_from_file_location("point_bench", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_point_benchmark_prints_each_case(monkeypatch, capsys) -> None:
    bench = _bench_module()
    monkeypatch.setattr("sys.argv", ["point.py", "--json", "--repeats", "2"])
    bench.main()
    out = json.loads(capsys.readouterr().out)
    assert [(r["thermal"], r["directions"]) for r in out["rows"]] == [
        ("isothermal", 0), ("isothermal", 6), ("isothermal", 7),
        ("adiabatic", 0), ("adiabatic", 6), ("adiabatic", 7)]
    assert all(r["ms"] > 0 for r in out["rows"])


def test_the_benchmark_directions_are_per_unit_of_each_value() -> None:
    table7 = params.load("table7")
    directions, steps = _bench_module().directions(table7, with_k_E=True)
    assert directions.shape == (7, table7.packed().size)
    # A in MPa moves A_Pa by 1e6 per unit, k_E its own slot by 1 (to the rounding of a
    # forward difference of 1e-7: 1e-9)
    assert np.count_nonzero(directions[0]) == 1
    assert directions[0].max() == pytest.approx(1e6, rel=1e-8)
    assert np.count_nonzero(directions[6]) == 1
    assert directions[6].max() == pytest.approx(1.0, rel=1e-8)
