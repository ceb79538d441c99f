"""Published Taylor tests (a table of bars, speeds and final lengths) and the model's answer
for each by the axisymmetric FE reference (:mod:`sph_impact.axisym_fe`).

Table columns (docs/data-formats.md): source, temperature_K, diameter_mm, length_mm,
velocity_m_s, final_length_mm; '#' lines are comments. The 47 room-temperature OFHC copper
tests of five series are in data/taylor/ofhc_copper_room_temperature.csv of the repository;
bench/taylor_datasets.py runs them all.
"""

from __future__ import annotations

import csv
from pathlib import Path

from material.fileio import InputError
from sph_impact.axisym_fe import solve
from sph_impact.case import taylor_end_us

COLUMNS = ("source", "temperature_K", "diameter_mm", "length_mm", "velocity_m_s",
           "final_length_mm")


def read_taylor_tests(path: Path) -> list[dict]:
    """The tests of a CSV with COLUMNS; InputError naming the file and the line."""
    if not path.is_file():
        raise InputError("expected a Taylor test table, got no such file", file=str(path))
    lines = [(k, line) for k, line in enumerate(path.read_text().splitlines(), 1)
             if line.strip() and not line.startswith("#")]
    reader = csv.DictReader([line for _, line in lines])
    if tuple(reader.fieldnames or ()) != COLUMNS:
        raise InputError(f"expected the header {','.join(COLUMNS)}", file=str(path),
                         line=lines[0][0] if lines else 1)
    tests = []
    for (k, _), row in zip(lines[1:], reader, strict=True):
        try:
            test = {"source": row["source"]} | {c: float(row[c]) for c in COLUMNS[1:]}
        except (TypeError, ValueError):
            raise InputError(f"expected numbers in {', '.join(COLUMNS[1:])}", file=str(path),
                             line=k) from None
        if not all(test[c] > 0 for c in COLUMNS[1:]):
            raise InputError(f"expected positive values, got {row}", file=str(path), line=k)
        tests.append(test)
    return tests


def run_test(test: dict, cells: int, friction: float) -> dict:
    """The test's row with the model's final length and its difference from the measured."""
    end_us = taylor_end_us(test["length_mm"])
    run = solve(test["velocity_m_s"], cells, end_us, friction, diameter_mm=test["diameter_mm"],
                length_mm=test["length_mm"], temperature_K=test["temperature_K"])
    model = run["final_length_mm"]
    return test | {"model_final_length_mm": model, "end_us": end_us,
                   "difference_pct": 100.0 * (model / test["final_length_mm"] - 1.0),
                   "energy_balance_error_pct": run["energy_balance_error_pct"],
                   "wall_s": run["wall_s"]}
