"""Uncertainty weight from data: a stable, minimum-phase cover of the model error.

The paper builds its multiplicative weight by hand, ``wunc = 2 (G3 - 1)``
(eq. 19, G3 being the dynamics left out of the nominal ``G1 G2``).  Here
the weight comes from the data, in the spirit of MATLAB's ``ucover``:

1. error bound per line: multiplicative (input or output: equal for SISO)
   ``|H / P_nom - 1| + k std(H) / |P_nom|`` or additive
   ``|H - P_nom| + k std(H)``; with complex Gaussian noise the true
   response lies inside with probability ``1 - exp(-k^2)`` per line;
2. upper envelope on log-spaced bins (maximum per bin);
3. log-magnitude least squares of ``W(s)`` (n zeros, n poles, both in the
   open left half plane by the section parametrisation of
   :mod:`muarc.ident.ratfit`), violations penalised ``penalty`` times,
   started from (a) a rational fit of the minimum-phase response of that
   magnitude (phase from Bode's gain-phase integral) and (b) interleaved
   real roots; the better one is kept;
4. gain lifted so that ``|W| >= bound`` at every frequency of the grid;
5. order: the smallest ``n <= max_order`` whose mean excess
   ``mean(20 log10 |W|/bound)`` is within ``order_tol_db`` of the best.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import least_squares

from muarc.ident._checks import check_int, check_real, finite_1d, same_length
from muarc.ident._lsq import _memo_last
from muarc.ident.errors import FitError
from muarc.ident.factors import FactorSpec, _Factor, _factor_of, _zpk_tf
from muarc.ident.ratfit import _fit_rational
from muarc.io.frf import as_frf_data

__all__ = ["UncertaintyWeight", "error_bound", "fit_uncertainty_weight"]


def error_bound(
    H: np.ndarray,
    nominal: np.ndarray,
    *,
    kind: str = "multiplicative",
    variance: np.ndarray | None = None,
    k_sigma: float = 4.0,
) -> np.ndarray:
    """Per-line bound of the model error of ``H`` (data or a full model) about ``nominal``.

    Parameters
    ----------
    H, nominal : ndarray
        Complex responses on the same grid.
    kind : {"multiplicative", "input", "output", "additive"}
        Input and output multiplicative errors coincide for SISO systems.
    variance : ndarray, optional
        Variance of ``H``; adds ``k_sigma`` standard deviations.
    k_sigma : float
        Noise margin in standard deviations.

    Returns
    -------
    ndarray
        Non-negative bound per line.

    Raises
    ------
    FitError
        Unknown ``kind``; ``nominal`` zero at a line (multiplicative kinds);
        negative ``variance``; ``k_sigma`` negative or not finite.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.ident import error_bound
    >>> error_bound(np.array([1.1, 0.8]), np.array([1.0, 1.0]))
    array([0.1, 0.2])
    """
    if kind not in ("multiplicative", "input", "output", "additive"):
        raise FitError(
            f"kind must be 'multiplicative', 'input', 'output' or 'additive', got {kind!r}"
        )
    H = finite_1d("H", H, complex_ok=True)
    nominal = finite_1d("nominal", nominal, complex_ok=True)
    same_length(H=H, nominal=nominal)
    k_sigma = check_real("k_sigma", k_sigma, FitError, lo=0.0, lo_open=False)
    if variance is not None:
        variance = finite_1d("variance", variance)
        same_length(H=H, variance=variance)
        if np.any(variance < 0):
            i = int(np.flatnonzero(variance < 0)[0])
            raise FitError(
                f"variance must be >= 0 at every line, got {float(variance[i])!r} at index {i}"
            )
    return _error_bound(H, nominal, kind, variance, k_sigma)


def _error_bound(
    H: np.ndarray, nominal: np.ndarray, kind: str, variance: np.ndarray | None, k_sigma: float
) -> np.ndarray:
    """:func:`error_bound` on checked arrays (complex 1-D of one length, ``variance >= 0``).

    Only what no input check can promise is tested here: a multiplicative bound needs
    ``nominal != 0`` at every line (a model's response may vanish where the data do not).
    """
    std = np.zeros(len(H)) if variance is None else np.sqrt(variance)
    if kind == "additive":
        return np.abs(H - nominal) + k_sigma * std
    zero = nominal == 0
    if zero.any():
        i = int(np.flatnonzero(zero)[0])
        raise FitError(
            f"nominal is zero at {int(zero.sum())} line(s), first at index {i}: a "
            "multiplicative error |H/nominal - 1| needs nominal != 0 (use kind='additive')"
        )
    with np.errstate(over="ignore"):
        # |H/P - 1| may overflow to inf for a tiny nominal: an honest (unbounded) bound
        return np.abs(H / nominal - 1.0) + k_sigma * std / np.abs(nominal)


@dataclass(frozen=True)
class UncertaintyWeight:
    """A fitted uncertainty weight.

    Attributes
    ----------
    tf : control.TransferFunction
        Stable, minimum-phase, biproper weight ``W(s)``.
    order : int
        Its order.
    omega : ndarray
        Grid (rad/s) on which ``|W| >= bound`` holds.
    bound : ndarray
        The error bound it covers.
    margin_db : float
        ``min(20 log10 |W|/bound)`` (>= 0 by construction).
    mean_excess_db : float
        ``mean(20 log10 |W|/bound)`` (tightness).
    history : tuple of (int, float)
        ``(order, mean excess dB)`` of every order tried.
    status : str
    """

    tf: ct.TransferFunction
    order: int
    omega: np.ndarray
    bound: np.ndarray
    margin_db: float
    mean_excess_db: float
    history: tuple[tuple[int, float], ...]
    status: str

    def magnitude(self, omega: np.ndarray) -> np.ndarray:
        """``|W(j omega)|``."""
        return np.abs(np.asarray(ct.frequency_response(self.tf, omega).complex).reshape(-1))


def _regularise_roots(
    roots: np.ndarray, lo: float, hi: float, zeta_min: float = 0.05
) -> np.ndarray:
    """Roots with modulus clipped to ``[lo, hi]`` and damping ratio at least ``zeta_min``.

    A weight is a smooth envelope: roots on (or numerically at) the imaginary
    axis or at 0 would make it marginally stable or non-minimum phase.
    """
    roots = np.asarray(roots, dtype=complex)
    mag = np.clip(np.abs(roots), lo, hi)
    zeta = np.where(np.abs(roots) > 0, -roots.real / np.maximum(np.abs(roots), 1e-300), 1.0)
    zeta = np.clip(zeta, zeta_min, 1.0)
    sign = np.where(roots.imag < 0, -1.0, 1.0)
    imag = np.where(np.abs(roots.imag) > 0, sign * np.sqrt(1.0 - zeta**2), 0.0)
    return mag * (-zeta + 1j * imag)


def _zpk_response(zeros: np.ndarray, poles: np.ndarray, gain: float, s: np.ndarray) -> np.ndarray:
    num = np.prod(s[:, None] - zeros[None, :], axis=1) if len(zeros) else 1.0
    den = np.prod(s[:, None] - poles[None, :], axis=1) if len(poles) else 1.0
    return gain * num / den


def _envelope(omega: np.ndarray, bound: np.ndarray, n_bins: int) -> tuple[np.ndarray, np.ndarray]:
    edges = np.geomspace(omega.min(), omega.max() * (1 + 1e-12), n_bins + 1)
    idx = np.clip(np.searchsorted(edges, omega, side="right") - 1, 0, n_bins - 1)
    wb, bb = [], []
    for i in range(n_bins):
        m = idx == i
        if m.any():
            j = np.argmax(bound[m])
            wb.append(omega[m][j])
            bb.append(bound[m][j])
    return np.asarray(wb), np.asarray(bb)


def _bode_phase(w: np.ndarray, logb: np.ndarray, n_grid: int = 400) -> np.ndarray:
    """Minimum-phase phase of the magnitude ``exp(logb)`` (Bode gain-phase integral).

    ``phi(u0) = (1/pi) int dL/du ln coth(|u - u0| / 2) du`` with ``u = ln w``,
    the log-magnitude ``L`` held flat outside the grid.
    """
    u = np.log(w)
    span = u[-1] - u[0]
    ug = np.linspace(u[0] - span, u[-1] + span, 3 * n_grid)
    L = np.interp(ug, u, logb)
    mid = 0.5 * (ug[1:] + ug[:-1])  # derivative at midpoints: the kernel is never singular
    dL = np.diff(L)
    x = np.abs(u[:, None] - mid[None, :])
    kern = np.log(1.0 / np.tanh(x / 2.0))
    return (kern @ dL) / np.pi


def _fit_order(
    w: np.ndarray, logb: np.ndarray, n: int, penalty: float, phase: np.ndarray
) -> list[tuple[_Factor, np.ndarray]]:
    """Weights of order ``n`` fitted to ``logb`` from two starts; ``phase`` is
    ``_bode_phase(w, logb)``, the minimum phase of the first start."""
    w0 = float(np.sqrt(w.min() * w.max()))
    spec = FactorSpec(n, n, minimum_phase=True, w0=w0)
    s = 1j * w
    starts = []
    # start 1: rational fit of the minimum-phase complex response with that magnitude
    target = np.exp(logb + 1j * phase)
    try:
        mp = _fit_rational(w, target, n, n, minimum_phase=True, w0=w0)
        starts.append(_factor_of(mp))
    except (FitError, np.linalg.LinAlgError, ValueError):
        pass
    # start 2: zeros and poles interleaved on a log grid, gain from the mean level
    grid = np.geomspace(w.min(), w.max(), 2 * n + 2)[1:-1]
    rising = logb[-1] > logb[0]
    zeros = -grid[0::2] if rising else -grid[1::2]
    poles = -grid[1::2] if rising else -grid[0::2]
    starts.append(_Factor.from_roots(spec, zeros, poles, 1.0))
    out = []
    for fac in starts:

        @_memo_last  # the residual's value, reused by the Jacobian at the same point
        def logmag(x: np.ndarray, fac: _Factor = fac) -> np.ndarray:
            return np.log(np.abs(fac.evaluate(x, s)))

        x0 = fac.x0.copy()
        x0[-1] = float(x0[-1] * np.exp(np.mean(logb - logmag(x0))))

        def resid(x: np.ndarray, logmag=logmag) -> np.ndarray:
            r = logmag(x) - logb
            return np.where(r < 0, penalty * r, r)

        def jac(x: np.ndarray, fac: _Factor = fac, logmag=logmag) -> np.ndarray:
            J = fac.log_jacobian(x, s).real
            r = logmag(x) - logb
            return np.where((r < 0)[:, None], penalty * J, J)

        sol = least_squares(resid, x0, jac=jac, method="trf", max_nfev=200)
        out.append((fac, sol.x))
    return out


def fit_uncertainty_weight(
    omega: np.ndarray,
    bound: np.ndarray,
    *,
    order: int | None = None,
    max_order: int = 4,
    n_bins: int = 120,
    penalty: float = 30.0,
    order_tol_db: float = 1.0,
    hold_below: float = 1e3,
) -> UncertaintyWeight:
    """Fit a stable, minimum-phase weight with ``|W(j omega)| >= bound`` on the grid.

    Below the lowest line nothing is measured: the fit is asked to stay at the
    lowest bin's bound over ``hold_below`` times below the grid, so the weight
    does not rise where no line was taken (a weight that rises towards 0 Hz makes
    every loop with integral action, |T(0)| = 1, fail robust stability there).

    Parameters
    ----------
    omega : ndarray
        Grid (rad/s), > 0.
    bound : ndarray
        Error bound to cover (> 0), e.g. from :func:`error_bound`.
    order : int, optional
        Fixed order; if None, chosen in ``1 .. max_order``.
    max_order : int
        Largest order tried.
    n_bins : int
        Log-spaced bins of the upper envelope.
    penalty : float
        Weight of bound violations during the fit (before the final lift).
    order_tol_db : float
        Tolerance of the order choice (dB of mean excess).
    hold_below : float
        Ratio (≥ 1) of the lowest line to the lowest frequency down to which the fit
        holds the bound flat; 1 fits the grid alone.

    Returns
    -------
    UncertaintyWeight


    Examples
    --------
    >>> import numpy as np
    >>> from muarc.ident.uncertainty import fit_uncertainty_weight
    >>> w = np.logspace(0, 2, 30)
    >>> wt = fit_uncertainty_weight(w, 0.1 + 0.01 * w, order=1, n_bins=20)
    >>> wt.order, wt.status, bool(np.all(abs(wt.tf(1j * w)) >= 0.1 + 0.01 * w - 1e-9))
    (1, 'converged', True)
    """
    omega = finite_1d("omega", omega)
    bound = finite_1d("bound", bound)
    same_length(omega=omega, bound=bound)
    if np.any(omega <= 0):
        raise FitError("omega must be > 0 (rad/s)")
    if np.any(bound <= 0):
        raise FitError("bound must be > 0 at every frequency (a zero bound cannot be covered)")
    if order is not None:
        orders = [check_int("order", order, 0, FitError)]
    else:
        orders = _weight_orders(max_order)
    return _fit_uncertainty_weight(
        omega,
        bound,
        orders,
        check_int("n_bins", n_bins, 1, FitError),
        check_real("penalty", penalty, FitError, lo=0.0),
        check_real("order_tol_db", order_tol_db, FitError, lo=0.0, lo_open=False),
        check_real("hold_below", hold_below, FitError, lo=1.0, lo_open=False),
    )


def _weight_orders(max_order: object) -> list[int]:
    """The orders ``1 .. max_order`` that :func:`fit_uncertainty_weight` tries (checked)."""
    return list(range(1, check_int("max_order", max_order, 1, FitError) + 1))


def _fit_uncertainty_weight(
    omega: np.ndarray,
    bound: np.ndarray,
    orders: list[int],
    n_bins: int = 120,
    penalty: float = 30.0,
    order_tol_db: float = 1.0,
    hold_below: float = 1e3,
) -> UncertaintyWeight:
    """:func:`fit_uncertainty_weight` on checked inputs: ``omega > 0`` and ``bound > 0``
    finite 1-D float arrays of one length, the orders to try, the options as floats/ints."""
    wb, bb = _envelope(omega, bound, n_bins)
    if hold_below > 1.0:
        # pseudo-bins, half a decade apart, at the lowest bin's bound: they shape the
        # fit only (the cover and its lift are judged on the measured grid)
        k = int(np.ceil(2 * np.log10(hold_below)))
        w_low = wb[0] / np.geomspace(hold_below, 1.0, k + 1)[:-1]
        wb, bb = np.concatenate([w_low, wb]), np.concatenate([np.full(k, bb[0]), bb])
    logb = np.log(bb)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        phase = _bode_phase(wb, logb)  # the same for every order
    results = []
    for n in orders:
        if n == 0:
            gain, zeros, poles = float(bound.max()), np.zeros(0), np.zeros(0)
            resp = np.full(len(omega), gain)
        else:
            best = None
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                candidates = _fit_order(wb, logb, n, penalty, phase)
            for fac, x in candidates:
                z_, p_, g_ = fac.zpk(x)
                # the log-parametrised roots can drift towards 0 or the imaginary axis (a
                # pole at 1e-76 is an integrator numerically): keep every root within two
                # decades of the grid and damped, so the weight is strictly stable and
                # minimum phase (the gain lift below restores the cover)
                lo, hi = omega.min() / 100, omega.max() * 100
                z_, p_ = (_regularise_roots(r, lo, hi) for r in (z_, p_))
                r_ = np.abs(_zpk_response(z_, p_, g_, 1j * omega))
                # lift the gain: the cover then holds on the whole grid
                lift = float(np.max(bound / r_)) * (1 + 1e-9)
                ex = float(np.mean(np.log(lift * r_ / bound)))
                if np.isfinite(ex) and (best is None or ex < best[0]):
                    best = (ex, z_, p_, g_ * lift, r_ * lift)
            if best is None:
                raise FitError(f"no finite weight of order {n} found")
            _, zeros, poles, gain, resp = best
        excess = float(np.mean(20 * np.log10(resp / bound)))
        results.append((n, excess, zeros, poles, gain))
    best = min(r[1] for r in results)
    n, excess, zeros, poles, gain = next(r for r in results if r[1] <= best + order_tol_db)
    tf = _zpk_tf(zeros, poles, gain)
    mag = np.abs(np.asarray(ct.frequency_response(tf, omega).complex).reshape(-1))
    return UncertaintyWeight(
        tf=tf,
        order=n,
        omega=omega,
        bound=bound,
        margin_db=float(np.min(20 * np.log10(mag / bound))),
        mean_excess_db=excess,
        history=tuple((r[0], r[1]) for r in results),
        status="converged",
    )


def _cover_weight(w, H, variance, nominal, k_sigma, spread, orders, say) -> UncertaintyWeight:
    """The multiplicative weight covering the data ``H`` (and the ``spread`` FRFs) about
    ``nominal`` on the lines ``w`` (rad/s); checked data, ``orders`` to try, ``say`` reports."""
    bound = _error_bound(H, nominal, "multiplicative", variance, k_sigma)
    for other in spread:
        bound = np.maximum(bound, _spread_bound(other, w, nominal, k_sigma))
    if spread:
        say(f"uncertainty weight: covers {len(spread)} further FRF(s) of the stage")
    # the data are checked, the model's response is not: |H / P - 1| overflows to inf
    # (or is NaN) where P is tiny (or not finite), and no weight covers that
    bound = finite_1d("bound", np.maximum(bound, 1e-6))
    return _fit_uncertainty_weight(w, bound, orders)


def _spread_bound(frf, w: np.ndarray, nominal: np.ndarray, k_sigma: float) -> np.ndarray:
    """Multiplicative deviation of another FRF of the stage from ``nominal`` on ``w`` (rad/s).

    The other file is interpolated on log omega (log-magnitude and unwrapped phase,
    which vary slowly there); lines outside its range get 0 (no information).
    """
    d = as_frf_data(frf)
    lw = np.log(d.omega)
    inside = (w >= d.omega[0]) & (w <= d.omega[-1])
    out = np.zeros(w.size)
    if not inside.any():
        raise FitError(
            f"{d.source}: its lines ({d.omega[0]:.4g} ... {d.omega[-1]:.4g} rad/s) do not "
            f"overlap the fit band ({w[0]:.4g} ... {w[-1]:.4g} rad/s)"
        )
    x = np.log(w[inside])
    mag = np.interp(x, lw, np.log(np.abs(d.H)))
    ph = np.interp(x, lw, np.unwrap(np.angle(d.H)))
    Hk = np.exp(mag + 1j * ph)
    var = None if d.variance is None else np.interp(x, lw, d.variance)
    out[inside] = _error_bound(Hk, nominal[inside], "multiplicative", var, k_sigma)
    return out


def identification_weight(
    ident, lines: np.ndarray, k_sigma: float, spread, orders, say
) -> UncertaintyWeight:
    """The uncertainty weight covering an identification's data (and the ``spread`` FRFs)
    about its nominal model on the band ``lines``.

    Parameters
    ----------
    ident : DataIdentification
        The fitted identification.
    lines : ndarray of bool
        The lines of the fitted band.
    k_sigma : float
        Standard deviations of the measurement noise added to the cover.
    spread : sequence of FRF data
        Further machines' FRFs to cover (may be empty).
    orders : list of int
        Weight orders to try.
    say : callable
        Progress lines.

    Returns
    -------
    UncertaintyWeight

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> w = np.geomspace(10.0, 1000.0, 100)
    >>> H = (1 + 0.05 * w / 1000.0) / (1j * w) ** 2
    >>> frf = SimpleNamespace(omega=w, H=H, variance=np.full(w.size, 1e-16))
    >>> ident = SimpleNamespace(frf=frf, nominal_response=lambda s: 1 / (1j * s) ** 2)
    >>> wfit = identification_weight(ident, np.ones(w.size, bool), 2.0, (), [1], lambda m: None)
    >>> wfit.order
    1
    """
    w, H, variance = ident.frf.omega[lines], ident.frf.H[lines], ident.frf.variance[lines]
    wfit = _cover_weight(w, H, variance, ident.nominal_response(w), k_sigma, spread, orders, say)
    say(f"uncertainty weight: order {wfit.order}, margin {wfit.margin_db:.2f} dB")
    return wfit
