"""Identification from a user's measured data: FRF and time records in, models out.

:func:`identify_from_data` chains, on the user's own data:

1. the FRF (:class:`muarc.io.FRFData`, a ``control.FrequencyResponseData``, a
   :class:`muarc.ident.FRFEstimate`, or one estimated from a multisine time
   record by :func:`frf_from_record`); without measured variances they are
   estimated from the line-to-line roughness (:func:`estimate_frf_variance`),
   so the fit stays a weighted (approximately maximum-likelihood) one;
2. the model: the structured stage fit ``P = G1 G2 G3``
   (:func:`muarc.ident.stagefit.fit_stage_model`, any number of modes) or a
   generic rational fit (:func:`muarc.ident.ratfit.fit_rational`); split
   frequency and band are chosen from the data unless given
   (:func:`auto_split`);
3. the data-driven uncertainty weight about the nominal model, a cover of
   ``|H / P_nom - 1| + k std(H) / |P_nom|`` (MATLAB ``ucover``-like,
   :func:`muarc.ident.uncertainty.fit_uncertainty_weight`);
4. optionally the time-domain least squares of the paper's eq. 1 (mass,
   viscous and Coulomb friction, constant force) from a tracking record, with the
   fitted force-path dynamics removed from ``u`` and the arctan sharpness
   ``beta`` estimated (:func:`estimate_beta`) when not given.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.ndimage import median_filter
from scipy.optimize import minimize_scalar
from scipy.signal import find_peaks

from muarc.ident.errors import FitError, PeriodMismatchError
from muarc.ident.frf import estimate_frf
from muarc.ident.multisine import Multisine, crest_factor
from muarc.ident.ratfit import RationalFit, band_errors, fit_rational
from muarc.ident.stagefit import DEFAULT_BANDS, StageModel, fit_stage_model
from muarc.ident.timedomain import RigidBodyEstimate, fit_rigid_body
from muarc.ident.uncertainty import UncertaintyWeight, error_bound, fit_uncertainty_weight
from muarc.io.frf import FRFData, as_frf_data
from muarc.io.records import TimeRecord

__all__ = [
    "DataIdentification",
    "auto_split",
    "estimate_beta",
    "estimate_frf_variance",
    "frf_from_record",
    "identify_from_data",
]


def estimate_frf_variance(H: np.ndarray, window: int = 31) -> np.ndarray:
    """Per-line variance of a densely measured FRF from its line-to-line roughness.

    For a response that is smooth on the line spacing, the second difference
    ``H[k+1] - 2 H[k] + H[k-1]`` is dominated by the noise; for independent
    circular complex noise of variance ``s^2`` its squared modulus has mean
    ``6 s^2`` and median ``6 ln(2) s^2`` (exponential distribution).  The median
    over ``window`` lines (robust to resonances and outliers) divided by
    ``6 ln 2`` is returned.  On the twin's multisine FRF it is within a factor
    1.2 (median) of the sample variances of the periods.

    Parameters
    ----------
    H : ndarray
        Complex FRF on a dense grid (>= 3 lines).
    window : int
        Lines of the running median (odd).

    Returns
    -------
    ndarray
        Variance per line (> 0).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> H = 1.0 + 0.01 * (rng.normal(size=4000) + 1j * rng.normal(size=4000)) / np.sqrt(2)
    >>> round(float(np.median(estimate_frf_variance(H))) / 1e-4, 1)
    1.0
    """
    H = np.asarray(H, complex)
    if H.ndim != 1 or H.size < 3:
        raise FitError(f"need a 1-D FRF of >= 3 lines to estimate its variance, got {H.shape}")
    d2 = np.empty(H.size)
    d2[1:-1] = np.abs(H[2:] - 2.0 * H[1:-1] + H[:-2]) ** 2
    d2[0], d2[-1] = d2[1], d2[-2]
    var = median_filter(d2, size=int(window) | 1, mode="nearest") / (6.0 * np.log(2.0))
    floor = np.finfo(float).eps * np.max(np.abs(H)) ** 2
    return np.maximum(var, max(floor, np.finfo(float).tiny))


def auto_split(omega: np.ndarray, H: np.ndarray, n_modes: int = 1) -> tuple[float, list[float]]:
    """Split frequency (rad/s) of the structured fit: twice the ``n_modes``-th resonance.

    Resonances are the local maxima of the rigid-body-normalised magnitude
    ``|omega^2 H|`` (flat ``1/M`` for a pure mass; running median over +-5 % in
    frequency, so dense noisy grids are smoothed and sparse log grids are not) with
    a prominence of at least 6 dB that follow an anti-resonance: a local minimum
    at least 6 dB lower within a factor 3 below in frequency (the collocated
    pattern of a stage mode, paper Fig. 2).  The rise of ``|omega^2 H|`` below the
    viscous corner ``B/M`` is not a resonance.

    Returns
    -------
    split : float
    resonances : list of float
        Every resonance found (rad/s).

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> s = ct.tf("s")
    >>> P = 1 / s**2 * 1e5 * (s**2 + 20 * s + 4e4) / (4e4 * (s**2 + 30 * s + 1e5))
    >>> w = np.geomspace(5, 5000, 400)
    >>> split, peaks = auto_split(w, ct.frd(P, w).frdata[0, 0])
    >>> round(split), [round(p) for p in peaks]
    (638, [319])
    """
    omega = np.asarray(omega, float)
    g = 20 * np.log10(np.maximum(np.abs(np.asarray(H, complex)) * omega**2, 1e-300))
    lo_i = np.searchsorted(omega, omega / 1.05, side="left")
    hi_i = np.searchsorted(omega, omega * 1.05, side="right")
    g = np.array([np.median(g[a:b]) for a, b in zip(lo_i, hi_i, strict=True)])
    idx, _ = find_peaks(g, prominence=6.0)
    peaks = []
    for i in idx:
        lo = int(np.searchsorted(omega, omega[i] / 3.0))
        if i - lo < 2:
            continue
        j = lo + int(np.argmin(g[lo:i]))
        if lo < j < i and g[i] - g[j] >= 6.0:  # an interior minimum: the anti-resonance
            peaks.append(float(omega[i]))
    if len(peaks) < max(n_modes, 1):
        raise FitError(
            f"found {len(peaks)} resonance(s) of |omega^2 H| (6 dB prominence) for "
            f"{n_modes} mode(s): give the split frequency (rad/s) explicitly"
        )
    return 2.0 * peaks[max(n_modes, 1) - 1], peaks


def frf_from_record(
    record: TimeRecord, *, period: int | None = None, n_transient_periods: int = 1
) -> tuple[FRFData, str]:
    """FRF of a closed-loop multisine experiment (indirect method) from a time record.

    The record must hold the excitation ``r`` added at the plant input; its
    period (samples) comes from ``period`` or ``record.period``.  The excited
    lines are the DFT bins of one period of ``r`` above 1e-6 of the largest.
    A trailing partial period is dropped (noted in the returned string).

    Returns
    -------
    FRFData, str
        The ZOH-corrected FRF with its sample variances and coherence, and a note.

    Examples
    --------
    >>> import numpy as np
    >>> n = 64
    >>> r = np.tile(np.cos(2 * np.pi * 4 * np.arange(n) / n), 4)
    >>> y = np.roll(0.5 * r, 0)  # a static gain of 0.5 (no plant dynamics)
    >>> frf, note = frf_from_record(TimeRecord(r, y, 1000.0, r=r, period=n))
    >>> frf.omega.round(3).tolist(), note  # one line at 4 * fs / n Hz
    ([392.699], '')
    """
    if record.r is None:
        raise FitError(
            f"{record.source or 'time record'}: an FRF needs the excitation column 'r' "
            "(the multisine added at the plant input)"
        )
    n = period if period is not None else record.period
    if n is None:
        raise PeriodMismatchError(
            f"{record.source or 'time record'}: the excitation period is unknown: give "
            "'# period = N' (samples) in the file or --period"
        )
    n = int(n)
    n_per = record.n_samples // n
    note = ""
    if n_per * n != record.n_samples:
        note = f"dropped a trailing partial period of {record.n_samples - n_per * n} samples"
    if n_per - n_transient_periods < 2:
        raise PeriodMismatchError(
            f"{record.source}: {n_per} whole period(s) of {n} samples; need >= 2 after "
            f"{n_transient_periods} transient period(s)"
        )
    sig = record.r[:n]
    spec = np.fft.rfft(sig) * (2.0 / n)
    mag = np.abs(spec)
    mag[0] = 0.0
    lines = np.flatnonzero(mag > 1e-6 * mag.max())
    if n % 2 == 0:
        lines = lines[lines < n // 2]
    if lines.size == 0:
        raise FitError(f"{record.source}: the excitation r has no spectral line")
    band = np.arange(lines.min(), lines.max() + 1)
    exc = Multisine(
        fs=record.fs, n_samples=n, lines=lines, amplitudes=mag[lines],
        phases=np.angle(spec[lines]), detection_lines=np.setdiff1d(band, lines), signal=sig,
        crest_factor=crest_factor(sig), crest_history=(), design="from record",
    )  # fmt: skip
    m = n_per * n
    est = estimate_frf(record.u[:m], record.y[:m], exc, n_transient_periods=n_transient_periods)
    return FRFData(est.omega, est.H, variance=est.variance, coherence=est.coherence,
                   source=record.source), note  # fmt: skip


def estimate_beta(
    record: TimeRecord,
    input_dynamics: ct.LTI | None = None,
    bounds: tuple[float, float] = (1.0, 1e4),
    **kwargs: object,
) -> tuple[float, RigidBodyEstimate]:
    """Arctan sharpness ``beta`` (s/m) of eq. 1 minimising the least-squares residual.

    A bounded scalar search on ``log beta`` (Brent); returns ``beta`` and the
    estimate at that value.  On the twin's tracking record the minimum lies at
    the twin's ``beta`` (80.5 s/m) to within 1 %.

    Examples
    --------
    >>> import numpy as np
    >>> fs, t = 1000.0, np.arange(4000) / 1000.0
    >>> y = 0.05 * (1 - np.cos(2 * np.pi * t))  # a smooth back-and-forth motion
    >>> v, a = np.gradient(y, 1 / fs), np.gradient(np.gradient(y, 1 / fs), 1 / fs)
    >>> u = 0.5 * a + 0.2 * v + 0.1 * np.arctan(40.0 * v)
    >>> beta, est = estimate_beta(TimeRecord(u, y, fs), bounds=(5.0, 500.0), discard=0.1)
    >>> round(beta), round(est.M, 2)
    (40, 0.5)
    """
    lo, hi = (float(b) for b in bounds)
    if not 0 < lo < hi:
        raise FitError(f"beta bounds must satisfy 0 < lo < hi, got {bounds}")

    def cost(lb: float) -> float:
        r = fit_rigid_body(record.u, record.y, record.fs, float(np.exp(lb)),
                           input_dynamics=input_dynamics, **kwargs)  # fmt: skip
        return r.residual_rms

    res = minimize_scalar(cost, bounds=(np.log(lo), np.log(hi)), method="bounded",
                          options={"xatol": 1e-3})  # fmt: skip
    beta = float(np.exp(res.x))
    return beta, fit_rigid_body(record.u, record.y, record.fs, beta,
                                input_dynamics=input_dynamics, **kwargs)  # fmt: skip


@dataclass(frozen=True)
class DataIdentification:
    """Result of :func:`identify_from_data`.

    Attributes
    ----------
    frf : FRFData
        The data used (with the variances actually used as weights).
    variance_estimated : bool
        Whether those variances were estimated from the data (no ``var`` given).
    structure : {"stage", "rational"}
    nominal : control.StateSpace
        Design model (stage: ``G1 G2``; rational: the fit).
    full : control.StateSpace
        Nominal times the high-frequency factor (stage), else the fit.
    high : control.TransferFunction or None
        The high-frequency factor G3 (stage fit with ``high_orders``).
    stage : StageModel or None
    rational : RationalFit or None
    weight : UncertaintyWeight or None
        Multiplicative cover of the data about the nominal model on the fit band.
    band : (float, float)
        Fit band (rad/s).
    split : float or None
        Split frequency of the stage fit (rad/s).
    resonances : tuple of float
        Resonances seen in the data (rad/s), when the split was chosen from them.
    fit_percent : float
        Weighted NRMSE fit (%) of the full model on the band.
    band_errors : dict
        ``(lo, hi) -> (max dB error, max phase error deg)``.
    rigid : RigidBodyEstimate or None
        Time-domain least squares (eq. 1), when a record was given.
    beta : float or None
        Arctan sharpness used there (s/m).
    beta_estimated : bool
    notes : tuple of str
    timings : dict
    status : str
    """

    frf: FRFData
    variance_estimated: bool
    structure: str
    nominal: ct.StateSpace
    full: ct.StateSpace
    high: ct.TransferFunction | None
    stage: StageModel | None
    rational: RationalFit | None
    weight: UncertaintyWeight | None
    band: tuple[float, float]
    split: float | None
    resonances: tuple[float, ...]
    fit_percent: float
    band_errors: dict
    rigid: RigidBodyEstimate | None
    beta: float | None
    beta_estimated: bool
    notes: tuple[str, ...] = ()
    timings: dict = field(default_factory=dict)
    status: str = "ok"

    def response(self, omega: np.ndarray) -> np.ndarray:
        """Full-model response at ``omega`` (rad/s), from the well-conditioned factors."""
        s = 1j * np.asarray(omega, float)
        if self.stage is not None:
            return self.stage.response(omega)
        return self.rational(s)

    def nominal_response(self, omega: np.ndarray) -> np.ndarray:
        """Nominal-model response at ``omega`` (rad/s)."""
        s = 1j * np.asarray(omega, float)
        if self.stage is not None:
            return self.stage.low(s)
        return self.rational(s)

    def summary(self) -> dict:
        """JSON-compatible summary of the fit (numbers in SI units, rad/s)."""
        out: dict = {
            "structure": self.structure,
            "band_rad_s": list(self.band),
            "fit_percent": self.fit_percent,
            "band_errors": [
                {"band_rad_s": [lo, hi], "max_db": e[0], "max_deg": e[1]}
                for (lo, hi), e in self.band_errors.items()
            ],
            "n_lines": int(self.frf.omega.size),
            "variance_estimated": self.variance_estimated,
            "nominal_order": int(self.nominal.nstates),
            "full_order": int(self.full.nstates),
            "notes": list(self.notes),
            "status": self.status,
        }
        if self.split is not None:
            out["split_rad_s"] = self.split
        if self.resonances:
            out["resonances_rad_s"] = list(self.resonances)
        st = self.stage
        if st is not None:
            out["stage"] = {
                "M_fd": st.M_fd, "B_fd": st.B_fd, "lag_pole_rad_s": st.lag_pole,
                "modes": [
                    {"omega_ar_rad_s": m.omega_ar, "zeta_ar": m.zeta_ar,
                     "omega_r_rad_s": m.omega_r, "zeta_r": m.zeta_r} for m in st.modes
                ],
            }  # fmt: skip
        if self.weight is not None:
            out["weight"] = {"order": self.weight.order, "margin_db": self.weight.margin_db,
                             "mean_excess_db": self.weight.mean_excess_db}  # fmt: skip
        if self.rigid is not None:
            r = self.rigid
            out["time_domain"] = {
                "M": r.M, "B": r.B, "Af": r.Af, "Fdis": r.Fdis, "stderr": dict(r.stderr),
                "residual_rms": r.residual_rms, "condition": r.condition,
                "n_samples": r.n_samples, "beta_s_per_m": self.beta,
                "beta_estimated": self.beta_estimated,
            }  # fmt: skip
        return out


def _ss(sys: ct.LTI) -> ct.StateSpace:
    from muarc.io.realization import tf_realization

    return tf_realization(sys)


def identify_from_data(
    frf: object,
    *,
    structure: str = "stage",
    n_modes: int = 1,
    lag: bool = True,
    high_orders: tuple[int, int] | None = (7, 8),
    band: tuple[float, float] | None = None,
    split: float | None = None,
    orders: tuple[int, int] = (4, 6),
    integrators: int = 0,
    weight: bool = True,
    weight_max_order: int = 4,
    k_sigma: float = 4.0,
    record: TimeRecord | None = None,
    beta: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> DataIdentification:
    """Identify a stage model (and its uncertainty) from measured data.

    Parameters
    ----------
    frf : FRFData, control.FrequencyResponseData, FRFEstimate, path, ...
        Measured FRF (see :func:`muarc.io.as_frf_data`), omega in rad/s.
    structure : {"stage", "rational"}
        Structured stage fit or generic rational fit.
    n_modes, lag, high_orders
        Stage structure: flexible modes of G2, first-order lag, orders (zeros,
        poles) of the high-frequency factor G3 (None: no G3).
    band : (lo, hi), optional
        Fit band (rad/s); default: from the lowest line to ``5 split`` (stage) or
        the whole data (rational).
    split : float, optional
        Split frequency (rad/s) of the stage fit; default :func:`auto_split`.
    orders : (int, int)
        Zeros and free poles of the rational fit.
    integrators : int
        Poles fixed at 0 in the rational fit.
    weight : bool
        Fit the data-driven multiplicative uncertainty weight.
    weight_max_order, k_sigma
        Largest order of the weight, noise margin in standard deviations.
    record : TimeRecord, optional
        Tracking record for the time-domain least squares of eq. 1.
    beta : float, optional
        Arctan sharpness (s/m); estimated from the record when None.
    progress : callable, optional
        Called with a short message after each step.

    Returns
    -------
    DataIdentification

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> s = ct.tf("s")
    >>> P = 1 / (0.5 * s**2 + 5 * s) * 4e4 * (s**2 + 20 * s + 1e5) / (1e5 * (s**2 + 30 * s + 4e4))
    >>> w = np.geomspace(5, 2000, 400)
    >>> res = identify_from_data(ct.frd(P, w), lag=False, high_orders=None, weight=False)
    >>> round(res.stage.M_fd, 3), round(res.fit_percent, 1)
    (0.5, 100.0)
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    notes: list[str] = []
    data = as_frf_data(frf)
    var_est = data.variance is None
    variance = estimate_frf_variance(data.H) if var_est else data.variance
    if var_est:
        notes.append("no variances given: estimated from the line-to-line roughness")
    w, H = data.omega, data.H
    if structure not in ("stage", "rational"):
        raise FitError(f"structure must be 'stage' or 'rational', got {structure!r}")
    resonances: tuple[float, ...] = ()
    stage = rational = None
    high = None
    t = time.perf_counter()
    if structure == "stage":
        if split is None:
            split, peaks = auto_split(w, H, n_modes) if high_orders is not None else (None, [])
            resonances = tuple(peaks)
        if band is None:
            top = w[-1] if split is None else min(w[-1], 5.0 * split)
            if split is not None and np.count_nonzero((w >= split) & (w <= top)) < 2 * sum(
                high_orders
            ):  # sparse data: use every line above the split for the high-frequency factor
                top = w[-1]
            band = (float(w[0]), float(top))
        _check_band(band, w)
        resonances = tuple(r for r in resonances if r <= band[1])
        if split is not None and not band[0] < split < band[1]:
            raise FitError(
                f"the split frequency {split:.4g} rad/s must lie inside the band "
                f"({band[0]:.4g}, {band[1]:.4g}) rad/s"
            )
        if high_orders is not None:
            n_hi = int(np.count_nonzero((w >= split) & (w <= band[1])))
            if n_hi < sum(high_orders) + 1:
                raise FitError(
                    f"only {n_hi} line(s) between the split {split:.4g} rad/s and the band top "
                    f"{band[1]:.4g} rad/s for a high-frequency factor with {high_orders[0]} "
                    f"zeros and {high_orders[1]} poles: lower the orders, widen the band, or "
                    "fit without it (--no-high)"
                )
        bands = tuple(b for b in DEFAULT_BANDS if b[0] < band[1] and b[1] > band[0]) or (band,)
        stage = fit_stage_model(
            FRFData(w, H, variance=variance), split=split if split is not None else 1.0,
            omega_min=band[0], omega_max=band[1], g3_orders=high_orders, n_modes=n_modes,
            lag=lag, bands=bands,
        )  # fmt: skip
        from muarc.io.realization import zpk_realization

        # from the fitted roots (the expanded polynomials lose digits)
        nominal = zpk_realization(stage.low.zeros, stage.low.poles, stage.low.gain)
        full = nominal
        if high_orders is not None:
            hf = stage.high
            full = ct.series(nominal, zpk_realization(hf.zeros, hf.poles, hf.gain))
        high = stage.G3 if high_orders is not None else None
        fitp, berr = stage.fit_percent, stage.band_errors
        say(f"stage fit: {fitp:.1f} % over {band[0]:.4g} ... {band[1]:.4g} rad/s")
    else:
        band = (float(w[0]), float(w[-1])) if band is None else band
        _check_band(band, w)
        nz, npl = (int(o) for o in orders)
        rational = fit_rational(w, H, nz, npl, variance=variance, band=band,
                                fixed_poles=(0.0,) * int(integrators))  # fmt: skip
        nominal = full = _ss(rational.tf)
        fitp = rational.fit_percent
        m = (w >= band[0]) & (w <= band[1])
        berr = band_errors(w[m], H[m], rational(1j * w[m]), (band,))
        say(f"rational fit ({nz} zeros, {npl} poles): {fitp:.1f} %")
    timings["fit"] = time.perf_counter() - t
    ident = DataIdentification(
        frf=FRFData(w, H, variance=variance, coherence=data.coherence, source=data.source),
        variance_estimated=var_est, structure=structure, nominal=nominal, full=full, high=high,
        stage=stage, rational=rational, weight=None, band=(float(band[0]), float(band[1])),
        split=None if structure != "stage" or high_orders is None else float(split),
        resonances=resonances, fit_percent=float(fitp), band_errors=berr, rigid=None,
        beta=None, beta_estimated=False,
    )  # fmt: skip
    wfit = None
    if weight:
        t = time.perf_counter()
        m = (w >= band[0]) & (w <= band[1])
        nom = ident.nominal_response(w[m])
        bound = error_bound(H[m], nom, variance=variance[m], k_sigma=k_sigma)
        wfit = fit_uncertainty_weight(w[m], np.maximum(bound, 1e-6), max_order=weight_max_order)
        timings["weight"] = time.perf_counter() - t
        say(f"uncertainty weight: order {wfit.order}, margin {wfit.margin_db:.2f} dB")
    rigid, beta_used, beta_est = None, None, False
    if record is not None:
        t = time.perf_counter()
        dyn = None
        if stage is not None:
            dyn = stage.G3
            if lag and np.isfinite(stage.lag_pole):
                dyn = ct.tf([stage.lag_pole], [1.0, stage.lag_pole]) * dyn
        if beta is None:
            beta_used, rigid = estimate_beta(record, input_dynamics=dyn)
            beta_est = True
        else:
            beta_used = float(beta)
            rigid = fit_rigid_body(record.u, record.y, record.fs, beta_used, input_dynamics=dyn)
        timings["time_domain"] = time.perf_counter() - t
        say(f"time-domain LS: M={rigid.M:.4g} B={rigid.B:.4g} Af={rigid.Af:.4g} "
            f"Fdis={rigid.Fdis:.4g} (beta {beta_used:.4g} s/m)")  # fmt: skip
    timings["total"] = time.perf_counter() - t0
    from dataclasses import replace

    return replace(ident, weight=wfit, rigid=rigid, beta=beta_used, beta_estimated=beta_est,
                   notes=tuple(notes), timings=timings)  # fmt: skip


def _check_band(band: tuple[float, float], w: np.ndarray) -> None:
    lo, hi = (float(b) for b in band)
    if not (0 < lo < hi):
        raise FitError(f"band must satisfy 0 < lo < hi (rad/s), got {band}")
    n = int(np.count_nonzero((w >= lo) & (w <= hi)))
    if n < 10:
        raise FitError(
            f"only {n} line(s) of the data lie in the band ({lo:.4g}, {hi:.4g}) rad/s; the "
            f"data cover {w[0]:.4g} ... {w[-1]:.4g} rad/s"
        )
