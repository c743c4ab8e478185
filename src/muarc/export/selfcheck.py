"""Export-time check: each feedback variant of the generated C against the controller.

Every variant (state space and sections, ``double`` and ``float``) is run over a test
signal of 10^4 samples (a multisine from 2 periods per record to 0.4 of the sampling
rate, plus a pulse: a step up at 1/5 and down at 3/5 of the record, 1 um peak) and
compared with the state-space recursion of ``K_discrete`` in numpy (float64, the
operation order of :class:`muarc.controllers.DiscreteLTI`).  The error is
``max |u - u_ref| / max |u_ref|``.  With a C compiler the compiled code runs (through
:mod:`muarc.export.cbuild`); without one, the same recursion the C code runs is
evaluated in numpy in float64 / float32 and the check says it was not compiled.

Tolerances (relative to ``max |u_ref|``):

* double, :data:`DOUBLE_TOL` = 1e-9: both the reference and a right variant round at
  ``eps = 2.2e-16`` per operation, amplified by at most the noise gain of the poles near
  z = 1 (``1 / (1 - |p|)``, up to ~1e5 for a controller sampled at 20 kHz with a pole
  at 0.2 Hz) and summed over a few tens of operations per sample: ~1e-10 at worst.  A
  variant above 1e-9 does not realise the controller.
* float, :data:`FLOAT_TOL` = 1e-4: ``eps = 6e-8`` times the same amplification can reach
  ~1e-3 for poles at 1 - 1e-5; 1e-4 of the peak command is the resolution of a 13-14 bit
  drive command, below which the float variant is indistinguishable at the plant input.

Examples
--------
>>> from muarc.controllers import DiscreteLTI
>>> K = DiscreteLTI([[0.999, 0.0], [0.01, 0.9]], [1.0, 0.0], [0.0, 50.0], 2.0, 1e-4)
>>> chk = check_variants(K, compiled=None, n=2000)  # a shorter record than the default
>>> [(v.variant, v.usable) for v in chk.variants]
[('ss', True), ('ss_f', True), ('sos', True), ('sos_f', True)]
>>> chk.compiled
False
"""

from __future__ import annotations

import math
import tempfile
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from muarc.controllers.discrete import DiscreteLTI
from muarc.controllers.realization import DeltaSections
from muarc.export.c_lti import controller_sos

__all__ = [
    "DOUBLE_TOL",
    "FLOAT_TOL",
    "ExportCheck",
    "VariantCheck",
    "check_signal",
    "check_variants",
    "compile_and_check",
    "reference_output",
    "twin_output",
]

DOUBLE_TOL = 1e-9
FLOAT_TOL = 1e-4
VARIANTS = ("ss", "ss_f", "sos", "sos_f")
VARIANT_NAMES = {
    "ss": "state space, double",
    "ss_f": "state space, float",
    "sos": "sections, double",
    "sos_f": "sections, float",
}


@dataclass(frozen=True)
class VariantCheck:
    """Measured error of one variant.

    Attributes
    ----------
    variant : str
        ``"ss"``, ``"ss_f"``, ``"sos"`` or ``"sos_f"``.
    error : float
        ``max |u - u_ref| / max |u_ref|`` over the test signal (dimensionless).
    tolerance : float
        The bound it is held to.
    """

    variant: str
    error: float
    tolerance: float

    @property
    def is_float(self) -> bool:
        """A float variant."""
        return self.variant.endswith("_f")

    @property
    def usable(self) -> bool:
        """Error finite and within the tolerance."""
        return math.isfinite(self.error) and self.error <= self.tolerance

    def line(self) -> str:
        """One line for a README or a terminal."""
        status = "ok" if self.usable else "UNUSABLE"
        return (
            f"{self.variant:6s} {VARIANT_NAMES[self.variant]:22s} error {self.error:9.2e}  "
            f"tolerance {self.tolerance:.0e}  {status}"
        )


@dataclass(frozen=True)
class ExportCheck:
    """Result of :func:`check_variants`.

    Attributes
    ----------
    variants : tuple of VariantCheck
    n_samples : int
        Length of the test signal.
    compiled : bool
        True: the compiled C ran; False: the numpy twin of the C recursion.
    note : str
        How the check was done (compiler, or why not compiled).
    """

    variants: tuple[VariantCheck, ...]
    n_samples: int
    compiled: bool
    note: str

    @property
    def unusable(self) -> tuple[VariantCheck, ...]:
        """The variants above their tolerance."""
        return tuple(v for v in self.variants if not v.usable)

    def text(self) -> str:
        """The README paragraph: how it was measured and one line per variant."""
        head = textwrap.fill(
            f"Self-check at export ({self.note}): {self.n_samples} samples of a multisine + "
            "pulse (1 um peak) through each variant, against the float64 state-space "
            "recursion of K_discrete; error = max|u - u_ref| / max|u_ref|.",
            88,
        )
        lines = [head, *("  " + v.line() for v in self.variants)]
        for kind in ("double", "float"):
            ok = [v for v in self.variants if v.usable and v.is_float == (kind == "float")]
            best = min(ok, key=lambda v: v.error).variant if ok else "none (all UNUSABLE)"
            lines.append(f"Most accurate {kind} variant here: {best}")
        return "\n".join(lines) + "\n"


def check_signal(n: int = 10_000) -> np.ndarray:
    """The test input ``w`` (m): multisine (Schroeder phases) + a pulse, peak 1e-6.

    Examples
    --------
    >>> w = check_signal(1000)
    >>> w.shape, bool(abs(np.max(np.abs(w)) - 1e-6) < 1e-12)
    ((1000,), True)
    """
    k = np.arange(n)
    f = np.unique(np.round(np.geomspace(2, 0.4 * n, 16)))  # cycles per record
    ph = -np.pi * np.arange(f.size) * (np.arange(f.size) - 1) / f.size  # Schroeder
    ms = np.sin(2 * np.pi * np.outer(k, f) / n + ph).sum(axis=1)
    w = ms / np.max(np.abs(ms)) + ((k >= n // 5) & (k < 3 * n // 5))
    return 1e-6 * w / np.max(np.abs(w))


def reference_output(K: DiscreteLTI, w: np.ndarray) -> np.ndarray:
    """``u`` of the state-space recursion of ``K`` (float64, DiscreteLTI's operations).

    Examples
    --------
    >>> K = DiscreteLTI([[0.5]], [1.0], [1.0], 2.0, 1e-3)
    >>> reference_output(K, np.array([1.0, 0.0, 0.0])).tolist()
    [2.0, 1.0, 0.5]
    """
    x = K.initial_state()
    u = np.empty(len(w))
    for i, wi in enumerate(np.asarray(w, float)):
        u[i] = K.output(x, wi)
        x = K.update(x, wi)
    return u


def _ss_twin(K: DiscreteLTI, w: np.ndarray, fl: bool) -> np.ndarray:
    dt = np.float32 if fl else np.float64
    # float: x + (F x + B w) with F = A - I, as in the generated C (c_lti)
    M = (K.A - np.eye(K.n_states) if fl else K.A).astype(dt)
    B, C, D = K.B.astype(dt), K.C.astype(dt), dt(K.D)
    x = np.zeros(K.n_states, dt)
    u = np.empty(len(w), dt)
    for i, wi in enumerate(np.asarray(w, dt)):
        u[i] = (C @ x if x.size else dt(0)) + D * wi
        x = (x + (M @ x + B * wi)) if fl else (M @ x + B * wi)
    return u


def _sos_twin(secs: DeltaSections, w: np.ndarray, fl: bool) -> np.ndarray:
    dt = np.float32 if fl else float
    rows = [tuple(dt(c) for c in r) for r in secs.coef]
    st = [[dt(0), dt(0)] for _ in rows]
    u = np.empty(len(w), np.float32 if fl else np.float64)
    for k, wk in enumerate(np.asarray(w, np.float32 if fl else np.float64)):
        x = dt(wk)
        for (d, c1, c2, a1, a2), z in zip(rows, st, strict=True):
            s1, s2 = z
            y = s1 + d * x
            z[0] = s1 + ((s2 - a1 * s1) + c1 * x)
            z[1] = s2 + (c2 * x - a2 * s1)
            x = y
        u[k] = x
    return u


def twin_output(K: DiscreteLTI, variant: str, w: np.ndarray) -> np.ndarray:
    """The recursion of a generated C variant, evaluated in numpy (float64 or float32).

    Examples
    --------
    >>> K = DiscreteLTI([[0.5]], [1.0], [1.0], 2.0, 1e-3)
    >>> twin_output(K, "sos", np.array([1.0, 0.0, 0.0])).tolist()
    [2.0, 1.0, 0.5]
    """
    fl = variant.endswith("_f")
    if variant.startswith("ss"):
        return _ss_twin(K, w, fl)
    return _sos_twin(controller_sos(K), w, fl)


def _rel(u: np.ndarray, ref: np.ndarray) -> float:
    scale = float(np.max(np.abs(ref)))
    err = float(np.max(np.abs(np.asarray(u, float) - ref)))
    return err / scale if scale > 0 else (0.0 if err == 0 else math.inf)


def check_variants(
    K: DiscreteLTI, compiled=None, *, n: int = 10_000, note: str | None = None
) -> ExportCheck:
    """Measure each variant against :func:`reference_output` over :func:`check_signal`.

    Parameters
    ----------
    K : DiscreteLTI
        The sampled controller.
    compiled : muarc.export.CompiledController, optional
        The compiled export; None evaluates the numpy twin of each variant.
    n : int
        Samples of the test signal.
    note : str, optional
        How the check was done (default: "compiled C" or "not compiled: numpy twin").

    Returns
    -------
    ExportCheck

    Examples
    --------
    >>> K = DiscreteLTI([[0.9999]], [1.0], [1e-3], 1.0, 1e-4)
    >>> chk = check_variants(K, n=2000)
    >>> chk.variants[2].variant, chk.variants[2].error < DOUBLE_TOL
    ('sos', True)
    """
    w = check_signal(n)
    ref = reference_output(K, w)
    out = []
    for v in VARIANTS:
        if compiled is not None:
            compiled.reset()
            u = compiled.run(v, w)
        else:
            u = twin_output(K, v, w)
        out.append(VariantCheck(v, _rel(u, ref), FLOAT_TOL if v.endswith("_f") else DOUBLE_TOL))
    if note is None:
        note = (
            "compiled C"
            if compiled is not None
            else "not compiled: the C recursion evaluated in numpy float64/float32"
        )
    return ExportCheck(tuple(out), n, compiled is not None, note)


def compile_and_check(
    K: DiscreteLTI, files: dict[str, str], prefix: str, *, n: int = 10_000
) -> ExportCheck:
    """Compile the generated ``files`` (if a compiler exists) and :func:`check_variants`.

    Parameters
    ----------
    K : DiscreteLTI
        The sampled controller the files were generated from.
    files : dict of str to str
        :func:`muarc.export.controller_c_files` of it.
    prefix : str
        Their C prefix.
    n : int
        Samples of the test signal.

    Returns
    -------
    ExportCheck
        ``compiled`` False (and ``note`` saying so) when no compiler was found.

    Raises
    ------
    CompilerNotFoundError
        A compiler exists but the generated code does not compile.

    Examples
    --------
    >>> from muarc.design.controller_file import LoadedController
    >>> from muarc.export import controller_c_files
    >>> K = DiscreteLTI([[0.9999]], [1.0], [1e-3], 1.0, 1e-4)
    >>> files = controller_c_files(LoadedController(None, K, None, float("inf"), {}, "K"), "k")
    >>> chk = compile_and_check(K, files, "k", n=2000)
    >>> [v.usable for v in chk.variants]
    [True, True, True, True]
    """
    from muarc.export.cbuild import CompiledController, compile_shared, find_compiler

    cc = find_compiler()
    if cc is None:
        return check_variants(
            K,
            None,
            n=n,
            note="no C compiler found: the C recursion "
            "evaluated in numpy float64/float32, not compiled",
        )
    with tempfile.TemporaryDirectory() as td:
        d = Path(td)
        for name, text in files.items():
            (d / name).write_text(text)
        lib = compile_shared(sorted(d.glob("*.c")), d / f"lib{prefix}_check.so")
        return check_variants(
            K,
            CompiledController(lib.resolve(), prefix),
            n=n,
            note=f"compiled with {Path(cc).name} -std=c99 -O2 -ffp-contract=off",
        )
