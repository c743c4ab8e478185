"""Performance-scale search: the best performance that keeps a robust-stability margin.

With the paper's printed weights (paper §4.2) nominal performance alone cannot
go below γ = 100, so a robust-performance design with μ_RP < 1 does not
exist.  A well-posed variant: multiply the performance outputs by ρ > 0 and
look for the largest ρ (most demanding performance) whose D-K design still has
a robust-stability margin 1/μ_RS ≥ ``rs_target``.  ρ is bisected in log
scale; each trial is a short D-K iteration on a coarse grid, and the RS margin
is checked on the fine grid.  Monotonicity of the margin in ρ is assumed (it
is typical, not guaranteed); every trial is kept in ``history``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.dk.musyn import MusynResult, _as_plant, musyn
from muarc.robust.errors import RobustError
from muarc.robust.freqresp import default_omega
from muarc.robust.genplant import GeneralizedPlant, ss_arrays
from muarc.robust.plant_check import as_frequency_grid
from muarc.robust.report import robust_report

__all__ = ["RsTargetError", "RsTargetResult", "RsTrial", "musyn_rs_target", "search_rho"]


class RsTargetError(RobustError, ValueError):
    """The RS target cannot be met in the ρ range (or bad search options)."""


@dataclass(frozen=True)
class RsTrial:
    """One ρ tried: D-K design peaks (μ_RS, μ_NP on the fine grid, μ_RP of D-K)."""

    rho: float
    mu_rs: float
    mu_np: float
    mu_rp: float
    rs_margin: float
    feasible: bool
    controller_order: int
    dk_iterations: int
    time: float


@dataclass(frozen=True)
class RsTargetResult:
    """Result of :func:`musyn_rs_target`.

    Attributes
    ----------
    rho : float
        Largest performance scale found whose design meets the RS target.
    K : control.StateSpace
        Its controller (for the ρ-scaled plant; the controller itself does not
        depend on how z_perf is scaled afterwards).
    musyn : MusynResult
        The D-K result of that design.
    mu_rs, mu_np, mu_rp, rs_margin : float
        Peaks of the chosen design on the fine grid (μ_NP, μ_RP for the
        ρ-scaled performance channels).
    status : str
        ``"bisected"``, ``"upper_bound_feasible"`` (ρ_max itself meets the
        target).
    history : tuple of RsTrial
        Every ρ tried, in order.
    omega : numpy.ndarray
        Fine grid (rad/s) of the RS checks.
    time : float
        Total wall time (s).
    """

    rho: float
    K: ct.StateSpace
    musyn: MusynResult
    mu_rs: float
    mu_np: float
    mu_rp: float
    rs_margin: float
    status: str
    history: tuple[RsTrial, ...]
    omega: np.ndarray
    time: float


def search_rho(
    trial: Callable[[float], tuple[bool, object]], lo: float, hi: float, iterations: int
) -> tuple[float | None, object, tuple[tuple[float, bool, object], ...]]:
    """Largest feasible ρ in [lo, hi] by log bisection (feasibility assumed monotone in ρ).

    ``lo`` is tried first (if it is infeasible the search stops there), then
    ``hi`` (if feasible it is the answer), then ``iterations`` midpoints in
    log ρ, each halving the bracket [largest feasible, smallest infeasible].

    Parameters
    ----------
    trial : callable
        ``trial(rho) -> (feasible, payload)``; ``payload`` is anything the
        caller wants back (a controller, a report ...).
    lo, hi : float
        Search interval, 0 < lo < hi.
    iterations : int
        Number of bisection steps after the two end points.

    Returns
    -------
    rho : float or None
        Largest feasible ρ tried; None if ``lo`` is infeasible.
    best : object
        Payload of that trial (None if ``lo`` is infeasible).
    history : tuple of (rho, feasible, payload)
        Every trial, in the order made.

    Examples
    --------
    >>> rho, best, hist = search_rho(lambda r: (r <= 0.3, round(r, 4)), 0.01, 1.0, 4)
    >>> round(rho, 4), best, len(hist), [h[1] for h in hist]
    (0.2371, 0.2371, 6, [True, False, True, False, True, True])
    """
    history: list[tuple[float, bool, object]] = []

    def run(rho: float) -> tuple[bool, object]:
        ok, payload = trial(rho)
        history.append((rho, bool(ok), payload))
        return bool(ok), payload

    ok, payload = run(lo)
    if not ok:
        return None, None, tuple(history)
    rho, best = lo, payload
    ok, payload = run(hi)
    if ok:
        return hi, payload, tuple(history)
    a, b = np.log(lo), np.log(hi)
    for _ in range(int(iterations)):
        mid = float(np.exp(0.5 * (a + b)))
        ok, payload = run(mid)
        if ok:
            a, rho, best = np.log(mid), mid, payload
        else:
            b = np.log(mid)
    return rho, best, tuple(history)


def _scale_perf(sys: ct.StateSpace, bs: BlockStructure, rho: float, nmeas: int) -> ct.StateSpace:
    a, b, c, d = ss_arrays(sys)
    s = np.ones(c.shape[0])
    nc = bs.m_shape[0]
    s[nc - bs.out_sizes[-1] : nc] = rho  # rows of the last (performance) block
    return ct.ss(a, b, s[:, None] * c, s[:, None] * d)


def musyn_rs_target(
    plant,
    nmeas: int | None = None,
    ncont: int | None = None,
    blk=None,
    rs_target: float = 1.13,
    *,
    rho_bounds: tuple[float, float] = (1e-4, 1.0),
    n_bisect: int = 6,
    omega: np.ndarray | None = None,
    search_points: int = 80,
    max_iter: int = 3,
    d_order: int | str = 2,
    final_max_iter: int = 0,
    exact_rs: bool = True,
    progress: Callable[[RsTrial], None] | None = None,
) -> RsTargetResult:
    """Bisect the performance scale ρ for the best design with 1/μ_RS ≥ rs_target.

    Parameters
    ----------
    plant : callable, control.StateSpace or GeneralizedPlant
        ``plant(rho)`` returning the generalised plant with performance
        outputs scaled by ρ (e.g. ``lambda r: paper_generalized_plant(perf_scale=r)``),
        or an unscaled plant whose performance outputs (rows of the last
        block) are multiplied by ρ here.
    nmeas, ncont : int, optional
        Measurements/controls (from a GeneralizedPlant if omitted).
    blk : block structure, optional
        All blocks, performance last (from a GeneralizedPlant if omitted).
    rs_target : float
        Required robust-stability margin 1/μ_RS (the paper reports 1.13).
    rho_bounds : (float, float)
        Search interval of ρ (> 0), bisected in log scale.
    n_bisect : int
        Number of bisection steps after the two end points.
    omega : numpy.ndarray, optional
        Fine grid (rad/s) for the RS/NP checks (default 200 points).
    search_points : int
        Points of the coarse log grid (same span as ``omega``) used by D-K.
    max_iter, d_order : int
        D-K iterations and D order of each trial (see :func:`musyn`).
    final_max_iter : int
        If > ``max_iter``, redo the chosen ρ with this many D-K iterations on
        the fine grid and keep it if it still meets the target.
    exact_rs : bool
        For a single complex full uncertainty block, take μ_RS as the
        grid-free peak ‖M_11‖∞ (:func:`muarc.robust.report.exact_rs_peak`), so
        narrow resonance peaks between grid points are not missed.
    progress : callable, optional
        Called with each :class:`RsTrial`.

    Returns
    -------
    RsTargetResult

    Raises
    ------
    RsTargetError
        Bad options, or the target is not met even at ρ_min.


    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.robust.dk.rs_target import musyn_rs_target
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> r = musyn_rs_target(P, 1, 1, [[1, 1], [1, 1]], rs_target=0.5, n_bisect=2, max_iter=1,
    ...                     omega=np.geomspace(0.1, 10.0, 10), search_points=10, d_order=0)
    >>> r.status, r.rho, round(r.rs_margin, 3)
    ('upper_bound_feasible', 1.0, 1.732)
    """
    t_start = time.perf_counter()
    lo, hi = _check_search(rho_bounds, rs_target, n_bisect)
    prob = _rs_problem(plant, nmeas, ncont, blk, omega, float(rs_target), d_order, exact_rs)
    coarse = np.geomspace(prob.omega.min(), prob.omega.max(), int(search_points))
    trials: list[RsTrial] = []

    def trial(rho: float) -> tuple[bool, tuple[MusynResult, RsTrial]]:
        out = _evaluate(prob, rho, coarse, max_iter, trials, progress)
        return out[1].feasible, out

    rho, best, hist = search_rho(trial, lo, hi, n_bisect)
    if rho is None:
        tr_lo = hist[0][2][1]
        raise RsTargetError(
            f"RS target {rs_target} not met even at rho = {lo:g}: margin "
            f"{tr_lo.rs_margin:.4g} (mu_RS = {tr_lo.mu_rs:.4g})"
        )
    status = "upper_bound_feasible" if rho == hi else "bisected"
    if final_max_iter > max_iter:
        # the chosen rho again on the fine grid with more iterations: kept if still feasible
        r, tr = _evaluate(prob, best[1].rho, prob.omega, final_max_iter, trials, progress)
        if tr.feasible:
            best = (r, tr)
    res, tr = best
    return RsTargetResult(
        rho=tr.rho,
        K=res.K,
        musyn=res,
        mu_rs=tr.mu_rs,
        mu_np=tr.mu_np,
        mu_rp=tr.mu_rp,
        rs_margin=tr.rs_margin,
        status=status,
        history=tuple(trials),
        omega=prob.omega,
        time=time.perf_counter() - t_start,
    )


def _check_search(rho_bounds, rs_target, n_bisect) -> tuple[float, float]:
    """The search options checked: (lo, hi) of ρ."""
    lo, hi = (float(v) for v in rho_bounds)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise RsTargetError(f"rho_bounds must satisfy 0 < lo < hi, found {rho_bounds!r}")
    if not (np.isfinite(rs_target) and rs_target > 0):
        raise RsTargetError(f"rs_target must be finite and > 0, found {rs_target!r}")
    if isinstance(n_bisect, bool) or not isinstance(n_bisect, int) or n_bisect < 0:
        raise RsTargetError(f"n_bisect must be an integer >= 0, found {n_bisect!r}")
    return lo, hi


@dataclass(frozen=True)
class _RsProblem:
    """The checked search problem: the ρ-scaled plant, channels, blocks, fine grid."""

    plant_at: Callable[[float], ct.StateSpace]
    nmeas: int
    ncont: int
    bs: BlockStructure
    omega: np.ndarray
    rs_target: float
    d_order: int | str
    exact_rs: bool


def _rs_problem(plant, nmeas, ncont, blk, omega, rs_target, d_order, exact_rs) -> _RsProblem:
    """The plant boundary: a builder ``plant(rho)`` or a plant scaled here, and the grid."""
    if callable(plant) and not isinstance(plant, ct.StateSpace | GeneralizedPlant):
        builder = plant
        probe = builder(1.0)
    else:
        probe = plant
        builder = None
    sys1, nmeas, ncont, bs = _as_plant(probe, nmeas, ncont, blk, stabilizable=True)
    if bs is None:
        raise RsTargetError("blk is required when the plant is a StateSpace")
    if bs.nblocks < 2:
        raise RsTargetError("blk needs uncertainty block(s) and a performance block (last)")

    def plant_at(rho: float) -> ct.StateSpace:
        if builder is None:
            return _scale_perf(sys1, bs, rho, nmeas)
        return _as_plant(builder(rho), nmeas, ncont)[0]

    if omega is None:
        omega = default_omega(sys1, 200)
    else:
        omega = as_frequency_grid(omega, "omega", min_size=2)
    return _RsProblem(plant_at, nmeas, ncont, bs, omega, rs_target, d_order, exact_rs)


def _evaluate(
    prob: _RsProblem, rho: float, grid: np.ndarray, iters: int, trials: list,
    progress: Callable[[RsTrial], None] | None,
) -> tuple[MusynResult, RsTrial]:  # fmt: skip
    """One trial: D-K design at ``rho`` on ``grid``, RS/NP/RP peaks on the fine grid."""
    t0 = time.perf_counter()
    p = prob.plant_at(rho)
    res = musyn(p, prob.nmeas, prob.ncont, prob.bs, grid, max_iter=iters, d_order=prob.d_order)
    # the closed-loop analysis of robust_report, fast path (upper bounds only)
    rep = robust_report(p, res.K, prob.bs, prob.omega, nmeas=prob.nmeas, ncont=prob.ncont,
                        refine=False, lower=False, exact=prob.exact_rs)  # fmt: skip
    tr = RsTrial(
        rho=rho,
        mu_rs=rep.mu_rs,
        mu_np=rep.mu_np,
        mu_rp=rep.mu_rp,
        rs_margin=rep.rs_margin,
        feasible=rep.feasible(prob.rs_target),
        controller_order=int(res.K.nstates),
        dk_iterations=len(res.history),
        time=time.perf_counter() - t0,
    )
    trials.append(tr)
    if progress is not None:
        progress(tr)
    return res, tr
