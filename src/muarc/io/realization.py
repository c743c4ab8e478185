"""Well-conditioned state space of a SISO transfer function: a cascade of sections.

The expanded polynomials of a fitted 8th-order factor have coefficients spanning
twenty decades, so a companion form (``control.tf2ss``) loses most digits.  Here
the poles and zeros are grouped into first- and second-order polynomials
(complex pairs, then pairs of real roots), each pole section receives at most as
many zeros as it has poles, and the proper sections are realised and connected in
series.  Unlike :func:`muarc.controllers.cascade_realization` any distribution of
real and complex roots works (e.g. two complex zero pairs over four real poles).

Examples
--------
>>> import control as ct
>>> import numpy as np
>>> s = ct.tf("s")
>>> g = (s**2 + 2 * s + 100) * (s**2 + s + 400) / ((s + 1) * (s + 2) * (s + 30) * (s + 40))
>>> ss = tf_realization(g)
>>> w = np.array([1.0, 10.0, 100.0])
>>> bool(np.allclose(ct.frequency_response(ss, w).complex, ct.frequency_response(g, w).complex))
True
"""

from __future__ import annotations

import control as ct
import numpy as np

from muarc.io.errors import ModelFileError

__all__ = ["tf_realization", "zpk_realization"]


def _quadratics(roots: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Monic second-order polynomials (complex pairs, then real pairs) and a first-order rest."""
    roots = np.asarray(roots, complex)
    tol = 1e-9 * np.maximum(1.0, np.abs(roots))
    cplx = roots[roots.imag > tol]
    real = np.sort(roots[np.abs(roots.imag) <= tol].real)
    quad = [np.real(np.poly([r, np.conj(r)])) for r in cplx]
    while real.size >= 2:
        quad.append(np.real(np.poly(real[:2])))
        real = real[2:]
    lin = [np.array([1.0, -r]) for r in real]
    n_neg = int(np.count_nonzero(roots.imag < -tol))
    if n_neg != len(cplx):
        raise ModelFileError("complex roots without their conjugates: not a real system")
    return quad, lin


def zpk_realization(zeros: np.ndarray, poles: np.ndarray, gain: float) -> ct.StateSpace:
    """Cascade realisation of ``gain prod(s - z) / prod(s - p)`` (proper).

    Examples
    --------
    >>> float(zpk_realization([-1.0], [-2.0, -4.0], 8.0).dcgain())
    1.0
    """
    zeros, poles = (
        np.atleast_1d(np.asarray(zeros, complex)),
        np.atleast_1d(np.asarray(poles, complex)),
    )
    if zeros.size > poles.size:
        raise ModelFileError(f"improper system: {zeros.size} zeros > {poles.size} poles")
    zq, zl = _quadratics(zeros)
    pq, pl = _quadratics(poles)
    sections = []
    for den in pq:  # a quadratic pole section takes a quadratic, or two/one linear zeros
        if zq:
            num = zq.pop()
        elif len(zl) >= 2:
            num = np.polymul(zl.pop(), zl.pop())
        elif zl:
            num = zl.pop()
        else:
            num = np.array([1.0])
        sections.append((num, den))
    for den in pl:
        sections.append((zl.pop() if zl else np.array([1.0]), den))
    if zq or zl:  # more zeros than the pole sections could take (cannot happen if proper)
        raise ModelFileError("zeros left over in the cascade realisation")
    out = ct.ss([], [], [], [[float(np.real(gain))]])
    for num, den in sections:
        out = ct.series(out, ct.ss(ct.tf(num, den)))
    return out


def tf_realization(sys: ct.LTI) -> ct.StateSpace:
    """:func:`zpk_realization` of a continuous SISO system (state space passed through)."""
    if isinstance(sys, ct.StateSpace):
        return sys
    tf = ct.tf(sys)
    if (tf.ninputs, tf.noutputs) != (1, 1):
        raise ModelFileError(f"expected a SISO system, found {tf.noutputs}x{tf.ninputs}")
    num = np.trim_zeros(np.atleast_1d(np.asarray(tf.num[0][0], float)), "f")
    den = np.trim_zeros(np.atleast_1d(np.asarray(tf.den[0][0], float)), "f")
    if num.size == 0:
        return ct.ss([], [], [], [[0.0]])
    if num.size > den.size:
        raise ModelFileError("improper transfer function (more zeros than poles)")
    gain = num[0] / den[0]
    return zpk_realization(np.roots(num), np.roots(den), gain)
