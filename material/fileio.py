"""What every package needs of files: the one input-error type, atomic writes, CSV tables.

:class:`InputError` is what the user gave wrong (a file, a row, an option). The command line
prints it as one line ``ionoheal: error: <message>`` with exit status 2 and no traceback, so
the message must stand on its own: the file, the line and the column, what was expected and
what was found. Anything else that goes wrong is a bug and keeps its traceback.

Writes go through a temporary file in the same folder and ``os.replace``, so a reader (or a
run that is killed half-way) never sees half a file.
"""

from __future__ import annotations

import contextlib
import csv
import io
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path


class InputError(ValueError):
    """Bad input: a file, a row, a cell or an option the user gave.

    ``str(err)`` is ``"<file>:<line>: column '<name>': <detail>"`` with the parts that do not
    apply left out; ``detail`` is usually ``"expected <what>, got <what was found>"``.
    ``line`` is the 1-based physical line of the file (comment lines count). A ValueError, so
    that library callers who catch ValueError keep working.
    """

    def __init__(
        self,
        detail: str,
        *,
        file: str | None = None,
        line: int | None = None,
        column: str | Sequence[str] | None = None,
    ) -> None:
        self.detail = " ".join(detail.split())  # one line, whatever the caller passed
        self.file = file
        self.line = line
        self.column = column
        super().__init__(self._compose())

    def _compose(self) -> str:
        prefix = ""
        if self.file is not None:
            prefix = f"{self.file}:{self.line}: " if self.line is not None else f"{self.file}: "
        if isinstance(self.column, str):
            prefix += f"column '{self.column}': "
        elif self.column:
            prefix += "columns " + " and ".join(f"'{c}'" for c in self.column) + ": "
        return " ".join((prefix + self.detail).split())


# ---------------------------------------------------------------- atomic writes


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix, for writers that go by it) to write to;
    moved onto ``path`` when the block ends without an exception, removed when it raises."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically, flushed to disk first."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically; line ends as given."""
    atomic_write_bytes(path, text.encode("utf-8"))


# ---------------------------------------------------------------- CSV


@dataclass(frozen=True)
class CsvTable:
    """A CSV file as read: header, data rows with their 1-based physical line numbers."""

    file: str  # as shown in messages
    header: tuple[str, ...]
    header_line: int
    rows: tuple[tuple[int, dict[str, str]], ...]
    leading_comments: tuple[str, ...]  # '#' lines before the header, '#' and one space removed

    def require(self, *names: str) -> None:
        """Raise InputError naming the first of ``names`` that is not in the header."""
        for name in names:
            if name not in self.header:
                raise InputError(
                    f"expected this column in the header, got only {self.found_columns()}",
                    file=self.file,
                    line=self.header_line,
                    column=name,
                )

    def found_columns(self) -> str:
        return ", ".join(f"'{h}'" for h in self.header) or "no columns"


def read_csv_table(path: Path, display: str) -> CsvTable:
    """Read a CSV with a header row; '#' lines and blank lines are skipped anywhere.

    Each physical line is parsed on its own so line numbers stay exact (quoted cells may
    hold commas but not newlines).
    """
    try:
        text = path.read_text(encoding="utf-8-sig")  # -sig: Excel writes a BOM
    except UnicodeDecodeError as exc:
        raise InputError(f"expected UTF-8 text, got undecodable bytes ({exc.reason})",
                         file=display) from None
    except OSError as exc:
        raise InputError(f"expected a readable file, got {exc.strerror or exc}",
                         file=display) from None
    header: tuple[str, ...] | None = None
    header_line = 0
    comments: list[str] = []
    rows: list[tuple[int, dict[str, str]]] = []
    for lineno, raw in enumerate(text.split("\n"), start=1):
        stripped = raw.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            if header is None:
                body = stripped[1:]
                comments.append((body[1:] if body.startswith(" ") else body).rstrip())
            continue
        cells = [c.strip() for c in next(csv.reader([raw]))]
        if header is None:
            header, header_line = _check_header(cells, display, lineno), lineno
            continue
        if len(cells) > len(header) and any(cells[len(header):]):
            raise InputError(
                f"expected at most {len(header)} cells as in the header, got {len(cells)}",
                file=display, line=lineno,
            )
        rows.append((lineno, {h: (cells[k] if k < len(cells) else "")
                              for k, h in enumerate(header) if h}))
    if header is None:
        raise InputError("expected a header row, got an empty file", file=display)
    return CsvTable(display, header, header_line, tuple(rows), tuple(comments))


def _check_header(cells: list[str], display: str, lineno: int) -> tuple[str, ...]:
    seen: set[str] = set()
    for name in cells:
        if name and name in seen:
            raise InputError("expected unique column names, got this name twice in the header",
                             file=display, line=lineno, column=name)
        seen.add(name)
    return tuple(cells)


def parse_float(text: str, *, file: str, line: int, column: str) -> float:
    """A finite float from a cell, or InputError naming file, line and column."""
    if not text:
        raise InputError("expected a number, got an empty cell", file=file, line=line,
                         column=column)
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"expected a number, got {text!r}", file=file, line=line,
                         column=column) from None
    if not math.isfinite(value):
        raise InputError(f"expected a finite number, got {text!r}", file=file, line=line,
                         column=column)
    return value


def csv_text(rows: Sequence[Sequence[str]], comments: Sequence[str] = ()) -> str:
    """CSV text with '# ' comment lines first; '\\n' line ends."""
    buf = io.StringIO()
    for line in comments:
        buf.write(f"# {line}".rstrip() + "\n")
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def fmt_float(x: float) -> str:
    """Shortest text that reads back to the same float."""
    return repr(float(x))
