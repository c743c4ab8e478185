"""Compile the simulator's kernels once, ahead of the first simulation.

numba compiles each kernel on its first use and caches the machine code on disk
(``cache=True``); later processes load it in about a second.  The first compile
of all kernels costs tens of seconds of CPU, and processes that start before the
cache is written (parallel test workers, Dask workers, a batch of CLI runs) each
compile again.  :func:`compile_kernels` pays it once, up front: after installing,
in a container build, or before starting workers (``muarc info --compile``).
numba compiles in one thread, so on a machine with several cores the kernels
can be compiled side by side, one group per process (``processes=2``).
"""

from __future__ import annotations

import subprocess
import sys
import time

from muarc import _jit
from muarc.errors import MuarcInputError
from muarc.sim.loop import KernelUnavailableError

__all__ = ["KERNEL_GROUPS", "compile_kernels"]

#: the kernels in groups of about equal compile time, compiled side by side by
#: ``compile_kernels(processes=2)``: the batch loop with the built-in projection LS step;
#: the generic batch loop (taking an estimator step) with the step-by-step runner's kernels
KERNEL_GROUPS: tuple[str, ...] = ("loop_ls", "loop_generic+stepper")


def compile_kernels(processes: int = 1) -> float:
    """Compile (or load from numba's disk cache) the simulator's and estimator's kernels.

    The batch loop in both forms (with the built-in projection LS step, and generic,
    taking an estimator step), and the step-by-step runner's sub-step and band
    product.  Without numba there is nothing to compile.

    Parameters
    ----------
    processes : int
        ``1``: compile every group in this process.  ``>= 2``: this process compiles
        the first of :data:`KERNEL_GROUPS` while a child process compiles each other
        group side by side (they reach this process through the disk cache on first
        use); this shortens a first compile on a multi-core machine.  There are two
        groups, so more than 2 changes nothing.

    Returns
    -------
    float
        Wall time taken (s): tens of seconds on a first compile, about a second
        when the kernels come from the disk cache.

    Raises
    ------
    MuarcInputError
        ``processes`` is not an integer >= 1 (also a ``ValueError``).
    KernelUnavailableError
        A child process failed to compile its group (its stderr is in the message;
        also a ``RuntimeError``).

    Examples
    --------
    >>> compile_kernels() >= 0.0
    True
    >>> compile_kernels(processes=0)
    Traceback (most recent call last):
    ...
    muarc.errors.MuarcInputError: processes: expected an integer >= 1, got 0
    """
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise MuarcInputError(f"processes: expected an integer >= 1, got {processes!r}")
    t0 = time.perf_counter()
    if not _jit.numba_available():
        return 0.0
    # this process compiles the first group while children compile the others: with a warm
    # cache a child costs its interpreter's start-up on top of the load
    in_children = KERNEL_GROUPS[1:] if processes > 1 else ()
    children = _start_children(in_children)
    try:
        for group in KERNEL_GROUPS:
            if group not in in_children:
                _compile_group(group)
        _wait_for(children)
    finally:
        for _, child in children:
            if child.poll() is None:
                child.kill()
                child.wait()
    return time.perf_counter() - t0


def _compile_group(group: str) -> None:
    """Compile one of :data:`KERNEL_GROUPS` in this process."""
    if group not in _COMPILERS:
        raise MuarcInputError(f"kernel group: expected one of {KERNEL_GROUPS}, got {group!r}")
    _COMPILERS[group]()


def _loop_ls() -> None:
    from muarc.sim.loop import _numba_loop

    _numba_loop(static_ls=True)


def _loop_generic_and_stepper() -> None:
    from muarc.plant import DigitalTwin, TwinParameters
    from muarc.sim.loop import _numba_loop
    from muarc.sim.stepwise import TwinStepper

    _numba_loop(static_ls=False)
    # the step-by-step runner's sub-step and band product, compiled for the types it passes
    twin = DigitalTwin(TwinParameters(M=1.0, B=0.0, Af=0.0, beta=1.0, J=1.0, K_rot=1.0,
                                      c_alpha=0.0, l1=0.1, l2=0.1))  # fmt: skip
    TwinStepper(twin, Ts=1e-3).advance(0.0)


_COMPILERS = dict(zip(KERNEL_GROUPS, (_loop_ls, _loop_generic_and_stepper), strict=True))


def _start_children(groups: tuple[str, ...]) -> list[tuple[str, subprocess.Popen]]:
    """One child process per group, each compiling it (:func:`_compile_group`)."""
    code = "import sys; from muarc.sim.warmup import _compile_group; _compile_group(sys.argv[1])"
    return [
        (g, subprocess.Popen([sys.executable, "-c", code, g], stderr=subprocess.PIPE, text=True))
        for g in groups
    ]


def _wait_for(children: list[tuple[str, subprocess.Popen]]) -> None:
    for group, child in children:
        _, err = child.communicate()
        if child.returncode != 0:
            raise KernelUnavailableError(
                f"compiling the kernel group {group!r} failed "
                f"(exit status {child.returncode}):\n{err.strip()}"
            )
