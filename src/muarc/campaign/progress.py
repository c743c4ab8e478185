"""A progress bar on stderr for campaigns (no dependency; silenced with ``enabled=False``)."""

from __future__ import annotations

import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """``runs 1200/2000 [#######.....] 60 %  34 s, ~23 s left`` on one updated line.

    On a terminal the line is redrawn in place (at most 5 times a second);
    otherwise a line is printed at every 10 % step.

    Parameters
    ----------
    total : int
        Runs of the campaign.
    done : int
        Runs already done (a resumed campaign).
    stream : file
        Where to draw (stderr).
    enabled : bool
        Draw nothing when False.

    Examples
    --------
    >>> import io
    >>> s = io.StringIO()
    >>> bar = ProgressBar(4, 0, s)
    >>> bar.update(2); bar.update(2); bar.close()
    >>> s.getvalue().splitlines()[-1].startswith("  runs 4/4")
    True
    """

    def __init__(self, total: int, done: int, stream: TextIO, enabled: bool = True) -> None:
        self.total, self.done, self.start_done = int(total), int(done), int(done)
        self.stream, self.enabled = stream, enabled
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._last_draw = 0.0
        self._last_decile = -1
        self._drawn = False

    def _line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        width = 24
        fill = round(width * frac)
        el = time.perf_counter() - self.t0
        new = self.done - self.start_done
        left = ""
        if 0 < new and self.done < self.total:
            left = f", ~{el / new * (self.total - self.done):.0f} s left"
        return (
            f"  runs {self.done}/{self.total} [{'#' * fill}{'.' * (width - fill)}] "
            f"{100 * frac:3.0f} %  {el:.0f} s{left}"
        )

    def update(self, n: int) -> None:
        """``n`` more runs are done."""
        self.done += int(n)
        if not self.enabled:
            return
        now = time.perf_counter()
        if self.tty:
            if now - self._last_draw >= 0.2 or self.done >= self.total:
                print("\r" + self._line(), end="", file=self.stream, flush=True)
                self._last_draw, self._drawn = now, True
            return
        decile = int(10 * self.done / max(self.total, 1))
        if decile != self._last_decile:
            print(self._line(), file=self.stream, flush=True)
            self._last_decile = decile

    def close(self) -> None:
        """End the line (terminal)."""
        if self.enabled and self.tty and self._drawn:
            print("\r" + self._line(), file=self.stream, flush=True)
