"""Structured fit of the stage model ``P = G1 G2 G3`` (paper eqs. 6-7) to a measured FRF.

The paper fits its factors over different frequency ranges; here:

A. below ``split`` (default 1000 rad/s): rigid body + ``n_modes`` flexible
   modes (default 1, the fundamental) + an optional first-order lag,
   ``K prod_i (s^2 + a1_i s + a0_i) / (s (s + pB) prod_i (s^2 + b1_i s + b0_i) (s + p_lag))``
   with the integrator pole fixed at 0 (``2 n`` zeros / ``2 n + 2`` free poles);
B. above ``split``: the high-frequency factor ``G3`` (7 zeros / 8 poles as
   eq. 7, DC gain fixed to 1) on ``H / A`` (``g3_orders=None``: no such factor);
C. joint maximum-likelihood refinement of both factors over the whole band
   (the two-range start alone double-counts G3's phase below ``split``).

Factorisation (eq. 7 form): ``G1 = 1/(M s^2 + B s)``, ``G2`` the modes and
lag with unit DC gain, ``G3`` as fitted; ``omega_ar = sqrt(a0)``,
``omega_r = sqrt(b0)`` (undamped natural frequencies, as the paper's section 2).

The data may be a :class:`muarc.ident.FRFEstimate`, a
``control.FrequencyResponseData``, a :class:`muarc.io.FRFData` or any object with
``omega`` (rad/s) and ``H``; without a ``variance`` the fit weights are ``1/|H|``
(relative errors) instead of maximum likelihood.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.errors import MuarcTypeError
from muarc.ident.errors import FitError
from muarc.ident.factors import _sections
from muarc.ident.frf import FRFEstimate
from muarc.ident.ratfit import (
    RationalFit,
    _check_band_pair,
    _check_data,
    _check_lines,
    _check_orders,
    _fit_rational,
    band_errors,
)
from muarc.ident.ratfit_refine import _refine_product

__all__ = ["DEFAULT_BANDS", "StageMode", "StageModel", "fit_stage_model"]

#: bands (rad/s) for the per-band error report
DEFAULT_BANDS = ((10.0, 100.0), (100.0, 1000.0), (1000.0, 2000.0), (2000.0, 5000.0))


@dataclass(frozen=True)
class StageMode:
    """One flexible mode of the fit: anti-resonance and resonance (rad/s) with dampings."""

    omega_ar: float
    zeta_ar: float
    omega_r: float
    zeta_r: float


@dataclass(frozen=True)
class StageModel:
    """Fitted ``P = G1 G2 G3`` and its physical reading.

    Attributes
    ----------
    P, G1, G2, G3 : control.TransferFunction
        Full model and factors (``G2(0) = G3(0) = 1``).
    low, high : RationalFit
        The refined low-band (G1 G2) and high-frequency (G3) factors.
    M_fd, B_fd : float
        Mass and viscous damping of G1 (frequency-domain values).
    omega_ar, omega_r : float
        Anti-resonance and resonance of the fundamental (lowest) mode (rad/s).
    zeta_ar, zeta_r : float
        Their damping ratios.
    lag_pole : float
        Pole of the first-order lag of G2 (rad/s); NaN without a lag.
    fit_percent : float
        Weighted NRMSE fit (%) of P over the fit band.
    band_errors : dict
        ``(lo, hi) -> (max dB error, max phase error deg)`` against the data.
    band : tuple
        Fit band (rad/s).
    status : str
    modes : tuple of StageMode
        Every fitted mode, by increasing resonance frequency.
    """

    P: ct.TransferFunction
    G1: ct.TransferFunction
    G2: ct.TransferFunction
    G3: ct.TransferFunction
    low: RationalFit
    high: RationalFit
    M_fd: float
    B_fd: float
    omega_ar: float
    omega_r: float
    zeta_ar: float
    zeta_r: float
    lag_pole: float
    fit_percent: float
    band_errors: dict[tuple[float, float], tuple[float, float]]
    band: tuple[float, float]
    status: str
    modes: tuple[StageMode, ...] = ()

    def response(self, omega: np.ndarray) -> np.ndarray:
        """``P(j omega)`` from the factored form (well conditioned)."""
        s = 1j * np.asarray(omega, float)
        return self.low(s) * self.high(s)

    @property
    def nominal(self) -> ct.TransferFunction:
        """Nominal model ``G1 G2`` (paper §4.2)."""
        return self.G1 * self.G2


def _split_low(
    fit: RationalFit, n_modes: int = 1, lag: bool = True
) -> tuple[float, list[tuple[float, float]], float, list[tuple[float, float]]]:
    """Rigid pole, mode pole sections, lag pole (NaN without) and zero sections.

    Sections are ``(b, c)`` of ``s^2 + b s + c`` sorted by ``c``; the mode poles must
    be complex pairs, the zero sections may be real pairs (overdamped anti-resonance).
    """
    poles = fit.poles[np.abs(fit.poles) > 1e-9]  # drop the fixed integrator
    cplx = poles[poles.imag > 1e-12 * np.maximum(1.0, np.abs(poles))]
    real = np.sort(
        np.abs(poles[np.abs(poles.imag) <= 1e-12 * np.maximum(1.0, np.abs(poles))].real)
    )
    zfirst, zsec = _sections(fit.zeros)
    want_real = 1 + int(lag)
    if len(cplx) != n_modes or len(real) != want_real or zfirst or len(zsec) != n_modes:
        lag_txt = " + lag" if lag else ""
        raise FitError(
            f"low-band fit does not have the rigid-body + {n_modes} mode(s){lag_txt} "
            f"structure: expected {n_modes} complex pole pair(s), {want_real} real pole(s) and "
            f"{n_modes} zero pair(s), got poles {fit.poles} and zeros {fit.zeros}"
        )
    psec = sorted(((-2.0 * p.real, abs(p) ** 2) for p in cplx), key=lambda bc: bc[1])
    zsec = sorted(zsec, key=lambda bc: bc[1])
    return float(real[0]), psec, float(real[1]) if lag else float("nan"), zsec


def _frf_arrays(frf: object) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """``(omega, H, variance or None)`` of the accepted FRF types."""
    if isinstance(frf, ct.FrequencyResponseData):
        if (frf.noutputs, frf.ninputs) != (1, 1):
            raise FitError(f"the stage fit needs a SISO FRF, got {frf.noutputs}x{frf.ninputs}")
        resp = frf.frdata if hasattr(frf, "frdata") else frf.fresp
        return np.asarray(frf.omega, float), np.asarray(resp)[0, 0, :], None
    if hasattr(frf, "omega") and hasattr(frf, "H"):
        var = getattr(frf, "variance", None)
        return (
            np.asarray(frf.omega, float),
            np.asarray(frf.H, complex),
            None if var is None else np.asarray(var, float),
        )
    raise MuarcTypeError(
        "frf must be a control.FrequencyResponseData, muarc.io.FRFData, muarc.ident.FRFEstimate "
        f"or an object with 'omega' (rad/s) and 'H', got {type(frf).__name__}"
    )


def _mode_modulus(b: float, c: float) -> tuple[float, float]:
    """Natural frequency and damping ratio of ``s^2 + b s + c``."""
    wn = float(np.sqrt(c))
    return wn, float(b / (2.0 * wn))


def fit_stage_model(
    frf: FRFEstimate | ct.FrequencyResponseData | object,
    *,
    split: float = 1000.0,
    omega_min: float = 5.0,
    omega_max: float = 5000.0,
    g3_orders: tuple[int, int] | None = (7, 8),
    g3_starts: tuple[float, ...] = (0.8, 1.3),
    bands: tuple[tuple[float, float], ...] = DEFAULT_BANDS,
    n_modes: int = 1,
    lag: bool = True,
) -> StageModel:
    """Fit ``P = G1 G2 G3`` to a (ZOH-corrected, continuous-time) measured FRF.

    Parameters
    ----------
    frf : FRFEstimate, control.FrequencyResponseData, muarc.io.FRFData or similar
        Measured FRF (omega in rad/s); a ``variance`` gives maximum-likelihood weights.
    split : float
        Boundary (rad/s) between the low-band and the high-frequency factor.
    omega_min, omega_max : float
        Fit band (rad/s).
    g3_orders : (int, int)
        Zeros and poles of G3 (eq. 7: 7 and 8).
    g3_starts : tuple of float
        Extra upper limits (fractions of ``omega_max``) of the G3 start; the
        joint fit with the lowest cost is kept.
    bands : tuple of (lo, hi)
        Bands of the error report.
    n_modes : int
        Flexible modes of the low-band factor G2 (>= 0).
    lag : bool
        Whether G2 has a first-order lag.

    Returns
    -------
    StageModel

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> s = ct.tf("s")
    >>> P = 1 / (0.5 * s**2 + 5 * s) * 4e4 * (s**2 + 20 * s + 1e5) / (1e5 * (s**2 + 30 * s + 4e4))
    >>> w = np.geomspace(5, 5000, 300)
    >>> frd = ct.frd(P, w)
    >>> m = fit_stage_model(frd, g3_orders=None, lag=False, omega_min=5, omega_max=5000)
    >>> round(m.M_fd, 3), round(m.omega_r, 1), round(m.omega_ar, 1)
    (0.5, 200.0, 316.2)
    """
    w, H, var = _frf_arrays(frf)
    n_modes = _check_stage_options(n_modes, split, omega_min, omega_max, g3_orders)
    w, H = _check_data(w, H)
    var = _check_lines(w, H, var, None, None, None)[0]
    _check_first_band(split, omega_min, omega_max, g3_orders)
    return _fit_stage_model(
        w,
        H,
        var,
        split=split,
        omega_min=omega_min,
        omega_max=omega_max,
        g3_orders=g3_orders,
        g3_starts=g3_starts,
        bands=bands,
        n_modes=n_modes,
        lag=lag,
    )


def _check_stage_options(
    n_modes, split, omega_min, omega_max, g3_orders, *, with_band: bool = False
) -> int:
    """``n_modes`` as an int >= 0 and the split inside the band (rad/s), else :class:`FitError`.

    ``with_band``: also the band of the first rational fit (up to the split, or the whole
    band without G3), for callers whose lines are checked; :func:`fit_stage_model` checks
    it after the lines, where the rational fit's own checks had it.
    """
    n_modes = int(n_modes)
    if n_modes < 0:
        raise FitError(f"n_modes must be >= 0, got {n_modes}")
    if g3_orders is not None and not omega_min < split < omega_max:
        raise FitError(
            f"need omega_min < split < omega_max (rad/s), got {omega_min}, {split}, {omega_max}"
        )
    if not omega_min < omega_max:
        raise FitError(f"need omega_min < omega_max (rad/s), got {omega_min}, {omega_max}")
    if with_band:
        _check_first_band(split, omega_min, omega_max, g3_orders)
    return n_modes


def _check_first_band(split, omega_min, omega_max, g3_orders) -> None:
    """The band (rad/s) of the first rational fit: up to the split, or the whole band
    without G3 (a finite pair ``0 <= lo <= hi``), else :class:`FitError`."""
    _check_band_pair((omega_min, omega_max if g3_orders is None else split))


def _fit_stage_model(
    w: np.ndarray,
    H: np.ndarray,
    var: np.ndarray | None,
    *,
    split: float = 1000.0,
    omega_min: float = 5.0,
    omega_max: float = 5000.0,
    g3_orders: tuple[int, int] | None = (7, 8),
    g3_starts: tuple[float, ...] = (0.8, 1.3),
    bands: tuple[tuple[float, float], ...] = DEFAULT_BANDS,
    n_modes: int = 1,
    lag: bool = True,
) -> StageModel:
    """:func:`fit_stage_model` on checked inputs: ``w > 0`` (rad/s), ``H`` and ``var`` finite,
    1-D, of one length; the options as :func:`_check_stage_options` returns and passes them.
    """
    nz, npl = 2 * n_modes, 2 * n_modes + 1 + int(lag)
    if g3_orders is None:
        return _finish(
            w,
            H,
            var,
            _fit_low_only(w, H, var, nz, npl, omega_min, omega_max),
            None,
            n_modes,
            lag,
            (omega_min, omega_max),
            bands,
        )
    low0 = _fit_rational(w, H, nz, npl, variance=var, band=(omega_min, split), fixed_poles=(0.0,))
    # the SK start of the 8th-order G3 can land in a poor local solution (a noise-fitting
    # pole pair at the band edge): start from a few upper limits, keep the best joint fit
    best = None
    for top in sorted({omega_max, *(f * omega_max for f in g3_starts)}):
        m = (w >= split) & (w <= top)
        try:
            # G3's orders are the caller's: a pair no proper factor has fails each start,
            # like a start that lands badly, and the loop reports that no start fitted
            high0 = _fit_rational(
                w[m],
                H[m],
                *_check_orders(g3_orders[0], g3_orders[1]),
                variance=None if var is None else var[m],
                known=low0(1j * w[m]),
                dc_gain=1.0,
            )
            (low, high), fitp, status = _refine_product(
                w, H, [low0, high0], variance=var, band=(omega_min, omega_max)
            )
            _split_low(low, n_modes, lag)
        except (FitError, np.linalg.LinAlgError):
            continue
        cost = low.cost_history[-1]
        if best is None or cost < best[0]:
            best = (cost, low, high, fitp, status)
    if best is None:
        raise FitError(
            f"no G3 start gave a model with the rigid-body + {n_modes} mode(s)"
            f"{' + lag' if lag else ''} structure"
        )
    _, low, high, fitp, status = best
    return _finish(
        w, H, var, (low, fitp, status), high, n_modes, lag, (omega_min, omega_max), bands
    )


def _fit_low_only(w, H, var, nz, npl, omega_min, omega_max):
    """Low-band structure over the whole band (no high-frequency factor)."""
    low = _fit_rational(
        w, H, nz, npl, variance=var, band=(omega_min, omega_max), fixed_poles=(0.0,)
    )
    return low, low.fit_percent, low.status


def _finish(w, H, var, low_fit, high, n_modes, lag, band, bands) -> StageModel:
    low, fitp, status = low_fit
    omega_min, omega_max = band
    p_b, psec, p_lag, zsec = _split_low(low, n_modes, lag)
    # low = K prod(s^2 + a1 s + a0) / (s (s + pB) prod(s^2 + b1 s + b0) (s + p_lag)), G2(0) = 1
    k = low.gain
    a0 = float(np.prod([c for _, c in zsec])) if zsec else 1.0
    b0 = float(np.prod([c for _, c in psec])) if psec else 1.0
    M = b0 * (p_lag if lag else 1.0) / (k * a0)
    B = M * p_b
    g1 = ct.tf([1.0], [M, B, 0.0])
    num2 = np.array([k * M])
    for b, c in zsec:
        num2 = np.polymul(num2, [1.0, b, c])
    den2 = np.array([1.0, p_lag]) if lag else np.array([1.0])
    for b, c in psec:
        den2 = np.polymul(den2, [1.0, b, c])
    g2 = ct.tf(num2, den2)
    g3 = high.tf if high is not None else ct.tf([1.0], [1.0])
    mm = (w >= omega_min) & (w <= omega_max)
    s = 1j * w[mm]
    model = low(s) * (high(s) if high is not None else 1.0)
    modes = tuple(
        StageMode(*_mode_modulus(*z), *_mode_modulus(*p)) for z, p in zip(zsec, psec, strict=True)
    )
    first = modes[0] if modes else StageMode(*(float("nan"),) * 4)
    if high is None:
        high = RationalFit(
            tf=g3,
            zeros=np.zeros(0),
            poles=np.zeros(0),
            gain=1.0,
            omega=w[mm],
            response=np.ones(int(mm.sum()), complex),
            fit_percent=float("nan"),
            cost_history=(),
            status="not fitted",
            spec=low.spec.__class__(0, 0),
        )
    return StageModel(
        P=g1 * g2 * g3,
        G1=g1,
        G2=g2,
        G3=g3,
        low=low,
        high=high,
        M_fd=float(M),
        B_fd=float(B),
        omega_ar=first.omega_ar,
        omega_r=first.omega_r,
        zeta_ar=first.zeta_ar,
        zeta_r=first.zeta_r,
        lag_pole=float(p_lag),
        fit_percent=float(fitp),
        band_errors=band_errors(w[mm], H[mm], model, bands),
        band=(float(omega_min), float(omega_max)),
        status=status,
        modes=modes,
    )
