"""The reproduction report: paper-vs-reproduction tables, figures, documents.

Sections follow the paper (Chen, Yao & Wang 2013): identification (§3),
μ-synthesis (§4.2), experiments (§5).  :func:`build_report` reads the typed
records of :mod:`muarc.studies.chen2013.steps`; :func:`comparison_rows` reads
the content of a ``results.json`` (so it can be rebuilt from the file).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import control as ct
import numpy as np

from muarc.report.document import Figure, Section, Table, write_documents
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.report_designs import comparison_section
from muarc.studies.chen2013.report_experiments import (
    TRAJECTORY_SENSITIVITY,
    experiments_section,
)
from muarc.studies.chen2013.report_experiments import fmt as _f

__all__ = ["TRAJECTORY_SENSITIVITY", "build_report", "comparison_rows"]


def _resp(sys: ct.LTI, w: np.ndarray) -> np.ndarray:
    return np.asarray(ct.frequency_response(sys, w).complex).reshape(-1)


def _verdict(ours: float | None, theirs: float, rel: float) -> str:
    if ours is None or not np.isfinite(ours):
        return "not measured"
    dev = abs(ours - theirs) / abs(theirs)
    return f"matches ({100 * dev:.1f} % off)" if dev <= rel else f"differs ({100 * dev:.0f} %)"


def comparison_rows(results: dict[str, Any]) -> list[list[str]]:
    """Rows ``[quantity, paper, reproduction, verdict]`` of the side-by-side table.

    ``results`` is the content of ``results.json``.

    Parameters
    ----------
    results : dict
        Content of ``results.json`` (identification, design, paper controller, cases).

    Returns
    -------
    list of list of str

    Examples
    --------
    It needs the ``results.json`` of a whole study, so it is not run as a doctest:

    >>> import json
    >>> from muarc.studies.chen2013.report import comparison_rows
    >>> rows = comparison_rows(json.load(open("muarc-report/results.json")))  # doctest: +SKIP
    >>> rows[0][:2]  # doctest: +SKIP
    ['anti-resonance ωar (rad/s), eq. 7', '285.5']
    """
    i, d, pc = results["identification"], results["design"], results["paper_controller"]
    rows = [
        ["anti-resonance ωar (rad/s), eq. 7", "285.5", _f(i["omega_ar"], 1),
         _verdict(i["omega_ar"], 285.5, 0.02)],
        ["resonance ωr (rad/s), eq. 7 (printed 476.5, a typo for sqrt(2.186e5))", "467.5",
         _f(i["omega_r"], 1), _verdict(i["omega_r"], 467.5, 0.02)],
        ["M, frequency domain (G1)", "0.56", _f(i["M_fd"]),
         _verdict(i["M_fd"], 0.56, 0.05) + "; twin uses M = 0.61"],
        ["B, frequency domain (G1)", "12.3", _f(i["B_fd"], 2), _verdict(i["B_fd"], 12.3, 0.1)],
        ["M, time domain", "0.61", _f(i["M"]), _verdict(i["M"], 0.61, 0.05)],
        ["B, time domain", "0.23", _f(i["B"]), _verdict(i["B"], 0.23, 0.05)],
        ["Af, time domain", "0.15", _f(i["Af"]), _verdict(i["Af"], 0.15, 0.05)],
        ["RS margin of the mu design, on the identified G1·G2", "1.13", _f(d["rs_margin"]),
         "meets the target" if d["rs_margin"] >= d["rs_target"] else "below the target"],
        ["RS margin of the mu design, on eq. 7's printed G1·G2", "1.13",
         _f(d["rs_margin_on_paper_model"]),
         "meets the target" if d["rs_margin_on_paper_model"] >= d["rs_target"]
         else "below the target"],
        ["controller order", "9", str(d["order"]), "ok" if d["order"] <= 9 else "higher"],
        ["RS margin of the printed K (eq. 20), printed weights, on eq. 7's printed G1·G2",
         "1.13", _f(pc["rs_margin_on_paper_model"]),
         _verdict(pc["rs_margin_on_paper_model"], 1.13, 0.02)
         + " (the printed coefficients or weights are not those designed with)"],
        ["RS margin of the printed K (eq. 20), printed weights, on the identified G1·G2",
         "1.13", _f(pc["rs_margin"]), _verdict(pc["rs_margin"], 1.13, 0.02)],
    ]  # fmt: skip
    low = results["experiments"].get("low")
    if low:
        for c in ("C1", "C2"):
            for k in ("eM_um", "eF_um"):
                pub = paper.PUBLISHED_TABLE1_LOW[c][k]
                ours = low[c][k]
                rows.append(
                    [
                        f"Table 1, low speed, {c} {k[:2]} (µm)",
                        f"{pub}",
                        _f(ours, 1),
                        _verdict(ours, pub, 0.1),
                    ]
                )
    return rows


_VARIANT_LABELS = {
    "paper_model": "paper's G1 G2 (eq. 7), paper's wunc",
    "data_weight": "identified G1 G2, data-driven wunc",
    "paper_weight": "identified G1 G2, paper's wunc",
}

_STATUS_TEXT = {
    "ok": "ok",
    "ok_rho_stepped_down": "ok (rho stepped down after the reduction)",
    "rho_at_upper_bound": "rho at its search bound 1e3: the RS target never became active",
}


def _status(s: str) -> str:
    return _STATUS_TEXT.get(s, s)


def _variants_table(variants) -> Table:
    rows = [
        [
            _VARIANT_LABELS.get(v.name, v.name),
            _f(v.perf_scale, 4),
            _f(v.rs_margin),
            _f(v.mu_np, 4),
            "-" if v.order is None else str(v.order),
            _status(v.status),
        ]
        for v in variants
    ]
    return Table(
        "Design variants (same settings)",
        ["nominal model, uncertainty weight", "rho", "RS margin", "mu_NP", "order", "status"],
        rows,
        note="A search that ends at the upper end of its interval (rho = 1e3) says so: that "
        "weight admits every performance scale tried, and mu_NP is then about 100·rho.",
    )


class _Context(NamedTuple):
    """What every section of :func:`build_report` reads."""

    folder: Path
    study: Any
    results: dict[str, Any]
    twin: Any
    cfg: Any
    nulls: dict[str, str]


def build_report(folder: Path, study: Any, *, twin: Any, cfg: Any) -> tuple[Path, Path]:
    """Write all figures and ``report.html`` / ``report.md`` into ``folder``.

    Parameters
    ----------
    folder : Path
        Destination (the staging folder of ``muarc reproduce``).
    study : muarc.studies.chen2013.steps.StudyResults
    twin : DigitalTwin
    cfg : ReproduceConfig

    Returns
    -------
    html, md : Path
        ``report.html`` and ``report.md``.

    Examples
    --------
    It needs the results of a whole study (:func:`muarc.studies.chen2013.reproduce.reproduce`),
    so it is not run as a doctest:

    >>> from muarc.studies.chen2013.report import build_report
    >>> html, md = build_report(out, study, twin=twin, cfg=cfg)  # doctest: +SKIP
    >>> html.name, md.name  # doctest: +SKIP
    ('report.html', 'report.md')
    """
    from muarc.outputs import strict_json

    folder = Path(folder)
    results = study.to_json()
    _, nulls = strict_json(results, reasons=study.null_reasons())
    ctx = _Context(folder, study, _clean(results), twin, cfg, nulls)
    sections = [
        _section_summary(ctx),
        _section_identification(ctx),
        _section_design(ctx),
        experiments_section(ctx),
    ]
    if getattr(study.design, "comparison", None) is not None:
        sections.append(_section_comparison(ctx))
    sections.append(_section_timing(ctx))
    return write_documents(folder, "muarc: reproduction of Chen, Yao & Wang (2013)", sections)


def _section_summary(ctx: _Context) -> Section:
    """The summary: the verdict in words and the paper-vs-reproduction table."""
    results = ctx.results
    cfg = ctx.cfg
    nulls = ctx.nulls
    ds = ctx.study.design
    ex = ctx.study.experiments
    dz = ds.design
    d = results["design"]
    pc = results["paper_controller"]
    win = all(
        m["C1"].eM_um < m["C2"].eM_um and m["C1"].eF_um < m["C2"].eF_um
        for m in ex.metrics.values()
    )
    summary = [
        "The study of Chen, Yao & Wang (IFAC Mechatronics 2013) run end to end on the "
        "muarc digital twin of the linear-motor stage"
        + (" (quick mode: coarser grids, shorter runs)." if cfg.quick else "."),
        f"C1 (mu feedback + adaptive feedforward) "
        f"{'beats' if win else 'does not beat'} C2 (PID + static feedforward) in eM "
        f"and eF at every speed run. The synthesised controller has order {d['order']} "
        f"and robust-stability margin {d['rs_margin']:.3f} on the identified G1·G2 "
        f"({d['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1·G2; target "
        f"{d['rs_target']}).",
        f"The printed controller of eq. 20 with the printed weights has margin "
        f"{pc['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1·G2 and "
        f"{pc['rs_margin']:.3f} on the identified G1·G2; the paper reports "
        f"{pc['published_rs_margin']}.",
        "Where the paper's numbers are not matched the table says so; the twin is a "
        "simulation derived from the paper's models, not the authors' hardware.",
    ]
    if dz.status != "ok":
        summary.append(f"Design status: {_status(dz.status)}.")
    if nulls:
        summary.append(
            "Values written as null in results.json (not finite): "
            + "; ".join(f"{k}: {why}" for k, why in nulls.items())
            + "."
        )
    return Section(
        "Summary",
        paragraphs=summary,
        tables=[
            Table(
                "Paper vs reproduction",
                ["quantity", "paper", "reproduction", "verdict"],
                comparison_rows(results),
            )
        ],
    )


def _section_identification(ctx: _Context) -> Section:
    """§3: the measured FRF against the fit, and the uncertainty weights."""
    from muarc.report import figures as fig

    folder = ctx.folder
    results = ctx.results
    twin = ctx.twin
    ident = ctx.study.ident
    idr = ident.raw
    w = np.geomspace(1.0, 3e4, 600)
    frf = idr.frf
    w_meas = np.asarray(frf.omega)
    # python-control >= 0.10.1 calls the response data "frdata" ("fresp" before)
    h_meas = np.asarray(frf.frdata if hasattr(frf, "frdata") else frf.fresp).reshape(-1)
    coh = getattr(getattr(idr, "measurement", None), "coherence", None)
    p1 = fig.plot_frf(
        folder / "fig_frf.png",
        w_meas,
        h_meas,
        w,
        {
            "fitted P = G1 G2 G3": _resp(idr.P, w),
            "paper's P (eq. 7)": _resp(paper.P(), w),
            "twin linearisation": _resp(twin.linearize(), w),
        },
        reference=("the fitted P", _resp(idr.P, w_meas)),
        coherence=None if coh is None else np.asarray(coh),
    )
    wunc_paper = np.abs(_resp(paper.weights()["wunc"], w))
    wdata = np.abs(_resp(idr.weight.tf, w))
    rel = np.abs(_resp(twin.linearize(), w) / _resp(idr.stage.nominal, w) - 1)
    p2 = fig.plot_magnitudes(
        folder / "fig_weights.png",
        w,
        {
            "|wunc| paper: 2(G3 - 1)": wunc_paper,
            "|w| data-driven fit": wdata,
            "true relative error |P_twin/G - 1|": rel,
        },
        ylabel="magnitude (dB, relative: 0 dB = 100 %)",
        title="Multiplicative uncertainty weights about the nominal G = G1 G2",
    )
    i = results["identification"]
    return Section(
        "1. Identification (paper §3, eqs. 6-7)",
        paragraphs=[
            f"Closed-loop multisine on {i['n_lines']} lines; indirect FRF estimate; "
            f"structured fit G1·G2·G3 with fit {i['fit_percent']:.1f} % and maximum error "
            f"{i['fit_max_error_db']:.2f} dB / {i['fit_max_error_deg']:.1f}° against the twin's "
            f"linearisation over 10-2000 rad/s.",
            f"B from the frequency domain ({i['B_fd']:.2f}) is far above B from the time domain "
            f"({i['B']:.3f}), as in the paper. The twin explains it: around rest the arctan "
            f"Coulomb term acts as a viscous term of slope Af·β "
            f"({twin.params.Af:.2f} × {twin.params.beta:.1f} = "
            f"{twin.params.Af * twin.params.beta:.2f}).",
        ],
        figures=[
            Figure(
                p1.name,
                "Measured FRF of the twin (black points), the fitted model, the paper's P "
                "and the twin's linearisation (cf. the paper's Fig. 2); residual of the "
                "measurement against the fit, and the coherence of each line.",
            ),
            Figure(
                p2.name,
                "Uncertainty weights (magnitude): the paper's 2(G3 - 1) and the weight "
                "fitted to the data, with the twin's true relative error.",
            ),
        ],
    )


def _section_design(ctx: _Context) -> Section:
    """§4.2: μ figures, D-K history, loop shapes, the design tables."""
    figures = [*_mu_figures(ctx), *_loop_figures(ctx)]
    d, pc = ctx.results["design"], ctx.results["paper_controller"]
    dz = ctx.study.design.design
    return Section(
        "2. mu-synthesis (paper §4.2, Fig. 3, eqs. 19-20)",
        paragraphs=[
            "Nominal model G = G1·G2 from the identification; weights of eq. 19. The printed "
            "weights are not normalised (nominal performance alone cannot go below 100), so the "
            "performance channels are scaled by rho and rho is bisected for the best design "
            f"whose robust-stability margin 1/mu_RS stays >= {d['rs_target']}.",
            f"Chosen rho = {d['perf_scale']:.4g} (status: {_status(dz.status)}); D-K "
            f"controller of order {d['full_order']} reduced to {d['order']} states; the margin "
            f"was re-checked after the reduction ({d['rs_margin']:.3f} on the identified "
            f"G1·G2). On eq. 7's printed G1·G2 the same controller has margin "
            f"{d['rs_margin_on_paper_model']:.3f}; with the data-driven weight "
            f"{d['rs_margin_with_data_weight']:.3f}. Closed loop with the full twin "
            f"linearisation: {'stable' if d['stable_on_twin'] else 'UNSTABLE'}.",
            f"The printed controller (eq. 20), printed weights: margin "
            f"{pc['rs_margin_on_paper_model']:.3f} on eq. 7's printed G1·G2 and "
            f"{pc['rs_margin']:.3f} on the identified G1·G2 (mu_RS = {pc['mu_rs']:.3f} at "
            f"{pc['omega_rs']:.0f} rad/s); the paper reports {pc['published_rs_margin']}.",
        ],
        tables=_design_tables(ctx),
        figures=figures,
    )


def _mu_figures(ctx: _Context) -> list[Figure]:
    """The μ curves: robust stability of both controllers, then NP / RP of the design."""
    from muarc.report import figures as fig

    folder = ctx.folder
    d = ctx.results["design"]
    ds = ctx.study.design
    dz = ds.design
    rep = ds.final.report
    pk, pkp = ds.paper_K.report, ds.paper_K_on_paper_G.report
    p3 = fig.plot_mu(
        folder / "fig_mu.png",
        {
            "RS, printed K (eq. 20), eq. 7's G1 G2": (pkp.omega, pkp.rs_upper, None),
            "RS, printed K (eq. 20), identified G1 G2": (pk.omega, pk.rs_upper, pk.rs_lower),
            "RS, mu design, identified G1 G2": (rep.omega, rep.rs_upper, rep.rs_lower),
        },
        target=float(d["rs_target"]),
        zoom=(800.0, 3000.0),
        title="Robust stability: mu of the uncertainty channel (margin = 1/peak)",
    )
    floor = 100.0 * dz.rho  # |wu(0) wd(0)| = 100: nominal performance floor (eq. 19), scaled
    p3b = fig.plot_mu(
        folder / "fig_mu_rp.png",
        {
            "NP, mu design (rho-scaled)": (rep.omega, rep.np_curve, None),
            "RP, mu design (rho-scaled)": (rep.omega, rep.rp_upper, rep.rp_lower),
        },
        floor=(f"NP floor 100·rho = {floor:.3g} (printed weights, eq. 19)", floor),
        title=f"Robust and nominal performance of the design (rho = {dz.rho:.3g})",
    )
    return [
        Figure(
            p3.name,
            "mu of the uncertainty channel (log axis): the design and the printed "
            "controller, with mu = 1 and the RS target 1/1.13 marked.",
        ),
        Figure(
            p3b.name,
            "Robust (RP) and nominal (NP) performance of the design (log axis): both "
            "sit on the floor 100·rho set by the printed weights, far above mu = 1.",
        ),
    ]


def _loop_figures(ctx: _Context) -> list[Figure]:
    """The D-K iteration history and the loop shapes with the fitted plant."""
    from muarc.report import figures as fig
    from muarc.report import loopfigures as loopfig

    folder = ctx.folder
    d = ctx.results["design"]
    dz = ctx.study.design.design
    idr = ctx.study.ident.raw
    floor = 100.0 * dz.rho  # |wu(0) wd(0)| = 100: nominal performance floor (eq. 19), scaled
    p4 = fig.plot_dk_history(
        folder / "fig_dk.png",
        [
            (
                f"rho = {dz.rho:.3g}",
                [it.mu_peak for it in dz.musyn_history],
                [it.gamma for it in dz.musyn_history],
            ),
        ],
        floor=(f"NP floor 100·rho = {floor:.3g}", floor),
        title="D-K iteration history of the chosen design",
    )
    wb = np.geomspace(1.0, 1e5, 800)
    P_fit = _resp(idr.P, wb)
    p5 = loopfig.plot_loop(
        folder / "fig_bode.png",
        wb,
        {"P fitted (G1 G2 G3)": P_fit, "P twin linearisation": _resp(ctx.twin.linearize(), wb)},
        {"K designed": _resp(dz.K, wb), "K printed, eq. 20": _resp(paper.K_paper(), wb)},
        plant=P_fit,
        wunc=_resp(paper.weights()["wunc"], wb),
        rs_target=float(d["rs_target"]),
        title="Loop with the fitted plant: margins, S, and T against 1/|wunc|",
    )
    return [
        Figure(p4.name, "Peak mu and gamma per D-K iteration, with the floor 100·rho."),
        Figure(
            p5.name,
            "Plant, controllers, loop gain with phase and gain margins, sensitivity S "
            "and complementary sensitivity T against 1/|wunc| (robust stability "
            "needs |T| < 1/|wunc|).",
        ),
    ]


def _design_tables(ctx: _Context) -> list[Table]:
    """The design summary, the performance-scale search and the design variants."""
    d, pc = ctx.results["design"], ctx.results["paper_controller"]
    ds = ctx.study.design
    dz = ds.design
    rho_rows = [
        [
            _f(t.rho, 4),
            _f(t.rs_margin),
            _f(t.mu_rs),
            _f(t.mu_np, 4),
            "yes" if t.feasible else "no",
            str(t.controller_order),
        ]
        for t in dz.rho_history
    ]
    return [
        Table(
            "Design summary (identified G1·G2 unless stated)",
            ["quantity", "mu design", "printed K (eq. 20)"],
            [
                ["mu_RS (peak)", _f(d["mu_rs"]), _f(pc["mu_rs"])],
                ["RS margin 1/mu_RS", _f(d["rs_margin"]), _f(pc["rs_margin"])],
                [
                    "RS margin on eq. 7's printed G1·G2",
                    _f(d["rs_margin_on_paper_model"]),
                    _f(pc["rs_margin_on_paper_model"]),
                ],
                [
                    "mu_NP (rho-scaled for the design)",
                    _f(d["mu_np"], 4),
                    _f(pc["mu_np"], 4),
                ],
                ["mu_RP (rho-scaled)", _f(d["mu_rp"], 4), "n/a"],
                ["order", str(d["order"]), "9"],
            ],
        ),
        Table(
            "Performance-scale search",
            ["rho", "RS margin", "mu_RS", "mu_NP", "meets target", "order"],
            rho_rows,
        ),
        _variants_table(ds.variants),
    ]


def _section_timing(ctx: _Context) -> Section:
    """Wall time of each step."""
    results = ctx.results
    return Section(
        "Timing",
        tables=[
            Table(
                "Wall time per step (s)",
                ["step", "seconds"],
                [[k, f"{v:.2f}"] for k, v in results["timing_s"].items()]
                or [["(written in results.json)", ""]],
            )
        ],
    )


def _section_comparison(ctx: _Context) -> Section:
    """The compared designs (fixed order, D-G-K): :mod:`.report_designs`."""
    study, results = ctx.study, ctx.results
    return comparison_section(
        ctx.folder,
        study.design.comparison,
        rs_target=float(results["design"]["rs_target"]),
        speeds=list(study.experiments.runs),
    )


def _clean(o: Any) -> Any:
    """Non-finite floats as None (what results.json holds)."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, float) and not np.isfinite(o):
        return None
    return o
