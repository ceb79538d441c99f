"""The one exception type for bad user input (data files, paths).

The CLI catches :class:`InputError` and prints ``ionoheal: error: <message>`` without a
traceback, so the message must stand on its own: one line, naming the file, the line and
the column, what was expected and what was found.
"""

from __future__ import annotations

from collections.abc import Sequence


class InputError(Exception):
    """Bad input data.

    ``str(err)`` is ``"<file>:<line>: column '<name>': <detail>"`` with the parts that do not
    apply left out; ``detail`` is usually ``"expected <what>, got <what was found>"``.
    ``line`` is the 1-based physical line of the file (comment lines count).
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
