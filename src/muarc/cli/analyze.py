"""``muarc analyze``: mu, margins and weighted sensitivities of a controller on a model.

By default the weights, structure, rho and design plant are the ones the controller
file records (``muarc design`` writes them): the analysis is that of the design's
own loop, and its margins are those of the controller that runs (``K_discrete`` on
the sampled model with its delay).  ``--weights FILE|paper`` replaces the weights
only.  A controller of ``muarc tune`` records no weights but the loop it was tuned
for (``data.design.design_plant`` of kind ``"frf_tuned"``): its analysis is that
sampled loop (the model's nominal with its delay, zero-order hold, one sample of
computation) with its margins only, no mu, unless ``--weights`` names a weight set.
Another controller file that records no weights (hand-written, older files) is
analysed with the paper's weights on the model's nominal system, as before.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import NamedTuple

from muarc.cli._common import Say, add_figures_flag, add_output_flags, positive


def _unstable_note(m) -> str:
    return (
        f"n/a: closed loop UNSTABLE (closed-loop pole with Re = {m.closed_loop_max_real:.4g} "
        "rad/s)"
    )


def _db(x: float) -> str:
    return f" ({20 * math.log10(x):+.1f} dB)" if 0 < x < math.inf else ""


def _loop_rows(lp: dict, fs: float | None) -> list[str]:
    """Crossover, both gain margins, phase and delay margins of the loop that runs."""
    lo, hi, dm = lp["gain_margin_lower"], lp["gain_margin_upper"], lp["delay_margin_s"]
    cross = lp["crossover_hz"]
    delay = (
        "none (no gain crossover)"
        if not dm < math.inf
        else (f"{dm:.4g} s" + (f" ({dm * fs:.4g} samples)" if fs else ""))
    )
    return [
        f"| loop analysed for the margins | {lp['loop']} |",
        f"| crossover | {'none' if cross != cross else f'{cross:.4g} Hz'} |",
        f"| lower gain margin | {'none (the gain may go to 0)' if lo <= 0 else f'{lo:.4g}'}"
        f"{_db(lo)} |",
        f"| upper gain margin | {'none' if hi == math.inf else f'{hi:.4g}'}{_db(hi)} |",
        f"| phase margin | {lp['phase_margin_deg']:.4g} deg |",
        f"| delay margin | {delay} |",
    ]


def _margin_rows(a, fs: float | None) -> list[str]:
    """The margin rows of report.md; "n/a" when the closed loop is unstable."""
    m, mn = a.margins, a.summary()["margins_nominal"]
    if not m.applicable:
        na = _unstable_note(m)
        return [
            f"| gain margin | {na} |",
            f"| phase margin | {na} |",
            f"| disk margin alpha | {na} |",
        ]
    return [
        *_loop_rows(dict(a.loop), fs),
        f"| stability margin min abs(1 + L) | {mn['stability_margin']:.4g} |",
        f"| disk margin alpha | {mn['disk_alpha']:.4g} (gain {mn['disk_gain_margin_db'][0]:.3g}"
        f" ... {mn['disk_gain_margin_db'][1]:.3g} dB, phase +-{mn['disk_phase_margin_deg']:.3g} "
        f"deg; {mn['disk_source']}) |",
    ]


def _report_md(k_path: str, m_path: str, src: str, a, info: dict) -> str:
    s, fs = a.summary(), info["fs"]
    lines = [
        "# Controller analysis",
        "",
        f"Controller `{k_path}` on model `{m_path}`, weights: {src}"
        + ("." if a.report is None else f" (structure `{a.structure}`, rho = {a.rho:.4g})."),
        "",
        f"Design model: {info['plants']}.",
        "",
        *([info["weights_note"], ""] if info.get("weights_note") else []),
        "| quantity | value |",
        "|---|---|",
        f"| nominal closed loop | {'stable' if a.stable else 'UNSTABLE'} |",
        *_margin_rows(a, fs),
        *([] if a.report is None else _mu_rows(a, info)),
        f"| controller order | {info['order']} |",
        f"| sample rate | {'none (continuous only)' if fs is None else f'{fs:g} Hz'} |",
    ]
    if a.margins_full is not None:
        mf = a.margins_full
        if mf.applicable:
            val = f"{mf.gain_margin:.4g} / {mf.phase_margin_deg:.3g} deg (stable)"
        else:
            val = _unstable_note(mf)
        lines.append(f"| full model: gain / phase margin | {val} |")
    if s["weight_bounds"]:
        lines += ["", "| bound | peak of abs(curve * weight) |", "|---|---|"]
        lines += [f"| {k} | {v['peak_ratio']:.4g} |" for k, v in s["weight_bounds"].items()]
    figs = _figure_names(a, info)
    listed = ", ".join(f"`{f}`" for f in figs) if figs else "none (--no-figures)"
    lines += ["", f"Figures: {listed}.", ""]
    return "\n".join(lines)


def _figure_names(a, info: dict) -> tuple[str, ...]:
    """The figures the analysis writes (none with ``--no-figures``; no mu without weights)."""
    if not info["figures"]:
        return ()
    return ("mu.png", "sensitivities.png", "loop.png")[a.report is None :]


def _mu_rows(a, info: dict) -> list[str]:
    """The mu rows of report.md (with weights only)."""
    return [
        f"| mu_RS (peak) | {a.mu_rs:.4g} at {a.report.omega_rs:.4g} rad/s "
        f"({'w-plane; ' if info['w_plane'] else ''}"
        f"{float(info['to_hz'](a.report.omega_rs)):.4g} Hz) |",
        f"| RS margin 1/mu_RS | {a.rs_margin:.4g} (target {info['rs_target']}) |",
        f"| mu_NP (peak) | {a.mu_np:.4g} |",
        f"| mu_RP (peak) | {a.mu_rp:.4g} |",
    ]


class _Weights(NamedTuple):
    """What the analysis is made against (``weights`` None: the margins only)."""

    structure: str
    weights: dict | None  # None: margins only
    rho: float
    units: str
    source: str
    omega: object  # ndarray of the mu grid (rad/s), or None for the default grid
    rs_target: float | None
    note: str = ""  # said in report.md and on stdout


def _weights(args, kf, model, rec, facts) -> _Weights:
    """Structure, weights, rho, units, source, grid and RS target of the analysis."""
    from muarc.design import load_weights

    design = kf.data.get("design", {}) if isinstance(kf.data.get("design"), dict) else {}
    if rec is not None and args.weights is None:
        src = f"recorded in {args.controller} (the design's own)"
        return _Weights(rec.structure, rec.weights, rec.rho, rec.units, src, rec.omega,
                        design.get("rs_target"))  # fmt: skip
    if args.weights is None and (facts or {}).get("kind") == "frf_tuned":
        return _no_weights(args)
    ws = load_weights(None if args.weights in (None, "paper") else args.weights, model)
    rho = float(design.get("rho", 1.0)) if rec is None else rec.rho
    units = str(design.get("units_during_design", "um")) if rec is None else rec.units
    omega = None if rec is None else rec.omega
    return _Weights(ws.structure, ws.weights, rho, units, ws.source, omega,
                    design.get("rs_target"))  # fmt: skip


def _no_weights(args) -> _Weights:
    """A tuned controller records no weights: its margins only, and say so."""
    src = f"none recorded ({args.controller} was tuned on measured FRFs; margins only)"
    note = (
        "No weights were recorded: the controller was tuned on measured FRFs for a disk "
        "margin, so mu_RS, mu_NP and mu_RP are not computed; give --weights paper|FILE "
        "to compute them against a weight set."
    )
    return _Weights("none", None, 1.0, "um", src, None, None, note)


def _discrete(kf, fs):
    """``K_discrete`` as it runs (the file's, else ``K`` by Tustin at ``fs``) and its rate."""
    import control as ct

    from muarc.design.controller_file import read_controller

    if "K_discrete" in kf.systems:
        Kd = ct.ss(kf.systems["K_discrete"])
        read_controller(kf)  # the same checks as every verb that runs it (dt, SISO, data)
        return Kd, 1.0 / float(Kd.dt)
    if fs is None:
        return None, None
    return read_controller(kf, sample_rate_hz=fs).discrete.to_statespace(), fs


def _figures(out, a, plants, K, Kd, weights, info) -> None:
    import control as ct
    import numpy as np

    from muarc.report.figures import plot_mu
    from muarc.report.loopfigures import plot_loop
    from muarc.report.stageplots import plot_sensitivities

    rep, fs, to_hz = a.report, info["fs"], info["to_hz"]
    w_plane = info["w_plane"]
    if rep is not None:
        plot_mu(
            out / "mu.png",
            {
                "RS": (to_hz(rep.omega), rep.rs_upper, rep.rs_lower),
                "NP": (to_hz(rep.omega), rep.np_curve, None),
                "RP": (to_hz(rep.omega), rep.rp_upper, rep.rp_lower),
            },
            title=f"mu of the closed loop (rho = {a.rho:.3g})",
            target=info["rs_target"],
            freq_unit="Hz",
            separate=True,
        )
    plot_sensitivities(out / "sensitivities.png", a.omega, a.curves, a.bounds)
    resp = lambda sys, w: np.asarray(ct.frequency_response(sys, w).complex).ravel()  # noqa: E731
    if Kd is not None and plants.sampled is not None:
        w = np.geomspace(1e-4 * np.pi * fs, 0.999 * np.pi * fs, 3000)
        P, Kr = resp(plants.sampled, w), resp(Kd, w)
        nu = (2.0 * fs) * np.tan(w / (2.0 * fs)) if w_plane else w
        what = f"K_discrete, sampled at {fs:g} Hz"
    else:
        wc = a.margins.omega_gain_crossover
        w = np.geomspace(1e-3, 1e3, 3000) * (wc if np.isfinite(wc) else 1.0)
        P, Kr, nu, what = resp(plants.G, w), resp(K, w), w, "K, continuous"
    weights = weights or {}
    uname = "W3" if "W3" in weights else "wunc"
    unc = weights.get(uname)
    plot_loop(
        out / "loop.png",
        w,
        {"model": P},
        {"K": Kr},
        plant=P,
        wunc=None if unc is None else resp(unc, nu),
        rs_target=info["rs_target"],
        title=f"Loop of the controller that runs ({what})",
        controller_unit="u/m",
        plant_unit="m/u",
        freq_unit="Hz",
        wunc_label=uname,
        margins={"K": dict(a.loop)} if a.margins.applicable else None,
    )


def run(args: argparse.Namespace) -> int:
    from muarc.design import analyze_controller
    from muarc.design.analysis import loop_plants
    from muarc.design.controller_file import read_design_record, read_loop_facts
    from muarc.design.margins import w_plane_hz
    from muarc.io import ModelFileError, load_model
    from muarc.outputs import check_output_dir

    say = Say("analyze", args.quiet)
    wfile = None if args.weights in (None, "paper") else args.weights
    plan = check_output_dir(
        args.out, force=args.force, kind="analyze", inputs=(args.controller, args.model, wfile)
    )
    kf = load_model(args.controller, kind="controller")
    model = load_model(args.model, kind="plant")
    K = kf.systems.get("K")
    if K is None:
        raise ModelFileError(f"{args.controller}: analysis needs the continuous controller 'K'")
    rec = read_design_record(kf)
    # the loop K was made for: recorded with the weights, or alone (muarc tune)
    facts = rec.facts if rec else read_loop_facts(kf)
    design = kf.data.get("design", {}) if isinstance(kf.data.get("design"), dict) else {}
    Kd, fs = _discrete(kf, rec.sample_rate_hz if rec else design.get("sample_rate_hz"))
    plants = loop_plants(
        model,
        facts,
        design_plant=None if rec is None else rec.design_plant,
        sample_rate_hz=fs,
        source=args.controller,
    )
    ws = _weights(args, kf, model, rec, facts)
    structure, weights, units, src = ws.structure, ws.weights, ws.units, ws.source
    rho = args.rho if args.rho is not None else ws.rho
    say(
        f"analysing {args.controller} ({K.nstates} states) on {args.model}, {structure}, "
        f"rho {rho:.4g}; weights: {src}"
    )
    a = analyze_controller(
        K,
        plants.G,
        weights,
        structure=structure,
        full=plants.full,
        rho=rho,
        units=units,
        omega=ws.omega,
        K_discrete=Kd,
        G_sampled=plants.sampled,
    )
    info = {
        "fs": fs,
        "plants": plants.description,
        "order": int(K.nstates),
        "w_plane": plants.w_plane,
        "rs_target": ws.rs_target,
        "weights_note": ws.note,
        "figures": not args.no_figures,
    }
    # physical frequency (Hz) of the design's frequency variable (w-plane: the warped one)
    info["to_hz"] = (
        (lambda w: w_plane_hz(w, 1.0 / fs)) if plants.w_plane else (lambda w: w / (2 * math.pi))
    )
    _write_outputs(args, plan, a, src, facts, plants, info, (K, Kd, weights))
    n_fig = len(_figure_names(a, info))
    say(f"wrote {Path(args.out) / 'analysis.json'}, report.md and {n_fig} figures")
    return _print_result(args, a, info)


def _write_outputs(args, plan, a, src, facts, plants, info, loop) -> None:
    """analysis.json, report.md and the figures in the output folder; ``loop``: K, Kd, weights."""
    from muarc.outputs import output_folder

    K, Kd, weights = loop
    with output_folder(args.out, force=args.force, kind="analyze", plan=plan) as out:
        tmp = out.path
        doc = {
            **a.summary(),
            "weights_source": src,
            "loop_facts": dict(facts or {"kind": "model"}),
            "design_model": plants.description,
            "order": info["order"],
            "sample_rate_hz": info["fs"],
        }
        (tmp / "analysis.json").write_text(json.dumps(_clean(doc), indent=1) + "\n")
        (tmp / "report.md").write_text(_report_md(args.controller, args.model, src, a, info))
        if info["figures"]:
            _figures(tmp, a, plants, K, Kd, weights, info)


def _print_result(args, a, info) -> int:
    """The result lines on stdout; exit status 1 when the nominal loop is unstable."""
    from muarc.cli.design import loop_lines

    fs = info["fs"]
    m = a.margins
    stable = bool(a.stable and m.applicable)
    # the result lines on stdout (--quiet silences the progress on stderr only)
    head = (
        "no weights recorded (tuned on measured FRFs): margins only"
        if a.report is None
        else f"RS margin {a.rs_margin:.4g}, mu_NP {a.mu_np:.4g}, mu_RP {a.mu_rp:.4g}"
    )
    if not stable:
        print(
            f"{head}; nominal loop UNSTABLE (closed-loop pole with Re = "
            f"{m.closed_loop_max_real:.4g} rad/s): gain, phase and disk margins do not apply"
        )
        print(
            f"muarc analyze: {args.controller} does not stabilise {args.model} (report "
            f"written to {args.out}); exit status 1",
            file=sys.stderr,
        )
        return 1
    print(f"{head}; nominal loop stable")
    for line in loop_lines(dict(a.loop), fs):
        print(f"  {line}")
    print(
        f"  controller order {info['order']}, sample rate "
        + (f"{fs:g} Hz" if fs else "none (continuous only)")
    )
    return 0


def _clean(v):
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_clean(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    return v


def register(sub) -> None:
    p = sub.add_parser(
        "analyze",
        help="mu_RS/NP/RP, margins and S/T against 1/W of a controller on a model",
        description=(
            "Analyse a controller file (state space or transfer function 'K') against "
            "a plant model; write analysis.json, report.md and figures into the output "
            "folder.  The weights, rho and design model are the ones the controller "
            "file records (muarc design writes them); the margins (crossover, lower "
            "and upper gain margins, phase, delay and disk margins) are those of "
            "K_discrete on the sampled model with its delay.  If the nominal closed "
            "loop is unstable, the margins are marked as not applicable and the exit "
            "status is 1."
        ),
    )
    p.add_argument("controller", help="controller file (muarc design --out, or hand-written)")
    p.add_argument("model", help="plant model file")
    p.add_argument(
        "--weights",
        help="weight set: 'paper' (Fig. 3 / eq. 19) or a TOML file; "
        "default: the weights the controller file records, else the paper's",
    )
    p.add_argument("--rho", type=positive, help="performance scale (default: the design's)")
    p.add_argument("--out", required=True, help="output folder")
    add_figures_flag(p, "analysis.json and report.md")
    add_output_flags(p)
    p.set_defaults(func=run)
