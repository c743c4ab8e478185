"""Fitting stable, minimum-phase rational D-scales to per-frequency magnitudes.

μ analysis returns, at each frequency ω_k, positive D-scale magnitudes
d_i(ω_k) (one per block, the last block normalised to 1).  D-K iteration
needs a rational D_i(s) with |D_i(jω)| ≈ d_i(ω) that is stable and minimum
phase, so that both D_i and D_i⁻¹ are stable and can be absorbed into the
generalised plant.

Method (own design, in the spirit of MATLAB ``fitmagfrd``): a log-magnitude
least-squares fit with a parametrisation that is stable and minimum phase by
construction.  D(s) is a gain times a cascade of sections

    (s + z)/(s + p)                                        (z, p > 0)
    (s² + 2ζ_n ω_n s + ω_n²)/(s² + 2ζ_d ω_d s + ω_d²)       (ζ, ω > 0)

and every polynomial with positive coefficients of degree ≤ 2 is Hurwitz,
while every Hurwitz polynomial factors into such sections; so the search
covers the stable, minimum-phase, biproper D of the given order (with ω and
ζ bounded to a band around the data, which keeps poles away from s = 0 and
∞).  The parameters are the logarithms of z, p, ω, ζ and the gain; the residual
is w_k (ln|D(jω_k)| − ln d_k) with an analytic Jacobian.  The order is built
up one pole/zero pair at a time: a new pair starts as a cancelling pair
(s + q)/(s + q) at a few candidate frequencies, and the best refined
candidate is kept (deterministic multi-start).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial

import control as ct
import numpy as np

from muarc.errors import MuarcError
from muarc.robust.blocks import BlockStructure
from muarc.robust.dk.dfit_kernels import (
    GrowthCache,
    build_sections,
    fit_error,
    grow_order,
    logmag_and_jac,
    normalised,
    refine_fit,
    response,
)

__all__ = [
    "DFitError",
    "DScaleFit",
    "MagnitudeFit",
    "d_scale_response",
    "fit_d_scales",
    "fit_d_scales_auto",
    "fit_magnitude",
    "refit_d_scales",
    "scaled_peak",
]


#: order growths already run (the same data are fitted again by D-K iterations)
_GROWTHS = GrowthCache()


class DFitError(MuarcError, ValueError):
    """Bad data or options for a D-scale fit."""


@dataclass(frozen=True)
class MagnitudeFit:
    """A stable, minimum-phase, biproper D(s) fitted to magnitude data.

    Attributes
    ----------
    system : control.StateSpace
        SISO D(s), stable and minimum phase (so ``inverse`` is stable too).
    inverse : control.StateSpace
        D(s)⁻¹, realised from the swapped sections (stable).
    order : int
        McMillan degree of D(s).
    fit_error : float
        Weighted RMS of ln|D(jω)| − ln d(ω) (≈ relative magnitude error).
    max_log_error : float
        max over ω of |ln|D(jω)| − ln d(ω)|.
    gain : float
        Overall gain k (D(∞) = k).
    zeros, poles : numpy.ndarray
        Zeros and poles of D(s) (rad/s), all in the open left half plane.
    """

    system: ct.StateSpace
    inverse: ct.StateSpace
    order: int
    fit_error: float
    max_log_error: float
    gain: float
    zeros: np.ndarray
    poles: np.ndarray
    _sections: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = ()
    _theta: tuple[float, ...] = ()

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        """Complex response D(jω) on ``omega`` (rad/s), from the sections (fast)."""
        return response(self.gain, self._sections, omega)


def _cascade(k: float, secs: list, invert: bool) -> ct.StateSpace:
    sys = ct.ss([], [], [], [[1.0 / k if invert else k]])
    for num, den in secs:
        n, d = (den, num) if invert else (num, den)
        sys = ct.series(sys, ct.tf2ss(ct.tf(list(n), list(d))))
    return sys


def _check_data(omega: np.ndarray, magnitude: np.ndarray) -> None:
    if omega.ndim != 1 or magnitude.shape != omega.shape:
        raise DFitError(
            f"omega and magnitude must be 1-D of equal length, found shapes "
            f"{omega.shape} and {magnitude.shape}"
        )
    if omega.size < 2:
        raise DFitError(f"need at least 2 frequencies, found {omega.size}")
    if not (np.all(np.isfinite(omega)) and np.all(omega > 0)):
        raise DFitError("omega must be finite and > 0 rad/s")
    if not (np.all(np.isfinite(magnitude)) and np.all(magnitude > 0)):
        raise DFitError("D magnitudes must be finite and > 0 (found NaN/inf/non-positive)")


def fit_magnitude(
    omega: np.ndarray,
    magnitude: np.ndarray,
    order: int,
    *,
    weights: np.ndarray | None = None,
    n_starts: int = 4,
    tol: float | None = None,
) -> MagnitudeFit:
    """Fit a stable, minimum-phase D(s) of given order to |D(jω)| data.

    Parameters
    ----------
    omega : numpy.ndarray
        Frequencies (rad/s), positive, shape (nw,).
    magnitude : numpy.ndarray
        Target magnitudes d(ω) > 0, shape (nw,).
    order : int
        McMillan degree of D(s) (0 = constant).
    weights : numpy.ndarray, optional
        Non-negative per-frequency weights of the log-magnitude residual
        (e.g. μ(ω)/max μ so the fit is best where μ is high).  Default 1.
    n_starts : int
        Candidate start frequencies tried when raising the order by one.
    tol : float, optional
        If given, ``order`` is the largest order: the lowest order with
        ``fit_error`` <= ``tol`` is returned, else the one of smallest error
        (orders grow from each other: one fit's cost, not one per order).

    Returns
    -------
    MagnitudeFit

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit import fit_magnitude
    >>> w = np.logspace(-1, 1, 20)
    >>> fit = fit_magnitude(w, np.sqrt(1 + w**2), order=1)  # |s + 1| on the grid
    >>> fit.order, f"{fit.fit_error:.1e}", round(float(fit.system.zeros()[0].real), 2)
    (1, '9.9e-04', -1.0)
    >>> fit_magnitude(w, np.sqrt(1 + w**2), order=4, tol=1e-2).order  # lowest order within tol
    1
    """
    omega = np.asarray(omega, dtype=float)
    magnitude = np.asarray(magnitude, dtype=float)
    _check_data(omega, magnitude)
    if isinstance(order, bool) or int(order) != order or order < 0:
        raise DFitError(f"order must be an integer >= 0, found {order!r}")
    w = _checked_weights(weights, omega)
    wc, x, y = normalised(omega, magnitude)
    path = _magnitude_path(omega, magnitude, int(order), w, n_starts)
    if tol is None:
        *_, last = path
        return _make_fit(last, int(order), wc, x, y, w)
    best, best_err = None, np.inf
    for n, th in enumerate(path):  # the order search of the caller, one growth for all orders
        err = fit_error(logmag_and_jac(th, n, x)[0] - y, w)
        if best is None or err < best_err:
            best, best_err = (th, n), err
        if err <= tol:
            return _make_fit(th, n, wc, x, y, w)
    return _make_fit(*best, wc, x, y, w)


def _checked_weights(weights, omega: np.ndarray) -> np.ndarray:
    w = np.ones_like(omega) if weights is None else np.asarray(weights, dtype=float)
    if w.shape != omega.shape or not np.all(np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise DFitError("weights must be finite, >= 0, not all zero, one per frequency")
    return w


def _magnitude_path(omega, magnitude, order: int, w, n_starts: int):
    """The parameters of the fits of orders 0, 1, …, ``order`` along one growth.

    Order n + 1 starts from the order-n parameters times a cancelling pair, so
    every order costs one growth step, and the order-n fit is the same whatever
    the largest order asked for.  The growth is deterministic in the (checked)
    data, so the parameters found are kept for the same data (``_GROWTHS``: D-K
    iterations and order searches fit the same magnitudes again).
    """
    _, x, y = normalised(omega, magnitude)
    thetas = _GROWTHS.get(omega, magnitude, w, n_starts)
    for n in range(order + 1):
        if len(thetas) == n:
            th = refine_fit(np.zeros(1), 0, x, y, w) if n == 0 else None
            th = _grown(thetas[n - 1], n - 1, x, y, w, n_starts) if n else th
            _GROWTHS.put(thetas, n, th)
        yield thetas[n]


def _grown(theta: np.ndarray, n: int, x, y, w, n_starts: int) -> np.ndarray:
    """Order n + 1 from the order-n parameters: the best refined cancelling pair."""

    def resid(th: np.ndarray, order: int) -> np.ndarray:
        return w * (logmag_and_jac(th, order, x)[0] - y)

    r = resid(theta, n)
    # candidate frequencies: worst residual, then log-spread over the band
    cand = [float(x[np.argmax(np.abs(r))])]
    cand += list(np.geomspace(x.min(), x.max(), max(n_starts - 1, 1) + 2)[1:-1])
    best, best_cost = None, np.inf
    for q in cand[: max(n_starts, 1)]:
        th = refine_fit(grow_order(theta, n, q), n + 1, x, y, w)
        cost = float(np.sum(resid(th, n + 1) ** 2))
        if cost < best_cost:
            best, best_cost = th, cost
    return best


def _make_fit(theta, order, wc, x, y, w) -> MagnitudeFit:
    """The MagnitudeFit of parameters ``theta`` (log-magnitude data y on x = ω/wc)."""
    k, secs = build_sections(theta, order, wc)
    err = logmag_and_jac(theta, order, x)[0] - y
    sysd = _cascade(k, secs, invert=False)
    zeros = np.concatenate([np.roots(nu) for nu, _ in secs]) if secs else np.zeros(0)
    poles = np.concatenate([np.roots(de) for _, de in secs]) if secs else np.zeros(0)
    return MagnitudeFit(
        system=sysd,
        inverse=_cascade(k, secs, invert=True),
        order=order,
        fit_error=fit_error(err, w),
        max_log_error=float(np.max(np.abs(err))),
        gain=k,
        zeros=zeros,
        poles=poles,
        _sections=tuple(secs),
        _theta=tuple(float(t) for t in theta),
    )


# ----------------------------------------------------------------------------
# per-block fits
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class DScaleFit:
    """Fitted D-scales of all blocks (the last block is fixed to D = 1).

    Attributes
    ----------
    fits : tuple of MagnitudeFit
        One per block; the last is the constant 1.
    orders : tuple of int
        Order of each block's D(s).
    fit_errors : tuple of float
        Weighted RMS log-magnitude error of each block.
    scaled_peak : float or None
        max_ω σ̄(D_l(jω) M D_r(jω)⁻¹) with the fitted D (set by the auto fit and
        by :func:`fit_d_scales` when ``M`` is given).
    """

    fits: tuple[MagnitudeFit, ...]
    orders: tuple[int, ...]
    fit_errors: tuple[float, ...]
    scaled_peak: float | None = None

    @property
    def total_order(self) -> int:
        return int(sum(self.orders))


def _unit_fit() -> MagnitudeFit:
    one = ct.ss([], [], [], [[1.0]])
    return MagnitudeFit(one, one, 0, 0.0, 0.0, 1.0, np.zeros(0), np.zeros(0), ())


def _orders_list(order: int | Sequence[int], nblocks: int) -> list[int]:
    if isinstance(order, int | np.integer) and not isinstance(order, bool):
        out = [int(order)] * (nblocks - 1)
    else:
        try:
            out = [int(o) for o in order]  # type: ignore[union-attr]
        except TypeError:
            raise DFitError(f"order must be an int or a per-block list, found {order!r}") from None
        if len(out) == nblocks:
            out = out[:-1]  # the last (performance) block is fixed to 1
        if len(out) != nblocks - 1:
            raise DFitError(
                f"per-block order list needs {nblocks - 1} (or {nblocks}) entries, "
                f"found {len(out)}"
            )
    if any(o < 0 for o in out):
        raise DFitError(f"orders must be >= 0, found {out}")
    return out


def _check_dscales(omega: np.ndarray, d_scales: np.ndarray, bs: BlockStructure) -> None:
    if bs.has_real or bs.has_repeated_scalar:
        raise DFitError("D-scale fitting supports complex full blocks and 1x1 scalar blocks only")
    if d_scales.shape != (omega.size, bs.nblocks):
        raise DFitError(
            f"d_scales must have shape (nw, nblocks) = ({omega.size}, {bs.nblocks}), "
            f"found {d_scales.shape}"
        )


def fit_d_scales(
    omega: np.ndarray,
    d_scales: np.ndarray,
    blk,
    order: int | Sequence[int] = 2,
    *,
    weights: np.ndarray | None = None,
    M: np.ndarray | None = None,
) -> DScaleFit:
    """Fit each block's D-scale magnitude with a stable, minimum-phase D_i(s).

    Parameters
    ----------
    omega : numpy.ndarray
        Frequencies (rad/s), shape (nw,).
    d_scales : numpy.ndarray
        Per-frequency D magnitudes, shape (nw, nblocks), last column ≡ 1
        (as returned by ``mussv``; other normalisations are divided out).
    blk : list or BlockStructure
        MATLAB-style block structure (all blocks, performance block last).
    order : int or sequence of int
        D order for every block but the last, or one per block.
    weights : numpy.ndarray, optional
        Per-frequency weights of the fit (default 1).
    M : numpy.ndarray, optional
        Frequency response (nw, Σc, Σr); if given, ``scaled_peak`` is filled.

    Returns
    -------
    DScaleFit

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit import fit_d_scales
    >>> w = np.logspace(-1, 1, 20)
    >>> fit = fit_d_scales(w, np.c_[np.sqrt(1 + w**2), np.ones_like(w)], [[1, 1], [1, 1]], 1)
    >>> fit.orders, f"{fit.fit_errors[0]:.1e}"
    ((1, 0), '9.9e-04')
    """
    bs = BlockStructure.from_matlab(blk)
    omega = np.asarray(omega, dtype=float)
    d_scales = np.asarray(d_scales, dtype=float)
    _check_dscales(omega, d_scales, bs)
    orders = _orders_list(order, bs.nblocks)
    d = d_scales / d_scales[:, -1:]
    fits = [fit_magnitude(omega, d[:, i], n, weights=weights) for i, n in enumerate(orders)]
    return _d_scale_fit(fits, omega, bs, M)


def refit_d_scales(
    omega: np.ndarray,
    d_scales: np.ndarray,
    blk,
    start: DScaleFit,
    *,
    weights: np.ndarray | None = None,
    M: np.ndarray | None = None,
) -> DScaleFit:
    """The fits of ``start`` refined on new D magnitudes (same orders, one local solve).

    For data close to what ``start`` was fitted to (e.g. a modified D-step of the
    same D-K iteration): no order growth and no multi-start, so the cost of one
    least-squares solve per block.  Arguments as for :func:`fit_d_scales`.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit import fit_d_scales, refit_d_scales
    >>> w, blk = np.logspace(-1, 1, 20), [[1, 1], [1, 1]]
    >>> f = fit_d_scales(w, np.c_[np.sqrt(1 + w**2), np.ones_like(w)], blk, 1)
    >>> g = refit_d_scales(w, np.c_[np.sqrt(4 + w**2), np.ones_like(w)], blk, f)  # |s + 2|
    >>> g.orders, round(float(-g.fits[0].zeros[0].real), 1)
    ((1, 0), 2.0)
    """
    bs = BlockStructure.from_matlab(blk)
    omega = np.asarray(omega, dtype=float)
    d_scales = np.asarray(d_scales, dtype=float)
    _check_dscales(omega, d_scales, bs)
    if len(start.fits) != bs.nblocks:
        raise DFitError(f"start has {len(start.fits)} D-scales, blk has {bs.nblocks} blocks")
    d = d_scales / d_scales[:, -1:]
    w = _checked_weights(weights, omega)
    wc = float(np.sqrt(omega.min() * omega.max()))
    x = omega / wc
    fits = []
    for i, f0 in enumerate(start.fits[:-1]):
        _check_data(omega, d[:, i])
        y = np.log(d[:, i])
        th0 = np.asarray(f0._theta) if f0._theta else np.zeros(1)
        n = f0.order if f0._theta else 0
        fits.append(_make_fit(refine_fit(th0, n, x, y, w), n, wc, x, y, w))
    return _d_scale_fit(fits, omega, bs, M)


def _d_scale_fit(fits: list, omega: np.ndarray, bs: BlockStructure, M) -> DScaleFit:
    """The DScaleFit of the fitted blocks ``fits`` (the unit D of the last block added)."""
    fits = [*fits, _unit_fit()]
    peak = None if M is None else scaled_peak(M, omega, bs, fits)
    return DScaleFit(
        fits=tuple(fits),
        orders=tuple(f.order for f in fits),
        fit_errors=tuple(f.fit_error for f in fits),
        scaled_peak=peak,
    )


def d_scale_response(
    omega: np.ndarray, blk, fits: Sequence[MagnitudeFit]
) -> tuple[np.ndarray, np.ndarray]:
    """Diagonals of D_l(jω) (length Σc) and D_r(jω) (length Σr), shape (nw, ·).

    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s), shape (nw,).
    blk : array_like or BlockStructure
        Block structure (MATLAB ``blk`` convention).
    fits : sequence of MagnitudeFit
        One fitted D(s) per block.

    Returns
    -------
    Dl, Dr : ndarray
        Complex diagonals, shapes (nw, Σc) and (nw, Σr).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit import d_scale_response, fit_d_scales
    >>> w = np.logspace(-1, 1, 20)
    >>> fit = fit_d_scales(w, np.c_[np.sqrt(1 + w**2), np.ones_like(w)], [[1, 1], [1, 1]], 1)
    >>> Dl, Dr = d_scale_response(w, [[1, 1], [1, 1]], fit.fits)
    >>> Dl.shape, Dr.shape, np.abs(Dl[-1]).round(2).tolist()
    ((20, 2), (20, 2), [10.02, 1.0])
    """
    bs = BlockStructure.from_matlab(blk)
    resp = np.stack([f(omega) for f in fits], axis=1)  # (nw, nblocks)
    return resp[:, bs.out_index], resp[:, bs.in_index]


def scaled_peak(M: np.ndarray, omega: np.ndarray, blk, fits: Sequence[MagnitudeFit]) -> float:
    """max_ω σ̄(D_l(jω) M(jω) D_r(jω)⁻¹) with rational (fitted) D-scales.

    Parameters
    ----------
    M : ndarray
        Frequency response stack (nw, n, m).
    omega : ndarray
        Frequencies (rad/s), shape (nw,).
    blk : array_like or BlockStructure
        Block structure.
    fits : sequence of MagnitudeFit
        One fitted D(s) per block.

    Returns
    -------
    float
        The peak (the unit of ``M``).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.dk.dfit import fit_d_scales, scaled_peak
    >>> w = np.logspace(-1, 1, 5)
    >>> M = np.tile(np.array([[0.0, 4.0], [1.0, 0.0]]), (5, 1, 1))
    >>> fit = fit_d_scales(w, np.c_[np.full(5, 0.5), np.ones(5)], [[1, 1], [1, 1]], 0)
    >>> round(scaled_peak(M, w, [[1, 1], [1, 1]], fit.fits), 6)  # D = diag(1/2, 1): mu = 2
    2.0
    """
    M = np.asarray(M)
    dl, dr = d_scale_response(omega, blk, fits)
    scaled = dl[:, :, None] * M / dr[:, None, :]
    return float(np.max(np.linalg.norm(scaled, ord=2, axis=(1, 2))))


def fit_d_scales_auto(
    omega: np.ndarray,
    d_scales: np.ndarray,
    blk,
    M: np.ndarray,
    mu_upper: np.ndarray | float,
    *,
    tol: float = 0.02,
    max_order: int = 4,
    weights: np.ndarray | None = None,
) -> DScaleFit:
    """Smallest common D order whose fitted-D peak is within ``tol`` of μ.

    The fitted-D peak max_ω σ̄(D_l M D_r⁻¹) is an upper bound of μ that the
    next K-step can use; the order is raised from 0 until it is at most
    (1 + tol)·max μ_upper.  If no order up to ``max_order`` reaches it, the
    order with the lowest fitted peak is returned.

    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s), shape (nw,).
    d_scales : ndarray
        D magnitude per block, shape (nw, nblocks), last column 1.
    blk : array_like or BlockStructure
        Block structure.
    M : ndarray
        Frequency response stack (nw, n, m) the D-scales refer to.
    mu_upper : ndarray or float
        μ upper bound on the grid (or its peak).
    tol : float
        Relative tolerance on the fitted-D peak.
    max_order : int
        Largest D order tried.
    weights : ndarray, optional
        Fit weight per frequency.

    Returns
    -------
    DScaleFit
        With ``scaled_peak`` set.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dk.dfit import fit_d_scales_auto
    >>> from muarc.robust.mu.upper import complex_upper_bound
    >>> from muarc.robust.freqresp import freqresp_arrays
    >>> w = np.logspace(-1, 1, 20)
    >>> a, b, c = -np.eye(1), np.array([[1.0, 0.0]]), np.array([[1.0], [0.0]])
    >>> M = freqresp_arrays(a, b, c, np.array([[0, 2.0], [0.5, 0]]), w)
    >>> ub = complex_upper_bound(M, BlockStructure.from_matlab([[1, 1], [1, 1]]))
    >>> fit = fit_d_scales_auto(w, ub.d_scales, [[1, 1], [1, 1]], M, ub.upper)
    >>> fit.orders, round(fit.scaled_peak, 4), round(float(ub.upper.max()), 4)
    ((0, 0), 1.6144, 1.6144)
    """
    bs = BlockStructure.from_matlab(blk)
    omega = np.asarray(omega, dtype=float)
    d_scales = np.asarray(d_scales, dtype=float)
    _check_dscales(omega, d_scales, bs)
    d = d_scales / d_scales[:, -1:]
    w = _checked_weights(weights, omega)
    for i in range(bs.nblocks - 1):
        _check_data(omega, d[:, i])
    # one growth per block for all orders (order n is the same fit whatever max_order is)
    paths = [_magnitude_path(omega, d[:, i], max_order, w, 4) for i in range(bs.nblocks - 1)]
    wc = normalised(omega, d[:, 0])[0]
    target = (1.0 + tol) * float(np.max(mu_upper))
    best = None
    unit = partial(response, 1.0, ())
    for n in range(max_order + 1):
        thetas = [next(p) for p in paths]
        # the peak needs the responses only: the systems are built for the order returned
        resp = [partial(response, *build_sections(th, n, wc)) for th in thetas]
        peak = scaled_peak(M, omega, bs, [*resp, unit])
        if best is None or peak < best[0] * (1.0 - 1e-9):
            best = (peak, n, thetas)
        if peak <= target:
            break
    else:
        _, n, thetas = best
    fits = []
    for i, th in enumerate(thetas):
        _, x, y = normalised(omega, d[:, i])
        fits.append(_make_fit(th, n, wc, x, y, w))
    return _d_scale_fit(fits, omega, bs, M)
