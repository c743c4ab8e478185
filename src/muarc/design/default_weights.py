"""Default mixed-sensitivity weights derived from a stage model and the sample rate.

``muarc design`` without ``--weights`` builds its weights here, so that a stage of
any common kind (rigid body or suspended mass, collocated or non-collocated
modes, actuator lag, input delay) gets a controller without hand tuning.

Structure: ``mixsyn`` (:mod:`muarc.design.plants`), ``W1`` on ``S``, ``W2`` on
``K S``, ``W3`` on ``T`` read as output multiplicative uncertainty.  The numbers:

1. **Effective delay** ``tau = tau_d + n_c T + T/2``: the model's input delay,
   ``n_c`` samples of computation and half a sample for the zero-order hold
   (Astrom & Wittenmark, *Computer-Controlled Systems*, 3rd ed., sec. 7.2).  The
   design model is the nominal model in series with a Pade approximant of ``tau``.
2. **Target crossover** ``w_c``: the smallest of
   - the delay's phase budget ``phi / tau`` (``phi = 0.6 rad``: the lag the delay may
     take at crossover so that about 45 deg of phase margin remain with a
     lead-lag loop shape);
   - ``w_N / 8`` (``w_N`` the Nyquist frequency): the discretised controller keeps
     its continuous shape to well past crossover;
   - half the first flexible mode when that mode is non-collocated (it cannot be
     phase-stabilised; gain stabilisation needs the loop gain well below 1 there);
     a collocated mode does not limit it (Preumont, *Vibration Control of Active
     Structures*, 3rd ed., sec. 4.4: alternating poles and zeros keep the phase
     within 180 deg);
   - a third of the frequency where the uncertainty weight reaches 1 (``|T| < 1/|W3|``).
3. ``W1 = (s/M + w_b) / (s + w_b A)`` with ``w_b = w_c/2``, ``M = 1.6`` (|S| peak
   4 dB, disk margin ~0.6), ``A = 1e-3``: integral action below ``w_b A``
   (Skogestad & Postlethwaite, *Multivariable Feedback Control*, 2nd ed., eq. 2.105).
4. ``W2 = |G(j w_c)|/k_u ((s/w_r + 1)/(s/w_h + 1))^2`` with ``k_u = 3``, ``w_r = 3 w_c``,
   ``w_h = min(0.8 w_N, 30 w_c)``: the controller gain may reach ``k_u/|G|`` near
   crossover and must roll off at 40 dB/decade above ``w_r``.
5. ``W3 = (s/w_u + r_0)/(s/(r_inf w_u) + 1)`` with ``r_0 = 0.1`` (10 % model error at
   low frequency), ``r_inf = 10`` and ``w_u`` the highest measured line (at most
   ``w_N``), lowered until ``|W3|`` also bounds the relative error of the Pade
   approximant up to ``w_N`` (Skogestad & Postlethwaite, eq. 7.33).  A fitted
   uncertainty weight of the model replaces it when it is below 1 at ``w_c``.

The performance scale (rho search of :func:`muarc.design.design_controller`)
then says which fraction of the target the model allows: rho = 0.6 means the
achieved |S| bound is that of a 0.6 times lower bandwidth.

Examples
--------
>>> import control as ct
>>> s = ct.tf("s")
>>> m = StageDesignModel(nominal=ct.ss(1 / (2.0 * s**2 + 5.0 * s)), delay_s=50e-6)
>>> dw = default_weights(m, 5000.0)
>>> sorted(dw.weights), dw.limited_by
(['W1', 'W2', 'W3'], 'delay')
>>> round(dw.crossover_hz, 1), dw.pade_order
(272.8, 1)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import control as ct
import numpy as np

from muarc.controllers.realization import cascade_realization
from muarc.design.errors import WeightSpecError
from muarc.design.margins import w_plane_frequency
from muarc.design.weights import weight_system
from muarc.robust.delay import pade_order

__all__ = [
    "DefaultWeights",
    "StageDesignModel",
    "StageMode",
    "default_weights",
    "modes_from_poles",
    "sampled_design_plant",
    "stage_model_from_file",
    "w_plane",
]

TWO_PI = 2.0 * math.pi
PHASE_BUDGET_RAD = 0.6  # delay lag allowed at crossover
NYQUIST_FRACTION = 1.0 / 8.0  # crossover <= w_N / 8
NONCOLLOCATED_FRACTION = 0.5  # crossover <= first non-collocated mode / 2
UNCERTAINTY_FRACTION = 1.0 / 3.0  # crossover <= (|W3| = 1) / 3
S_PEAK = 1.6  # M of W1
LF_ERROR = 1e-3  # A of W1
KU = 3.0  # |K S| <= KU / |G(j w_c)| in the band
R0, RINF = 0.1, 10.0  # W3 at low / high frequency


@dataclass(frozen=True)
class StageMode:
    """A flexible mode of the stage: resonance (Hz), damping (-), kind."""

    f_hz: float
    zeta: float = math.nan
    collocated: bool = True


@dataclass(frozen=True)
class StageDesignModel:
    """What the default weights need from a model of the stage.

    Attributes
    ----------
    nominal : control.StateSpace
        Continuous model, input ``u`` to position (m), *without* the input delay.
    delay_s : float
        Input delay (s) of the stage (amplifier, encoder, bus), not counting the
        controller's computation.
    modes : tuple of StageMode
        Flexible modes by increasing frequency (empty: read from the poles and
        zeros of ``nominal``, :func:`modes_from_poles`).
    band_max_hz : float or None
        Highest measured frequency line (Hz); None: the Nyquist frequency.
    wunc : control LTI or None
        Fitted multiplicative uncertainty weight, if any.
    sample_rate_hz : float or None
        The stage's sampling rate if the model file states it.
    """

    nominal: ct.StateSpace
    delay_s: float = 0.0
    modes: tuple[StageMode, ...] = ()
    band_max_hz: float | None = None
    wunc: ct.LTI | None = None
    sample_rate_hz: float | None = None

    def __post_init__(self) -> None:
        d = self.delay_s
        if isinstance(d, bool) or not isinstance(d, int | float) or not (0 <= d < math.inf):
            raise WeightSpecError(f"delay_s must be a number of seconds >= 0, found {d!r}")
        b = self.band_max_hz
        if b is not None and not (isinstance(b, int | float) and 0 < b < math.inf):
            raise WeightSpecError(f"band_max_hz must be a number of Hz > 0 or None, found {b!r}")


def modes_from_poles(G: ct.LTI, max_zeta: float = 0.2) -> tuple[StageMode, ...]:
    """Flexible modes of ``G``: lightly damped pole pairs with a zero pair nearby.

    A pole pair without a zero pair within a factor 3 (a suspension, a spring to
    ground) is not a flexible mode.  A mode is collocated when its nearest zero
    pair lies below it in the left half plane (Preumont, sec. 4.4).

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> w = 2 * math.pi * 100.0
    >>> G = 1 / s**2 + 0.5 / (s**2 + 0.02 * w * s + w**2)       # collocated mode
    >>> [(round(float(m.f_hz), 1), m.collocated) for m in modes_from_poles(G)]
    [(100.0, True)]
    >>> [m.collocated for m in modes_from_poles(1 / s**2 - 0.5 / (s**2 + 0.02 * w * s + w**2))]
    [False]
    """
    g = ct.ss(G)
    poles = np.linalg.eigvals(np.asarray(g.A, float)) if g.nstates else np.zeros(0)
    zeros = np.asarray(ct.zeros(g), complex) if g.nstates else np.zeros(0, complex)
    zeros = zeros[np.isfinite(zeros)]
    out = []
    for p in poles[poles.imag > 0]:
        wn = abs(p)
        if -p.real / wn > max_zeta or zeros.size == 0:
            continue
        zn = np.abs(zeros)
        near = np.nonzero((zn > wn / 3) & (zn < wn * 3))[0]
        if near.size == 0:
            continue
        z = zeros[near[np.argmin(np.abs(np.log(zn[near] / wn)))]]
        collocated = bool(abs(z) < wn and z.real <= 0 and abs(z.imag) > 0)
        out.append(StageMode(float(wn / TWO_PI), float(-p.real / wn), collocated))
    return tuple(sorted(out, key=lambda m: m.f_hz))


def _stage_summary(data: object) -> Mapping:
    """The identification's stage summary in a model file's ``data`` (empty if none)."""
    if not isinstance(data, Mapping):
        return {}
    ident = data.get("identification", {})
    ident = ident if isinstance(ident, Mapping) else {}
    for cand in (ident.get("stage"), ident.get("modal"), ident):
        if isinstance(cand, Mapping) and ("modes" in cand or "delay_s" in cand):
            return cand
    return {}


def _number(v: object) -> float | None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return None
    return float(v)


def stage_model_from_file(model) -> StageDesignModel:
    """The :class:`StageDesignModel` of a plant model file (``muarc identify --out``).

    Reads the system ``nominal_no_delay`` (else ``nominal``), the optional
    ``wunc``, and from ``data["identification"]`` (its ``stage`` or ``modal``
    summary) the ``delay_s``, the ``modes`` (``f_hz`` or ``omega_r_rad_s``,
    ``zeta_r``, ``collocated``, else ``omega_ar_rad_s`` below the resonance), the
    highest line ``f_max_hz`` (else the top of ``band_rad_s``) and the
    ``sample_rate_hz``; what is missing is derived from the model
    (:func:`modes_from_poles`) or left to the caller.  A file with only ``nominal``
    whose ``data["plant"]["pade_order"]`` is positive already holds its delay in
    that system: the delay is then not added a second time.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.io import ModelFile
    >>> s = ct.tf("s")
    >>> mf = ModelFile("plant", "demo", {"nominal": ct.ss(1 / (2.0 * s**2))},
    ...                data={"identification": {"stage": {"delay_s": 8e-5, "modes": []}}})
    >>> stage_model_from_file(mf).delay_s
    8e-05
    """
    systems = getattr(model, "systems", {})
    data = getattr(model, "data", {})
    st = _stage_summary(data)
    plant = data.get("plant", {}) if isinstance(data, Mapping) else {}
    plant = plant if isinstance(plant, Mapping) else {}
    if "nominal_no_delay" in systems:
        G, delay_inside = ct.ss(systems["nominal_no_delay"]), False
    else:  # identify's nominal carries the delay's Pade when pade_order > 0
        G = ct.ss(model.system("nominal"))
        delay_inside = (_number(plant.get("pade_order")) or 0) > 0
    modes = []
    for md in st.get("modes", ()) or ():
        if not isinstance(md, Mapping):
            continue
        f = _number(md.get("f_hz"))
        if f is None and _number(md.get("omega_r_rad_s")) is not None:
            f = float(md["omega_r_rad_s"]) / TWO_PI
        if f is not None and f > 0:
            zeta = _number(md.get("zeta_r"))
            w_ar = _number(md.get("omega_ar_rad_s"))
            # without the flag: collocated when the anti-resonance lies below the resonance
            col = md.get("collocated", True if w_ar is None else w_ar < TWO_PI * f)
            modes.append(StageMode(f, math.nan if zeta is None else zeta, bool(col)))
    ident = data.get("identification", {}) if isinstance(data, Mapping) else {}
    ident = ident if isinstance(ident, Mapping) else {}
    band = _number(st.get("f_max_hz", ident.get("f_max_hz")))
    lines = ident.get("band_rad_s")
    if band is None and isinstance(lines, list | tuple) and lines:
        hi = _number(lines[-1])
        band = None if hi is None else hi / TWO_PI
    fs = _number(st.get("sample_rate_hz", ident.get("sample_rate_hz")))
    delay = 0.0 if delay_inside else (_number(st.get("delay_s")) or 0.0)
    return StageDesignModel(
        nominal=G,
        delay_s=max(delay, 0.0),
        modes=tuple(sorted(modes, key=lambda m: m.f_hz)) if modes else modes_from_poles(G),
        band_max_hz=band if band and band > 0 else None,
        wunc=systems.get("wunc"),
        sample_rate_hz=fs if fs and fs > 0 else None,
    )


@dataclass(frozen=True)
class DefaultWeights:
    """Result of :func:`default_weights`.

    Attributes
    ----------
    weights : dict of str -> control.TransferFunction
        ``W1, W2, W3`` (s in rad/s).
    specs : dict
        The same as ``{num, den}`` tables (for the controller file and a TOML).
    G_design : control.StateSpace
        The w-plane model (:func:`w_plane`) of ``G_sampled``: the weights and the
        synthesis are in its frequency variable.
    G_sampled : control.StateSpace
        The nominal model with its delay (Pade) sampled by a zero-order hold, times
        the computation delay (discrete).
    design : dict
        ``[design]`` settings (see :class:`muarc.design.DesignOptions`).
    crossover_hz, bandwidth_hz : float
        Target crossover and |S| bandwidth ``w_b``.
    limits_hz : dict of str -> float
        Each crossover limit: ``delay``, ``nyquist``, ``first_mode`` (if
        non-collocated), ``uncertainty``.
    limited_by : str
        The smallest limit's name.
    effective_delay_s : float
    pade_order : int
    uncertainty_hz : float
        Frequency where the simple ``W3`` reaches 1 (Hz; NaN with a fitted weight).
    notes : tuple of str
    """

    weights: Mapping[str, ct.LTI]
    specs: Mapping[str, object]
    G_design: ct.StateSpace
    G_sampled: ct.StateSpace
    design: Mapping[str, object]
    crossover_hz: float
    bandwidth_hz: float
    limits_hz: Mapping[str, float]
    limited_by: str
    effective_delay_s: float
    pade_order: int
    uncertainty_hz: float
    notes: tuple[str, ...] = field(default_factory=tuple)

    def lines(self) -> list[str]:
        """Readable lines: the target, each limit with its reason, the weights' corners."""
        why = {
            "delay": f"phase budget {PHASE_BUDGET_RAD:g} rad / effective delay "
            f"{self.effective_delay_s * 1e6:.4g} us",
            "nyquist": "Nyquist frequency / 8",
            "first_mode": "half the first (non-collocated) mode",
            "uncertainty": "a third of where the uncertainty weight W3 reaches 1",
        }
        out = [
            f"target crossover {self.crossover_hz:.4g} Hz, |S| bandwidth "
            f"{self.bandwidth_hz:.4g} Hz (limited by {self.limited_by})"
        ]
        out += [f"  limit {k}: {v:.4g} Hz ({why[k]})" for k, v in self.limits_hz.items()]
        wb, wc = self.bandwidth_hz, self.crossover_hz
        out.append(
            f"  W1 (on S): corner {wb:.4g} Hz, |S| peak <= {S_PEAK:g} "
            f"({20 * math.log10(S_PEAK):.1f} dB), integral action below "
            f"{wb * LF_ERROR:.3g} Hz"
        )
        out.append(
            f"  W2 (on KS): |K S| <= {KU:g}/|G| at crossover, 40 dB/dec roll-off above "
            f"{3 * wc:.4g} Hz"
        )
        if math.isfinite(self.uncertainty_hz):
            out.append(
                f"  W3 (on T): model error {R0:.0%} at low frequency, 100 % at "
                f"{self.uncertainty_hz:.4g} Hz, {R0 * RINF * 10:.0f}x beyond"
            )
        delay = (
            f"Pade({self.pade_order}) of the input delay" if self.pade_order else "no input delay"
        )
        out.append(
            f"  design model: nominal, {delay}, zero-order hold, 1 sample of computation "
            f"(effective delay {self.effective_delay_s * 1e6:.4g} us), in the w-plane"
        )
        return out + [f"  note: {n}" for n in self.notes]


def _pade(delay: float, omega_max: float) -> tuple[ct.StateSpace, int]:
    if delay <= 0:
        return ct.ss([], [], [], [[1.0]]), 0
    n = pade_order(delay, omega_max, tol_deg=5.0)
    num, den = ct.pade(delay, n)
    return ct.ss(cascade_realization(ct.tf(num, den))), n


def w_plane(Gd: ct.StateSpace) -> ct.StateSpace:
    """The continuous system whose Tustin discretisation is ``Gd`` (the w-plane model).

    With ``s = (2/T)(z - 1)/(z + 1)`` a controller designed in continuous time on
    this model and discretised by Tustin (no prewarping) gives exactly the loop of
    the continuous design on the sampled plant ``Gd`` (Franklin, Powell & Workman,
    *Digital Control of Dynamic Systems*, 3rd ed., sec. 6.3.2, the w-plane design).
    From ``G(z) = C (zI - Phi)^-1 Gamma + D``: ``A = (2/T)(I + Phi)^-1 (Phi - I)``,
    ``B = (I + Phi)^-1 Gamma``, ``C_w = (4/T) C (I + Phi)^-1``,
    ``D_w = D - C (I + Phi)^-1 Gamma``.

    Examples
    --------
    >>> import control as ct
    >>> Gd = ct.c2d(ct.ss(ct.tf([1.0], [1.0, 1.0])), 0.01, method="tustin")
    >>> Gw = w_plane(Gd)
    >>> round(float(Gw.dcgain()), 9), np.round(np.linalg.eigvals(Gw.A).real, 9).tolist()
    (1.0, [-1.0])
    """
    T = float(Gd.dt)
    Phi, Gam = np.asarray(Gd.A, float), np.asarray(Gd.B, float)
    C, D = np.asarray(Gd.C, float), np.asarray(Gd.D, float)
    n = Phi.shape[0]
    if n == 0:
        return ct.ss([], [], [], D)
    M = np.linalg.solve(np.eye(n) + Phi, np.eye(n))  # (I + Phi)^-1; Phi has no eigenvalue -1
    A = (2.0 / T) * M @ (Phi - np.eye(n))
    return ct.ss(A, M @ Gam, (4.0 / T) * C @ M, D - C @ M @ Gam)


def sampled_design_plant(
    G: ct.LTI, delay_s: float, sample_rate_hz: float, computation_delay_samples: int = 1
) -> tuple[ct.StateSpace, int]:
    """``G`` with its input delay (Pade) sampled by a zero-order hold, times ``z^-n_c``.

    Returns the discrete model (s, at ``1/sample_rate_hz``) and the Pade order (its
    phase within 5 deg of the delay up to the Nyquist frequency).

    Examples
    --------
    >>> import control as ct
    >>> Gd, n = sampled_design_plant(ct.ss(ct.tf([1.0], [1.0, 0.0, 0.0])), 0.0, 1000.0)
    >>> Gd.dt, Gd.nstates, n
    (0.001, 3, 0)
    """
    T = 1.0 / sample_rate_hz
    pade, n_pade = _pade(delay_s, math.pi * sample_rate_hz)
    Gd = ct.c2d(ct.series(pade, ct.ss(G)), T, method="zoh")
    for _ in range(int(computation_delay_samples)):
        Gd = ct.series(Gd, ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], T))
    return ct.ss(Gd), n_pade


def _zpk(zeros: list[float], poles: list[float], gain: float) -> tuple[ct.LTI, dict]:
    """A weight and its ``{zeros, poles, gain}`` specification (one built from the other)."""
    spec = {
        "zeros": [float(v) for v in zeros],
        "poles": [float(v) for v in poles],
        "gain": float(gain),
    }
    return weight_system(spec, "default"), spec


def _spec(w: ct.LTI) -> dict:
    tf = ct.tf(w)
    return {
        "num": [float(v) for v in np.atleast_1d(tf.num[0][0])],
        "den": [float(v) for v in np.atleast_1d(tf.den[0][0])],
    }


def _mag(sys: ct.LTI, omega: np.ndarray) -> np.ndarray:
    return np.abs(np.asarray(ct.frequency_response(sys, omega).complex).reshape(-1))


def _uncertainty_weight(w_u: float, delay: float, n_pade: int, w_nyq: float, warp):
    """The simple W3 (in the w-plane) with corner ``w_u`` (physical, rad/s) lowered until it
    bounds the relative error of the Pade approximant of ``delay`` up to ``w_N``."""
    w = np.geomspace(w_nyq * 1e-3, 0.999 * w_nyq, 400)
    nu = np.array([warp(x) for x in w])
    err = np.zeros_like(w)
    if n_pade:
        num, den = ct.pade(delay, n_pade)
        err = np.abs(
            np.polyval(num, 1j * w) / np.polyval(den, 1j * w) * np.exp(1j * w * delay) - 1.0
        )
    for _ in range(40):
        nu_u = warp(w_u)
        # (s/nu_u + r0) / (s/(r_inf nu_u) + 1) = r_inf (s + r0 nu_u) / (s + r_inf nu_u)
        W3, spec = _zpk([-R0 * nu_u], [-RINF * nu_u], RINF)
        if np.all(_mag(W3, nu) >= err):
            break
        w_u /= 1.25
    return W3, spec, w_u


def default_weights(
    stage: StageDesignModel, sample_rate_hz: float, *, computation_delay_samples: int = 1
) -> DefaultWeights:
    """Mixed-sensitivity weights and design settings for ``stage`` sampled at ``sample_rate_hz``.

    Parameters
    ----------
    stage : StageDesignModel
    sample_rate_hz : float
        Sampling rate of the controller (Hz).
    computation_delay_samples : int
        Samples between the measurement and the output of the control (1: the
        output of step k is applied at step k + 1).

    Returns
    -------
    DefaultWeights

    Raises
    ------
    WeightSpecError
        A sample rate that is not a number > 0, a computation delay that is not an
        integer in [0, 100], or a nominal model that is not SISO.

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> m = StageDesignModel(nominal=ct.ss(1 / (25.0 * s**2 + 40.0 * s)), delay_s=250e-6,
    ...                      modes=(StageMode(42.0, 0.015, collocated=False),))
    >>> dw = default_weights(m, 2000.0)
    >>> dw.limited_by, round(dw.crossover_hz, 1), round(dw.limits_hz["delay"], 1)
    ('first_mode', 21.0, 95.5)
    """
    fs = sample_rate_hz
    G = _checked_nominal(stage, fs, computation_delay_samples)
    T = 1.0 / fs
    w_nyq = math.pi * fs

    def warp(w: float) -> float:  # physical frequency -> w-plane frequency (rad/s)
        return float(w_plane_frequency(min(w, 0.999 * w_nyq), fs))

    tau = stage.delay_s + computation_delay_samples * T + 0.5 * T
    Gd, n_pade = sampled_design_plant(G, stage.delay_s, fs, computation_delay_samples)
    G_design = w_plane(Gd)
    notes = []
    band = stage.band_max_hz * TWO_PI if stage.band_max_hz else w_nyq
    w_u = min(band, 0.5 * w_nyq)
    W3, spec3, w_u = _uncertainty_weight(w_u, stage.delay_s, n_pade, w_nyq, warp)
    limits = _crossover_limits(stage, tau, w_nyq, w_u, notes)
    limited_by = min(limits, key=limits.get)
    wc = limits[limited_by]
    nu_c = warp(wc)
    w_unc_hz = w_u / TWO_PI
    if stage.wunc is not None:
        if _mag(stage.wunc, np.array([wc]))[0] < 1.0:
            W3, spec3, w_unc_hz = stage.wunc, _spec(stage.wunc), math.nan
            notes.append("W3 is the model's fitted uncertainty weight")
        else:
            notes.append(
                "the model's fitted uncertainty weight is >= 1 at the target crossover; "
                "the simple W3 is used instead"
            )
    nu_b = 0.5 * nu_c
    # (s/M + nu_b) / (s + nu_b A) = (1/M) (s + M nu_b) / (s + A nu_b)
    W1, spec1 = _zpk([-S_PEAK * nu_b], [-LF_ERROR * nu_b], 1.0 / S_PEAK)
    g_c = float(_mag(G_design, np.array([nu_c]))[0])
    w_r = 3.0 * nu_c
    w_h = max(min(warp(0.8 * w_nyq), 30.0 * nu_c), 1.01 * w_r)
    # (g_c/k_u) ((s/w_r + 1)/(s/w_h + 1))^2 = (g_c/k_u)(w_h/w_r)^2 (s + w_r)^2/(s + w_h)^2
    W2, spec2 = _zpk([-w_r, -w_r], [-w_h, -w_h], g_c / KU * (w_h / w_r) ** 2)
    weights = {"W1": W1, "W2": W2, "W3": W3}
    specs = {"W1": spec1, "W2": spec2, "W3": spec3}
    order = sum(int(ct.ss(v).nstates) for v in (G_design, W1, W2)) + int(
        ct.minreal(ct.ss(W3), verbose=False).nstates
    )
    design = _design_settings(order, nu_b, float(warp(0.95 * w_nyq)), fs)
    return DefaultWeights(
        weights=weights,
        specs=specs,
        G_design=G_design,
        G_sampled=Gd,
        design=design,
        crossover_hz=wc / TWO_PI,
        bandwidth_hz=0.5 * wc / TWO_PI,
        limits_hz={k: v / TWO_PI for k, v in limits.items()},
        limited_by=limited_by,
        effective_delay_s=tau,
        pade_order=n_pade,
        uncertainty_hz=w_unc_hz,
        notes=tuple(notes),
    )


def _checked_nominal(stage: StageDesignModel, fs, n_c) -> ct.StateSpace:
    """The SISO nominal model, the sample rate (Hz) and computation delay checked first."""
    if isinstance(fs, bool) or not isinstance(fs, int | float) or not (0 < fs < math.inf):
        raise WeightSpecError(f"sample_rate_hz must be a number of Hz > 0, found {fs!r}")
    if isinstance(n_c, bool) or not isinstance(n_c, int | np.integer) or not 0 <= n_c <= 100:
        raise WeightSpecError(
            f"computation_delay_samples must be an integer in [0, 100], found {n_c!r}"
        )
    G = ct.ss(stage.nominal)
    if (G.ninputs, G.noutputs) != (1, 1):
        raise WeightSpecError(f"the nominal model must be SISO, found {G.noutputs}x{G.ninputs}")
    return G


def _crossover_limits(
    stage: StageDesignModel, tau: float, w_nyq: float, w_u: float, notes: list[str]
) -> dict[str, float]:
    """Upper limits (rad/s) of the crossover: delay, Nyquist, first mode, uncertainty."""
    limits = {"delay": PHASE_BUDGET_RAD / tau, "nyquist": NYQUIST_FRACTION * w_nyq}
    first = stage.modes[0] if stage.modes else None
    if first is not None and not first.collocated:
        limits["first_mode"] = NONCOLLOCATED_FRACTION * TWO_PI * first.f_hz
    elif first is not None:
        notes.append(
            f"first mode {first.f_hz:.4g} Hz is collocated: it does not limit the "
            "crossover (the design model holds it)"
        )
    limits["uncertainty"] = UNCERTAINTY_FRACTION * w_u
    return limits


def _design_settings(order: int, nu_b: float, nu_top: float, fs: float) -> dict:
    """The ``[design]`` table: order bound, rho search, w-plane grid up to ``3 nu_top``."""
    return {
        "rs_target": 1.0,
        "max_order": order,
        "units": "um",
        "rho_bounds": [0.05, 4.0],
        "rho_iterations": 6,
        "n_omega": 200,
        "omega_min": nu_b * 1e-3,
        "omega_max": 3.0 * nu_top,
        "sample_rate_hz": float(fs),
        "method": "tustin",
    }
