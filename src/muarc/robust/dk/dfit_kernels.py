"""Kernels of the D-scale fit of :mod:`muarc.robust.dk.dfit` (numpy in, numpy out).

The parametrisation of a stable, minimum-phase, biproper D(s) as a gain times
first-order and biquad sections, its log-magnitude with the analytic Jacobian,
and the growth of the order by a cancelling pole/zero pair.
"""

from __future__ import annotations

import threading
from collections import OrderedDict

import numpy as np
from scipy.optimize import least_squares

__all__ = [
    "GrowthCache",
    "LN_ZETA_MAX",
    "LN_ZETA_MIN",
    "ROOT_BAND",
    "build_sections",
    "fit_error",
    "grow_order",
    "logmag_and_jac",
    "normalised",
    "refine_fit",
    "response",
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


class GrowthCache:
    """Parameters of the order growths already run, per data set (least recently used out).

    The growth of a fit is a deterministic function of the frequencies, the
    magnitudes, the weights and the number of starts, so the same data need not
    be fitted twice.  ``get`` returns the list of the parameters of orders
    0, 1, … found so far for the data (empty the first time), ``put`` adds the
    next order's parameters (read-only, so that no caller can change them).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import GrowthCache
    >>> cache, w = GrowthCache(2), np.ones(3)
    >>> cache.put(cache.get(w, w, w, 4), 0, np.zeros(1))
    >>> len(cache.get(w, w, w, 4)), len(cache.get(w, 2 * w, w, 4))
    (1, 0)
    """

    def __init__(self, size: int = 64) -> None:
        self._size = size
        self._paths: OrderedDict[tuple, list[np.ndarray]] = OrderedDict()
        self._lock = threading.Lock()

    def get(
        self, omega: np.ndarray, magnitude: np.ndarray, w: np.ndarray, n_starts: int
    ) -> list[np.ndarray]:
        key = (omega.size, int(n_starts), omega.tobytes(), magnitude.tobytes(), w.tobytes())
        with self._lock:
            path = self._paths.pop(key, [])
            self._paths[key] = path
            while len(self._paths) > self._size:
                self._paths.popitem(last=False)
        return path

    def put(self, path: list[np.ndarray], order: int, theta: np.ndarray) -> None:
        theta = np.array(theta, dtype=float)
        theta.setflags(write=False)
        with self._lock:
            # another consumer of the same data may have grown this order already
            # (to the same parameters: the growth is deterministic)
            if len(path) == order:
                path.append(theta)


def response(gain: float, sections, omega: np.ndarray) -> np.ndarray:
    """D(jω) of a gain and (num, den) sections in s.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import response
    >>> response(2.0, [((1.0, 10.0), (1.0, 40.0))], np.array([0.0, 20.0])).round(4).tolist()
    [(0.5+0j), (0.8+0.6j)]
    """
    s = 1j * np.asarray(omega, dtype=float)
    out = np.full(s.shape, gain, dtype=complex)
    for num, den in sections:
        out *= np.polyval(num, s) / np.polyval(den, s)
    return out


def normalised(omega: np.ndarray, magnitude: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Centre frequency w_c, normalised frequencies ω/w_c and log-magnitudes of the data.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import normalised
    >>> wc, x, y = normalised(np.array([1.0, 100.0]), np.array([1.0, np.e]))
    >>> wc, x.tolist(), y.tolist()
    (10.0, [0.1, 10.0], [0.0, 1.0])
    """
    wc = float(np.sqrt(omega.min() * omega.max()))
    return wc, omega / wc, np.log(magnitude)


def fit_error(err: np.ndarray, w: np.ndarray) -> float:
    """Weighted RMS of the log-magnitude errors ``err``.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import fit_error
    >>> round(fit_error(np.array([0.3, -0.4]), np.ones(2)), 6)  # sqrt((0.09 + 0.16) / 2)
    0.353553
    """
    return float(np.sqrt(np.sum((w * err) ** 2) / np.sum(w * w)))


def refine_fit(th0: np.ndarray, n: int, x: np.ndarray, y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Weighted least-squares log-magnitude fit of order n from the parameters th0.

    ``x`` are normalised frequencies and ``y`` log-magnitudes (:func:`normalised`);
    the parameters are those of :func:`logmag_and_jac`, kept within the band of the
    data (:data:`ROOT_BAND`) and the damping bounds.

    Examples
    --------
    Recovering 2 (s + 1)/(s + 4) from its magnitude:

    >>> import numpy as np
    >>> from muarc.robust.dk.dfit_kernels import logmag_and_jac, refine_fit
    >>> x = np.geomspace(0.01, 100.0, 40)
    >>> y = logmag_and_jac(np.log([2.0, 1.0, 4.0]), 1, x)[0]
    >>> np.exp(refine_fit(np.log([1.0, 0.5, 2.0]), 1, x, y, np.ones(40))).round(6).tolist()
    [2.0, 1.0, 4.0]
    """
    if n == 0:
        return np.array([np.sum(w * w * y) / np.sum(w * w)])
    lo, hi = np.log(x.min() / ROOT_BAND), np.log(x.max() * ROOT_BAND)
    lb = np.full(th0.size, lo)
    ub = np.full(th0.size, hi)
    j = 1 + 2 * (n % 2)
    lb[j:] = np.tile([lo, LN_ZETA_MIN], 2 * (n // 2))  # (ln ω₀, ln ζ) pairs
    ub[j:] = np.tile([hi, LN_ZETA_MAX], 2 * (n // 2))
    lb[0], ub[0] = -np.inf, np.inf
    th0 = np.clip(th0, lb + 1e-9, ub - 1e-9)

    last: list = [None, None]  # the Jacobian is asked for where the residual just was

    def kernel(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # (th the same length as the cached point: elementwise == is np.array_equal)
        if last[0] is None or not (last[0] == th).all():
            last[:] = th.copy(), logmag_and_jac(th, n, x)
        return last[1]

    def resid(th: np.ndarray) -> np.ndarray:
        return w * (kernel(th)[0] - y)

    sol = least_squares(resid, th0, jac=lambda th: w[:, None] * kernel(th)[1], bounds=(lb, ub),
                        method="trf", max_nfev=200, x_scale=1.0)  # fmt: skip
    return sol.x
