"""Robust stability margin of an uncertain system (MATLAB ``robstab``).

The margin is the largest factor α by which the normalised uncertainty may
grow (every |δ_i| ≤ α, ‖Δ_j‖∞ ≤ α) with the system still stable.  With
M(s) the Δ-channel part of the LFT, α = 1/sup_ω μ_Δ(M(jω)) (Zhou, Doyle &
Glover 1996, Thm. 11.8 / 11.9; Skogestad & Postlethwaite 2005, §8.8), the
supremum including ω = 0 (a real parameter moving a real pole through 0) and
ω = ∞ (well-posedness).

- ``lower`` = 1/(μ upper bound over the analysed frequency set), from
  :func:`~muarc.robust.mu.sweep.mu_upper_sweep` (D,G certificates on a grid
  refined at lightly damped poles, at the frequency where the destabiliser's pole
  crosses, and by golden section at each local peak), widened by a rounding
  allowance of 1e-8.
- ``upper`` = the size of a concrete perturbation verified to destabilise:
  candidates from the μ lower bound of ``mussv`` (:func:`muarc.robust.mu.lower.lower_bound`,
  each Δ verified) at the peak frequencies
  (full blocks realised as stable all-pass interpolants), from a search over
  the vertices and random directions of the real-parameter box, and from the
  real-pole crossings at ω = 0 (det(I − M(0)Δ) = 0); each candidate direction
  is scanned and its bracket shrunk to the smallest unstable scale, and a real-parameter
  destabiliser's direction is polished by a pattern search.

The two bounds are independent certificates: neither is ever set to the other
(a μ bound above a verified destabiliser's μ would be reported in ``status``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.freqresp import default_omega
from muarc.robust.mu.lower import lower_bound
from muarc.robust.mu.sweep import mu_upper_sweep
from muarc.robust.uncertain.analysis.destabilize import LoopModel
from muarc.robust.uncertain.errors import UncertainTypeError
from muarc.robust.uncertain.models.levels import at_level
from muarc.robust.uncertain.models.lft import freqresp
from muarc.robust.uncertain.models.system import as_uss

__all__ = ["RobstabResult", "robstab"]

#: relative widening of the computed sup of the μ upper bound: the rounding of the
#: certificate's eigenvalue, and of the crossing frequency it is evaluated at (the
#: destabiliser, whose pole gives that frequency, is bracketed to 1e-9 relative)
_ROUNDING = 1e-8


@dataclass(frozen=True)
class RobstabResult:
    """Robust stability margin bounds (normalised units) and a destabilising perturbation.

    Attributes
    ----------
    lower, upper : float
        lower ≤ margin ≤ upper; margin ≥ 1 means stable for the stated ranges.
        ``inf`` when no bound was found (no uncertainty / nothing destabilises).
    critical_frequency : float
        rad/s: where the destabilising pole crosses the imaginary axis (the μ
        peak frequency if no destabiliser was found).
    destabilizing : dict
        atom name → value (atom units; ultidyn: a control.StateSpace or matrix)
        of the verified destabiliser of size ``upper``; empty if none found.
    destabilizing_normalized : dict
        The same in normalised units.
    destabilizing_pole : complex
        Rightmost pole of the destabilised system (Re ≥ 0; inf if ill-posed).
    destabilizing_sample : control.StateSpace or None
        The destabilised system (None if complex-valued).
    nominal_stable : bool
    omega : numpy.ndarray
        Final frequency set of the μ sweep (rad/s).
    mu_upper : numpy.ndarray
        μ upper bound at ``omega``.
    status : str
    history : tuple of (stage, lower, upper, frequency)
    n_mu_evaluations : int
        D,G certificate evaluations of the sweep (cheap complex bounds not counted).
    n_closed_loop_evaluations : int
    seconds : float
    """

    lower: float
    upper: float
    critical_frequency: float
    destabilizing: dict[str, Any]
    destabilizing_normalized: dict[str, Any]
    destabilizing_pole: complex
    destabilizing_sample: ct.StateSpace | None
    nominal_stable: bool
    omega: np.ndarray = field(repr=False)
    mu_upper: np.ndarray = field(repr=False)
    status: str = ""
    history: tuple[tuple[str, float, float, float], ...] = field(default=(), repr=False)
    n_mu_evaluations: int = 0
    n_closed_loop_evaluations: int = 0
    seconds: float = 0.0


def mu_lower_bounds(
    M: np.ndarray, bs: BlockStructure, upper: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """μ lower bounds and their verified Δ (det(I − MΔ) = 0, ‖Δ‖ = 1/lower) on a stack.

    :func:`muarc.robust.mu.lower.lower_bound`, the one ``mussv`` uses, called
    directly: ``mussv(..., lower=True)`` would also recompute the mixed upper bound.
    """
    lo = lower_bound(M, bs, rng, np.maximum(upper, 1e-12))
    return lo.lower, lo.delta


def _m11(model: LoopModel):
    A, Bw, Cz, Dzw = model.A, model.Bw, model.Cz, model.Dzw

    def mfun(w: np.ndarray) -> np.ndarray:
        return freqresp(A, Bw, Cz, Dzw, np.asarray(w, float))

    return mfun


class _Best:
    """Smallest verified destabiliser so far."""

    def __init__(self) -> None:
        self.t = np.inf
        self.vals: list | None = None
        self.pole = complex(np.nan)
        self.source = ""

    def offer(self, found, direction, source: str) -> bool:
        if found is None:
            return False
        t, pole = found
        if t < self.t:
            self.t, self.vals, self.pole, self.source = t, direction, pole, source
            return True
        return False


def _refine_real_direction(model: LoopModel, best: _Best, h_min: float = 1e-7) -> bool:
    """Pattern search over a real-parameter destabiliser's direction (box surface).

    The candidates come from a finite set of directions (vertices, random points, μ
    lower bounds at grid frequencies), so the smallest destabilising scale along the
    best one can sit slightly above the margin.  Each coordinate of the direction is
    moved by ±h (h quartered down to ``h_min``), the result projected back on the box
    surface (max |v_i| = 1) and kept when a verified destabiliser of smaller size is
    found on it.  Only parameter-only perturbations (real scalars) are refined.
    Returns True if the destabiliser improved.
    """
    if best.vals is None or not np.isfinite(best.t) or best.t <= 0:
        return False
    if any(b.atom.kind != "real" for b in model.blocks):
        return False
    d = np.array([float(v) for v in best.vals])
    d /= np.max(np.abs(d))
    improved, h = False, 0.05
    while h >= h_min:
        moved = False
        for i in range(d.size):
            for sgn in (1.0, -1.0):
                e = d.copy()
                e[i] += sgn * h
                if np.max(np.abs(e)) == 0:
                    continue
                e /= np.max(np.abs(e))
                vals = [float(x) for x in e]
                # stable at the current best size: this direction is no better (1 call)
                if not model.unstable(model.scaled(vals, best.t * (1 - 1e-12))):
                    continue
                if best.offer(model.boundary(vals, best.t, n_scan=1), vals, best.source):
                    d, moved, improved = e, True, True
        if not moved:
            h *= 0.25
    return improved


def robstab(
    sys: Any,
    omega: Any = None,
    *,
    rng: np.random.Generator | None = None,
    n_grid: int = 60,
    prune_rtol: float = 0.003,
    refine_levels: int = 2,
    mixed_check: bool = False,
    level: float = 1.0,
) -> RobstabResult:
    """Robust stability margin of an uncertain system.

    Parameters
    ----------
    sys : USS (or control.StateSpace, then without uncertainty)
    omega : array of float, optional
        Analyse only these frequencies (rad/s); default: an automatic grid
        (``n_grid`` log points over the dynamics, ω = 0 and ∞, points at lightly
        damped poles) refined around the peak.
    rng : numpy.random.Generator, optional
        For the random search directions and μ lower-bound restarts (default seed 0).
    n_grid : int
        Points of the automatic log grid.
    prune_rtol : float
        Relative tolerance of the μ branch-and-bound (``lower`` stays a valid
        bound on the analysed frequencies, possibly up to this much conservative).
    refine_levels : int
        Rounds of grid refinement around the μ peak.
    mixed_check : bool
        Also re-check the μ peak with ``mussv``'s mixed bound: the same D,G engine
        as the sweep (:mod:`muarc.robust.mu.dg`) from a fresh start, the smaller
        bound kept.
    level : float
        Uncertainty level (MATLAB's ``ULevel``): every normalised range is scaled by
        ``level`` first (2 = twice the stated ranges), so the margin returned is
        relative to the scaled ranges (``level * margin`` in the stated ones).

    Returns
    -------
    RobstabResult

    Examples
    --------
    A mass-spring-damper with uncertain damping c ∈ [0.1, 0.5] (nominal 0.3):
    the poles of s² + c s + 4 cross the axis when c = 0, i.e. at
    δ = −0.3/0.2 = −1.5 at ω = 2 rad/s.

    >>> from muarc.uncertain import robstab, ureal, uss
    >>> c = ureal("c", 0.3, plusminus=0.2)
    >>> G = uss([[0, 1], [-4, -c]], [[0], [1]], [[1, 0]], [[0]])
    >>> r = robstab(G)
    >>> round(r.lower, 3), round(r.upper, 3), round(r.critical_frequency, 3)
    (1.5, 1.5, 2.0)
    >>> abs(r.destabilizing["c"]) < 1e-6, r.destabilizing_pole.real >= 0
    (True, True)
    """
    t0 = time.perf_counter()
    sys = as_uss(sys)
    if level != 1.0:
        sys = at_level(sys, level)
    if rng is None:
        rng = np.random.default_rng(0)
    if not isinstance(rng, np.random.Generator):
        raise UncertainTypeError(
            f"rng: expected a numpy.random.Generator, found {type(rng).__name__}"
        )
    model = LoopModel(sys)
    history: list[tuple[str, float, float, float]] = []
    early = _trivial_cases(model, sys, history, t0)
    if early is not None:
        return early
    bs = BlockStructure.from_matlab(sys.blk)
    # 1. real-parameter search: box directions and the ω = 0 crossings
    best = _parameter_search(model, rng, history)
    # 2. μ upper bound over frequency
    om, levels, extra = _frequencies(model, omega, n_grid, refine_levels, best)
    mfun = _m11(model)
    sweep = mu_upper_sweep(
        mfun,
        om,
        bs,
        prune_rtol=prune_rtol,
        refine_levels=levels,
        extra=extra,
        final_mixed=mixed_check,
        floor=1.0 / best.t if best.t > 0 else 0.0,
    )
    # rounding of the certificate and of the crossing frequency (see _ROUNDING)
    peak = sweep.peak * (1.0 + _ROUNDING)
    lower = np.inf if peak <= 0 else 1.0 / peak
    history.append(("μ upper bound sweep", lower, best.t, sweep.peak_omega))
    # 3. μ lower bounds at the top frequencies → verified destabilisers
    _lower_bound_candidates(model, mfun, sweep, bs, rng, best, lower, history)
    upper = best.t
    crit = abs(best.pole.imag) if np.isfinite(best.t) else sweep.peak_omega
    return _result(
        model,
        lower,
        upper,
        crit,
        best.vals,
        best.pole,
        True,
        sweep.omega,
        sweep.upper,
        _status(lower, upper),
        history,
        sweep.n_full,
        t0,
    )


def _trivial_cases(model: LoopModel, sys, history: list, t0: float) -> RobstabResult | None:
    """The result of a nominally unstable system (margin 0) or one without uncertainty."""
    nominal = model.zero()
    p_nom = model.poles(nominal)
    p_nom = np.zeros(0, complex) if p_nom is None else p_nom
    empty = np.zeros(0)
    if p_nom.size and np.max(p_nom.real) >= 0:
        p = complex(p_nom[int(np.argmax(p_nom.real))])
        return _result(
            model, 0.0, 0.0, abs(p.imag), nominal, p, False, empty, empty,
            "nominally unstable: margin 0", history, 0, t0,
        )  # fmt: skip
    if not sys.blocks:
        return _result(
            model, np.inf, np.inf, np.nan, None, complex(np.nan), True, empty, empty,
            "no uncertainty: stable", history, 0, t0,
        )  # fmt: skip
    return None


def _parameter_search(model: LoopModel, rng: np.random.Generator, history: list) -> _Best:
    """Smallest destabiliser over the ω = 0 crossings and the box directions, polished.

    A sharp destabiliser first: 1/size is the sweep's floor (fewer frequencies refined).
    """
    best = _Best()
    t_cap = 10.0
    for t_zero, v in model.zero_frequency_directions(rng):
        if t_zero < min(best.t, t_cap) * 1.001:
            best.offer(model.boundary(v, min(t_zero * 1.001, t_cap), n_scan=4), v, "ω = 0")
    for v in model.real_directions(rng):
        best.offer(model.boundary(v, min(best.t, t_cap)), v, "real-parameter box")
    history.append(("parameter search", 0.0, best.t, abs(best.pole.imag)))
    if _refine_real_direction(model, best):
        history.append(("local search over the direction", 0.0, best.t, abs(best.pole.imag)))
    return best


def _frequencies(model: LoopModel, omega, n_grid: int, refine_levels: int, best: _Best):
    """(initial frequency set, refinement levels, extra frequencies) of the μ sweep."""
    if omega is not None:
        om = np.asarray(omega, dtype=float).ravel()
        if om.size == 0 or np.any(om < 0) or np.any(np.isnan(om)):
            raise UncertainTypeError(
                f"omega: expected non-negative frequencies (rad/s), found {_quote(om)}"
            )
        return om, 0, None
    om = np.append(default_omega(model.A, n_grid, zero=True, zeta_max=0.3), np.inf)
    extra = [abs(best.pole.imag)] if np.isfinite(best.t) else None
    return om, refine_levels, extra


def _quote(om: np.ndarray) -> str:
    """At most ~200 characters of a frequency array, for an error message."""
    text = np.array2string(om, precision=4, threshold=20)
    return text if len(text) <= 200 else text[:197] + "..."


def _lower_bound_candidates(model, mfun, sweep, bs, rng, best: _Best, lower, history) -> None:
    """Verified destabilisers from μ lower bounds at the top frequencies of the sweep."""
    t_before = best.t
    order = np.argsort(-sweep.upper)
    top = list(sweep.omega[order[:3]])
    if np.isfinite(best.t):
        top.append(abs(best.pole.imag))
    top_arr = np.unique(np.array(top, dtype=float))
    fin = np.isfinite(sweep.omega)
    up_top = np.interp(top_arr, sweep.omega[fin], sweep.upper[fin])
    low_val, low_delta = mu_lower_bounds(mfun(top_arr), bs, up_top, rng)
    for k, w in enumerate(top_arr):
        if low_val[k] <= 0:
            continue
        vals, size = model.from_delta(low_delta[k], float(w))
        if size <= 0:
            continue
        direction = model.scaled(vals, 1.0 / size)
        t_try = min(size * 1.02, best.t)
        best.offer(model.boundary(direction, t_try), direction, f"μ lower bound at {w:.6g} rad/s")
    history.append(("μ lower bound candidates", lower, best.t, abs(best.pole.imag)))
    if best.t < t_before and _refine_real_direction(model, best):
        history.append(("local search over the direction", lower, best.t, abs(best.pole.imag)))


def _status(lower: float, upper: float) -> str:
    status = (
        "robustly stable for the stated ranges"
        if lower >= 1
        else (
            "not robustly stable: a destabilising perturbation within the ranges"
            if upper < 1
            else "undecided: the margin bounds bracket 1"
        )
    )
    if lower > upper:
        # not expected (the crossing frequency is in the sweep); reported, never hidden
        status += f" (inconsistent: μ bound gave {lower:.9g} > verified {upper:.9g})"
    return status


def _result(
    model, lower, upper, crit, vals, pole, nominal_stable, om, mu, status, history, n_mu, t0
) -> RobstabResult:
    if vals is not None and (np.isfinite(upper) or upper == 0):
        names = [b.name for b in model.blocks]
        destab = model.actual_values(model.scaled(vals, upper) if upper > 0 else vals)
        norm = {}
        for n_, v in zip(names, model.scaled(vals, upper) if upper > 0 else vals, strict=True):
            norm.setdefault(n_, v)
        sample = model.sample_system(model.scaled(vals, upper) if upper > 0 else vals)
    else:
        destab, norm, sample = {}, {}, None
    return RobstabResult(
        lower=float(lower),
        upper=float(upper),
        critical_frequency=float(crit),
        destabilizing=destab,
        destabilizing_normalized=norm,
        destabilizing_pole=complex(pole),
        destabilizing_sample=sample,
        nominal_stable=nominal_stable,
        omega=om,
        mu_upper=mu,
        status=status,
        history=tuple(history),
        n_mu_evaluations=int(n_mu),
        n_closed_loop_evaluations=model.n_eval,
        seconds=time.perf_counter() - t0,
    )
