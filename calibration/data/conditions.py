"""Test conditions: the temperature and speed of a tensile test, and the paper's programme.

The strain rate of a test is its crosshead speed over the 22 mm grip distance of the half
ASTM D1708 specimen (docs/data-formats.md §1); this module is where that conversion lives.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from material.fileio import InputError
from material.units import KELVIN
from meshes.dogbone import GRIP_DISTANCE_MM  # strain rate = crosshead speed / 22 mm

SECONDS_PER_MINUTE = 60.0
# A manifest that gives both the rate and the crosshead speed: beyond 2 % one is a typo.
RATE_AGREEMENT = 0.02
# A curve is "at" a condition within these: a test "at 23 °C" is 22-24 °C, and 10 mm/min is
# 0.0075 or 0.0076 1/s depending on how the rate was rounded.
CONDITION_TOLERANCE_C = 1.0
CONDITION_RATE_TOLERANCE = 0.05


def crosshead_to_rate(crosshead_mm_per_min: float) -> float:
    """Nominal strain rate (1/s) of a crosshead speed (mm/min) over the grip distance."""
    return crosshead_mm_per_min / SECONDS_PER_MINUTE / GRIP_DISTANCE_MM


def rate_to_crosshead(strain_rate_per_s: float) -> float:
    """The crosshead speed (mm/min) of a nominal strain rate (1/s) over the grip distance."""
    return strain_rate_per_s * SECONDS_PER_MINUTE * GRIP_DISTANCE_MM


def rate_matches(rate_per_s: float, nominal_per_s: float,
                 tolerance: float = CONDITION_RATE_TOLERANCE) -> bool:
    """Whether a curve's rate is the nominal one, within ``tolerance`` (relative)."""
    return abs(rate_per_s - nominal_per_s) <= tolerance * nominal_per_s


@dataclass(frozen=True)
class Condition:
    """One test condition: initial temperature [°C] and nominal strain rate [1/s]."""

    temperature_C: float
    strain_rate_per_s: float
    crosshead_mm_per_min: float | None = None
    max_strain: float = 1.0

    @property
    def temperature_K(self) -> float:
        return self.temperature_C + KELVIN

    @property
    def speed_mm_per_min(self) -> float:
        """The crosshead speed, given or from the rate over the grip distance."""
        return self.crosshead_mm_per_min or rate_to_crosshead(self.strain_rate_per_s)

    @property
    def curve_id(self) -> str:
        speed = (f"{self.crosshead_mm_per_min:g}mmpmin" if self.crosshead_mm_per_min
                 else f"{self.strain_rate_per_s:.3g}ps")
        return f"T{self.temperature_C:g}C_{speed}"

    def with_max_strain(self, max_strain: float) -> Condition:
        return Condition(self.temperature_C, self.strain_rate_per_s, self.crosshead_mm_per_min,
                         max_strain)


def at_condition(curves: Sequence, temperature_C: float, strain_rate_per_s: float,
                 temperature_tol_C: float = CONDITION_TOLERANCE_C,
                 rate_tol: float = CONDITION_RATE_TOLERANCE) -> list:
    """The curves (anything with temperature_C and strain_rate_per_s) at a condition."""
    return [c for c in curves if abs(c.temperature_C - temperature_C) <= temperature_tol_C
            and rate_matches(c.strain_rate_per_s, strain_rate_per_s, rate_tol)]


def crosshead(temperature_C: float, mm_per_min: float, max_strain: float = 1.0) -> Condition:
    return Condition(temperature_C, crosshead_to_rate(mm_per_min), mm_per_min, max_strain)


# The paper's test programme (§2.3): 23 °C at 0.1–500 mm/s, and -40 to 60 °C at 10–500 mm/min.
# Speeds between the end points are the ones §2.4 names (10, 25, 65, 180, 500 mm/min) and
# decades of mm/s; temperatures -40, 0, 23, 40, 60 °C.
CONDITION_SETS: dict[str, tuple[Condition, ...]] = {
    "stage1": (crosshead(23, 10), crosshead(60, 10), crosshead(23, 500 * 60)),
    "paper": (
        *(crosshead(23, v * 60) for v in (0.1, 1.0, 10.0, 100.0, 500.0)),
        *(crosshead(23, v) for v in (10, 25, 65, 180, 500)),
        *(crosshead(t, v) for t in (-40, 0, 40, 60) for v in (10, 180, 500)),
    ),
    # 15 curves for the diagnosis: the rate range at 23 °C, temperatures across the
    # order-disorder transition (23-42 °C, paper §3.3) at 10 mm/min, two faster hot tests.
    "diagnose": (
        *(crosshead(23, v) for v in (10, 100, 60, 600, 6000, 30000)),
        *(crosshead(t, 10) for t in (-40, 0, 30, 35, 40, 50, 60)),
        crosshead(40, 500), crosshead(60, 500),
    ),
}


def read_conditions(spec: str) -> tuple[Condition, ...]:
    """A named set (stage1, paper, diagnose) or a CSV with temperature_C and a rate column.

    CSV columns: temperature_C, strain_rate_per_s or crosshead_mm_per_min, optional max_strain.
    """
    if spec in CONDITION_SETS:
        return CONDITION_SETS[spec]
    path = Path(spec)
    if not path.is_file():
        raise InputError(f"{spec}: expected a condition set ({', '.join(CONDITION_SETS)}) "
                         "or a CSV file of conditions")
    out = []
    with path.open(newline="") as fh:
        rows = csv.DictReader(line for line in fh if not line.startswith("#"))
        for line, row in enumerate(rows, start=2):
            try:
                temp = float(row["temperature_C"])
                max_strain = float(row.get("max_strain") or 1.0)
                if row.get("crosshead_mm_per_min"):
                    out.append(crosshead(temp, float(row["crosshead_mm_per_min"]), max_strain))
                else:
                    out.append(Condition(temp, float(row["strain_rate_per_s"]), None, max_strain))
            except (KeyError, TypeError, ValueError):
                raise InputError(
                    f"{path}:{line}: expected numbers in temperature_C and strain_rate_per_s "
                    f"or crosshead_mm_per_min, got {dict(row)}") from None
    if not out:
        raise InputError(f"{path}: expected at least one condition row")
    return tuple(out)
