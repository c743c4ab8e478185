"""SIGINT and SIGTERM as exceptions, so clean-up code runs on ``kill`` too.

:func:`catch_signals` turns both signals into :class:`Interrupted` (a
``KeyboardInterrupt``) inside a ``with`` block; :func:`signals_blocked` defers
them while a few file operations must finish together (e.g. moving a finished
report into place).  Used by the ``muarc`` command's error boundary and by
:mod:`muarc.outputs`.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["Interrupted", "catch_signals", "signals_blocked"]


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived inside :func:`catch_signals`.

    Attributes
    ----------
    signum : int
        The signal number; ``exit_code`` is ``128 + signum`` (130, 143).
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + signal number."""
        return 128 + self.signum


@contextlib.contextmanager
def signals_blocked() -> Iterator[None]:
    """Defer SIGINT/SIGTERM while a few file operations must finish together.

    A signal that arrives inside the block is delivered when it ends (main
    thread only; elsewhere the block does nothing).

    Examples
    --------
    >>> with signals_blocked():
    ...     pass  # e.g. os.replace() of several files
    """
    can = (
        hasattr(signal, "pthread_sigmask")
        and threading.current_thread() is threading.main_thread()
    )
    if not can:
        yield
        return
    sigs = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def catch_signals() -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`Interrupted` (a ``KeyboardInterrupt``).

    So ``finally`` blocks (e.g. :func:`output_folder`'s clean-up) run on
    ``kill`` too.  The previous handlers are restored on exit; outside the main
    thread this does nothing.

    Examples
    --------
    >>> import signal
    >>> with catch_signals():
    ...     signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    True
    >>> Interrupted(signal.SIGTERM).exit_code
    143
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _raise(signum: int, _frame: Any) -> None:
        raise Interrupted(signum)

    old = {s: signal.signal(s, _raise) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
