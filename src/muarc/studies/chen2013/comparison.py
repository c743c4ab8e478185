"""Two further designs next to the reduced D-K controller, and their comparison.

- a directly designed fixed-order controller (:mod:`.fixed_order`: D-K with
  structured H∞ K-steps, no reduction), at the paper's order 9 and lower;
- a D-G-K design with real uncertain mass, damping and bearing stiffness
  (:mod:`.real_uncertainty`) next to the complex block of eq. 19.

:func:`compare_designs` runs both at the reduced design's performance scale ρ;
:func:`with_tracking` adds C1 runs (paper §5) with each controller.  The
record feeds ``results.json`` (``"design_comparison"``) and the report.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from muarc.errors import MuarcError
from muarc.studies.chen2013.design import MuDesign, analyse_controller
from muarc.studies.chen2013.fixed_order import FixedOrderDesign, design_fixed_order
from muarc.studies.chen2013.real_uncertainty import (
    RealModelAnalysis,
    RealUncertaintyDesign,
    design_dgk,
    mirror_slow_unstable_poles,
)
from muarc.studies.chen2013.steps import CaseMetrics

__all__ = ["QUICK_COMPARISON", "DesignComparison", "compare_designs", "with_tracking"]

#: grid of the D-G-K design and of the real-parameter analyses (rad/s): D-G-K's
#: mixed-μ steps cost about 1 s per 5 points, so it is coarser than the design grid
DGK_OMEGA = np.geomspace(0.1, 1e5, 41)

#: :func:`compare_designs` settings of ``muarc reproduce --quick``, fewer iterations as
#: for the quick design: one fixed-order D-K iteration (it starts from the reduced
#: design's controller and D-scales), two D-G-K iterations (it starts unscaled)
QUICK_COMPARISON: Mapping[str, int] = {"dk_iterations": 1, "dgk_iterations": 2}


@dataclass(frozen=True)
class DesignComparison:
    """The designs compared (all at the reduced design's ρ).

    Attributes
    ----------
    reduced : MuDesign
        The reduced D-K design (complex uncertainty, the study's controller).
    fixed : tuple of FixedOrderDesign
        Direct fixed-order designs, the order-9 one first.
    dgk : RealUncertaintyDesign or None
        D-G-K design on the real-parameter model (with the reduced design's K on
        that model), None when not run.
    dgk_on_complex : ControllerAnalysis or None
        The D-G-K controller on the complex-only problem (the study's analysis).
    tracking : Mapping
        ``tracking[name][speed]``: C1 measures with each controller
        (names as :meth:`names`).
    timings : Mapping
        Wall time (s) of each design.
    notes : tuple of str
        Why a design has no tracking measures.
    """

    reduced: MuDesign
    fixed: tuple[FixedOrderDesign, ...]
    dgk: RealUncertaintyDesign | None
    dgk_on_complex: Any
    tracking: Mapping[str, Mapping[str, CaseMetrics]] = field(default_factory=dict)
    timings: Mapping[str, float] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    def controllers(self) -> dict[str, Any]:
        """``{name: K (input in m)}`` of every design that produced a controller, for the runs.

        Poles ``0 < Re p <= 1e-5`` rad/s (a near-integrator the H∞ steps may leave on
        the wrong side) are mirrored (:func:`.real_uncertainty.mirror_slow_unstable_poles`).
        """
        out = {"reduced_dk": self.reduced.K}
        for d in self.fixed:
            if d.analysis is not None:
                out[f"fixed_order_{d.order}"] = d.K
        if self.dgk is not None:
            out["dgk_real"] = self.dgk.K
        return {name: mirror_slow_unstable_poles(K)[0] for name, K in out.items()}

    def rows(self) -> list[dict[str, Any]]:
        """One dict per design: order, RS margin, μ_RP (complex and, if analysed, real model)."""
        red = self.reduced
        real = None if self.dgk is None else self.dgk.complex_design
        rows = [_row("reduced_dk", red.order, red.rs_margin, red.mu_rp, real, red.status)]
        for d in self.fixed:
            rows.append(
                _row(f"fixed_order_{d.order}", d.order, d.rs_margin, d.mu_rp, None, d.status)
            )
        if self.dgk is not None:
            a = self.dgk_on_complex
            rows.append(
                _row(
                    "dgk_real", self.dgk.order, a.rs_margin, a.mu_rp, self.dgk.dgk, self.dgk.status
                )
            )
        for r in rows:
            r["tracking"] = {
                sp: {"eM_um": m.eM_um, "eF_um": m.eF_um}
                for sp, m in self.tracking.get(r["name"], {}).items()
            }
        return rows

    def to_json(self) -> dict[str, Any]:
        """results.json's ``"design_comparison"`` (non-finite values left for the writer)."""
        return {
            "rho": float(self.reduced.rho),
            "designs": {r.pop("name"): r for r in self.rows()},
            "timing_s": {k: float(v) for k, v in self.timings.items()},
            "notes": list(self.notes),
        }


def _row(name, order, rs, rp, real: RealModelAnalysis | None, status) -> dict[str, Any]:
    out = {
        "name": name,
        "order": int(order),
        "rs_margin": float(rs),
        "mu_rp": float(rp),
        "status": str(status),
    }
    if real is not None:  # analysed on the real-parameter model too
        out["rs_margin_real_model"] = float(real.rs_margin)
        out["mu_rp_real_model"] = float(real.mu_rp)
    return out


def compare_designs(
    design: MuDesign,
    G=None,
    weights: Mapping | None = None,
    *,
    orders: tuple[int, ...] = (9,),
    dk_iterations: int = 3,
    dgk: bool = True,
    dgk_iterations: int = 3,
    G_unc=None,
    progress: Callable[[str], None] | None = None,
) -> DesignComparison:
    """Fixed-order and D-G-K designs at ``design.rho``, compared with ``design``.

    Parameters
    ----------
    design : MuDesign
        The reduced D-K design (warm start, ρ, grid, D-scales).
    G, weights : optional
        Nominal plant and weight overrides of ``design``.
    orders : tuple of int
        Orders of the direct fixed-order designs (paper: 9).
    dk_iterations, dgk_iterations : int
        D-K iterations of the fixed-order designs; D-G-K iterations.
    dgk : bool
        Run the D-G-K design.
    G_unc : muarc.uncertain.USS, optional
        Real-parameter stage of the D-G-K design (default
        :func:`~muarc.studies.chen2013.real_uncertainty.uncertain_stage`, eq. 7's values).
    progress : callable, optional
        ``progress(message)``.

    Returns
    -------
    DesignComparison

    Examples
    --------
    It runs several μ designs (tens of seconds), so it is not run as a doctest:

    >>> from muarc.studies.chen2013.design import QUICK_SETTINGS, design_mu_controller
    >>> c = compare_designs(design_mu_controller(**QUICK_SETTINGS))  # doctest: +SKIP
    >>> [r["name"] for r in c.rows()]  # doctest: +SKIP
    ['reduced_dk', 'fixed_order_9', 'dgk_real']
    """
    say = progress or (lambda msg: None)
    timings: dict[str, float] = {}
    fixed = []
    for k in orders:
        t0 = time.perf_counter()
        d = design_fixed_order(design, G, weights, order=int(k), dk_iterations=dk_iterations)
        timings[f"fixed_order_{k}"] = time.perf_counter() - t0
        fixed.append(d)
        say(
            f"fixed order {k}: RS margin {d.rs_margin:.3f}, mu_RP {d.mu_rp:.4g}, "
            f"status {d.status} ({timings[f'fixed_order_{k}']:.1f} s)"
        )
    dres, on_complex = None, None
    if dgk:
        t0 = time.perf_counter()
        dres = design_dgk(
            design.K_um,
            design.rho,
            DGK_OMEGA,
            G_unc=G_unc,
            weights=weights,
            max_iter=dgk_iterations,
        )
        on_complex = analyse_controller(
            dres.K, G=G, weights=weights, omega=design.omega, perf_scale=design.rho
        )
        timings["dgk_real"] = time.perf_counter() - t0
        say(
            f"D-G-K (real M, B, k): order {dres.order}, robstab margin {dres.dgk.rs_margin:.3f} "
            f"(reduced D-K: {dres.complex_design.rs_margin:.3f}) ({timings['dgk_real']:.1f} s)"
        )
    notes = [
        f"{name}: {n} pole(s) with 0 < Re p <= 1e-5 rad/s mirrored for the runs on the twin "
        "(the analyses use the controller as designed)"
        for name, n in (
            (f"fixed_order_{d.order}", mirror_slow_unstable_poles(d.K)[1]) for d in fixed
        )
        if n
    ]
    if dres is not None:
        notes += list(dres.notes)
    return DesignComparison(
        design, tuple(fixed), dres, on_complex, timings=timings, notes=tuple(notes)
    )


def with_tracking(
    comp: DesignComparison,
    run: Callable[[Any, str], Any],
    speeds,
    final_window: float,
) -> DesignComparison:
    """``comp`` with C1 measures of every controller at each speed.

    Parameters
    ----------
    comp : DesignComparison
    run : callable
        ``run(K_metres, speed) -> simulation result`` (C1 with that feedback).
    speeds : iterable of str
    final_window : float
        Window of eF (s).

    Returns
    -------
    DesignComparison

    Examples
    --------
    It needs a whole comparison and closed-loop runs, so it is not run as a doctest:

    >>> run = lambda K, sp: run_paper_case("C1", sp, K=K)  # doctest: +SKIP
    >>> c = with_tracking(c, run, ["low"], 0.5)  # doctest: +SKIP
    >>> sorted(c.tracking)  # doctest: +SKIP
    ['dgk_real', 'fixed_order_9', 'reduced_dk']
    """
    out, notes = {}, list(comp.notes)
    for name, K in comp.controllers().items():
        try:
            out[name] = {sp: CaseMetrics.from_run(run(K, sp), final_window) for sp in speeds}
        except MuarcError as exc:  # e.g. a sampled-data controller refused (RHP pole)
            notes.append(f"{name}: not run on the twin: {str(exc)[:200]}")
    return replace(comp, tracking=out, notes=tuple(notes))
