"""Data preparation for :func:`muarc.ident.identify_from_data`: FRF, variances, friction.

:func:`frf_from_record` estimates the FRF of a closed-loop multisine record,
:func:`estimate_frf_variance` the per-line variance of a densely measured FRF from
its line-to-line roughness, and :func:`estimate_beta` the arctan sharpness of the
friction from a tracking record; :func:`line_variances` gives the fit its line
variances and :func:`rigid_body_of_record` runs eq. 1 on a tracking record with the
identified force path removed.
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np
from scipy.ndimage import median_filter
from scipy.optimize import minimize_scalar

from muarc.ident.errors import FitError, PeriodMismatchError
from muarc.ident.frf import estimate_frf
from muarc.ident.multisine import Multisine, crest_factor
from muarc.ident.quality import _check_stage_frf
from muarc.ident.timedomain import RigidBodyEstimate, fit_rigid_body
from muarc.io.frf import FRFData
from muarc.io.records import TimeRecord

__all__ = ["estimate_beta", "estimate_frf_variance", "frf_from_record"]


def estimate_frf_variance(H: np.ndarray, window: int = 31, robust: bool = False) -> np.ndarray:
    """Per-line variance of a densely measured FRF from its line-to-line roughness.

    For a response that is smooth on the line spacing, the second difference
    ``H[k+1] - 2 H[k] + H[k-1]`` is dominated by the noise; for independent
    circular complex noise of variance ``s^2`` its squared modulus has mean
    ``6 s^2`` and median ``6 ln(2) s^2`` (exponential distribution).  The median
    over ``window`` lines (robust to resonances and outliers) divided by
    ``6 ln 2`` is returned.  On the twin's multisine FRF it is within a factor
    1.2 (median) of the sample variances of the periods.

    Near an anti-resonance the window mixes lines of much larger ``|H|``, so for
    noise proportional to ``|H|`` this overestimates the relative noise there;
    ``robust=True`` returns the smaller of it and the same statistic of ``log H``
    (relative roughness, times ``|H|^2``), each estimate being high only where the
    other is not.

    Parameters
    ----------
    H : ndarray
        Complex FRF on a dense grid (>= 3 lines).
    window : int
        Lines of the running median (odd).
    robust : bool
        The smaller of the absolute and the relative (``log H``) estimate.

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
    if robust and np.all(H != 0):
        lg = np.log(np.abs(H)) + 1j * np.unwrap(np.angle(H))
        r2 = np.empty(H.size)
        r2[1:-1] = np.abs(lg[2:] - 2.0 * lg[1:-1] + lg[:-2]) ** 2
        r2[0], r2[-1] = r2[1], r2[-2]
        rel = median_filter(r2, size=int(window) | 1, mode="nearest") / (6.0 * np.log(2.0))
        var = np.minimum(var, rel * np.abs(H) ** 2)
    floor = np.finfo(float).eps * np.max(np.abs(H)) ** 2
    return np.maximum(var, max(floor, np.finfo(float).tiny))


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
        fs=record.fs,
        n_samples=n,
        lines=lines,
        amplitudes=mag[lines],
        phases=np.angle(spec[lines]),
        detection_lines=np.setdiff1d(band, lines),
        signal=sig,
        crest_factor=crest_factor(sig),
        crest_history=(),
        design="from record",
    )
    m = n_per * n
    est = estimate_frf(record.u[:m], record.y[:m], exc, n_transient_periods=n_transient_periods)
    return FRFData(
        est.omega, est.H, variance=est.variance, coherence=est.coherence, source=record.source
    ), note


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
        r = fit_rigid_body(
            record.u,
            record.y,
            record.fs,
            float(np.exp(lb)),
            input_dynamics=input_dynamics,
            **kwargs,
        )
        return r.residual_rms

    res = minimize_scalar(
        cost, bounds=(np.log(lo), np.log(hi)), method="bounded", options={"xatol": 1e-3}
    )
    beta = float(np.exp(res.x))
    return beta, fit_rigid_body(
        record.u, record.y, record.fs, beta, input_dynamics=input_dynamics, **kwargs
    )


def line_variances(data: FRFData, modal: bool, notes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The line variances of the fit and of the modal path (estimated when not measured).

    A modal structure first checks that the data can be a stage FRF at all; ``notes``
    gets a line when the variances are estimates.

    Parameters
    ----------
    data : FRFData
        The checked FRF.
    modal : bool
        Whether the fit is one of the modal structures.
    notes : list of str
        The identification's notes, appended to.

    Returns
    -------
    variance, var_m : ndarray
        Per-line variance of ``H`` for the fit and for the modal path.

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(1.0, 100.0, 50)
    >>> notes = []
    >>> v, vm = line_variances(FRFData(w, 1 / (1j * w) ** 2), False, notes)
    >>> v.shape, notes
    ((50,), ['no variances given: estimated from the line-to-line roughness'])
    """
    var_est = data.variance is None
    H = data.H
    # modal data too short for an estimate is refused by the stage check below, which
    # names the lines a stage fit needs
    rough = estimate_frf_variance(H) if modal and H.size >= 3 else None
    plain = estimate_frf_variance(H) if var_est and not modal else rough
    # the modal path weighs lines by their relative noise: the robust estimate
    robust = estimate_frf_variance(H, robust=True) if var_est and rough is not None else None
    if modal:
        _check_stage_frf(data.omega, H, np.ones(H.size) if rough is None else rough, data.source)
    # one roughness estimate serves the modal check and the fit
    variance = plain if var_est else data.variance
    var_m = robust if robust is not None else variance
    if var_est:
        notes.append("no variances given: estimated from the line-to-line roughness")
    return variance, var_m


def rigid_body_of_record(
    record: TimeRecord, ident, beta: float | None, say: Callable[[str], None]
) -> tuple[RigidBodyEstimate, float, bool]:
    """Eq. 1 least squares on ``record``, the identification's force-path dynamics
    (the stage's ``G3`` and lag pole, or the modal model's lag pole) removed from ``u``.

    Parameters
    ----------
    record : TimeRecord
        A tracking record.
    ident : DataIdentification
        The FRF identification whose force path is removed.
    beta : float or None
        Arctan sharpness (s/m); estimated with :func:`estimate_beta` when None.
    say : callable
        Progress lines.

    Returns
    -------
    rigid, beta_used, beta_estimated : RigidBodyEstimate, float, bool

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> t = np.arange(4000) / 1000.0
    >>> y = 0.01 * np.sin(2 * np.pi * t)
    >>> v = np.gradient(y, t)
    >>> u = 2.0 * np.gradient(v, t) + 5.0 * v
    >>> flat = SimpleNamespace(stage=None, modal=None)
    >>> rec = TimeRecord(u=u, y=y, fs=1000.0)
    >>> rigid, b, est = rigid_body_of_record(rec, flat, 1e4, lambda line: None)
    >>> round(rigid.M, 1), round(rigid.B, 1), b, est
    (2.0, 5.0, 10000.0, False)
    """
    dyn = None
    stage, mod = ident.stage, ident.modal
    if stage is not None:
        dyn = stage.G3
        if np.isfinite(stage.lag_pole):
            dyn = ct.tf([stage.lag_pole], [1.0, stage.lag_pole]) * dyn
    elif mod is not None and np.isfinite(mod.lag_pole):
        dyn = ct.tf([mod.lag_pole], [1.0, mod.lag_pole])
    if beta is None:
        beta_used, rigid = estimate_beta(record, input_dynamics=dyn)
        estimated = True
    else:
        beta_used, estimated = float(beta), False
        rigid = fit_rigid_body(record.u, record.y, record.fs, beta_used, input_dynamics=dyn)
    say(
        f"time-domain LS: M={rigid.M:.4g} B={rigid.B:.4g} Af={rigid.Af:.4g} "
        f"Fdis={rigid.Fdis:.4g} (beta {beta_used:.4g} s/m)"
    )
    return rigid, beta_used, estimated
