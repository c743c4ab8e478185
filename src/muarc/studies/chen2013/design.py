"""μ-synthesis design of the paper's feedback controller (paper §4.2, Fig. 3, eqs. 19–20).

:func:`design_mu_controller` is the toolbox design
(:func:`muarc.design.design_controller`, structure ``fig3``) applied to the
paper's problem; the study supplies only what is the paper's:

- the nominal model (default ``G1 G2`` of eq. 7) and the weights of eq. 19
  (:func:`muarc.studies.chen2013.generalized_plant.paper_generalized_plant`
  merges overrides into them);
- the robust-stability target 1/μ_RS ≥ 1.13 (§4.2) and the order 9 of eq. 20;
- two extra closed-loop checks it asks for explicitly: on the linearised
  digital twin and on the paper's ``P = G1 G2 G3`` (eq. 7).  A reduced
  controller that destabilises either is rejected like one missing the RS target.

The toolbox runs the performance-scale (ρ) search (the printed weights of
eq. 19 are not normalised: nominal performance alone cannot go below 100, so
μ_RP ≫ 1 for any K), D-K at each ρ, the order reduction with the margin
re-checked on the full generalised plant, the step-downs of ρ when no reduced
controller meets the target, and the checks.  A search that ends at
``rho_bounds[1]`` says so in ``status`` (``"rho_at_upper_bound"``: the RS
target never became active).

Reduction order (:data:`REDUCTION_METHODS`): the closed-loop weighted (Enns)
truncation first, then plain balanced truncation, as the toolbox does.
Measured on ``muarc reproduce --quick`` (ρ = 0.75, 16 → 9 states): on the
identified ``G1 G2`` plain balanced truncation keeps the margin 1.127 < 1.13
(rejected) and the weighted one 1.171; on eq. 7's ``G1 G2`` 1.113 (rejected)
and 1.147.  So the controller of the experiments is the weighted one in either
order, with one reduction fewer this way.  Only with the data-driven weight
(ρ = 1e3, 10 → 9 states) do both methods pass; their margins agree to 7e-9
(1.2708224 either way).

μ_NP and μ_RP are peaks of upper bounds on the analysis grid; μ_RS (one
complex full uncertainty block, so μ_RS = |M_11|) is the grid-free peak
‖M_11‖∞ (``RobustReport.mu_rs`` uses it): G3's lightly damped pole pair at
1332 rad/s gives an RS peak narrower than the grid spacing.

The admissible settings (``max_order``, ``d_order``, grid, ...) are defined
once, in :func:`muarc.studies.chen2013.config.design_setting_problems`, for
this function and for ``muarc reproduce``'s configuration alike.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.design.checks import closed_loop_stable, robust_report_safe
from muarc.design.errors import DesignFailedError
from muarc.design.options import DesignOptions
from muarc.design.synthesis import ControllerDesign, ReductionTrial, design_controller
from muarc.errors import MuarcInputError
from muarc.robust.report import RobustReport
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.config import design_setting_problems
from muarc.studies.chen2013.generalized_plant import (
    controller_from_metres,
    paper_generalized_plant,
    paper_weights,
)

__all__ = [
    "ControllerAnalysis",
    "MuDesign",
    "MuDesignError",
    "MuDesignInputError",
    "QUICK_SETTINGS",
    "REDUCTION_METHODS",
    "ReductionTrial",
    "analyse_controller",
    "default_design_omega",
    "design_mu_controller",
    "negative_feedback_stable",
]

#: settings for a fast design (``design_mu_controller(**QUICK_SETTINGS)``)
QUICK_SETTINGS: Mapping[str, int] = {"n_omega": 61, "dk_iterations": 3, "rho_iterations": 3}

#: reduction methods tried in turn (measured choice, see the module docstring)
REDUCTION_METHODS: tuple[str, ...] = ("weighted", "balanced")

#: ``negative_feedback_stable(G, K_metres)``: is ``u = -K e``, ``e = G u`` internally stable?
#: (the toolbox's :func:`muarc.design.closed_loop_stable`; returns (stable, max Re pole))
negative_feedback_stable = closed_loop_stable


class MuDesignError(DesignFailedError):
    """No reduced controller meeting the RS target and stabilising the plants was found."""


class MuDesignInputError(MuarcInputError):
    """Design settings outside their limits (:func:`design_setting_problems`)."""


def _forward(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.design, name), doc=doc)


@dataclass(frozen=True)
class MuDesign:
    """Result of :func:`design_mu_controller`: the toolbox design and the paper's checks.

    Attributes
    ----------
    design : muarc.design.ControllerDesign
        The toolbox record (ρ search, D-K, reduction, checks on every model).
    stable_on_twin, stable_on_paper_plant : bool
        Negative-feedback closed loop with ``K`` stable on the linearised twin
        and on ``G1 G2 G3`` of eq. 7.
    twin_poles_max_real : float
        Largest real part of the closed-loop poles on the twin (rad/s).
    status : str
        ``"ok"``; ``"ok_rho_stepped_down"`` (the reduced controller at the
        searched ρ missed the target, a smaller ρ was used); or
        ``"rho_at_upper_bound"``: the search ended at ``rho_bounds[1]`` (the RS
        target never became active, so the design is limited by the search
        interval, not by robust stability: μ_NP ≈ 100·ρ is then huge).

    The other attributes are those of ``design``: ``K`` (input in metres,
    ``u_fb = −K (e + n)``, the convention of eq. 20), ``K_um`` (input = the
    measurement in µm, ``design.K_design``), ``order``, ``rho``, ``mu_rs``,
    ``mu_np``, ``mu_rp``, ``rs_margin`` (of the reduced controller on the
    ρ-scaled plant), ``full_order``, ``full_rs_margin``, ``musyn`` (D-K result at
    ρ) and ``musyn_history``, ``rho_history``, ``reduction_history``, ``report``,
    ``omega``, ``timings`` (``"rho_search"``, ``"reduction"``, ``"verification"``,
    ``"total"``, s) and ``notes``.
    """

    design: ControllerDesign
    stable_on_twin: bool
    stable_on_paper_plant: bool
    twin_poles_max_real: float
    status: str

    K = _forward("K", "Reduced controller, input in metres (eq. 20 convention).")
    K_um = _forward("K_design", "Reduced controller, input = measurement y in µm.")
    order = _forward("order", "States of the reduced controller (<= max_order).")
    rho = _forward("rho", "Performance scale of the design.")
    mu_rs = _forward("mu_rs", "μ_RS of the reduced controller (grid-free peak).")
    mu_np = _forward("mu_np", "μ_NP peak on the ρ-scaled plant.")
    mu_rp = _forward("mu_rp", "μ_RP peak (upper bound) on the ρ-scaled plant.")
    rs_margin = _forward("rs_margin", "1/μ_RS of the reduced controller.")
    full_order = _forward("full_order", "Order of the unreduced D-K controller.")
    full_rs_margin = _forward("full_rs_margin", "RS margin of the unreduced controller at ρ.")
    musyn = _forward("musyn", "D-K result at ρ (MusynResult).")
    rho_history = _forward("rho_history", "Every ρ of the search, then the step-downs.")
    reduction_history = _forward("reduction_history", "Reduction trials (ReductionTrial).")
    report = _forward("report", "RobustReport of the reduced controller on the ρ-scaled plant.")
    omega = _forward("omega", "Design grid (rad/s).")
    timings = _forward("timings", "Wall times (s) of the steps.")
    notes = _forward("notes", "Notes of the design (tuple of str).")

    @property
    def musyn_history(self) -> tuple:
        """D-K iterations at ρ (μ peak and γ per iteration, for the D-K history plot)."""
        return self.design.musyn.history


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


def _twin_linearisation() -> ct.StateSpace:
    from muarc.studies.chen2013.twin import default_twin

    return default_twin().linearize()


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
    MuDesignInputError
        Bad options.
    MuDesignError
        The target is not met even at ``rho_bounds[0]`` by the full-order design,
        or no reduced controller meets it and stabilises the twin and ``P``.

    Examples
    --------
    The design runs D-K iterations on the paper's 12-state plant (minutes), so it is
    not run as a doctest:

    >>> from muarc.studies.chen2013.design import design_mu_controller
    >>> des = design_mu_controller(dk_iterations=2, rho_iterations=2)  # doctest: +SKIP
    >>> des.rs_margin >= 1.13  # doctest: +SKIP
    True
    """
    _check_inputs(rs_target, max_order, dk_iterations, d_order, rho_iterations, rho_bounds)
    omega = default_design_omega(n_omega) if omega is None else _check_omega(omega)
    options = DesignOptions(
        rs_target=float(rs_target),
        max_order=int(max_order),
        units="um",
        rho_bounds=tuple(rho_bounds),
        rho_iterations=int(rho_iterations),
        dk_iterations=int(dk_iterations),
        d_order=int(d_order),
        rho_step=float(rho_step),
        max_step_downs=int(max_step_downs),
        sample_rate_hz=None,  # run_paper_case discretises (paper §5: 5 kHz)
        reduction_methods=REDUCTION_METHODS,
    )
    nominal = paper.G1() * paper.G2() if G is None else G
    full_weights = paper_weights(weights)
    twin_lin, P = _twin_linearisation(), paper.P()
    try:
        d = design_controller(
            nominal,
            full_weights,
            structure="fig3",
            variants={"twin": twin_lin, "paper_plant": P},
            options=options,
            omega=omega,
            progress=progress,
        )
    except DesignFailedError as exc:
        raise MuDesignError(str(exc)) from None
    status = d.status
    if status == "ok" and d.rho == options.rho_bounds[1]:
        status = "rho_at_upper_bound"
    return MuDesign(
        design=d,
        stable_on_twin=bool(d.stable_variants["twin"]),
        stable_on_paper_plant=bool(d.stable_variants["paper_plant"]),
        twin_poles_max_real=closed_loop_stable(twin_lin, d.K)[1],
        status=status,
    )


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

    Examples
    --------
    The printed controller on a coarse grid (the full analysis uses 121 points):

    >>> a = analyse_controller(paper.K_paper(), omega=np.logspace(2, 4, 7))
    >>> round(a.rs_margin, 2), round(a.omega_rs), a.stable  # -, rad/s, -
    (0.92, 1328, True)
    """
    omega = default_design_omega() if omega is None else np.asarray(omega, dtype=float)
    k_m = ct.ss(K_metres)
    k_um = ct.ss(controller_from_metres(k_m, "um"))
    gp = paper_generalized_plant(G=G, weights=weights, units="um", perf_scale=perf_scale)
    rep = robust_report_safe(gp, k_um, omega=omega)
    return ControllerAnalysis(
        K=k_m,
        K_um=k_um,
        perf_scale=float(perf_scale),
        mu_rs=rep.mu_rs,
        omega_rs=rep.omega_rs,
        mu_np=rep.mu_np,
        mu_rp=rep.mu_rp,
        rs_margin=rep.rs_margin,
        stable=rep.stable,
        stable_on_twin=closed_loop_stable(_twin_linearisation(), k_m)[0],
        stable_on_paper_plant=closed_loop_stable(paper.P(), k_m)[0],
        report=rep,
    )
