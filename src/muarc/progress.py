"""Progress lines for long work on the command line (silenced with ``verbose=False``)."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """Prints ``[i/n] step ...`` lines with timings and records the timings.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> prog = Progress(1, stream=out)
    >>> with prog.step("a", "step a"):
    ...     prog.info("detail")
    >>> print(out.getvalue().splitlines()[:2])
    ['[1/1] step a ...', '      detail']
    >>> sorted(prog.timings)
    ['a']

    Parameters
    ----------
    n_steps : int
        Number of top-level steps (for the ``[i/n]`` counter).
    verbose : bool
        Print to ``stream``; when False nothing is printed but timings are kept.
    stream : file, optional
        Where to print (default ``sys.stderr``, so stdout stays for results).
    """

    def __init__(self, n_steps: int, verbose: bool = True, stream: TextIO | None = None) -> None:
        self.n_steps = n_steps
        self.verbose = verbose
        self.stream = stream if stream is not None else sys.stderr
        self.timings: dict[str, float] = {}
        self._i = 0
        self._t0 = time.perf_counter()

    def _print(self, text: str) -> None:
        if self.verbose:
            print(text, file=self.stream, flush=True)

    @contextmanager
    def step(self, key: str, title: str) -> Iterator[None]:
        """Time one step; its duration is stored under ``key``."""
        self._i += 1
        self._print(f"[{self._i}/{self.n_steps}] {title} ...")
        t0 = time.perf_counter()
        try:
            yield
        finally:
            # the timing is kept either way; "done" is printed only when the step finished
            # (a failed or interrupted step is reported once, by the caller)
            self.timings[key] = time.perf_counter() - t0
        self._print(f"      {title}: done in {self.timings[key]:.1f} s")

    def info(self, text: str) -> None:
        """An indented detail line inside the current step."""
        self._print(f"      {text}")

    @property
    def total(self) -> float:
        """Seconds since the progress object was created."""
        return time.perf_counter() - self._t0
