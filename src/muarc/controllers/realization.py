"""Well-conditioned state space of a SISO transfer function: a cascade of sections.

The expanded polynomials of a high-order factor (eq. 20's controller, a fitted
8th-order G3) have coefficients spanning twenty decades or more, so a companion
form (``control.tf2ss``) loses most digits.  :func:`zpk_realization` groups the
poles and zeros into monic first- and second-order polynomials (conjugate pairs
``s^2 - 2 Re(r) s + |r|^2``, real roots ``s - r``), gives each pole section at
most as many zeros as it has poles (a quadratic pole section takes a complex
zero pair, or two or one real zeros; a first-order one a real zero), realises
each proper section and connects them in series, the gain on the last input and
feedthrough.  When there are more complex zero pairs than complex pole pairs
(e.g. two complex zero pairs over four real poles, as a fitted weight had), the
real poles closest to each extra pair (in ``log |p|``) are joined into a
quadratic section that takes it: any root layout of a proper system works.

Examples
--------
>>> import control as ct
>>> import numpy as np
>>> s = ct.tf("s")
>>> g = (s**2 + 2 * s + 100) * (s**2 + s + 400) / ((s + 1) * (s + 2) * (s + 30) * (s + 40))
>>> ss = cascade_realization(g)
>>> w = np.array([1.0, 10.0, 100.0])
>>> bool(np.allclose(ct.frequency_response(ss, w).complex, ct.frequency_response(g, w).complex))
True
"""

from __future__ import annotations

import math

import control as ct
import numpy as np

from muarc.controllers.errors import (
    ControllerInputError,
    ControllerTypeError,
    RealizationError,
    SamplingPeriodError,
)

__all__ = ["RealizationError", "cascade_realization", "zpk_realization"]


def _siso_model(sys: object, name: str) -> ct.StateSpace | ct.TransferFunction:
    """``sys`` checked to be a SISO python-control TF or SS (message names ``name``)."""
    if not isinstance(sys, (ct.TransferFunction, ct.StateSpace)):
        raise ControllerTypeError(
            f"{name} must be a python-control TransferFunction or StateSpace, got "
            f"{type(sys).__name__}"
        )
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise ControllerInputError(
            f"{name} must be SISO (one input w = yd - y, one output u_fb), got "
            f"{sys.noutputs} outputs x {sys.ninputs} inputs"
        )
    return sys


def _pair(roots: np.ndarray, tol: float = 1e-9) -> list[np.ndarray]:
    """Group roots into real singles and conjugate pairs as monic polynomials."""
    roots = list(np.asarray(roots, dtype=complex))
    polys = []
    while roots:
        r = roots.pop(0)
        if abs(r.imag) <= tol * max(1.0, abs(r)):
            polys.append(np.array([1.0, -r.real]))
            continue
        j = int(np.argmin([abs(c - np.conj(r)) for c in roots]))
        roots.pop(j)
        polys.append(np.array([1.0, -2 * r.real, abs(r) ** 2]))
    return polys


def _join_real_poles(ps1: list[np.ndarray], z2: np.ndarray) -> np.ndarray:
    """Remove from ``ps1`` the two real poles closest to the zero pair ``z2``; their product."""
    wz = math.log(max(math.sqrt(abs(z2[2])), 1e-300))
    dist = [abs(math.log(max(abs(p[1]), 1e-300)) - wz) for p in ps1]
    i, j = sorted(np.argsort(dist, kind="stable")[:2])
    pj, pi = ps1.pop(j), ps1.pop(i)
    return np.polymul(pi, pj)


def zpk_realization(zeros, poles, gain: float) -> ct.StateSpace:
    """Cascade realisation of ``gain prod(s - z) / prod(s - p)`` (proper, real).

    Parameters
    ----------
    zeros, poles : array_like of complex
        Roots; complex ones in conjugate pairs.
    gain : float
        Leading-coefficient ratio.

    Raises
    ------
    RealizationError
        More zeros than poles, or complex roots without their conjugates.

    Examples
    --------
    >>> float(zpk_realization([-1.0], [-2.0, -4.0], 8.0).dcgain())
    1.0
    """
    roots = []
    for name, r in (("zeros", zeros), ("poles", poles)):
        r = np.atleast_1d(np.asarray(r, dtype=complex))
        tol = 1e-9 * np.maximum(1.0, np.abs(r))
        if np.count_nonzero(r.imag > tol) != np.count_nonzero(r.imag < -tol):
            raise RealizationError(f"{name}: complex roots without their conjugates (not real)")
        roots.append(r)
    z, p = roots
    if z.size > p.size:
        raise RealizationError(f"system must be proper, got {z.size} zeros > {p.size} poles")
    zs = sorted(_pair(z), key=len)
    ps = sorted(_pair(p), key=len)
    ps2 = [q for q in ps if len(q) == 3]
    ps1 = [q for q in ps if len(q) == 2]
    zs2 = [q for q in zs if len(q) == 3]
    zs1 = [q for q in zs if len(q) == 2]
    # more complex zero pairs than complex pole pairs: real pole pairs host the extra ones
    # (properness guarantees enough real poles)
    for extra in zs2[: max(0, len(zs2) - len(ps2))]:
        ps2.append(_join_real_poles(ps1, extra))
    sections = []
    for q in ps2:
        num = zs2.pop() if zs2 else (np.polymul(zs1.pop(), zs1.pop()) if len(zs1) >= 2 else
                                     (zs1.pop() if zs1 else np.array([1.0])))  # fmt: skip
        sections.append((num, q))
    for q in ps1:
        sections.append((zs1.pop() if zs1 else np.array([1.0]), q))
    g = float(np.real(gain))
    if not sections:
        return ct.ss([], [], [], [[g]])
    out = None
    for num, den in sections:
        sec = ct.ss(ct.tf(num, den))
        out = sec if out is None else ct.series(out, sec)
    return ct.ss(out.A, out.B * g, out.C, out.D * g)


def cascade_realization(sys: ct.LTI) -> ct.StateSpace:
    """Continuous SISO transfer function -> :func:`zpk_realization` (a StateSpace is kept).

    Raises
    ------
    ControllerTypeError, ControllerInputError
        Not a python-control model, not SISO.
    SamplingPeriodError
        A discrete-time system.
    RealizationError
        Improper.

    Examples
    --------
    >>> import control as ct
    >>> cascade_realization(ct.tf([1.0, 3.0], [1.0, 2.0, 5.0])).nstates
    2
    """
    _siso_model(sys, "sys")
    if sys.isdtime(strict=True):
        raise SamplingPeriodError(
            f"cascade_realization expects a continuous-time system, got dt = {sys.dt!r}"
        )
    if isinstance(sys, ct.StateSpace):
        return sys
    num = np.trim_zeros(np.atleast_1d(np.asarray(sys.num[0][0], float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(sys.den[0][0], float)), "f")
    if num.size == 0:
        return ct.ss([], [], [], [[0.0]])
    if num.size > den.size:
        raise RealizationError(
            f"system must be proper, got num degree {num.size - 1} > den degree {den.size - 1}"
        )
    return zpk_realization(np.roots(num), np.roots(den), num[0] / den[0])
