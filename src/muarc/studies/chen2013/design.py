"""μ-synthesis design of the paper's feedback controller (paper §4.2, Fig. 3, eqs. 19–20).

Pipeline of :func:`design_mu_controller`:

1. performance-scale search (:func:`muarc.robust.rs_target.musyn_rs_target`):
   the largest ρ in ``rho_bounds`` whose D-K design on
   ``paper_generalized_plant(perf_scale=ρ)`` keeps 1/μ_RS ≥ ``rs_target``
   (the printed weights of eq. 19 are not normalised: nominal performance
   alone cannot go below 100, so μ_RP ≫ 1 for any K); a search that ends at
   ``rho_bounds[1]`` says so in ``status`` (the RS target never became active);
2. order reduction to ``max_order`` states
   (:func:`muarc.robust.reduction.reduce_controller` with a ``check`` that runs
   :func:`muarc.robust.report.robust_report` on the full generalised plant):
   plain balanced truncation first, closed-loop (Enns) weighted truncation if
   the plain one loses stability or the margin;
3. if no reduced controller meets the target, the next feasible ρ of the
   search (descending), then ρ stepped down by ``rho_step``, is tried;
4. the final controller, converted to metres (input = position error in m,
   ``u_fb = −K_m (e + n)``, the convention of the printed eq. 20), is checked in
   negative feedback on the linearised digital twin and on the paper's
   ``P = G1 G2 G3`` (eq. 7).

μ_NP and μ_RP are peaks of upper bounds on the analysis grid; μ_RS (one
complex full uncertainty block, so μ_RS = |M_11|) is the grid-free peak
‖M_11‖∞ (``RobustReport.mu_rs`` uses it): G3's lightly damped pole pair at
1332 rad/s gives an RS peak narrower than the grid spacing.

The admissible settings (``max_order``, ``d_order``, grid, ...) are defined
once, in :func:`muarc.studies.chen2013.config.design_setting_problems`, for
this function and for ``muarc reproduce``'s configuration alike.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.errors import MuarcError, MuarcInputError
from muarc.robust.errors import ReductionError
from muarc.robust.musyn import MusynIteration, MusynResult, musyn
from muarc.robust.reduction import reduce_controller
from muarc.robust.report import RobustReport, robust_report
from muarc.robust.rs_target import RsTrial, musyn_rs_target
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.config import design_setting_problems
from muarc.studies.chen2013.generalized_plant import (
    controller_from_metres,
    controller_to_metres,
    paper_generalized_plant,
)

__all__ = [
    "ControllerAnalysis",
    "MuDesign",
    "MuDesignError",
    "MuDesignInputError",
    "QUICK_SETTINGS",
    "ReductionTrial",
    "analyse_controller",
    "default_design_omega",
    "design_mu_controller",
    "negative_feedback_stable",
]

#: settings for a fast design (``design_mu_controller(**QUICK_SETTINGS)``)
QUICK_SETTINGS: Mapping[str, int] = {"n_omega": 61, "dk_iterations": 3, "rho_iterations": 3}


class MuDesignError(MuarcError, RuntimeError):
    """No reduced controller meeting the RS target and stabilising the plants was found."""


class MuDesignInputError(MuarcInputError):
    """Design settings outside their limits (:func:`design_setting_problems`)."""


@dataclass(frozen=True)
class ReductionTrial:
    """One reduction attempt (one ρ, one method), margin re-checked on the full plant."""

    rho: float
    method: str
    order: int
    full_order: int
    rs_margin: float
    stable: bool
    accepted: bool
    note: str = ""


@dataclass(frozen=True)
class MuDesign:
    """Result of :func:`design_mu_controller`.

    Attributes
    ----------
    K_um : control.StateSpace
        Reduced controller, input = measurement y in µm (``u_fb = K_um y``,
        ``y = −(e + n)·1e6``), output u in normalised force units.
    K : control.StateSpace
        Same controller with input in metres, negative-feedback convention of
        eq. 20: ``u_fb = −K (e + n)``.
    order : int
        States of the reduced controller (≤ ``max_order``).
    rho : float
        Performance scale of the design.
    mu_rs, mu_np, mu_rp, rs_margin : float
        Peaks of the reduced controller on the ρ-scaled plant; ``rs_margin = 1/mu_rs``.
    full_order, full_rs_margin : int, float
        Order and RS margin of the unreduced D-K controller at ``rho``.
    musyn : MusynResult
        D-K result at ``rho`` (``musyn.history``: per-iteration μ peak and γ).
    musyn_history : tuple of MusynIteration
        Alias of ``musyn.history`` (for a D-K history plot).
    rho_history : tuple of RsTrial
        Every ρ of the search (ρ, μ's, margin, feasible), then the step-downs.
    reduction_history : tuple of ReductionTrial
    report : RobustReport
        Robustness curves of the reduced controller on the ρ-scaled plant.
    stable_on_twin, stable_on_paper_plant : bool
        Negative-feedback closed loop with ``K`` stable on the linearised twin
        and on ``G1 G2 G3`` of eq. 7.
    twin_poles_max_real : float
        Largest real part of the closed-loop poles on the twin (rad/s).
    omega : numpy.ndarray
        Analysis grid (rad/s).
    timings : dict
        Wall time (s) of ``"rho_search"``, ``"reduction"``, ``"verification"``, ``"total"``.
    status : str
        ``"ok"``; ``"ok_rho_stepped_down"`` (the reduced controller at the
        searched ρ missed the target, a smaller ρ was used); or
        ``"rho_at_upper_bound"``: the search ended at ``rho_bounds[1]`` (the RS
        target never became active, so the design is limited by the search
        interval, not by robust stability: μ_NP ≈ 100·ρ is then huge).
    notes : tuple of str
    """

    K_um: ct.StateSpace
    K: ct.StateSpace
    order: int
    rho: float
    mu_rs: float
    mu_np: float
    mu_rp: float
    rs_margin: float
    full_order: int
    full_rs_margin: float
    musyn: MusynResult
    musyn_history: tuple[MusynIteration, ...]
    rho_history: tuple[RsTrial, ...]
    reduction_history: tuple[ReductionTrial, ...]
    report: RobustReport
    stable_on_twin: bool
    stable_on_paper_plant: bool
    twin_poles_max_real: float
    omega: np.ndarray
    timings: dict
    status: str
    notes: tuple[str, ...]


@dataclass(frozen=True)
class ControllerAnalysis:
    """Result of :func:`analyse_controller` (μ analysis of a metres-convention K)."""

    K: ct.StateSpace
    K_um: ct.StateSpace
    perf_scale: float
    mu_rs: float
    omega_rs: float
    mu_np: float
    mu_rp: float
    rs_margin: float
    stable: bool
    stable_on_twin: bool
    stable_on_paper_plant: bool
    report: RobustReport


def default_design_omega(n_omega: int = 121, omega_min: float = 0.1, omega_max: float = 1e5):
    """Log-spaced design grid (rad/s), default 121 points over 0.1 … 1e5 rad/s.

    Examples
    --------
    >>> default_design_omega(21)[[0, -1]]
    array([1.e-01, 1.e+05])
    """
    problems = design_setting_problems(n_omega=n_omega, omega_min=omega_min, omega_max=omega_max)
    if problems:
        raise MuDesignInputError("; ".join(problems))
    return np.geomspace(omega_min, omega_max, int(n_omega))


def negative_feedback_stable(G, K_metres) -> tuple[bool, float]:
    """Is ``u = −K e`` with ``e = G u`` internally stable? Returns (stable, max Re pole).

    Both ``G`` (u → position in m) and ``K_metres`` (m → u) as control systems.

    Examples
    --------
    >>> import control as ct
    >>> negative_feedback_stable(ct.tf([1.0], [1.0, 1.0, 0.0]), ct.tf([1.0], [1.0]))[0]
    True
    """
    g = ct.ss(G)
    k = ct.ss(K_metres)
    cl = ct.feedback(ct.series(k, g), 1, sign=-1)  # state space of the loop: K and G states
    a = np.asarray(cl.A, dtype=float)
    mre = float(np.max(np.linalg.eigvals(a).real)) if a.size else -np.inf
    return bool(mre < 0), mre


def _check_inputs(rs_target, max_order, dk_iterations, d_order, rho_iterations, rho_bounds):
    problems = design_setting_problems(
        rs_target=rs_target,
        max_order=max_order,
        dk_iterations=dk_iterations,
        d_order=d_order,
        rho_iterations=rho_iterations,
    )
    try:
        lo, hi = (float(v) for v in rho_bounds)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (0 < lo < hi and np.isfinite(hi)):
        problems.append(f"rho_bounds must satisfy 0 < lo < hi, got {rho_bounds!r}")
    if problems:
        raise MuDesignInputError("; ".join(problems))


def _check_omega(omega) -> np.ndarray:
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise MuDesignInputError(
            f"omega must be an array of frequencies (rad/s), got {omega!r}"
        ) from None
    if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0):
        raise MuDesignInputError(
            f"omega must be a 1-D grid of >= 2 finite frequencies > 0 (rad/s), got shape {w.shape}"
        )
    return np.sort(w)


def design_mu_controller(
    G=None,
    weights: Mapping | None = None,
    *,
    rs_target: float = paper.RS_MARGIN_PUBLISHED,
    max_order: int = 9,
    omega: np.ndarray | None = None,
    n_omega: int = 121,
    dk_iterations: int = 4,
    d_order: int = 2,
    rho_iterations: int = 6,
    rho_bounds: tuple[float, float] = (1e-2, 1e3),
    rho_step: float = 0.5,
    max_step_downs: int = 6,
    progress: Callable[[str, dict], None] | None = None,
) -> MuDesign:
    """Reduced-order μ-synthesis controller with a robust-stability margin ≥ ``rs_target``.

    Parameters
    ----------
    G : control system, optional
        Nominal plant u → position (m); default ``G1 G2`` of eq. 7.
    weights : mapping, optional
        Overrides of the eq. 19 weights (``wunc, wd, wn, wu, we``).
    rs_target : float
        Required margin 1/μ_RS (paper: 1.13).
    max_order : int
        Largest order of the final controller (paper: 9).
    omega : numpy.ndarray, optional
        Grid (rad/s); default ``n_omega`` log points over 0.1 … 1e5 rad/s.
    n_omega : int
        Points of the default grid (121; 61 in :data:`QUICK_SETTINGS`).
    dk_iterations, d_order : int
        D-K iterations per ρ trial and order of the fitted D-scales.
    rho_iterations : int
        Bisection steps of ρ (log scale) after the two end points.
    rho_bounds : (float, float)
        Search interval of ρ.
    rho_step : float
        Factor by which ρ is stepped down when no reduced controller meets the target.
    max_step_downs : int
        Largest number of such steps.
    progress : callable, optional
        ``progress(stage, info)`` with stages ``"rho_trial"``, ``"rho_search_done"``,
        ``"reduction"``, ``"step_down"``, ``"done"``.

    Returns
    -------
    MuDesign

    Raises
    ------
    ValueError
        Bad options.
    muarc.robust.rs_target.RsTargetError
        The target is not met even at ``rho_bounds[0]`` by the full-order design.
    MuDesignError
        No reduced controller meets the target and stabilises the plants.
    """
    t_start = time.perf_counter()
    _check_inputs(rs_target, max_order, dk_iterations, d_order, rho_iterations, rho_bounds)
    omega = default_design_omega(n_omega) if omega is None else _check_omega(omega)
    say = progress if progress is not None else (lambda stage, info: None)
    notes: list[str] = []
    timings: dict[str, float] = {}

    def builder(r: float):
        return paper_generalized_plant(G=G, weights=weights, units="um", perf_scale=r)

    # 1. performance-scale search (D-K on the same grid as the checks)
    t0 = time.perf_counter()
    search = musyn_rs_target(
        builder,
        rs_target=rs_target,
        rho_bounds=rho_bounds,
        n_bisect=int(rho_iterations),
        omega=omega,
        search_points=omega.size,
        max_iter=int(dk_iterations),
        d_order=int(d_order),
        progress=lambda tr: say("rho_trial", _trial_info(tr)),
    )
    timings["rho_search"] = time.perf_counter() - t0
    say(
        "rho_search_done",
        {
            "rho": search.rho,
            "rs_margin": search.rs_margin,
            "status": search.status,
            "trials": len(search.history),
            "time_s": timings["rho_search"],
        },
    )
    if search.status == "upper_bound_feasible":
        notes.append(
            f"rho search: rho_max = {search.rho:g} already meets the RS target "
            f"(margin {search.rs_margin:.4g}); the performance scale is not limited by RS"
        )
    rho_history = list(search.history)

    # 2.-3. reduction with re-check; fall back to lower rho
    t0 = time.perf_counter()
    red_hist: list[ReductionTrial] = []
    feas = sorted({t.rho for t in search.history if t.feasible}, reverse=True)
    queue: list[tuple[float, MusynResult | None]] = [(search.rho, search.musyn)]
    queue += [(r, None) for r in feas if r != search.rho]
    chosen = None
    n_steps = 0
    status = "rho_at_upper_bound" if search.status == "upper_bound_feasible" else "ok"
    while chosen is None:
        if queue:
            rho, res = queue.pop(0)
        else:
            if n_steps >= max_step_downs:
                break
            n_steps += 1
            rho, res = min(t.rho for t in rho_history) * rho_step, None
        gp = builder(rho)
        if res is None:
            res = musyn(gp, omega=omega, max_iter=int(dk_iterations), d_order=int(d_order))
            rep_full = robust_report(gp, res.K, omega=omega)
            mu_f, marg_f = rep_full.mu_rs, rep_full.rs_margin
            tr = RsTrial(
                rho=rho,
                mu_rs=mu_f,
                mu_np=rep_full.mu_np,
                mu_rp=rep_full.mu_rp,
                rs_margin=marg_f,
                feasible=bool(rep_full.stable and marg_f >= rs_target),
                controller_order=int(res.K.nstates),
                dk_iterations=len(res.history),
                time=0.0,
            )
            if rho not in {t.rho for t in rho_history}:
                rho_history.append(tr)
                say("step_down", _trial_info(tr))
            if not tr.feasible:
                continue
        chosen = _reduce_and_check(gp, res, rho, max_order, rs_target, omega, red_hist, say)
        if chosen is not None and rho != search.rho:
            status = "ok_rho_stepped_down"
            notes.append(
                f"reduced controller at rho = {search.rho:g} missed the target; used rho = {rho:g}"
            )
    timings["reduction"] = time.perf_counter() - t0
    if chosen is None:
        raise MuDesignError(
            f"no controller of order <= {max_order} with RS margin >= {rs_target} found; "
            f"reduction trials: {[(t.rho, t.method, round(t.rs_margin, 4)) for t in red_hist]}"
        )
    rho, res, k_red, rep, method = chosen
    if method == "weighted":
        notes.append("reduction needed the closed-loop weighted (Enns) method")
    elif method == "none":
        notes.append("no reduction needed")

    # 4. verification on the twin and on P = G1 G2 G3
    t0 = time.perf_counter()
    k_m = ct.ss(controller_to_metres(k_red, "um"))
    from muarc.studies.chen2013.twin import default_twin

    ok_twin, mre_twin = negative_feedback_stable(default_twin().linearize(), k_m)
    ok_p, _ = negative_feedback_stable(paper.P(), k_m)
    timings["verification"] = time.perf_counter() - t0
    if not ok_twin:
        notes.append(f"closed loop on the linearised twin UNSTABLE (max Re {mre_twin:.3g})")
    if not ok_p:
        notes.append("closed loop on P = G1 G2 G3 UNSTABLE")
    timings["total"] = time.perf_counter() - t_start
    full_rep_margin = next(
        (t.rs_margin for t in red_hist if t.rho == rho and t.method == "full"), np.nan
    )
    out = MuDesign(
        K_um=k_red,
        K=k_m,
        order=int(k_red.nstates),
        rho=float(rho),
        mu_rs=rep.mu_rs,
        mu_np=rep.mu_np,
        mu_rp=rep.mu_rp,
        rs_margin=rep.rs_margin,
        full_order=int(res.K.nstates),
        full_rs_margin=float(full_rep_margin),
        musyn=res,
        musyn_history=res.history,
        rho_history=tuple(rho_history),
        reduction_history=tuple(red_hist),
        report=rep,
        stable_on_twin=ok_twin,
        stable_on_paper_plant=ok_p,
        twin_poles_max_real=mre_twin,
        omega=omega,
        timings=timings,
        status=status,
        notes=tuple(notes),
    )
    say(
        "done",
        {
            "rho": out.rho,
            "order": out.order,
            "rs_margin": out.rs_margin,
            "stable_on_twin": ok_twin,
            "time_s": timings["total"],
        },
    )
    return out


def _trial_info(tr: RsTrial) -> dict:
    return {
        "rho": tr.rho,
        "rs_margin": tr.rs_margin,
        "mu_rs": tr.mu_rs,
        "mu_np": tr.mu_np,
        "feasible": tr.feasible,
        "order": tr.controller_order,
        "time_s": tr.time,
    }


def _reduce_and_check(gp, res, rho, max_order, rs_target, omega, hist, say):
    """Reduce ``res.K`` (plain, then weighted); return the first accepted design or None.

    The margin of each reduced controller is checked by ``reduce_controller``'s
    ``check`` (a :func:`robust_report` on the full ρ-scaled plant).
    """
    K = res.K
    n = int(K.nstates)
    rep_full = robust_report(gp, K, omega=omega)
    ok_full = n <= max_order and rep_full.stable and rep_full.rs_margin >= rs_target
    hist.append(
        ReductionTrial(rho, "full", n, n, rep_full.rs_margin, rep_full.stable, bool(ok_full))
    )
    if ok_full:
        return rho, res, K, rep_full, "none"
    for method in ("balanced", "weighted"):
        reports: list[RobustReport] = []

        def check(k_red, reports=reports):
            rep = robust_report(gp, k_red, omega=omega)
            reports.append(rep)
            return bool(rep.stable and rep.rs_margin >= rs_target)

        try:
            red = reduce_controller(K, max_order, P=gp, method=method, check=check)
        except ReductionError as exc:
            hist.append(ReductionTrial(rho, method, max_order, n, np.nan, False, False, str(exc)))
            continue
        rep = reports[-1]
        ok = bool(red.check_passed and red.stable)
        note = "" if red.stable else "closed loop unstable"
        margin = rep.rs_margin if rep.stable else np.nan
        hist.append(ReductionTrial(rho, method, red.order, n, margin, rep.stable, ok, note))
        say(
            "reduction",
            {
                "rho": rho,
                "method": method,
                "stable": rep.stable,
                "rs_margin": margin,
                "order": red.order,
            },
        )
        if ok:
            return rho, res, red.K, rep, method
    return None


def analyse_controller(
    K_metres,
    G=None,
    weights: Mapping | None = None,
    omega: np.ndarray | None = None,
    perf_scale: float = 1.0,
) -> ControllerAnalysis:
    """μ analysis of a controller given in the metres convention of eq. 20.

    Parameters
    ----------
    K_metres : control system
        ``u_fb = −K_metres (e + n)``, e in m (e.g. :func:`muarc.studies.chen2013.paper.K_paper`).
    G, weights : optional
        Nominal plant and weight overrides (see :func:`paper_generalized_plant`).
    omega : numpy.ndarray, optional
        Grid (rad/s); default 121 points over 0.1 … 1e5 rad/s.
    perf_scale : float
        ρ of the performance channels (affects μ_NP, μ_RP only).

    Returns
    -------
    ControllerAnalysis
    """
    omega = default_design_omega() if omega is None else np.asarray(omega, dtype=float)
    k_m = ct.ss(K_metres)
    k_um = ct.ss(controller_from_metres(k_m, "um"))
    gp = paper_generalized_plant(G=G, weights=weights, units="um", perf_scale=perf_scale)
    rep = robust_report(gp, k_um, omega=omega)
    from muarc.studies.chen2013.twin import default_twin

    ok_twin, _ = negative_feedback_stable(default_twin().linearize(), k_m)
    ok_p, _ = negative_feedback_stable(paper.P(), k_m)
    mu_rs, margin = rep.mu_rs, rep.rs_margin
    return ControllerAnalysis(
        K=k_m,
        K_um=k_um,
        perf_scale=float(perf_scale),
        mu_rs=mu_rs,
        omega_rs=rep.omega_rs,
        mu_np=rep.mu_np,
        mu_rp=rep.mu_rp,
        rs_margin=margin,
        stable=rep.stable,
        stable_on_twin=ok_twin,
        stable_on_paper_plant=ok_p,
        report=rep,
    )
