"""Tensile data directory (docs/data-formats.md §1): reader with validation, writer, summary.

Units: strain dimensionless (never %), stress in MPa, temperature in °C, strain rate in 1/s,
crosshead speed in mm/min.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath

import numpy as np

from calibration.data.conditions import GRIP_DISTANCE_MM, RATE_AGREEMENT, crosshead_to_rate
from material.fileio import (
    InputError,
    atomic_write_text,
    csv_text,
    fmt_float,
    parse_float,
    read_csv_table,
)
from material.units import ABSOLUTE_ZERO_C, KELVIN

MEASURES = ("true", "engineering")
MANIFEST_NAME = "manifest.csv"
RATE_COLUMNS = ("strain_rate_per_s", "crosshead_mm_per_min")
# Unit-mistake thresholds: the material breaks near 2-4 strain, flows at ~10-40 MPa and
# melts at 94 °C, so values past these are almost surely %, Pa or kelvin.
MAX_STRAIN = 20.0
MAX_ABS_STRESS_MPA = 1e4
KELVIN_SUSPECT_C = 200.0


@dataclass(frozen=True, eq=False)  # eq=False: generated __eq__ on arrays would raise
class TensileCurve:
    """One measured curve: strain (dimensionless) vs stress (MPa) at temperature_C (°C).

    ``strain_rate_per_s`` (1/s) is always filled; ``crosshead_mm_per_min`` (mm/min) only when
    the manifest gave it. ``temperature_history_C`` (°C) is the optional per-point measured
    specimen temperature. ``file`` is the curve path relative to the dataset root.
    """

    curve_id: str
    temperature_C: float  # noqa: N815 (unit suffix, as in the data format)
    strain_rate_per_s: float
    crosshead_mm_per_min: float | None
    measure: str
    strain: np.ndarray
    stress_MPa: np.ndarray  # noqa: N815
    temperature_history_C: np.ndarray | None  # noqa: N815
    file: str

    def __post_init__(self) -> None:
        # Accept lists from callers; store float arrays so all consumers see one type.
        strain = np.asarray(self.strain, dtype=float)
        stress = np.asarray(self.stress_MPa, dtype=float)
        object.__setattr__(self, "strain", strain)
        object.__setattr__(self, "stress_MPa", stress)
        if strain.ndim != 1 or stress.shape != strain.shape:
            raise ValueError(
                f"curve {self.curve_id!r}: strain and stress_MPa must be 1-D of equal length, "
                f"got shapes {strain.shape} and {stress.shape}"
            )
        if self.temperature_history_C is not None:
            hist = np.asarray(self.temperature_history_C, dtype=float)
            object.__setattr__(self, "temperature_history_C", hist)
            if hist.shape != strain.shape:
                raise ValueError(
                    f"curve {self.curve_id!r}: temperature_history_C must match strain, "
                    f"got shape {hist.shape} for {strain.shape}"
                )
        if self.measure not in MEASURES:
            raise ValueError(f"curve {self.curve_id!r}: measure must be one of {MEASURES}")
        if not (math.isfinite(self.strain_rate_per_s) and self.strain_rate_per_s > 0):
            raise ValueError(f"curve {self.curve_id!r}: strain_rate_per_s must be positive")

    def points(self, which: slice | np.ndarray) -> TensileCurve:
        """The curve at some of its points (a slice or a boolean mask)."""
        hist = self.temperature_history_C
        return dataclasses.replace(self, strain=self.strain[which],
                                   stress_MPa=self.stress_MPa[which],
                                   temperature_history_C=None if hist is None else hist[which])

    @property
    def temperature_K(self) -> float:
        """The initial (test) temperature [K]."""
        return self.temperature_C + KELVIN

    @property
    def measured_temperature_K(self) -> np.ndarray | None:
        """The measured specimen temperature at each point [K], or None."""
        h = self.temperature_history_C
        return None if h is None else h + KELVIN


@dataclass(frozen=True)
class TensileDataset:
    """A tensile data directory: its root, its curves in manifest order, its leading comment."""

    root: Path
    curves: tuple[TensileCurve, ...]
    comment: str


# ---------------------------------------------------------------- reader


def read_tensile_dataset(path: str | Path) -> TensileDataset:
    """Read and validate a tensile data directory (or its manifest.csv) per data-format §1."""
    path = Path(path)
    if path.is_file() or (not path.exists() and path.suffix == ".csv"):
        manifest = path
    else:
        if not path.exists():
            raise InputError("expected a tensile data directory, got no such directory",
                             file=str(path))
        manifest = path / MANIFEST_NAME
    if not manifest.is_file():
        raise InputError(
            f"expected a tensile dataset manifest, got no such file"
            f"{' (the directory has no manifest.csv)' if path.is_dir() else ''}",
            file=str(manifest),
        )
    root = manifest.parent
    table = read_csv_table(manifest, str(manifest))
    table.require("curve_id", "file", "temperature_C", "measure")
    if not any(c in table.header for c in RATE_COLUMNS):
        raise InputError(
            f"expected at least one of these columns in the header, "
            f"got only {table.found_columns()}",
            file=table.file, line=table.header_line, column=RATE_COLUMNS,
        )
    if not table.rows:
        raise InputError("expected at least one curve row after the header, got none",
                         file=table.file)
    first_line: dict[str, int] = {}
    curves = []
    for line, row in table.rows:
        curve_id = row["curve_id"]
        if not curve_id:
            raise InputError("expected a curve name, got an empty cell", file=table.file,
                             line=line, column="curve_id")
        if curve_id in first_line:
            raise InputError(
                f"expected unique curve ids, got {curve_id!r} on line {first_line[curve_id]} "
                f"and again on line {line}",
                file=table.file, line=line, column="curve_id",
            )
        first_line[curve_id] = line
        curves.append(_read_manifest_row(table.file, line, row, root))
    return TensileDataset(root, tuple(curves), "\n".join(table.leading_comments).strip("\n"))


def _read_manifest_row(mfile: str, line: int, row: dict[str, str], root: Path) -> TensileCurve:
    where = {"file": mfile, "line": line}
    temperature = parse_float(row["temperature_C"], column="temperature_C", **where)
    _check_celsius(temperature, column="temperature_C", **where)
    rate, crosshead = _read_rate(row, **where)
    measure = row["measure"].lower()
    if measure not in MEASURES:
        raise InputError(f"expected 'true' or 'engineering', got {row['measure']!r}",
                         column="measure", **where)
    rel = row["file"]
    full = root / _safe_relative(rel, **where)
    if not full.is_file():
        raise InputError(f"expected an existing curve file, got {rel!r} (no such file: {full})",
                         column="file", **where)
    strain, stress, history = _read_curve(full, str(full))
    return TensileCurve(row["curve_id"], temperature, rate, crosshead, measure,
                        strain, stress, history, rel)


def _check_celsius(value: float, *, file: str, line: int | None, column: str,
                   what: str = "") -> None:
    if value >= KELVIN_SUSPECT_C:
        raise InputError(f"temperature looks like kelvin ({what}{value!r}); give it in °C",
                         file=file, line=line, column=column)
    if value < ABSOLUTE_ZERO_C:
        raise InputError(f"expected a temperature above {ABSOLUTE_ZERO_C:g} °C, got {value!r}",
                         file=file, line=line, column=column)


def _read_rate(row: dict[str, str], *, file: str, line: int) -> tuple[float, float | None]:
    """Strain rate (1/s) and crosshead speed (mm/min, or None) of one manifest row."""
    rate_text = row.get("strain_rate_per_s", "")
    cross_text = row.get("crosshead_mm_per_min", "")
    present = tuple(c for c in RATE_COLUMNS if c in row)
    if not rate_text and not cross_text:
        raise InputError(
            "expected a strain rate (1/s) or a crosshead speed (mm/min), got "
            + ("both empty" if len(present) == 2 else "an empty cell"),
            file=file, line=line, column=present if len(present) == 2 else present[0],
        )
    rate = cross = None
    if rate_text:
        rate = parse_float(rate_text, file=file, line=line, column="strain_rate_per_s")
        if rate <= 0:
            raise InputError(f"expected a positive strain rate (1/s), got {rate!r}",
                             file=file, line=line, column="strain_rate_per_s")
    if cross_text:
        cross = parse_float(cross_text, file=file, line=line, column="crosshead_mm_per_min")
        if cross <= 0:
            raise InputError(f"expected a positive crosshead speed (mm/min), got {cross!r}",
                             file=file, line=line, column="crosshead_mm_per_min")
    if cross is None:
        return rate, None
    derived = crosshead_to_rate(cross)
    if rate is not None and abs(rate - derived) > RATE_AGREEMENT * derived:
        raise InputError(
            f"expected them to agree within {100 * RATE_AGREEMENT:g} % (crosshead {cross:g} "
            f"mm/min / {GRIP_DISTANCE_MM:g} mm = "
            f"{derived:.4g} 1/s), got strain rate {rate:.4g} 1/s "
            f"({100 * (rate - derived) / derived:+.0f} %)",
            file=file, line=line, column=RATE_COLUMNS,
        )
    return (derived if rate is None else rate), cross


def _safe_relative(rel: str, *, file: str, line: int) -> str:
    """The manifest path with '/' separators, refused when absolute or escaping the root."""
    if not rel:
        raise InputError("expected a curve file path, got an empty cell", file=file, line=line,
                         column="file")
    win = PureWindowsPath(rel)
    if PurePosixPath(rel).is_absolute() or win.is_absolute() or win.drive:
        raise InputError(
            f"expected a path relative to the manifest's folder, got absolute path {rel!r}",
            file=file, line=line, column="file",
        )
    posix = rel.replace("\\", "/")  # manifests written on Windows
    depth = 0
    for part in PurePosixPath(posix).parts:
        depth += -1 if part == ".." else (0 if part == "." else 1)
        if depth < 0:
            raise InputError(
                f"expected a path inside the manifest's folder, got {rel!r}, which leaves it",
                file=file, line=line, column="file",
            )
    return posix


def _read_curve(path: Path, display: str) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """strain (-), stress (MPa), temperature history (°C or None) of one curve file."""
    table = read_csv_table(path, display)
    table.require("strain", "stress_MPa")
    rows = table.rows
    if not rows:
        raise InputError("expected data rows after the header, got none", file=display)
    if len(rows) < 2:
        raise InputError("expected at least 2 data rows, got 1", file=display, line=rows[0][0])
    # A temperature_C column left entirely blank means "no history", not an error.
    has_history = "temperature_C" in table.header and any(r["temperature_C"] for _, r in rows)
    n = len(rows)
    strain, stress = np.empty(n), np.empty(n)
    history = np.empty(n) if has_history else None
    for k, (line, row) in enumerate(rows):
        strain[k] = parse_float(row["strain"], file=display, line=line, column="strain")
        if k and strain[k] < strain[k - 1]:
            raise InputError(
                f"expected non-decreasing strain (loading only), got {float(strain[k])!r} after "
                f"{float(strain[k - 1])!r} on line {rows[k - 1][0]}",
                file=display, line=line, column="strain",
            )
        stress[k] = parse_float(row["stress_MPa"], file=display, line=line, column="stress_MPa")
        if history is not None:
            history[k] = parse_float(row["temperature_C"], file=display, line=line,
                                     column="temperature_C")
    lines = [line for line, _ in rows]
    k = int(np.argmax(strain))
    if strain[k] > MAX_STRAIN:
        raise InputError(
            f"strain looks like percent (max {float(strain[k])!r}); give it as a fraction",
            file=display, line=lines[k], column="strain",
        )
    k = int(np.argmax(np.abs(stress)))
    if abs(stress[k]) > MAX_ABS_STRESS_MPA:
        raise InputError(
            f"stress looks like Pa (max |stress| {float(abs(stress[k]))!r}); give it in MPa",
            file=display, line=lines[k], column="stress_MPa",
        )
    if history is not None:
        k = int(np.argmax(history))
        _check_celsius(float(history[k]), file=display, line=lines[k], column="temperature_C",
                       what="max ")
        k = int(np.argmin(history))
        _check_celsius(float(history[k]), file=display, line=lines[k], column="temperature_C")
    return strain, stress, history


# ---------------------------------------------------------------- writer


def write_tensile_dataset(path: str | Path, curves: Sequence[TensileCurve], comment: str) -> Path:
    """Write ``path/manifest.csv`` and ``path/curves/<curve_id>.csv``; return ``path``.

    Refuses (InputError) a non-empty directory without manifest.csv, so a wrong path cannot
    clobber unrelated files; an existing dataset is overwritten file by file.
    """
    root = Path(path)
    if root.exists() and not root.is_dir():
        raise InputError("expected a directory for the tensile dataset, got a file",
                         file=str(root))
    if root.is_dir() and any(root.iterdir()) and not (root / MANIFEST_NAME).is_file():
        raise InputError(
            "expected an empty directory or an existing tensile dataset, got a non-empty "
            "directory without manifest.csv; refusing to overwrite it",
            file=str(root),
        )
    seen: set[str] = set()
    for curve in curves:
        _check_writable(curve)
        if curve.curve_id in seen:
            raise ValueError(f"duplicate curve id {curve.curve_id!r}")
        seen.add(curve.curve_id)
    (root / "curves").mkdir(parents=True, exist_ok=True)
    manifest_rows = [["curve_id", "file", "temperature_C", *RATE_COLUMNS, "measure"]]
    for curve in curves:
        rel = f"curves/{curve.curve_id}.csv"
        header = ["strain", "stress_MPa"]
        columns = [curve.strain.tolist(), curve.stress_MPa.tolist()]
        if curve.temperature_history_C is not None:
            header.append("temperature_C")
            columns.append(curve.temperature_history_C.tolist())
        body = [header, *([fmt_float(v) for v in vals] for vals in zip(*columns, strict=True))]
        # the dataset's first comment line (SYNTHETIC, and how, for data made here) in each
        # curve file too: a curve file copied out of its dataset still says where it is from
        atomic_write_text(root / rel, csv_text(body, comment.splitlines()[:1]))
        cross = curve.crosshead_mm_per_min
        manifest_rows.append([
            curve.curve_id, rel, fmt_float(curve.temperature_C),
            fmt_float(curve.strain_rate_per_s), "" if cross is None else fmt_float(cross),
            curve.measure,
        ])
    # Manifest last: an interrupted write never leaves a manifest naming missing curves.
    atomic_write_text(root / MANIFEST_NAME, csv_text(manifest_rows, comment.splitlines()))
    return root


def _check_writable(curve: TensileCurve) -> None:
    """Refuse (ValueError) what the reader would reject, before anything is written."""
    cid = curve.curve_id
    if not cid or cid != cid.strip() or cid.startswith((".", "#")) or any(
        c in cid for c in '/\\:,"\n'
    ):
        raise ValueError(f"curve id {cid!r} cannot be used as a file name")
    arrays = [curve.strain, curve.stress_MPa]
    if curve.temperature_history_C is not None:
        arrays.append(curve.temperature_history_C)
    if len(curve.strain) < 2 or not all(np.isfinite(a).all() for a in arrays):
        raise ValueError(f"curve {cid!r}: needs at least 2 points, all finite")
    if np.any(np.diff(curve.strain) < 0):
        raise ValueError(f"curve {cid!r}: strain must be non-decreasing")
    cross = curve.crosshead_mm_per_min
    if cross is not None and not (
        cross > 0 and abs(curve.strain_rate_per_s - crosshead_to_rate(cross))
        <= RATE_AGREEMENT * crosshead_to_rate(cross)
    ):
        raise ValueError(f"curve {cid!r}: crosshead speed disagrees with strain rate")


# ---------------------------------------------------------------- summary


def summarize(ds: TensileDataset) -> str:
    """Human summary: curve count, one line per curve (conditions and ranges), the comment."""
    head = ("id", "T °C", "rate 1/s", "crosshead mm/min", "measure", "points",
            "strain range", "stress range MPa", "T history")
    table = [head]
    for c in ds.curves:
        table.append((
            c.curve_id, f"{c.temperature_C:g}", f"{c.strain_rate_per_s:.3g}",
            "-" if c.crosshead_mm_per_min is None else f"{c.crosshead_mm_per_min:g}",
            c.measure, str(len(c.strain)),
            f"{c.strain.min():.3g}..{c.strain.max():.3g}",
            f"{c.stress_MPa.min():.3g}..{c.stress_MPa.max():.3g}",
            "yes" if c.temperature_history_C is not None else "no",
        ))
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    lines = [f"{ds.root}: {len(ds.curves)} curve{'s' if len(ds.curves) != 1 else ''}"]
    lines += ["  " + "  ".join(cell.ljust(w) for cell, w in zip(r, widths, strict=True)).rstrip()
              for r in table]
    if ds.comment:
        lines += ["comment:", *("  " + line for line in ds.comment.splitlines())]
    return "\n".join(lines)
