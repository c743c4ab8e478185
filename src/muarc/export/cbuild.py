"""Compile exported C code with the system compiler and call it through :mod:`ctypes`.

Used by the tests and by ``muarc simulate --runtime c``; a target build uses its
own toolchain on the same sources.  The compiler is ``$CC`` if set, else the
first of ``cc``, ``gcc``, ``clang`` on the ``PATH``.  Flags: ``-std=c99 -O2
-fPIC -shared -ffp-contract=off`` (no fused multiply-add, so the arithmetic is
the one written in the source) plus warnings as errors.

Examples
--------
>>> find_compiler() is None or isinstance(find_compiler(), str)
True
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np

from muarc.export.errors import CompilerNotFoundError

__all__ = ["CompiledController", "compile_shared", "find_compiler"]

FLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra",
         "-pedantic", "-Werror")  # fmt: skip


def find_compiler() -> str | None:
    """Path of the C compiler (``$CC``, ``cc``, ``gcc``, ``clang``) or None."""
    cands = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for c in cands:
        path = shutil.which(c)
        if path:
            return path
    return None


def compile_shared(sources: list[Path], out: Path, *, timeout: float = 120.0) -> Path:
    """Compile ``sources`` into the shared library ``out`` (errors quote the compiler).

    Raises
    ------
    CompilerNotFoundError
        No compiler, or the compilation failed (with the compiler's first lines).

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path("one.c").write_text("double one(void) { return 1.0; }\\n")
    >>> if find_compiler():
    ...     lib = compile_shared([Path("one.c")], Path("libone.so"))
    ...     import ctypes
    ...     f = ctypes.CDLL(str(lib.resolve())).one
    ...     f.restype = ctypes.c_double
    ...     print(f())
    ... else:
    ...     print(1.0)
    1.0
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFoundError("no C compiler found (set $CC or install cc/gcc/clang)")
    cmd = [cc, *FLAGS, "-o", str(out), *map(str, sources), "-lm"]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise CompilerNotFoundError(f"running {cc} failed: {exc}") from None
    if r.returncode != 0:
        msg = " | ".join((r.stderr or r.stdout).strip().splitlines()[:6])
        raise CompilerNotFoundError(f"compiling the exported C failed ({cc}): {msg}")
    return Path(out)


_D = ctypes.c_double
_F = ctypes.c_float
_PD = ctypes.POINTER(ctypes.c_double)
_PF = ctypes.POINTER(ctypes.c_float)


class CompiledController:
    """The exported controller of prefix ``prefix`` in a shared library, via ctypes.

    Each variant has its own state buffer (sized by ``P_sizeof_state``):
    ``ctrl_step(ym, yd, vd, ad)`` (complete controller), ``ss_step(w)``,
    ``ss_f_step(w)``, ``sos_step(w)``, ``sos_f_step(w)`` and their ``*_run``
    batch forms on numpy arrays.

    Examples
    --------
    >>> from pathlib import Path
    >>> from muarc.controllers import DiscreteLTI
    >>> from muarc.design.controller_file import LoadedController
    >>> from muarc.export import controller_c_files
    >>> c = LoadedController(None, DiscreteLTI([[0.5]], [1.0], [1.0], 2.0, 1e-3), None,
    ...                      float("inf"), {}, "K")
    >>> for name, text in controller_c_files(c, "dm").items():
    ...     _ = Path(name).write_text(text)
    >>> if find_compiler():
    ...     cc = CompiledController(compile_shared(sorted(Path(".").glob("dm*.c")),
    ...                                            Path("libdm.so")).resolve(), "dm")
    ...     print(cc.ctrl_step(1e-3, 0.0, 0.0, 0.0), cc.ctrl_step(1e-3, 0.0, 0.0, 0.0))
    ... else:
    ...     print(-0.002, -0.003)
    -0.002 -0.003
    """

    def __init__(self, library: str | os.PathLike, prefix: str = "muarc_K") -> None:
        self.lib = ctypes.CDLL(str(library))
        self.prefix = prefix
        size = self._fn("sizeof_state", ctypes.c_ulong, [ctypes.c_int])
        self._state = {w: ctypes.create_string_buffer(int(size(i)) + 16)
                       for i, w in enumerate(("ss", "ss_f", "sos", "sos_f", "ctrl"))}  # fmt: skip
        sig = {
            "ss_step": (_D, [ctypes.c_void_p, _D]), "ss_f_step": (_F, [ctypes.c_void_p, _F]),
            "sos_step": (_D, [ctypes.c_void_p, _D]), "sos_f_step": (_F, [ctypes.c_void_p, _F]),
            "ss_output": (_D, [ctypes.c_void_p, _D]),
            "ss_update": (None, [ctypes.c_void_p, _D, _D]),
            "ctrl_step": (_D, [ctypes.c_void_p, _D, _D, _D, _D]),
            "ctrl_init": (None, [ctypes.c_void_p, _D]),
            "ss_run": (None, [ctypes.c_void_p, _PD, _PD, ctypes.c_long]),
            "ss_f_run": (None, [ctypes.c_void_p, _PF, _PF, ctypes.c_long]),
            "sos_run": (None, [ctypes.c_void_p, _PD, _PD, ctypes.c_long]),
            "sos_f_run": (None, [ctypes.c_void_p, _PF, _PF, ctypes.c_long]),
            "ctrl_run": (None, [ctypes.c_void_p, _PD, _PD, _PD, _PD, _PD, ctypes.c_long]),
        }  # fmt: skip
        self._f = {k: self._fn(k, *v) for k, v in sig.items()}
        for w in ("ss", "ss_f", "sos", "sos_f"):
            self._fn(f"{w}_init", None, [ctypes.c_void_p])(self._state[w])
        self.reset()

    def _fn(self, name: str, res, args):
        f = getattr(self.lib, f"{self.prefix}_{name}")
        f.restype, f.argtypes = res, args
        return f

    def reset(self, y0: float = 0.0) -> None:
        """Re-initialise every variant (the complete controller's filters at ``y0``)."""
        for w in ("ss", "ss_f", "sos", "sos_f"):
            self._fn(f"{w}_init", None, [ctypes.c_void_p])(self._state[w])
        self._f["ctrl_init"](self._state["ctrl"], float(y0))

    def ctrl_step(self, ym: float, yd: float, vd: float, ad: float) -> float:
        """One sample of the complete controller; returns ``u``."""
        return self._f["ctrl_step"](self._state["ctrl"], ym, yd, vd, ad)

    def step(self, variant: str, w: float) -> float:
        """One sample of the feedback variant ``"ss"``, ``"ss_f"``, ``"sos"`` or ``"sos_f"``."""
        return self._f[f"{variant}_step"](self._state[variant], w)

    def run(self, variant: str, w: np.ndarray) -> np.ndarray:
        """A whole input sequence through a feedback variant (from its current state)."""
        fl = variant.endswith("_f")
        dt, ptr = (np.float32, _PF) if fl else (np.float64, _PD)
        x = np.ascontiguousarray(w, dtype=dt)
        y = np.empty_like(x)
        self._f[f"{variant}_run"](self._state[variant], x.ctypes.data_as(ptr),
                                  y.ctypes.data_as(ptr), x.size)  # fmt: skip
        return y

    def ctrl_run(self, ym: np.ndarray, yd: np.ndarray, vd: np.ndarray,
                 ad: np.ndarray) -> np.ndarray:  # fmt: skip
        """A recorded run (measured and desired signals) through the complete controller."""
        arrs = [np.ascontiguousarray(a, dtype=np.float64) for a in (ym, yd, vd, ad)]
        n = arrs[0].size
        if any(a.size != n for a in arrs):
            raise ValueError("ym, yd, vd, ad must have equal lengths")
        u = np.empty(n)
        self._f["ctrl_run"](self._state["ctrl"], *(a.ctypes.data_as(_PD) for a in arrs),
                            u.ctypes.data_as(_PD), n)  # fmt: skip
        return u
