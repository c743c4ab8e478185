"""SIGINT, SIGTERM and SIGHUP as exceptions, so clean-up code runs on ``kill`` too.

:func:`catch_signals` turns these signals into :class:`Interrupted` (a
``KeyboardInterrupt``) inside a ``with`` block; :func:`signals_blocked` defers
them while a few file operations must finish together (e.g. moving a finished
report into place).  Used by the ``muarc`` command's error boundary and by
:mod:`muarc.outputs`.

Long computations that leave Python for a while (a compiled kernel) run in
pieces and call :func:`raise_if_interrupted` between them: Python runs a signal
handler only in the main thread and only between bytecodes, so the main thread
stops at the end of the current piece by itself, and a worker thread learns of
the signal from the flag this module keeps.
"""

from __future__ import annotations

import _thread
import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

__all__ = [
    "HANDLED_SIGNALS",
    "Interrupted",
    "catch_signals",
    "interrupt_pending",
    "raise_if_interrupted",
    "signals_blocked",
]

#: the signals turned into :class:`Interrupted` (SIGHUP: a closed terminal or ssh session;
#: absent on Windows)
HANDLED_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)

# the signal number that arrived inside the outermost catch_signals block (0: none); a plain
# int read without a lock (one load per check, set once by the handler)
_pending = 0
_depth = 0
# signals_blocked nesting and the signal it deferred: the OS mask blocks a signal only in
# the main thread, and a signal sent to the process may reach another thread (numpy's BLAS,
# a thread pool), whose C handler still schedules the Python handler; that handler defers
_blocked = 0
_deferred = 0
# Python cannot propagate an exception out of a weakref callback or a __del__ method (the
# import system runs such callbacks on every import): it prints "Exception ignored in ..."
# through sys.unraisablehook and carries on.  A handler that raised there is delivered again
# a moment later, when the main thread is most likely back in ordinary code, unless the
# main thread has raised the pending signal meanwhile (raise_if_interrupted): a second
# Interrupted would cut short the clean-up the first one started.  The signal swallowed
# and not raised since (0: none), and the deliveries asked for and not yet handled; all
# three are changed by the main thread only (hook, handler and raises run there)
_REDELIVER_AFTER = 0.02  # s
_swallowed = 0
_redeliveries = 0


class Interrupted(KeyboardInterrupt):
    """SIGINT, SIGTERM or SIGHUP arrived inside :func:`catch_signals`.

    Attributes
    ----------
    signum : int
        The signal number; ``exit_code`` is ``128 + signum`` (130, 143, 129).
    """

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def exit_code(self) -> int:
        """The shell's convention: 128 + signal number."""
        return 128 + self.signum


def interrupt_pending() -> int:
    """The number of a signal caught by :func:`catch_signals` and not yet over, else 0.

    Cheap (one global read): meant to be called between the pieces of a long computation.

    Examples
    --------
    >>> interrupt_pending()
    0
    """
    return _pending


def raise_if_interrupted() -> None:
    """Raise :class:`Interrupted` if a handled signal arrived inside :func:`catch_signals`.

    In the main thread the signal handler has raised already; this is how a worker thread
    (e.g. a simulation run by a thread pool) stops at its next check instead of running on.

    Raises
    ------
    Interrupted
        A signal arrived (its number in ``signum``).

    Examples
    --------
    A signal stays pending until the outermost :func:`catch_signals` block ends,
    also after the main thread caught its :class:`Interrupted`:

    >>> import signal
    >>> raise_if_interrupted() is None  # no signal
    True
    >>> with catch_signals():
    ...     try:
    ...         signal.raise_signal(signal.SIGINT)
    ...     except Interrupted:
    ...         pass
    ...     try:
    ...         raise_if_interrupted()  # what a worker thread's next check does
    ...     except Interrupted as exc:
    ...         print(f"{type(exc).__name__}: {exc}")
    Interrupted: SIGINT
    """
    if _pending:
        raise _interrupted(_pending)


@contextlib.contextmanager
def signals_blocked() -> Iterator[None]:
    """Defer SIGINT/SIGTERM/SIGHUP while a few file operations must finish together.

    A signal that arrives inside the block is delivered when it ends (main
    thread only; elsewhere the block does nothing): by the OS signal mask, and
    inside :func:`catch_signals` also when the signal reached another thread.

    Examples
    --------
    >>> import signal
    >>> done = []
    >>> with catch_signals():
    ...     try:
    ...         with signals_blocked():
    ...             signal.raise_signal(signal.SIGINT)
    ...             done.append("block")  # e.g. os.replace() of several files
    ...     except Interrupted as exc:
    ...         done.append(exc.exit_code)
    >>> done
    ['block', 130]
    """
    global _blocked, _deferred
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    mask = hasattr(signal, "pthread_sigmask")
    old = signal.pthread_sigmask(signal.SIG_BLOCK, set(HANDLED_SIGNALS)) if mask else None
    _blocked += 1
    try:
        yield
    finally:
        if mask:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
        _blocked -= 1
        if not _blocked and _deferred:
            signum, _deferred = _deferred, 0
            raise _interrupted(signum)


@contextlib.contextmanager
def catch_signals() -> Iterator[None]:
    """Turn SIGINT, SIGTERM and SIGHUP into :class:`Interrupted` (a ``KeyboardInterrupt``).

    So ``finally`` blocks (e.g. :func:`output_folder`'s clean-up) run on
    ``kill`` and on a closed terminal too, and :func:`raise_if_interrupted`
    stops worker threads.  The previous handlers are restored on exit (and the
    pending flag cleared when the outermost block ends); outside the main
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
    global _depth, _pending, _swallowed, _redeliveries
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def _raise(signum: int, _frame: Any) -> None:
        global _deferred, _pending, _redeliveries
        if _redeliveries:  # a swallowed signal delivered again (_redeliver_swallowed)
            _redeliveries -= 1
            if not _swallowed:
                return  # raised in the meantime: its clean-up runs
        _pending = signum
        if _blocked:
            _deferred = signum  # raised when the signals_blocked block ends
            return
        raise _interrupted(signum)

    old = {s: signal.signal(s, _raise) for s in HANDLED_SIGNALS}
    old_hook = sys.unraisablehook
    if _depth == 0:
        sys.unraisablehook = _redeliver_swallowed(old_hook)
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:
            _pending = _swallowed = _redeliveries = 0
            sys.unraisablehook = old_hook
        for s, h in old.items():
            signal.signal(s, h)


def _redeliver_swallowed(previous: Any) -> Any:
    """An unraisable-exception hook that sends a swallowed :class:`Interrupted` again.

    The new delivery goes through :func:`_thread.interrupt_main`, which does nothing once
    the handlers are restored (a signal left to its default action would kill the process).
    """

    def hook(unraisable: Any) -> None:
        global _swallowed, _redeliveries
        exc = unraisable.exc_value
        if not isinstance(exc, Interrupted):
            previous(unraisable)
            return
        _swallowed = exc.signum
        _redeliveries += 1
        timer = threading.Timer(_REDELIVER_AFTER, _interrupt_main_if_catching, (exc.signum,))
        timer.daemon = True
        timer.start()

    return hook


def _interrupt_main_if_catching(signum: int) -> None:
    if _depth:
        _thread.interrupt_main(signum)


def _interrupted(signum: int) -> Interrupted:
    """The exception to raise for ``signum``; raised in the main thread, it is the delivery
    of a swallowed signal too (no second one is sent)."""
    global _swallowed
    if threading.current_thread() is threading.main_thread():
        _swallowed = 0
    return Interrupted(signum)
