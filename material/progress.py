"""Progress of a long run: a redrawn tqdm bar on a terminal, plain lines anywhere else.

A bar redrawn with carriage returns is unreadable in a log file or a pipe (every redraw is
kept). When stderr is not a terminal, :func:`progress_bar` gives a :class:`LineProgress`
instead, which prints one line each time the count passes another tenth of the total, and a
last one when it ends. Both take the calls the solvers make: ``update``, ``set_postfix_str``,
``close``, and ``with``.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

LINE_FRACTION = 0.1  # a plain line each time another tenth of the total is done


class LineProgress:
    """Plain progress lines ``desc: n/total unit (p %, s elapsed)`` on ``stream``."""

    def __init__(self, total: float, desc: str = "", unit: str = "it", initial: float = 0.0,
                 disable: bool = False, stream: TextIO | None = None) -> None:
        self.total, self.desc, self.unit = float(total), desc, unit
        self.n = float(initial)
        self.disable = disable
        self.stream = stream if stream is not None else sys.stderr
        self._start = time.monotonic()
        self._next = self._next_mark(self.n)
        self._closed = False

    def _next_mark(self, n: float) -> float:
        if self.total <= 0:
            return float("inf")
        step = LINE_FRACTION * self.total
        return (int(n / step) + 1) * step

    def _line(self) -> None:
        if self.disable:
            return
        pct = 100.0 * self.n / self.total if self.total > 0 else 100.0
        head = f"{self.desc}: " if self.desc else ""
        print(f"{head}{self.n:g}/{self.total:g} {self.unit} ({pct:.0f} %, "
              f"{time.monotonic() - self._start:.0f} s)", file=self.stream, flush=True)

    def update(self, n: float = 1.0) -> None:
        self.n += n
        if self.n >= self._next * (1.0 - 1e-9) and self.n < self.total * (1.0 - 1e-9):
            self._line()
            self._next = self._next_mark(self.n)

    def set_postfix_str(self, text: str) -> None:
        """The bar's postfix (a step count, a time step): not worth a line of its own."""

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._line()

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress_bar(total: float, desc: str = "", unit: str = "it", initial: float = 0.0,
                 disable: bool = False, **bar_options: Any) -> Any:
    """A tqdm bar when stderr is a terminal, else :class:`LineProgress`; ``bar_options``
    (tqdm's ``bar_format`` and the like) apply to the bar only."""
    if sys.stderr.isatty():
        from tqdm import tqdm  # noqa: PLC0415 - only a terminal draws a bar

        return tqdm(total=total, desc=desc, unit=unit, initial=initial, disable=disable,
                    **bar_options)
    return LineProgress(total, desc, unit, initial, disable)
