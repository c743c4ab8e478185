"""Compile the simulator's kernels once, ahead of the first simulation.

numba compiles each kernel on its first use and caches the machine code on disk
(``cache=True``); later processes load it in about a second.  The first compile
of all kernels costs tens of seconds of CPU, and processes that start before the
cache is written (parallel test workers, Dask workers, a batch of CLI runs) each
compile again.  :func:`compile_kernels` pays it once, up front: after installing,
in a container build, or before starting workers (``muarc info --compile``).
"""

from __future__ import annotations

import time

from muarc import _jit

__all__ = ["compile_kernels"]


def compile_kernels() -> float:
    """Compile (or load from numba's disk cache) the simulator's and estimator's kernels.

    The batch loop in both forms (with the built-in projection LS step, and generic,
    taking an estimator step), and the step-by-step runner's sub-step and band
    product.  Without numba there is nothing to compile.

    Returns
    -------
    float
        Wall time taken (s): tens of seconds on a first compile, about a second
        when the kernels come from the disk cache.

    Examples
    --------
    >>> compile_kernels() >= 0.0
    True
    """
    t0 = time.perf_counter()
    if not _jit.numba_available():
        return 0.0
    from muarc.plant import DigitalTwin, TwinParameters
    from muarc.sim.loop import _numba_loop
    from muarc.sim.stepwise import TwinStepper

    _numba_loop(static_ls=True)
    _numba_loop(static_ls=False)
    # the step-by-step runner's sub-step and band product, compiled for the types it passes
    twin = DigitalTwin(TwinParameters(M=1.0, B=0.0, Af=0.0, beta=1.0, J=1.0, K_rot=1.0,
                                      c_alpha=0.0, l1=0.1, l2=0.1))  # fmt: skip
    TwinStepper(twin, Ts=1e-3).advance(0.0)
    return time.perf_counter() - t0
