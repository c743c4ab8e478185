"""Margins that :func:`muarc.design.loop_margins` does not give: lower gain margin, delay margin.

For a stable closed loop with ``L = G K`` (negative feedback), from its frequency
response on a dense grid:

- the **gain margins** are the factors ``k = 1/|L(j w_pc)|`` at the phase
  crossovers ``w_pc`` (``L`` real and negative): the loop stays stable for gains in
  ``(lower, upper)`` with ``lower`` the largest ``k < 1`` (0 when none: the loop may be
  turned down to zero) and ``upper`` the smallest ``k > 1`` (inf when none); a
  conditionally stable loop has both (Skogestad & Postlethwaite, *Multivariable
  Feedback Control*, 2nd ed., sec. 2.4.3);
- the **delay margin** is ``min_i PM_i / w_ci`` over the gain crossovers ``w_ci``
  (``|L| = 1``), ``PM_i`` the phase margin there in rad (``[0, 2 pi)``): the extra
  input delay the loop tolerates (ibid., eq. 2.39).

For a sampled loop the response is ``L(e^{j w T})`` on ``0 < w < pi/T``; the
margins are those of the discrete loop.  :func:`w_plane_hz` converts a w-plane
frequency (the design variable of :func:`muarc.design.default_weights.w_plane`)
to the physical one.

Examples
--------
>>> import control as ct
>>> s = ct.tf("s")
>>> w = np.geomspace(0.01, 100.0, 20000)
>>> L = np.asarray(ct.frequency_response(2.0 / (s * (s + 1)), w).complex).ravel()
>>> m = extra_margins(w, L)
>>> round(m.crossover_hz * 2 * np.pi, 3), round(m.phase_margin_deg, 1), m.gain_margin_upper
(1.25, 38.7, inf)
>>> round(m.delay_margin_s, 2)   # 0.675 rad / 1.25 rad/s
0.54
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.design.checks import closed_loop_stable
from muarc.design.errors import WeightSpecError
from muarc.robust.freqresp import freqresp_arrays
from muarc.robust.genplant import ss_arrays
from muarc.robust.norms import hinfnorm

__all__ = [
    "ExtraMargins",
    "LoopMargins",
    "extra_margins",
    "loop_margins",
    "loop_summary",
    "w_plane_hz",
]


@dataclass(frozen=True)
class LoopMargins:
    """Margins of the loop ``L = G K`` (negative feedback).

    A margin measures how far a *stable* closed loop is from instability; for an
    unstable closed loop the crossings of ``L`` say nothing of the kind, so
    ``gain_margin`` and ``phase_margin_deg`` are NaN, ``disk_alpha`` is 0 and
    :attr:`applicable` is False.

    Attributes
    ----------
    stable : bool
        Closed loop internally stable.
    gain_margin : float
        Classic gain margin (factor; inf without phase crossover; NaN when unstable).
    phase_margin_deg : float
        Classic phase margin (deg; NaN when unstable).
    omega_gain_crossover, omega_phase_crossover : float
        rad/s (NaN when absent).
    stability_margin : float
        ``min |1 + L| = 1/||S||_inf``.
    disk_alpha : float
        Balanced disk margin.
    disk_gain_margin : (float, float)
        Disk-based gain margin interval.
    disk_phase_margin_deg : float
    disk_source : str
        ``"muarc.robust.diskmargin"`` or the fallback formula.
    closed_loop_max_real : float
        Largest real part of the closed-loop poles (rad/s; > 0 or 0: unstable).
    """

    stable: bool
    gain_margin: float
    phase_margin_deg: float
    omega_gain_crossover: float
    omega_phase_crossover: float
    stability_margin: float
    disk_alpha: float
    disk_gain_margin: tuple[float, float]
    disk_phase_margin_deg: float
    disk_source: str
    closed_loop_max_real: float = math.nan

    @property
    def applicable(self) -> bool:
        """The margins mean something: the closed loop is stable."""
        return self.stable

    def to_dict(self) -> dict:
        """JSON-compatible form (dB added; margins null, with a note, for an unstable loop)."""
        db = lambda x: 20 * math.log10(x) if x > 0 and math.isfinite(x) else x  # noqa: E731
        if not self.stable:
            return {
                "stable": False,
                "applicable": False,
                "closed_loop_max_real_rad_s": self.closed_loop_max_real,
                "note": "closed loop unstable: gain, phase and disk margins do not apply",
                **{
                    k: None
                    for k in (
                        "gain_margin",
                        "gain_margin_db",
                        "phase_margin_deg",
                        "stability_margin",
                        "disk_alpha",
                        "disk_gain_margin",
                        "disk_gain_margin_db",
                        "disk_phase_margin_deg",
                    )
                },
                "omega_gain_crossover_rad_s": self.omega_gain_crossover,
                "omega_phase_crossover_rad_s": self.omega_phase_crossover,
                "disk_source": self.disk_source,
            }
        return {
            "stable": self.stable,
            "applicable": True,
            "closed_loop_max_real_rad_s": self.closed_loop_max_real,
            "gain_margin": self.gain_margin,
            "gain_margin_db": db(self.gain_margin),
            "phase_margin_deg": self.phase_margin_deg,
            "omega_gain_crossover_rad_s": self.omega_gain_crossover,
            "omega_phase_crossover_rad_s": self.omega_phase_crossover,
            "stability_margin": self.stability_margin,
            "disk_alpha": self.disk_alpha,
            "disk_gain_margin": list(self.disk_gain_margin),
            "disk_gain_margin_db": [db(x) for x in self.disk_gain_margin],
            "disk_phase_margin_deg": self.disk_phase_margin_deg,
            "disk_source": self.disk_source,
        }


def _disk_margin(L: ct.StateSpace, stable: bool) -> tuple[float, str]:
    """The balanced disk margin of ``L`` and where it comes from (``disk_source``)."""
    from muarc.robust import diskmargin

    # the closed form below when diskmargin gives no finite margin (or fails on this loop)
    try:
        res = diskmargin(L)
        alpha = getattr(res, "alpha", getattr(res, "disk_margin", None))
        if alpha is not None and np.isfinite(float(alpha)):
            return float(alpha), "muarc.robust.diskmargin"
    except Exception:
        pass
    if not stable:
        return 0.0, "fallback: 1/||S - 1/2||_inf (loop unstable)"
    S = ct.feedback(ct.ss([], [], [], [[1.0]]), L, sign=-1)
    sm = ct.ss(S.A, S.B, S.C, S.D - 0.5)
    peak = float(hinfnorm(sm)[0])
    return (math.inf if peak == 0 else 1.0 / peak), "fallback: 1/||S - 1/2||_inf (skew 0)"


def _refined(f, w: np.ndarray, i: np.ndarray) -> np.ndarray:
    """Zeros of ``f`` bracketed by ``w[i]``, ``w[i + 1]`` (Brent's method)."""
    from scipy.optimize import brentq

    return np.array([brentq(f, w[k], w[k + 1]) for k in i], dtype=float)


def _classic_margins(
    omega: np.ndarray, resp, with_sm: bool = True
) -> tuple[float, float, float, float, float]:
    """``(gm, pm, sm, wpc, wgc)`` of the loop response ``resp(w)`` by the rules of
    :func:`control.stability_margins` on a frequency grid.

    Crossings are bracketed on ``omega`` and refined on the exact response (python-control
    refines them on a spline through the grid, evaluated point by point): the gain margin
    is at the phase crossover (``L`` real and negative) with ``|log gm|`` smallest, the
    phase margin at the gain crossover with ``|pm|`` smallest, and ``sm`` the smallest
    local minimum of ``|1 + L|`` (inf when absent; NaN without ``with_sm``).
    """
    from scipy.optimize import minimize_scalar

    def at(w: float) -> complex:
        return complex(resp(np.array([w]))[0])

    L = resp(omega)
    i = np.nonzero(np.diff(np.sign(np.angle(-L))))[0]
    w180 = _refined(lambda w: np.angle(-at(w)), omega, i[L[i].real <= 0])
    wc = _refined(
        lambda w: abs(at(w)) - 1.0, omega, np.nonzero(np.diff(np.sign(np.abs(L) - 1)))[0]
    )
    dist = np.abs(1.0 + L)

    def closest(k: int) -> float:  # the local minimum of |1 + L| around omega[k + 1]
        lo, hi = omega[k], omega[k + 2]
        opts = {"xatol": 1e-8 * hi}
        return minimize_scalar(lambda w: abs(1.0 + at(w)), bounds=(lo, hi), method="bounded",
                               options=opts).x  # fmt: skip

    minima = np.nonzero(np.diff(np.sign(np.diff(dist))) > 0)[0] if with_sm else []
    ws = np.array([closest(k) for k in minima])
    with np.errstate(divide="ignore"):
        GM = 1.0 / np.abs(resp(w180)) if w180.size else np.zeros(0)
    gm, wpc = math.inf, math.nan
    if GM.size and not np.isinf(GM).all():
        with np.errstate(divide="ignore"):
            k = int(np.argmin(np.abs(np.log(GM))))
        gm, wpc = float(GM[k]), float(w180[k])
    pm, wgc = math.inf, math.nan
    if wc.size:
        PM = np.remainder(np.angle(resp(wc), deg=True), 360.0) - 180.0
        k = int(np.argmin(np.abs(PM)))
        pm, wgc = float(PM[k]), float(wc[k])
    sm = float(np.min(np.abs(1.0 + resp(ws)))) if ws.size else math.inf
    return gm, pm, (sm if with_sm else math.nan), wpc, wgc


def loop_margins(G: ct.LTI, K_m: ct.LTI, omega: np.ndarray | None = None) -> LoopMargins:
    """Classic and disk margins of ``L = G K_m`` (see the module docstring).

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> m = loop_margins(1 / (s * (s + 1)), ct.tf([1.0], [1.0]))
    >>> round(m.phase_margin_deg, 1), m.gain_margin
    (51.8, inf)
    >>> u = loop_margins(1 / (s * (s - 1)), ct.tf([0.5], [1.0]))   # unstable closed loop
    >>> u.applicable, u.gain_margin, u.disk_alpha
    (False, nan, 0.0)
    """
    L = ct.ss(ct.series(ct.ss(K_m), ct.ss(G)))
    stable, max_re = closed_loop_stable(G, K_m)
    if omega is None:
        p = np.abs(np.linalg.eigvals(L.A)) if L.nstates else np.array([1.0])
        p = p[p > 0] if np.any(p > 0) else np.array([1.0])
        omega = np.geomspace(p.min() / 100, p.max() * 100, 6000)
    arrays = ss_arrays(L)
    # the stability margin of a stable loop is 1/||S||_inf (below), not a grid minimum
    gm, pm, sm, wpc, wgc = _classic_margins(
        np.sort(np.asarray(omega, float)),
        lambda w: freqresp_arrays(*arrays, w)[:, 0, 0],
        not stable,
    )
    if stable:
        S = ct.feedback(ct.ss([], [], [], [[1.0]]), L, sign=-1)
        sm = 1.0 / float(hinfnorm(ct.ss(S))[0])
    alpha, src = _disk_margin(L, stable)
    if not stable:  # an unstable loop has no margin (Seiler et al. 2020: alpha = 0)
        gm = pm = math.nan
        alpha = 0.0
    if alpha >= 2:
        dgm = (0.0, math.inf)
    else:
        dgm = ((2 - alpha) / (2 + alpha), (2 + alpha) / (2 - alpha))
    return LoopMargins(
        stable=stable,
        gain_margin=float(gm),
        phase_margin_deg=float(pm),
        omega_gain_crossover=float(wgc),
        omega_phase_crossover=float(wpc),
        stability_margin=float(sm),
        disk_alpha=float(alpha),
        disk_gain_margin=dgm,
        disk_phase_margin_deg=float(np.degrees(2 * math.atan(alpha / 2))),
        disk_source=src,
        closed_loop_max_real=float(max_re),
    )


@dataclass(frozen=True)
class ExtraMargins:
    """Crossover, both gain margins, phase and delay margins of a loop (see the module doc).

    Attributes
    ----------
    crossover_hz : float
        Lowest gain crossover (Hz; NaN when ``|L|`` never crosses 1).
    gain_margin_lower, gain_margin_upper : float
        Gain factors (-): 0 / inf when absent.
    phase_margin_deg : float
        Smallest phase margin over the gain crossovers (deg).
    delay_margin_s : float
        Smallest ``PM_i / w_ci`` (s; inf without a gain crossover).
    """

    crossover_hz: float
    gain_margin_lower: float
    gain_margin_upper: float
    phase_margin_deg: float
    delay_margin_s: float

    def to_dict(self) -> dict:
        """JSON-compatible form with the gain margins in dB too."""

        def db(x: float) -> float:
            return (
                20.0 * math.log10(x) if 0 < x < math.inf else (-math.inf if x == 0 else math.inf)
            )

        return {
            "crossover_hz": self.crossover_hz,
            "gain_margin_lower": self.gain_margin_lower,
            "gain_margin_lower_db": db(self.gain_margin_lower),
            "gain_margin_upper": self.gain_margin_upper,
            "gain_margin_upper_db": db(self.gain_margin_upper),
            "phase_margin_deg": self.phase_margin_deg,
            "delay_margin_s": self.delay_margin_s,
        }


def _crossings(x: np.ndarray) -> np.ndarray:
    """Indices i with a sign change of ``x`` between i and i + 1."""
    return np.nonzero(np.signbit(x[:-1]) != np.signbit(x[1:]))[0]


def _lerp(w: np.ndarray, f: np.ndarray, i: np.ndarray) -> np.ndarray:
    """Zero of ``f`` between ``w[i]`` and ``w[i + 1]`` by linear interpolation."""
    t = f[i] / (f[i] - f[i + 1])
    return w[i] + t * (w[i + 1] - w[i])


def extra_margins(omega: np.ndarray, L: np.ndarray) -> ExtraMargins:
    """Margins of a stable loop from its response ``L`` on the increasing grid ``omega`` (rad/s).

    Parameters
    ----------
    omega : array_like
        Increasing frequencies > 0 (rad/s), dense enough to resolve every crossing.
    L : array_like of complex
        Loop response at ``omega``.

    Returns
    -------
    ExtraMargins

    Raises
    ------
    WeightSpecError
        ``omega`` and ``L`` of different lengths, fewer than 2 points, or not finite.

    Examples
    --------
    >>> w = np.geomspace(0.1, 10.0, 2000)
    >>> round(extra_margins(w, 0.5 / (1j * w)).crossover_hz * 2 * np.pi, 4)  # |L| = 1 there
    0.5
    """
    w = np.asarray(omega, float)
    L = np.asarray(L, complex)
    if (
        w.ndim != 1
        or w.shape != L.shape
        or w.size < 2
        or not (np.all(np.isfinite(w)) and np.all(np.isfinite(L)))
    ):
        raise WeightSpecError(
            f"extra_margins needs equal 1-D finite arrays of >= 2 points, "
            f"found shapes {w.shape} and {L.shape}"
        )
    mag = np.abs(L)
    gi = _crossings(np.log(np.maximum(mag, 1e-300)))
    wc = _lerp(w, np.log(np.maximum(mag, 1e-300)), gi)
    # phase margin at each crossover: angle of L from -180 deg, in [0, 2 pi)
    ang = np.angle(L[gi] + (L[gi + 1] - L[gi]) * ((wc - w[gi]) / (w[gi + 1] - w[gi])))
    pm = np.mod(ang + math.pi, 2.0 * math.pi)
    # phase crossovers: Im L changes sign where Re L < 0
    pi_ = _crossings(L.imag)
    wp = _lerp(w, L.imag, pi_)
    t = (wp - w[pi_]) / (w[pi_ + 1] - w[pi_])
    Lp = L[pi_] + t * (L[pi_ + 1] - L[pi_])
    k = 1.0 / np.abs(Lp[Lp.real < 0])
    lower = float(np.max(k[k < 1.0])) if np.any(k < 1.0) else 0.0
    upper = float(np.min(k[k > 1.0])) if np.any(k > 1.0) else math.inf
    return ExtraMargins(
        crossover_hz=float(wc[0] / (2.0 * math.pi)) if wc.size else math.nan,
        gain_margin_lower=lower,
        gain_margin_upper=upper,
        phase_margin_deg=float(np.degrees(pm.min())) if pm.size else math.inf,
        delay_margin_s=float(np.min(pm / wc)) if wc.size else math.inf,
    )


def w_plane_frequency(omega: np.ndarray, fs_hz: float) -> np.ndarray:
    """w-plane frequency (rad/s) of the physical ``omega`` (rad/s): ``(2/T) tan(omega T/2)``.

    The inverse of :func:`w_plane_hz` (Tustin's frequency map at the rate ``fs_hz``).

    Examples
    --------
    >>> import numpy as np
    >>> round(float(w_plane_frequency(np.array([2 * np.pi * 250.0]), 1000.0)[0]), 6)  # tan(pi/4)
    2000.0
    """
    T = 1.0 / float(fs_hz)
    return (2.0 / T) * np.tan(np.asarray(omega, float) * T / 2.0)


def w_plane_hz(nu: float | np.ndarray, sample_period_s: float) -> float | np.ndarray:
    """Physical frequency (Hz) of the w-plane frequency ``nu`` (rad/s): ``(2/T) atan(nu T/2)``.

    Examples
    --------
    >>> round(float(w_plane_hz(2.0 / 1e-3, 1e-3)), 3)   # tan(pi/4) = 1: a quarter of fs
    250.0
    """
    T = float(sample_period_s)
    return (2.0 / T) * np.arctan(np.asarray(nu, float) * T / 2.0) / (2.0 * math.pi)


def loop_summary(
    G, K_m, Kd=None, Gd=None, n_grid: int = 4000, margins: LoopMargins | None = None
) -> dict:
    """What an engineer reads first about the loop ``u = K_m (yd - y)`` on ``G``.

    The disk margin, with its gain and phase ranges, is that of
    :func:`muarc.design.loop_margins` on ``(G, K_m)`` (exact for the sampled loop
    when ``G`` is the w-plane model of ``Gd``); crossover, both gain margins, the
    phase and the delay margin are those of the sampled loop ``Gd Kd`` when both
    are given (``Gd``: the discrete plant, ``Kd``: the discrete controller), else of
    the continuous loop.

    Parameters
    ----------
    G, K_m : control LTI
        Continuous design model (input ``u``, position m) and controller (error m to ``u``).
    Kd, Gd : control.StateSpace, optional
        Discrete controller and plant at the same sampling period.
    n_grid : int
        Grid points (log-spaced, up to the Nyquist frequency for the sampled loop).
    margins : LoopMargins, optional
        :func:`loop_margins` of ``(G, K_m)`` when the caller has it already.

    Returns
    -------
    dict
        ``stable, crossover_hz, gain_margin_lower(_db), gain_margin_upper(_db),
        phase_margin_deg, delay_margin_s, disk_margin, disk_gain_margin,
        disk_phase_margin_deg, loop``.

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> r = loop_summary(1 / (s * (s + 1)), ct.tf([1.0], [1.0]))
    >>> round(r["phase_margin_deg"], 1), r["gain_margin_upper"], r["loop"]
    (51.8, inf, 'continuous')
    """
    lm = loop_margins(G, K_m) if margins is None else margins
    out = {
        "stable": lm.stable,
        "disk_margin": lm.disk_alpha,
        "disk_gain_margin": list(lm.disk_gain_margin),
        "disk_phase_margin_deg": lm.disk_phase_margin_deg,
    }
    if Kd is not None and Gd is not None:
        T = float(Gd.dt)
        w = np.geomspace(1e-4 * math.pi / T, 0.9999 * math.pi / T, n_grid)
        L = (
            np.asarray(ct.frequency_response(Gd, w).complex).ravel()
            * np.asarray(ct.frequency_response(Kd, w).complex).ravel()
        )
        out["loop"] = f"sampled at {1.0 / T:.6g} Hz"
    else:
        wc = lm.omega_gain_crossover if math.isfinite(lm.omega_gain_crossover) else 1.0
        w = np.geomspace(wc * 1e-4, wc * 1e4, n_grid)
        L = (
            np.asarray(ct.frequency_response(G, w).complex).ravel()
            * np.asarray(ct.frequency_response(K_m, w).complex).ravel()
        )
        out["loop"] = "continuous"
    out.update(extra_margins(w, L).to_dict())
    if not lm.stable:  # margins of an unstable loop mean nothing (see LoopMargins)
        out.update(
            {
                k: math.nan
                for k in (
                    "gain_margin_lower",
                    "gain_margin_upper",
                    "phase_margin_deg",
                    "delay_margin_s",
                )
            }
        )
    return out
