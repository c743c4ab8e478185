"""Robust performance margin for a gain level (MATLAB ``robgain``).

For an uncertain system S(Δ) and a level γ the margin is

    α* = sup { α : ‖S(Δ)‖∞ < γ for every Δ of normalised size ≤ α },

the largest uncertainty level at which the peak gain stays below γ.

The main-loop theorem (Zhou, Doyle & Glover 1996, Thm 11.7; Skogestad &
Postlethwaite 2005, §8.10) turns the gain test into a stability test: close
S with a full complex performance block u = Δ_p y / γ (Δ_p of size
n_in × n_out, ‖Δ_p‖∞ ≤ 1).  The loop is stable for every such Δ_p iff
‖S(Δ)‖∞ < γ (small gain), so "gain < γ for all Δ of size ≤ α" is robust
stability of the augmented loop with the original uncertainty at level α
(:func:`muarc.robust.uncertain.models.levels.at_level`) and the performance block fixed at
1/γ.  That is a *skewed* μ problem: only the original blocks are scaled.  Its
uniform robust stability margin m(α) (all blocks, Δ_p included, scaled by m),
from :func:`muarc.uncertain.robstab`, gives two certificates at each α:

- m_lower(α) ≥ 1: for every Δ of size ≤ m_lower·α the loop is stable for all
  ‖Δ_p‖ ≤ m_lower/γ, i.e. ‖S(Δ)‖∞ ≤ γ/m_lower ≤ γ: **α* ≥ m_lower·α**;
- m_upper(α) ≤ 1: robstab's verified destabiliser has an uncertainty part of
  size ≤ m_upper·α and a Δ_p of size ≤ m_upper/γ, so that S(Δ) has
  ‖S(Δ)‖∞ ≥ γ/m_upper ≥ γ: **α* ≤ m_upper·α** — re-checked here by
  substituting the perturbation into S (``usubs``) and computing its H∞ norm.

m(α) decreases with α and m(α*) = 1; the root is found by a safeguarded secant
on log m against log α (a handful of robstab calls, no bisection over wcgain).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from muarc.robust.norms import hinfnorm
from muarc.robust.uncertain.analysis.robstab import robstab
from muarc.robust.uncertain.models.atoms import ultidyn
from muarc.robust.uncertain.models.levels import at_level, check_level
from muarc.robust.uncertain.models.sampling import usubs
from muarc.robust.uncertain.models.system import as_uss
from muarc.robust.uncertain.models.uss import USS, feedback

__all__ = ["RobgainResult", "SkewedMargin", "performance_loop", "robgain", "skewed_margin"]

#: relative shortfall of the substituted gain below the level that still counts as
#: reaching it: the destabiliser is bisected to about 1e-9 relative and the H∞
#: norm is computed to 1e-7 relative
_VERIFY_RTOL = 1e-6

#: largest robstab upper bound m_up whose destabiliser is checked: it gives a gain
#: ≥ γ/m_up ≥ γ·(1 − _VERIFY_RTOL), which counts as reaching the level; at the exact
#: margin m_up lands a rounding above 1 (the destabiliser is bracketed from above)
_M_UPPER_MAX = 1.0 / (1.0 - _VERIFY_RTOL)


@dataclass(frozen=True)
class RobgainResult:
    """Robust performance margin bounds for a gain level (normalised units).

    Attributes
    ----------
    lower, upper : float
        lower ≤ margin ≤ upper: the gain stays below ``level`` for all uncertainty
        of normalised size < lower, and a perturbation of size ``upper`` drives it to
        ``level``.  ``inf`` when no bound was found; 0 when the nominal gain already
        reaches ``level`` (or the nominal system is unstable, see ``nominal_gain``), and
        also when no level was certified (every robstab lower bound in ``history`` < 1:
        the search stayed inside robstab's gap between its bounds).
    critical_frequency : float
        rad/s: where the gain of the worst perturbation reaches ``level`` (the pole
        crossing of the augmented loop); nan if none was found.
    destabilizing : dict
        atom name → value (atom units; ultidyn: a control.StateSpace) of the
        perturbation of size ``upper``, accepted by :func:`muarc.uncertain.usubs`;
        empty if none was verified.
    destabilizing_gain : float
        ‖S‖∞ of ``sys`` at ``destabilizing`` (≥ level up to rounding; nan if none).
    level : float
        The gain level γ.
    nominal_gain : float
        ‖S‖∞ at the nominal values.
    history : tuple of (alpha, m_lower, m_upper)
        The robstab evaluations of the augmented loop.
    seconds : float
    """

    lower: float
    upper: float
    critical_frequency: float
    destabilizing: dict[str, Any]
    destabilizing_gain: float
    level: float
    nominal_gain: float
    history: tuple[tuple[float, float, float], ...] = field(default=(), repr=False)
    seconds: float = 0.0


def performance_loop(sys: USS, level: float, alpha: float, name: str) -> USS:
    """``sys`` at uncertainty level ``alpha`` closed with u = Δ_p y / level (Δ_p ``name``).

    The loop is stable for every ‖Δ_p‖∞ ≤ 1 iff ‖sys(Δ)‖∞ < level (small gain),
    so its robust stability is robust performance of ``sys`` at that level.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.uncertain import robstab, ureal, uss
    >>> from muarc.robust.uncertain.analysis.robgain import performance_loop
    >>> k = ureal("k", 1.0, percentage=20)
    >>> G = uss(ct.tf([1.0], [1.0, 1.0])) * k          # peak gain k
    >>> loop = performance_loop(G, 1.1, 1.0, "perf")
    >>> sorted(loop.atoms)
    ['k', 'perf']
    """
    perf = ultidyn(name, (sys.ninputs, sys.noutputs))
    return feedback(at_level(sys, alpha), perf * (1.0 / level), sign=1)


def _perf_name(sys: USS) -> str:
    name = "robgain_performance"
    while name in sys.atoms:
        name += "_"
    return name


def _peak(sample: Any) -> float:
    if isinstance(sample, USS):  # atoms the destabiliser leaves out stay nominal
        sample = sample.nominal
    try:
        return float(hinfnorm(sample)[0])
    except (ValueError, TypeError, np.linalg.LinAlgError):
        return float("nan")


def _next_alpha(points: list[tuple[float, float]], lo: float, hi: float) -> float:
    """Secant step for log m(α) = 0, kept inside the bracket (lo, hi) of the bounds."""
    (a0, m0), (a1, m1) = points[-2], points[-1]
    la0, la1, lm0, lm1 = np.log(a0), np.log(a1), np.log(m0), np.log(m1)
    if lm1 != lm0 and la1 != la0:
        guess = float(np.exp(la1 - lm1 * (la1 - la0) / (lm1 - lm0)))
    else:
        guess = a1 * m1
    if lo > 0.0 and np.isfinite(hi) and not lo < guess < hi:
        guess = float(np.sqrt(lo * hi))
    return guess


def _nudge(guess: float, lo: float, hi: float, rtol: float) -> float:
    """Factor moving the next α to the side whose certificate is missing or farther.

    Just below the root m > 1 (a lower bound), just above m < 1 (a verified upper).
    """
    if lo == 0.0:
        return 1.0 - rtol / 4
    if not np.isfinite(hi):
        return 1.0 + rtol / 4
    return 1.0 - rtol / 4 if guess - lo > hi - guess else 1.0 + rtol / 4


@dataclass(frozen=True)
class SkewedMargin:
    """Bounds of α* with m(α*) = 1 (see :func:`skewed_margin`)."""

    lower: float
    upper: float
    best: tuple[dict[str, Any], float, float]
    history: tuple[tuple[float, float, float], ...]


def skewed_margin(
    loop: Callable[[float], USS],
    verify: Callable[[Any, float], tuple[bool, dict[str, Any], float]],
    alpha0: float,
    *,
    omega: Any = None,
    rng: np.random.Generator | None = None,
    rtol: float = 1e-3,
    max_iter: int = 10,
    first_power: float = 1.0,
    robstab_options: dict[str, Any] | None = None,
) -> SkewedMargin:
    """The α where the robust stability margin m(α) of ``loop(α)`` crosses 1.

    ``loop(α)`` scales some blocks by α and keeps the others fixed; m(α) (from
    :func:`muarc.uncertain.robstab`, every block scaled together) decreases with
    α.  robstab's lower bound m_lo ≥ 1 certifies α* ≥ m_lo·α; its destabiliser with
    m_up ≤ 1 (up to the tolerance of the gain check) gives α* ≤ m_up·α once
    ``verify(result, α)`` confirms it by
    substitution (it returns ``(ok, values, measured)``).  Safeguarded secant on
    log m against log α, started from ``alpha0`` with a first step α·m^first_power.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.uncertain import ureal, uss
    >>> from muarc.robust.uncertain.analysis.robgain import performance_loop, skewed_margin
    >>> G = uss(ct.tf([1.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    >>> from muarc.robust import hinfnorm
    >>> from muarc.uncertain import usubs
    >>> def verify(res, alpha):  # the gain at the destabiliser's k reaches 1.1
    ...     vals = {"k": res.destabilizing["k"]}
    ...     gain = hinfnorm(usubs(G, vals))[0]
    ...     return gain >= 1.1 * (1 - 1e-6), vals, gain
    >>> sk = skewed_margin(lambda a: performance_loop(G, 1.1, a, "p"), verify, 1.0)
    >>> round(sk.lower, 3), round(sk.upper, 3)
    (0.5, 0.5)
    """
    lower, upper = 0.0, np.inf
    best: tuple[dict[str, Any], float, float] = ({}, np.nan, np.nan)
    points: list[tuple[float, float]] = []
    history: list[tuple[float, float, float]] = []
    alpha = float(alpha0)
    for _ in range(max_iter):
        res = robstab(loop(alpha), omega, rng=rng, **(robstab_options or {}))
        history.append((alpha, res.lower, res.upper))
        if res.lower >= 1.0:
            lower = max(lower, alpha * res.lower)
        if np.isfinite(res.upper) and res.upper <= _M_UPPER_MAX and alpha * res.upper < upper:
            ok, vals, measured = verify(res, alpha)
            if ok:
                upper = alpha * res.upper
                best = (vals, measured, res.critical_frequency)
        if upper <= lower * (1.0 + rtol):
            break
        m = float(np.sqrt(res.lower * res.upper)) if np.isfinite(res.upper) else res.lower
        if not (np.isfinite(m) and m > 0.0):
            break
        points.append((alpha, m))
        if len(points) == 1:
            guess = alpha * m**first_power
        else:
            guess = _next_alpha(points, lower, upper)
        alpha = guess * _nudge(guess, lower, upper, rtol)
    return SkewedMargin(lower, upper, best, tuple(history))


def robgain(
    sys: Any,
    level: float,
    omega: Any = None,
    *,
    rng: np.random.Generator | None = None,
    rtol: float = 1e-3,
    max_iter: int = 10,
    **robstab_options: Any,
) -> RobgainResult:
    """Robust performance margin: the largest uncertainty level with peak gain below ``level``.

    Parameters
    ----------
    sys : USS (or control.StateSpace, then without uncertainty)
    level : float
        Gain level γ > 0 (absolute, the units of ``sys``).
    omega : array of float, optional
        Frequencies (rad/s) of the analysis, as in :func:`muarc.uncertain.robstab`.
    rng : numpy.random.Generator, optional
        Passed to robstab (default seed 0).
    rtol : float
        Stop when upper ≤ lower·(1 + rtol).
    max_iter : int
        Maximum robstab evaluations of the augmented loop.
    **robstab_options
        ``n_grid``, ``prune_rtol``, ``refine_levels`` of robstab.

    Returns
    -------
    RobgainResult

    Examples
    --------
    k/(s + 1) with k ∈ [0.8, 1.2] (normalised δ: k = 1 + 0.2δ) has peak gain k at
    ω = 0, so the gain reaches 1.1 at δ = 0.5:

    >>> import control as ct
    >>> from muarc.uncertain import robgain, ureal, uss
    >>> k = ureal("k", 1.0, percentage=20)
    >>> G = uss(ct.tf([1.0], [1.0, 1.0])) * k
    >>> r = robgain(G, 1.1)
    >>> round(r.lower, 3), round(r.upper, 3), round(r.destabilizing["k"], 3)
    (0.5, 0.5, 1.1)
    """
    t0 = time.perf_counter()
    sys = as_uss(sys)
    lv = check_level(level, "a finite gain level > 0")
    g_nom = _peak(sys.nominal)
    if not g_nom < lv:  # nominally unstable, or already at the level
        return RobgainResult(0.0, 0.0, np.nan, {}, g_nom, lv, g_nom, (), 0.0)
    if not sys.atoms:
        return RobgainResult(np.inf, np.inf, np.nan, {}, np.nan, lv, g_nom, (), 0.0)
    name = _perf_name(sys)

    def verify(res, alpha):
        vals = {k: v for k, v in res.destabilizing.items() if k != name}
        gain = _peak(usubs(sys, vals))
        return gain >= lv * (1.0 - _VERIFY_RTOL), vals, gain

    sk = skewed_margin(
        lambda a: performance_loop(sys, lv, a, name),
        verify,
        1.0,
        omega=omega,
        rng=rng,
        rtol=rtol,
        max_iter=max_iter,
        first_power=3.0,  # m(α) flattens near α*: a longer first step
        robstab_options=robstab_options,
    )
    lower, upper, best, history = sk.lower, sk.upper, sk.best, sk.history
    vals, gain, crit = best
    return RobgainResult(
        lower=lower,
        upper=upper,
        critical_frequency=crit,
        destabilizing=vals,
        destabilizing_gain=gain,
        level=lv,
        nominal_gain=g_nom,
        history=tuple(history),
        seconds=time.perf_counter() - t0,
    )
