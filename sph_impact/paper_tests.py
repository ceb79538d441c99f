"""Impact test table (docs/data-formats.md §3): reader with validation, writer, the paper's
table (shipped with the package); the paper's own SPH results (its Table 8).

Units: velocity km/s, plate thickness and projectile diameter mm.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from material.fileio import (
    InputError,
    atomic_write_text,
    csv_text,
    fmt_float,
    parse_float,
    read_csv_table,
)

REQUIRED_COLUMNS = ("test", "velocity_km_s", "thickness_mm", "projectile_diameter_mm", "healed")
TABLE_NAME = "impact_tests.csv"
# Paper Tables 1 and 6 with the §3.1 observations, package data of sph_impact.
PAPER_IMPACT_TESTS: Path = Path(__file__).resolve().parent / "data" / TABLE_NAME
# Paper Table 8: its SPH exit speeds of tests 1 and 3, package data of sph_impact.
PAPER_SPH_RESULTS: Path = Path(__file__).resolve().parent / "data" / "paper_sph_results.csv"


@dataclass(frozen=True)
class ImpactTest:
    """One shot: velocity (km/s) on a plate of thickness_mm (mm) by a projectile (mm).

    ``healed`` is the visual hole closure; ``observations`` holds any further columns as
    raw strings ('' when blank), in file order.
    """

    test: int
    velocity_km_s: float
    thickness_mm: float
    projectile_diameter_mm: float
    healed: bool
    observations: dict[str, str] = field(default_factory=dict)


def read_impact_tests(path: str | Path) -> tuple[ImpactTest, ...]:
    """Read and validate an impact test table (a file, or a folder holding impact_tests.csv)."""
    path = Path(path)
    if path.is_dir():
        path = path / TABLE_NAME
    display = str(path)
    if not path.is_file():
        raise InputError("expected an impact test table, got no such file", file=display)
    table = read_csv_table(path, display)
    table.require(*REQUIRED_COLUMNS)
    if not table.rows:
        raise InputError("expected at least one test row after the header, got none",
                         file=display)
    extra = [h for h in table.header if h and h not in REQUIRED_COLUMNS]
    first_line: dict[int, int] = {}
    tests = []
    for line, row in table.rows:
        number = _positive_int(row["test"], file=display, line=line)
        if number in first_line:
            raise InputError(
                f"expected unique test numbers, got {number} on line {first_line[number]} "
                f"and again on line {line}",
                file=display, line=line, column="test",
            )
        first_line[number] = line
        values = {}
        for col in ("velocity_km_s", "thickness_mm", "projectile_diameter_mm"):
            values[col] = parse_float(row[col], file=display, line=line, column=col)
            if values[col] <= 0:
                raise InputError(f"expected a positive number, got {row[col]!r}",
                                 file=display, line=line, column=col)
        healed = row["healed"].lower()
        if healed not in ("yes", "no"):
            raise InputError(f"expected 'yes' or 'no', got {row['healed']!r}",
                             file=display, line=line, column="healed")
        tests.append(ImpactTest(number, healed=healed == "yes",
                                observations={h: row[h] for h in extra}, **values))
    return tuple(tests)


def _positive_int(text: str, *, file: str, line: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise InputError(
            f"expected a positive integer test number, got {text!r}" if text
            else "expected a positive integer test number, got an empty cell",
            file=file, line=line, column="test",
        ) from None
    if value <= 0:
        raise InputError(f"expected a positive integer test number, got {text!r}",
                         file=file, line=line, column="test")
    return value


def write_impact_tests(path: str | Path, tests: Sequence[ImpactTest]) -> Path:
    """Write the table (atomically) to ``path`` (a folder gets impact_tests.csv); return it.

    Columns: the required ones, then every observation key in order of first appearance.
    """
    path = Path(path)
    if path.is_dir():
        path = path / TABLE_NAME
    extra: dict[str, None] = {}  # ordered set
    for t in tests:
        for key in t.observations:
            if key in REQUIRED_COLUMNS:
                raise ValueError(f"test {t.test}: observation {key!r} shadows a required column")
            if any(c in str(t.observations[key]) for c in "\r\n"):
                raise ValueError(f"test {t.test}: observation {key!r} holds a line break")
            extra.setdefault(key, None)
    rows = [[*REQUIRED_COLUMNS, *extra]]
    for t in tests:
        rows.append([
            str(t.test), fmt_float(t.velocity_km_s), fmt_float(t.thickness_mm),
            fmt_float(t.projectile_diameter_mm), "yes" if t.healed else "no",
            *(str(t.observations.get(key, "")) for key in extra),
        ])
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, csv_text(rows))
    return path


@dataclass(frozen=True)
class PaperSPHResult:
    """A row of the paper's Table 8: its simulated exit speed (km/s) and healing (words)."""

    test: int
    v_out_km_s: float
    healing: str


def read_paper_sph_results(path: str | Path = PAPER_SPH_RESULTS) -> tuple[PaperSPHResult, ...]:
    """The paper's Table 8 (columns test, v_out_km_s, healing)."""
    display = str(path)
    if not Path(path).is_file():
        raise InputError("expected the paper's SPH results table, got no such file",
                         file=display)
    table = read_csv_table(Path(path), display)
    table.require("test", "v_out_km_s", "healing")
    return tuple(PaperSPHResult(_positive_int(row["test"], file=display, line=line),
                                parse_float(row["v_out_km_s"], file=display, line=line,
                                            column="v_out_km_s"), row["healing"])
                 for line, row in table.rows)
