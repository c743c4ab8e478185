"""One-call identification of the digital twin: :func:`identify_twin`.

Steps (defaults = the paper's experiment, paper §3):

1. Excitation: random-phase multisine on every line 1 ... 4999 Hz (1 Hz
   spacing, fs = 10 kHz), crest factor minimised, amplitude spectrum shaped
   for an equal signal-to-noise ratio ``a ~ 1/|P S|`` up to ``knee_hz``
   (constant above, with a floor at low frequency), using the paper's
   eq. 7 model as the prior and scaled so the stage velocity stays small,
   ``beta * rms(v) = velocity_target`` (the arctan friction is then close
   to its slope at v = 0).  Schroeder phases are avoided: a Schroeder
   multisine is a periodic chirp, the friction nonlinearity then acts at
   the same instants of every period and its distortion adds coherently to
   the lowest lines (several degrees at 1 Hz with Schroeder phases at this
   level, none with random phases).
2. Closed-loop FRF (indirect method) under a low-gain PD, 1 transient + n
   periods, with a small input dither (see :func:`muarc.ident.frf.measure_frf`).
3. Structured ML fit ``P = G1 G2 G3`` (:func:`muarc.ident.stagefit.fit_stage_model`).
4. Tracking experiment (PD, smooth 0.4 m strokes at 0.4 and 1 m/s, 5 kHz)
   and time-domain least squares of eq. 1 with the fitted force-path
   dynamics (lag and G3) taken out of ``u``; also the raw regression.
5. Data-driven multiplicative weight about the nominal ``G1 G2``.

Why B differs (paper §3): around rest the arctan friction acts like
a viscous damper of slope ``Af beta``; the multisine keeps the velocity
far below ``1/beta``, so the FRF sees ``B + Af beta kappa`` with
``kappa = E[1/(1 + beta^2 v^2)]`` close to 1 (describing function of the
arctan for a Gaussian velocity), i.e. about 12, while the large strokes of
the tracking run see ``B = 0.23`` and a saturated Coulomb term.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.ident.experiment import pd_controller, simulate_closed_loop
from muarc.ident.frf import FRFEstimate, measure_frf
from muarc.ident.multisine import Multisine, multisine
from muarc.ident.stagefit import StageModel, fit_stage_model
from muarc.ident.timedomain import RigidBodyEstimate, fit_rigid_body
from muarc.ident.uncertainty import UncertaintyWeight, error_bound, fit_uncertainty_weight
from muarc.plant.twin import DigitalTwin
from muarc.sim.trajectory import smooth_back_and_forth
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.twin import default_twin

__all__ = ["TwinIdentification", "friction_gain", "identify_twin", "shaped_multisine"]


def friction_gain(beta_sigma: float) -> float:
    """Describing-function gain ``kappa = E[1/(1 + beta^2 v^2)]`` for Gaussian ``v``.

    ``beta_sigma = beta * std(v)``; the arctan friction ``Af arctan(beta v)``
    acts on a small superposed signal like a damper ``Af beta kappa``.

    Parameters
    ----------
    beta_sigma : float
        ``beta * std(v)`` (dimensionless).

    Returns
    -------
    float
        ``kappa`` in ``(0, 1]`` (80-point Gauss-Hermite quadrature).

    Examples
    --------
    >>> friction_gain(0.0), round(friction_gain(0.1), 4), round(friction_gain(1.0), 3)
    (1.0, 0.9903, 0.656)
    """
    z, wq = np.polynomial.hermite_e.hermegauss(80)
    return float(np.sum(wq / (1.0 + (beta_sigma * z) ** 2)) / np.sqrt(2 * np.pi))


def shaped_multisine(
    prior: ct.LTI,
    controller: ct.LTI,
    beta: float,
    *,
    fs: float = 10000.0,
    n_samples: int = 10000,
    f_min: float = 1.0,
    f_max: float = 4999.0,
    knee_hz: float = 400.0,
    floor: float = 0.05,
    velocity_target: float = 0.1,
    crest_iterations: int = 100,
    rng: np.random.Generator,
) -> Multisine:
    """Random-phase multisine with amplitudes ``~ 1/|P S|`` for a target velocity level.

    Parameters
    ----------
    prior : control LTI
        Prior plant model (m per input unit) used only for the shaping.
    controller : control LTI
        The holding controller (for the sensitivity ``S = 1/(1 + P C)``).
    beta : float
        Arctan sharpness (s/m): sets the velocity scale ``1/beta``.
    fs, n_samples, f_min, f_max
        Line design (Hz), see :func:`muarc.ident.multisine.line_design`.
    knee_hz : float
        Equal-SNR shaping up to this frequency, constant amplitude above.
    floor : float
        Lowest amplitude relative to the knee amplitude (keeps the low lines
        above the friction distortion).
    velocity_target : float
        Predicted ``beta * rms(v)``.
    crest_iterations : int
        Clipping iterations of the crest-factor minimisation.
    rng : numpy Generator

    Returns
    -------
    Multisine
        Amplitudes in input units.

    Examples
    --------
    >>> from muarc.ident.experiment import pd_controller
    >>> ms = shaped_multisine(paper.P(), pd_controller(), 80.0, n_samples=1000, f_max=500.0,
    ...                       crest_iterations=10, rng=np.random.default_rng(0))
    >>> ms.signal.shape, len(ms.lines)  # 10 Hz spacing, 10 ... 500 Hz
    ((1000,), 50)
    """
    df = fs / n_samples
    f = np.arange(int(np.ceil(f_min / df - 1e-9)), int(np.floor(f_max / df + 1e-9)) + 1) * df
    s = 2j * np.pi * f
    P = np.asarray(ct.frequency_response(prior, np.abs(s)).complex).reshape(-1)
    C = np.asarray(ct.frequency_response(controller, np.abs(s)).complex).reshape(-1)
    ps = np.abs(P / (1.0 + P * C))
    shape = 1.0 / ps
    knee = min(int(np.searchsorted(f, knee_hz)), len(f) - 1)
    shape[knee:] = shape[knee]
    shape = np.maximum(shape, floor * shape[knee])
    vel = np.abs(s) * ps * shape  # predicted velocity per line (rigid body, closed loop)
    amp = shape * velocity_target / (beta * np.sqrt(np.sum(vel**2) / 2.0))
    return multisine(
        fs, n_samples, f_min, f_max, amplitude=amp, phases="random",
        crest_iterations=crest_iterations, rng=rng,
    )  # fmt: skip


@dataclass(frozen=True)
class TwinIdentification:
    """Result of :func:`identify_twin`.

    Attributes
    ----------
    frf : control.FrequencyResponseData
        Measured FRF (ZOH-corrected: continuous-time equivalent), rad/s.
    measurement : FRFEstimate
        The FRF with variances, coherence, raw (discrete) ratio.
    P : control.TransferFunction
        Fitted model ``G1 G2 G3``.
    G1, G2, G3 : control.TransferFunction
        Its factors (eq. 7 form).
    stage : StageModel
        The structured fit (omega_ar, omega_r, M_fd, B_fd, errors ...).
    M, B, Af, Fdis : float
        Time-domain least-squares estimates (force-path dynamics removed).
    rigid, rigid_raw : RigidBodyEstimate
        Time-domain estimates with and without removing the force-path dynamics.
    weight : UncertaintyWeight
        Data-driven multiplicative weight about ``G1 G2``: covers
        ``|H/G1G2 - 1| + 4 std(H)/|G1G2|`` on every line of the fit band.
    weight_model : UncertaintyWeight
        Weight covering the fitted full model's error ``|G3_fit - 1|``
        (the data-driven counterpart of the paper's ``2 (G3 - 1)`` without
        the factor 2 and without the noise margin).
    excitation : Multisine
    velocity_rms : float
        ``beta * rms(v)`` during the FRF measurement.
    kappa : float
        :func:`friction_gain` of that level; ``B + Af beta kappa`` is the
        damping the FRF should see.
    timings : dict
        Wall time (s) of each step.
    """

    frf: ct.FrequencyResponseData
    measurement: FRFEstimate
    P: ct.TransferFunction
    G1: ct.TransferFunction
    G2: ct.TransferFunction
    G3: ct.TransferFunction
    stage: StageModel
    M: float
    B: float
    Af: float
    Fdis: float
    rigid: RigidBodyEstimate
    rigid_raw: RigidBodyEstimate
    weight: UncertaintyWeight
    weight_model: UncertaintyWeight
    excitation: Multisine
    velocity_rms: float
    kappa: float
    timings: dict[str, float]

    @property
    def omega_ar(self) -> float:
        """Anti-resonance (rad/s)."""
        return self.stage.omega_ar

    @property
    def omega_r(self) -> float:
        """Resonance (rad/s)."""
        return self.stage.omega_r

    @property
    def M_fd(self) -> float:
        """Mass of G1 (frequency domain)."""
        return self.stage.M_fd

    @property
    def B_fd(self) -> float:
        """Viscous damping of G1 (frequency domain)."""
        return self.stage.B_fd


def identify_twin(
    twin: DigitalTwin | None = None,
    rng: np.random.Generator | None = None,
    *,
    quick: bool = False,
    n_periods: int | None = None,
    n_samples: int | None = None,
    f_max: float = 4999.0,
    velocity_target: float = 0.1,
    dither: float = 0.02,
    controller: ct.LTI | None = None,
    weight_max_order: int = 4,
    progress: Callable[[str], None] | None = None,
) -> TwinIdentification:
    """Identify the twin: multisine FRF, structured fit, time-domain LS, uncertainty weight.

    Parameters
    ----------
    twin : DigitalTwin, optional
        Default :func:`muarc.studies.chen2013.twin.default_twin`.
    rng : numpy Generator, optional
        Phases and dither; ``numpy.random.default_rng(0)`` if omitted (reproducible).
    quick : bool
        Smaller variant: 5000-sample periods (2 Hz lines), 4 periods, one
        tracking speed.
    n_periods, n_samples : int, optional
        Periods after the transient (default 10, quick 4) and samples per
        period (default 10000, quick 5000) at fs = 10 kHz.
    f_max : float
        Highest excited line (Hz), < 5000.
    velocity_target : float
        ``beta * rms(v)`` the excitation is scaled for.
    dither : float
        RMS of the input dither (input units).
    controller : control LTI, optional
        Holding controller of the FRF run (default low-gain PD).
    weight_max_order : int
        Largest order of the uncertainty weight.
    progress : callable, optional
        Called with a short message after each step.

    Returns
    -------
    TwinIdentification

    Examples
    --------
    The smallest run still takes a few seconds (FRF at 10 kHz, structured fit,
    time-domain least squares), so it is not run as a doctest:

    >>> import numpy as np
    >>> from muarc.studies.chen2013.identification import identify_twin
    >>> ident = identify_twin(rng=np.random.default_rng(0), quick=True)  # doctest: +SKIP
    >>> f"M = {ident.M:.2f} kg"  # doctest: +SKIP
    'M = 0.61 kg'
    """
    twin = default_twin() if twin is None else twin
    rng = np.random.default_rng(0) if rng is None else rng
    say = progress or (lambda _msg: None)
    fs = paper.IDENT_FS_HZ
    n_samples = n_samples or (5000 if quick else 10000)
    n_periods = n_periods or (4 if quick else 10)
    ctrl = pd_controller() if controller is None else controller
    beta = twin.params.beta
    timings: dict[str, float] = {}
    t0 = time.perf_counter()

    exc = shaped_multisine(
        paper.P(), ctrl, beta, fs=fs, n_samples=n_samples, f_max=f_max,
        velocity_target=velocity_target, rng=rng,
    )  # fmt: skip
    timings["excitation"] = time.perf_counter() - t0
    t = time.perf_counter()
    n_tr = int(np.ceil(0.5 * fs / n_samples))  # >= 0.5 s of transient, see pd_controller
    est, rec = measure_frf(
        twin, exc, n_periods=n_periods, n_transient_periods=n_tr, controller=ctrl,
        dither=dither, rng=rng,
    )  # fmt: skip
    timings["frf"] = time.perf_counter() - t
    say(f"FRF measured: {len(est.omega)} lines, {est.n_periods} periods")

    t = time.perf_counter()
    stage = fit_stage_model(est)
    timings["fit"] = time.perf_counter() - t
    say(f"P fitted: fit {stage.fit_percent:.1f} %")

    t = time.perf_counter()
    fs_track = paper.SAMPLE_RATE_HZ
    # the paper's strokes (0.4 m at 0.4 and 1 m/s): low accelerations keep the bias of the
    # unmodelled flexible mode on B small
    speeds = (1.0,) if quick else (paper.TRAJECTORY["vmax_low"], paper.TRAJECTORY["vmax_high"])
    yd, _, _ = smooth_back_and_forth(
        fs_track, speeds=speeds, travel=paper.TRAJECTORY["travel_m"], dwell=0.05
    )
    trk = simulate_closed_loop(
        twin, len(yd), fs_track, pd_controller(2500.0, 100.0), y_ref=yd, n_sub=2, rng=rng
    )
    lag = ct.tf([stage.lag_pole], [1.0, stage.lag_pole])
    rigid = fit_rigid_body(trk.u, trk.y_meas, fs_track, beta, input_dynamics=lag * stage.G3)
    rigid_raw = fit_rigid_body(trk.u, trk.y_meas, fs_track, beta)
    timings["timedomain"] = time.perf_counter() - t
    say(f"time-domain LS: M={rigid.M:.4f} B={rigid.B:.4f} Af={rigid.Af:.4f}")

    t = time.perf_counter()
    lo, hi = stage.band
    m = (est.omega >= lo) & (est.omega <= hi)
    nominal = stage.low(1j * est.omega[m])
    bound = error_bound(est.H[m], nominal, variance=est.variance[m])
    weight = fit_uncertainty_weight(est.omega[m], bound, max_order=weight_max_order)
    # model-based counterpart of the paper's 2 (G3 - 1): the fitted full model about G1 G2
    model_bound = np.maximum(error_bound(stage.response(est.omega[m]), nominal), 1e-6)
    weight_model = fit_uncertainty_weight(est.omega[m], model_bound, max_order=weight_max_order)
    timings["weight"] = time.perf_counter() - t
    timings["total"] = time.perf_counter() - t0
    say(f"weight fitted: order {weight.order}")

    vrms = float(np.std(rec.v1[n_tr * exc.n_samples :]) * beta)
    return TwinIdentification(
        frf=est.frd, measurement=est, P=stage.P, G1=stage.G1, G2=stage.G2, G3=stage.G3,
        stage=stage, M=rigid.M, B=rigid.B, Af=rigid.Af, Fdis=rigid.Fdis, rigid=rigid,
        rigid_raw=rigid_raw, weight=weight, weight_model=weight_model, excitation=exc,
        velocity_rms=vrms, kappa=friction_gain(vrms), timings=timings,
    )  # fmt: skip
