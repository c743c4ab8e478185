"""One source for muarc's numerical kernels: compiled by numba, or run as plain Python.

Kernels are written once, as ordinary Python functions on numpy arrays, and
decorated with :func:`njit`.  With numba installed (a runtime dependency) they
are compiled on first use and the machine code is cached next to the source
(``numba.njit(cache=True)``: later processes load it instead of compiling), so
no compiler is needed at run time.  When numba cannot be imported, or with the
environment variable ``MUARC_KERNEL=python``, :func:`njit` returns the function
unchanged: the same source runs as plain Python (slow), and :func:`warn_if_slow`
says so once on stderr.  :func:`pure` gives the plain-Python version of a
kernel even when numba is available (the reference the compiled kernel is
tested against).

Examples
--------
>>> import numpy as np
>>> from muarc._jit import njit, pure
>>> @njit
... def total(a):
...     s = 0.0
...     for v in a:
...         s += v
...     return s
>>> float(total(np.arange(4.0))), float(pure(total)(np.arange(4.0)))
(6.0, 6.0)
"""

from __future__ import annotations

import os
import types
import warnings
from collections.abc import Callable
from functools import cache
from typing import Any

from muarc.errors import MuarcTypeError

__all__ = [
    "FAST_FP",
    "NUMBA_MIN_VERSION",
    "SlowKernelWarning",
    "kernel_status",
    "njit",
    "numba_available",
    "numba_module",
    "pure",
    "warn_if_slow",
]

#: lowest numba release the kernels are tested with (pyproject.toml pins the same)
NUMBA_MIN_VERSION = "0.60"

#: ``fastmath`` flags of the time-critical loops (the simulator and the estimator step):
#: fused multiply-add and reassociated sums only, 1.5x faster on the 20 s C1 case.  The
#: flags that assume no NaN or inf (``nnan``, ``ninf``) are not set, so the divergence
#: tests (``math.isfinite``) keep their meaning; compiled and plain-Python runs then
#: agree to rounding, not bit for bit (tests/sim/test_loop.py compares each signal to 1e-12
#: of the terms whose rounding it carries).
FAST_FP = {"contract", "reassoc"}  # a set: numba refuses a frozenset


class SlowKernelWarning(RuntimeWarning):
    """The compiled kernels are unavailable: muarc runs them as plain Python (slow)."""


def _probe() -> tuple[Any, str]:
    """``(numba module or None, reason it is not used)``; evaluated once at import."""
    choice = os.environ.get("MUARC_KERNEL", "").strip().lower()
    if choice == "python":
        return None, "disabled by MUARC_KERNEL=python"
    try:
        import numba
    except ImportError as exc:  # pragma: no cover - numba is a dependency
        return None, f"numba cannot be imported ({exc})"
    major_minor = tuple(int(p) for p in numba.__version__.split(".")[:2])
    if major_minor < tuple(int(p) for p in NUMBA_MIN_VERSION.split(".")):
        return None, f"numba {numba.__version__} is older than {NUMBA_MIN_VERSION}"
    return numba, ""


_NUMBA, _REASON = _probe()
_WARNED = False


def numba_module() -> Any:
    """The numba module if the kernels are compiled in this process, else ``None``."""
    return _NUMBA


def numba_available() -> bool:
    """True if the kernels are compiled by numba in this process."""
    return _NUMBA is not None


def kernel_status() -> str:
    """One line for ``muarc info``: ``"numba X.Y (compiled)"`` or ``"python (slow: why)"``."""
    if _NUMBA is not None:
        return f"numba {_NUMBA.__version__} (compiled)"
    return f"python (slow: {_REASON})"


def warn_if_slow() -> None:
    """Warn once per process (on stderr) when the kernels run as plain Python."""
    global _WARNED
    if _NUMBA is None and not _WARNED:
        _WARNED = True
        warnings.warn(
            f"muarc kernels run as plain Python, about 100-1000x slower than compiled: "
            f"{_REASON} (see `muarc info`)",
            SlowKernelWarning,
            stacklevel=3,
        )


def njit(fn: Callable | None = None, **options: Any) -> Callable:
    """``numba.njit(cache=True)`` when numba is usable, else the function itself.

    IEEE arithmetic (``error_model="numpy"``: x/0 gives inf, no exception) and, unless
    ``fastmath`` is passed (:data:`FAST_FP`), no reordering, so compiled and
    plain-Python runs agree bit for bit up to the math library.
    """
    if fn is None:
        return lambda f: njit(f, **options)
    if _NUMBA is None:
        return fn
    # functions without a source file (doctests, a REPL) cannot be cached on disk
    on_disk = os.path.isfile(fn.__code__.co_filename)
    kw = {"cache": on_disk, "error_model": "numpy", "nogil": True} | options
    return _NUMBA.njit(**kw)(fn)


def _is_dispatcher(obj: object) -> bool:
    return hasattr(obj, "py_func") and hasattr(obj, "signatures")


@cache
def pure(fn: Callable) -> Callable:
    """Plain-Python version of a kernel (and of every kernel it calls).

    A copy of the function whose globals map each compiled kernel to its own
    plain-Python version, so no compiled code runs inside it.
    """
    f = fn.py_func if _is_dispatcher(fn) else fn
    if not isinstance(f, types.FunctionType):
        raise MuarcTypeError(f"pure() needs a Python function or a numba kernel, got {fn!r}")
    glb = dict(f.__globals__)
    for name in f.__code__.co_names:
        obj = glb.get(name)
        if _is_dispatcher(obj):
            glb[name] = pure(obj)
    out = types.FunctionType(f.__code__, glb, f.__name__, f.__defaults__, f.__closure__)
    out.__doc__, out.__qualname__ = f.__doc__, f.__qualname__
    out.__module__ = f.__module__
    out.__kwdefaults__ = f.__kwdefaults__
    return out
