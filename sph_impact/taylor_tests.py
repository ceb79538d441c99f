"""Published Taylor tests (a table of bars, speeds and final lengths) and the model's answer
for each by the axisymmetric FE reference (:mod:`sph_impact.axisym_fe`).

Table columns (docs/data-formats.md): source, temperature_K, diameter_mm, length_mm,
velocity_m_s, final_length_mm; '#' lines are comments. The 47 room-temperature OFHC copper
tests of five series are :data:`PUBLISHED_TAYLOR_TESTS` (package data);
bench/taylor_datasets.py runs them all.
"""

from __future__ import annotations

import csv
from pathlib import Path

from material.fileio import InputError
from sph_impact.axisym_fe import solve
from sph_impact.case import taylor_case, taylor_end_us
from sph_impact.run import run_case

# 47 room-temperature OFHC copper tests, five published series (sources in the file's header)
PUBLISHED_TAYLOR_TESTS: Path = Path(__file__).resolve().parent / "data" / "taylor_ofhc_copper.csv"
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


def summary(rows: list[dict]) -> dict:
    """Per series: the number of tests, the mean and the largest |difference| in %."""
    out = {}
    for source in dict.fromkeys(r["source"] for r in rows):
        d = [r["difference_pct"] for r in rows if r["source"] == source]
        out[source] = {"tests": len(d), "mean_difference_pct": sum(d) / len(d),
                       "max_abs_difference_pct": max(abs(x) for x in d)}
    return out


def published_png(rows: list[dict], path: Path, cells: int, friction: float) -> None:
    """Model against experiment, Lf / L0, one colour a series, with the +-3 % band."""
    import matplotlib  # noqa: PLC0415 - figures only when asked

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(6.0, 5.6))
    lo, hi = 0.5, 0.95
    ax.fill_between([lo, hi], [lo * 0.97, hi * 0.97], [lo * 1.03, hi * 1.03], color="0.9",
                    label="within 3 %")
    ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
    for source in dict.fromkeys(r["source"] for r in rows):
        sel = [r for r in rows if r["source"] == source]
        ax.plot([r["final_length_mm"] / r["length_mm"] for r in sel],
                [r["model_final_length_mm"] / r["length_mm"] for r in sel], "o", ms=5,
                label=source.replace("_", " "))
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_aspect("equal")
    ax.set_xlabel("experiment Lf / L0")
    ax.set_ylabel("model Lf / L0 (Johnson–Cook 1983 constants)")
    ax.set_title(f"OFHC copper Taylor tests, room temperature\naxisymmetric FE, {cells} cells "
                 f"across the radius, wall friction {friction:g}", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def run_sph_bar(velocity_m_s: float, spacing_mm: float | None, out_dir: str,
                end_us: float | None = None) -> dict:
    """The SPH bar of validation.md §C at velocity_m_s into out_dir (resumed from its
    checkpoint when one is there); its result.json. A unit of work for a scheduler."""
    case = taylor_case(velocity_m_s, spacing_mm, end_us)
    return run_case(case, Path(out_dir), progress=False, resume=True)
