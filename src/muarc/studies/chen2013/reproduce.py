"""``muarc reproduce``: the paper's study end to end on the digital twin.

Steps (Chen, Yao & Wang 2013, §3–5), each returning a frozen record of
:mod:`muarc.studies.chen2013.steps`:

1. identification of the twin (§3: multisine FRF in closed loop, structured fit
   of eq. 7, time-domain least squares of eq. 1, data-driven uncertainty
   weight) -> :class:`IdentStep`;
2. μ design on the identified nominal model G1 G2 with the weights of eq. 19
   (§4.2): performance-scale search for the best design with 1/μ_RS >= 1.13,
   D-K iteration, reduction to <= 9 states with the margin re-checked; the
   same analysis of the printed controller of eq. 20; next to it, at the same
   ρ, a directly designed order-9 controller (fixed-order K-steps) and a D-G-K
   design with real mass, damping and bearing stiffness
   (:mod:`muarc.studies.chen2013.comparison`) -> :class:`DesignStep`;
3. experiments C1 (μ + ARC), C2 (PID + static feedforward) and C1 with the
   printed K at low (0.4 m/s) and high (1 m/s) speed on the twin (§5)
   -> :class:`ExperimentStep`;
4. report: ``report.html``, ``report.md``, ``results.json`` (strict JSON,
   :meth:`StudyResults.to_json`) and figures, through
   :func:`muarc.outputs.output_folder`: the target is checked before any work,
   written to a temporary sibling and moved into place at the end; nothing
   muarc did not write is ever deleted.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import control as ct
import numpy as np

from muarc.outputs import check_output_dir, output_folder
from muarc.plant.twin import DigitalTwin
from muarc.progress import Progress
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.config import ReproduceConfig, load_config
from muarc.studies.chen2013.steps import (
    CaseMetrics,
    DesignStep,
    DesignVariant,
    ExperimentStep,
    IdentStep,
    StudyResults,
    ThetaSummary,
)
from muarc.studies.chen2013.twin import default_twin

__all__ = ["ReproduceResult", "reproduce"]

#: the label of every controller of the study, as the terminal and the report show it
CASE_LABELS = {
    "C1": "C1 (mu design + ARC)",
    "C2": "C2 (PID + static FF)",
    "C1_paperK": "C1 with printed K (eq. 20)",
}


def _num(x: Any, width: int, prec: int) -> str:
    """``x`` right-aligned with ``prec`` decimals, or ``n/a`` for a null / non-finite value."""
    if x is None or not np.isfinite(x):
        return f"{'n/a':>{width}}"
    return f"{x:{width}.{prec}f}"


@dataclass(frozen=True)
class ReproduceResult:
    """What :func:`reproduce` wrote and measured.

    Attributes
    ----------
    out_dir : Path
        The report folder.
    report_html, report_md, results_json : Path
        The three documents.
    results : dict
        The content of ``results.json`` (non-finite values as None).
    study : StudyResults
        The typed records of every step.
    """

    out_dir: Path
    report_html: Path
    report_md: Path
    results_json: Path
    results: dict[str, Any]
    study: StudyResults | None = None

    def summary_text(self) -> str:
        """A short plain-text summary table (for the terminal)."""
        r = self.results
        d, pc, i = r["design"], r["paper_controller"], r["identification"]
        status = d.get("status", "ok")
        lines = [
            "",
            f"mu design: order {d['order']}, rho = {d['perf_scale']:.3g}, "
            f"mu_RS {d['mu_rs']:.3f}, mu_NP {d['mu_np']:.3g}, mu_RP {d['mu_rp']:.3g}"
            + ("" if status == "ok" else f"; status {status}"),
            f"  RS margin (target {d['rs_target']}): {d['rs_margin']:.3f} on the identified "
            f"G1*G2, {d['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1*G2",
            f"printed K (eq. 20), printed weights (paper reports {pc['published_rs_margin']}):",
            f"  RS margin {pc['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1*G2, "
            f"{pc['rs_margin']:.3f} on the identified G1*G2",
            f"identification: M = {i['M']:.4f}, B = {i['B']:.4f}, Af = {i['Af']:.4f}, "
            f"fit max error {i['fit_max_error_db']:.2f} dB",
        ]
        for name, v in r["design_variants"].items():
            if v.get("status", "").startswith("failed") or v.get("status") == "ok":
                continue
            lines.append(f"design variant {name}: status {v['status']}")
        lines += [
            "",
            f"{'speed':<6}{'controller':<28}{'eM um':>8}{'eF um':>8}{'eS um':>8}"
            f"{'L2e um':>8}{'L2u':>7}",
        ]
        for speed, cases in r["experiments"].items():
            for name, m in cases.items():
                lines.append(
                    f"{speed:<6}{CASE_LABELS.get(name, name):<28}{_num(m['eM_um'], 8, 1)}"
                    f"{_num(m['eF_um'], 8, 1)}{_num(m['eS_um'], 8, 2)}"
                    f"{_num(m['L2e_um'], 8, 2)}{_num(m['L2u'], 7, 3)}"
                )
        for key, why in r.get("null_values", {}).items():
            lines.append(f"note: {key} is null: {why}")
        lines.append(f"\ntotal time {r['timing_s']['total']:.1f} s")
        return "\n".join(lines)


def _freq(sys: ct.LTI, omega: np.ndarray) -> np.ndarray:
    return np.asarray(ct.frequency_response(sys, omega).complex).reshape(-1)


def _step_identification(cfg: ReproduceConfig, twin: DigitalTwin, prog: Progress) -> IdentStep:
    from muarc.studies.chen2013.identification import identify_twin

    idr = identify_twin(
        twin,
        rng=np.random.default_rng(cfg.ident.seed),
        quick=cfg.quick,
        n_periods=cfg.ident.periods,
        velocity_target=cfg.ident.velocity_target,
        progress=prog.info,
    )
    band = (10.0, 2000.0)
    w = np.geomspace(*band, 300)
    ratio = _freq(idr.P, w) / _freq(twin.linearize(), w)
    st = idr.stage
    step = IdentStep(
        raw=idr,
        M=float(idr.M),
        B=float(idr.B),
        Af=float(idr.Af),
        Fdis=float(idr.Fdis),
        M_fd=float(st.M_fd),
        B_fd=float(st.B_fd),
        omega_ar=float(st.omega_ar),
        omega_r=float(st.omega_r),
        lag_pole=float(st.lag_pole),
        fit_percent=float(st.fit_percent),
        fit_max_error_db=float(np.max(np.abs(20 * np.log10(np.abs(ratio))))),
        fit_max_error_deg=float(np.max(np.abs(np.degrees(np.angle(ratio))))),
        fit_band_rad_s=band,
        n_lines=len(idr.frf.omega),
        weight_order=int(idr.weight.order),
        crest_factor=float(getattr(idr.excitation, "crest_factor", float("nan"))),
    )
    prog.info(
        f"M = {step.M:.4f}, B = {step.B:.4f}, Af = {step.Af:.4f} (time domain); "
        f"M_fd = {step.M_fd:.3f}, B_fd = {step.B_fd:.2f} (frequency domain)"
    )
    return step


def _step_design(cfg: ReproduceConfig, ident: IdentStep, prog: Progress) -> DesignStep:
    from muarc.studies.chen2013.design import analyse_controller, design_mu_controller

    d = cfg.design
    idr = ident.raw
    omega = np.geomspace(d.omega_min, d.omega_max, d.n_omega)
    weights = paper.weights()
    if d.use_data_weight:
        weights = {**weights, "wunc": idr.weight.tf}
    G = idr.stage.nominal

    def _cb(stage: str, info: dict) -> None:
        prog.info(
            f"{stage}: "
            + ", ".join(
                f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in info.items()
            )
        )

    common = {
        "rs_target": d.rs_target,
        "max_order": d.max_order,
        "omega": omega,
        "dk_iterations": d.dk_iterations,
        "d_order": d.d_order,
        "rho_iterations": d.rho_iterations,
    }
    design = design_mu_controller(G=G, weights=weights, progress=_cb, **common)
    if design.status != "ok":
        prog.info(f"design status: {design.status}")
    variants = _design_variants(d.use_data_weight, G, weights, idr.weight.tf, common, prog)
    # robust_report refines the grid around lightly damped closed-loop poles, so the
    # curves show the narrow RS peak of G3's modes near 1330 rad/s
    final = analyse_controller(design.K, G=G, weights=weights, omega=omega, perf_scale=design.rho)
    data_weights = {**paper.weights(), "wunc": idr.weight.tf}
    comparison = _step_comparison(design, G, weights, idr.stage, prog, quick=cfg.quick)
    return DesignStep(
        design=design,
        final=final,
        # the printed controller of eq. 20 on the identified problem and on eq. 7's model
        paper_K=analyse_controller(paper.K_paper(), G=G, weights=paper.weights(), omega=omega),
        paper_K_on_paper_G=analyse_controller(paper.K_paper(), omega=omega),
        design_on_paper_G=analyse_controller(design.K, omega=omega, perf_scale=design.rho),
        design_data_weight=analyse_controller(design.K, G=G, weights=data_weights, omega=omega),
        variants=variants,
        omega=omega,
        rs_target=float(d.rs_target),
        weight="data-driven" if d.use_data_weight else "paper eq. 19",
        comparison=comparison,
    )


def _design_variants(
    use_data_weight: bool, G: Any, weights: dict, wunc_data: Any, common: dict, prog: Progress
) -> tuple[DesignVariant, ...]:
    """The same design on eq. 7's printed G1 G2 and with the other uncertainty weight."""
    from muarc.studies.chen2013.design import MuDesignError, design_mu_controller

    # for comparison: the same design on the paper's printed G1 G2, and with the
    # other uncertainty weight (data-driven vs the paper's 2 (G3 - 1))
    other_w = paper.weights() if use_data_weight else {**weights, "wunc": wunc_data}
    cases = {
        "paper_model": (None, paper.weights()),
        "paper_weight" if use_data_weight else "data_weight": (G, other_w),
    }
    variants = []
    for name, (g_v, w_v) in cases.items():
        try:
            alt = design_mu_controller(G=g_v, weights=w_v, **common)
        except MuDesignError as exc:
            variants.append(DesignVariant(name, f"failed: {exc}"))
            continue
        variants.append(
            DesignVariant(
                name,
                alt.status,
                perf_scale=float(alt.rho),
                rs_margin=float(alt.rs_margin),
                mu_np=float(alt.mu_np),
                order=int(alt.order),
                stable_on_twin=bool(alt.stable_on_twin),
            )
        )
        prog.info(
            f"variant {name}: rho {alt.rho:.4g}, RS margin {alt.rs_margin:.3f}, "
            f"status {alt.status}"
        )
    return tuple(variants)


def _step_comparison(
    design: Any, G: Any, weights: Any, stage: Any, prog: Progress, *, quick: bool = False
) -> Any:
    """The direct fixed-order and the D-G-K designs next to the reduced one (at its rho).

    The real-parameter model takes the identified mass and damping of G1 (eq. 7's G2);
    ``quick`` runs fewer iterations (:data:`.comparison.QUICK_COMPARISON`).
    """
    from muarc.studies.chen2013.comparison import QUICK_COMPARISON, compare_designs
    from muarc.studies.chen2013.real_uncertainty import uncertain_stage

    G_unc = uncertain_stage(M=float(stage.M_fd), B=float(stage.B_fd))
    settings = QUICK_COMPARISON if quick else {}
    return compare_designs(design, G, weights, G_unc=G_unc, progress=prog.info, **settings)


def _step_experiments(
    cfg: ReproduceConfig, design_step: DesignStep, twin: DigitalTwin, prog: Progress
) -> tuple[DesignStep, ExperimentStep]:
    """C1 / C2 / C1 with the printed K; C1 with each compared design (into ``design_step``)."""
    from muarc.studies.chen2013.cases import run_paper_case
    from muarc.studies.chen2013.comparison import with_tracking

    K_design = design_step.design.K

    ex = cfg.experiments
    runs: dict[str, dict[str, Any]] = {}
    metrics: dict[str, dict[str, CaseMetrics]] = {}
    theta: dict[str, ThetaSummary] = {}
    M_true = twin.params.M + twin.params.load_mass
    for speed in ex.speeds:
        runs[speed], metrics[speed] = {}, {}
        for label, ctrl, K in (
            ("C1", "C1", K_design),
            ("C2", "C2", None),
            ("C1_paperK", "C1", None),
        ):
            kw: dict[str, Any] = {"duration": ex.duration_s, "twin": twin}
            if K is not None:
                kw["K"] = K
            t0 = time.perf_counter()
            res = run_paper_case(ctrl, speed, **kw)
            runs[speed][label] = res
            m = metrics[speed][label] = CaseMetrics.from_run(res, ex.final_window_s)
            prog.info(
                f"{speed:<4} {label:<9} eM {m.eM_um:6.1f} um  eF {m.eF_um:6.1f} um  "
                f"({time.perf_counter() - t0:.2f} s)"
            )
        th = np.asarray(runs[speed]["C1"].theta_hat)
        theta[speed] = ThetaSummary(
            theta_final=tuple(float(v) for v in th[-1]),
            M_error_percent=float(100 * abs(th[-1, 0] - M_true) / M_true),
        )
    if design_step.comparison is not None:
        # C1 with each compared controller (the cases above are not changed)
        design_step = replace(
            design_step,
            comparison=with_tracking(
                design_step.comparison,
                lambda K, sp: run_paper_case("C1", sp, K=K, duration=ex.duration_s, twin=twin),
                ex.speeds,
                ex.final_window_s,
            ),
        )
    return design_step, ExperimentStep(
        runs=runs,
        metrics=metrics,
        theta=theta,
        duration_s=float(ex.duration_s),
        final_window_s=float(ex.final_window_s),
    )


def reproduce(
    cfg: ReproduceConfig | None = None,
    out_dir: str | os.PathLike = "muarc-report",
    *,
    verbose: bool = True,
    twin: DigitalTwin | None = None,
    force: bool = False,
) -> ReproduceResult:
    """Run the paper's study on the twin and write the report.

    Parameters
    ----------
    cfg : ReproduceConfig, optional
        Settings (default: :func:`load_config` defaults, i.e. the paper).
    out_dir : str or path-like
        Report folder. Checked before any work (see
        :func:`muarc.outputs.check_output_dir`): it must be new, empty, or a
        previous muarc report (replaced only with ``force=True``, and then
        only the files its manifest lists).
    verbose : bool
        Progress lines (step names and timings) on stderr.
    twin : DigitalTwin, optional
        The stage to run on (default: the documented twin).
    force : bool
        Replace a previous muarc report in ``out_dir``.

    Returns
    -------
    ReproduceResult

    Raises
    ------
    muarc.outputs.OutputError
        ``out_dir`` refused or not writable (raised before any work).

    Examples
    --------
    The whole study (identification, μ design, all cases) takes minutes, so it is
    not run as a doctest:

    >>> from muarc.studies.chen2013.config import ReproduceConfig
    >>> from muarc.studies.chen2013.reproduce import reproduce
    >>> res = reproduce(ReproduceConfig(), "muarc-report", verbose=False)  # doctest: +SKIP
    >>> res.report_html.name  # doctest: +SKIP
    'report.html'
    """
    from muarc.studies.chen2013.report import build_report

    cfg = load_config() if cfg is None else cfg
    plan = check_output_dir(out_dir, force=force, kind="reproduce")
    twin = default_twin() if twin is None else twin
    prog = Progress(4, verbose=verbose)
    prog.info(f"muarc reproduce{' --quick' if cfg.quick else ''} -> {plan.path}")
    # the staging folder is created now, so an unwritable parent fails before any work
    with output_folder(plan.path, force=force, kind="reproduce", plan=plan) as out:
        with prog.step("identification", "identification of the twin (multisine FRF, LS)"):
            ident = _step_identification(cfg, twin, prog)
        with prog.step("design", "mu design (rho search, D-K, reduction)"):
            design = _step_design(cfg, ident, prog)
        with prog.step("experiments", "experiments C1 / C2 / C1 with printed K"):
            design, exps = _step_experiments(cfg, design, twin, prog)
        p = twin.params
        study = StudyResults(
            version=__import__("muarc").__version__,
            quick=cfg.quick,
            ident=ident,
            design=design,
            experiments=exps,
            twin={"M": p.M, "B": p.B, "Af": p.Af, "Fdis": p.Fdis, "beta": p.beta},
            published_rs_margin=paper.RS_MARGIN_PUBLISHED,
            published_table1_low=paper.PUBLISHED_TABLE1_LOW,
            timings=dict(prog.timings),  # the report step is added below
        )
        with prog.step("report", "figures and report"):
            build_report(out.path, study, twin=twin, cfg=cfg)
        study = _replace_timings(study, {**prog.timings, "total": prog.total})
        results = _write_results(out, study)
    return ReproduceResult(
        out_dir=plan.path,
        report_html=plan.path / "report.html",
        report_md=plan.path / "report.md",
        results_json=plan.path / "results.json",
        results=results,
        study=study,
    )


def _replace_timings(study: StudyResults, timings: dict[str, float]) -> StudyResults:
    return replace(study, timings=timings)


def _write_results(out: Any, study: StudyResults) -> dict[str, Any]:
    """Write results.json as strict JSON; returns its parsed content."""
    from muarc.outputs import strict_json

    data = study.to_json()
    _, nulls = strict_json(data, reasons=study.null_reasons())
    data["null_values"] = nulls  # every null of the file, with the reason
    text, _ = strict_json(data, reasons=study.null_reasons())
    out.write_text("results.json", text)
    return json.loads(text)
