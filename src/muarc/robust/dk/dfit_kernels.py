"""Kernels of the D-scale fit of :mod:`muarc.robust.dk.dfit` (numpy in, numpy out).

The parametrisation of a stable, minimum-phase, biproper D(s) as a gain times
first-order and biquad sections, its log-magnitude with the analytic Jacobian,
and the growth of the order by a cancelling pole/zero pair.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "LN_ZETA_MAX",
    "LN_ZETA_MIN",
    "ROOT_BAND",
    "build_sections",
    "grow_order",
    "logmag_and_jac",
]

# bounds of the biquad damping ratio: roots of s² + 2ζω₀s + ω₀² stay within
# ω₀/(4 ζ_max) … 4 ζ_max ω₀ (real case) or are lightly damped down to ζ_min
LN_ZETA_MIN = float(np.log(0.02))
LN_ZETA_MAX = float(np.log(30.0))
# poles/zeros (and ω₀) are kept within [ω_min/10, 10 ω_max] of the data
ROOT_BAND = 10.0


# ----------------------------------------------------------------------------
# parametrisation: theta = [ln k, (ln z, ln p) if odd, (ln ω₀n, ln ζn, ln ω₀d, ln ζd)*]
# frequencies are normalised by w_c (the geometric centre of the data).
# ----------------------------------------------------------------------------
def logmag_and_jac(theta: np.ndarray, order: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ln|D(jx)| and its Jacobian w.r.t. theta for normalised frequencies x.

    A biquad s² + 2ζω₀s + ω₀² is parametrised by (ln ω₀, ln ζ); with ζ and ω₀
    bounded its roots stay within a known band (no drift to s = 0 or ∞).

    Examples
    --------
    D(s) = 2 (s + 1)/(s + 4): |D| is 0.5 at 0 and tends to 2:

    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import logmag_and_jac
    >>> L, J = logmag_and_jac(np.log([2.0, 1.0, 4.0]), 1, np.array([0.0, 100.0]))
    >>> np.exp(L).round(6).tolist(), J.shape
    ([0.5, 1.998502], (2, 3))
    """
    x2 = x * x
    val = np.full_like(x, theta[0])
    jac = np.zeros((x.size, theta.size))
    jac[:, 0] = 1.0
    j = 1
    if order % 2:
        for sign in (1.0, -1.0):  # zero then pole: 0.5 ln(x² + z²)
            z = np.exp(theta[j])
            q = x2 + z * z
            val += sign * 0.5 * np.log(q)
            jac[:, j] = sign * z * z / q
            j += 1
    for _ in range(order // 2):
        for sign in (1.0, -1.0):  # 0.5 ln((b − x²)² + a² x²), a = 2ζω₀, b = ω₀²
            w0 = np.exp(theta[j])
            a = 2.0 * np.exp(theta[j + 1]) * w0
            b = w0 * w0
            re = b - x2
            q = re * re + a * a * x2
            val += sign * 0.5 * np.log(q)
            d_lna = a * a * x2 / q
            d_lnb = b * re / q
            jac[:, j] = sign * (d_lna + 2.0 * d_lnb)  # ln a and 2 ln b depend on ln ω₀
            jac[:, j + 1] = sign * d_lna
            j += 2
    return val, jac


def _biquad_params(r1: float, r2: float) -> list[float]:
    """(ln ω₀, ln ζ) of (s + r1)(s + r2), r1, r2 > 0."""
    w0 = np.sqrt(r1 * r2)
    return [float(np.log(w0)), float(np.log((r1 + r2) / (2.0 * w0)))]


def grow_order(theta: np.ndarray, order: int, q: float) -> np.ndarray:
    """Parameters of order+1 equal to theta times the cancelling pair (s+q)/(s+q).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import grow_order
    >>> np.exp(grow_order(np.log([2.0]), 0, 3.0)).round(6).tolist()  # 2 (s+3)/(s+3)
    [2.0, 3.0, 3.0]
    """
    lq = np.log(q)
    if order % 2 == 0:  # add a first-order section in front of the biquads
        return np.concatenate([theta[:1], [lq, lq], theta[1:]])
    z, p = np.exp(theta[1]), np.exp(theta[2])
    # (s+z)(s+q)/((s+p)(s+q)) becomes a biquad; keep biquads after it
    new = _biquad_params(z, q) + _biquad_params(p, q)
    return np.concatenate([theta[:1], new, theta[3:]])


def build_sections(theta: np.ndarray, order: int, wc: float) -> tuple[float, list]:
    """Gain and de-normalised sections (num, den) in s (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import build_sections
    >>> build_sections(np.log([2.0, 1.0, 4.0]), 1, 10.0)  # 2 (s + 10)/(s + 40)
    (2.0, [((1.0, 10.0), (1.0, 40.0))])
    """
    k = float(np.exp(theta[0]))
    secs = []
    j = 1
    if order % 2:
        z, p = np.exp(theta[j : j + 2]) * wc
        secs.append(((1.0, float(z)), (1.0, float(p))))
        j += 2
    for _ in range(order // 2):
        wn, zn, wd, zd = np.exp(theta[j : j + 4])
        num = (1.0, float(2.0 * zn * wn * wc), float((wn * wc) ** 2))
        den = (1.0, float(2.0 * zd * wd * wc), float((wd * wc) ** 2))
        secs.append((num, den))
        j += 4
    return k, secs
