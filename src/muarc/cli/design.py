"""``muarc design``: a robust controller for a model file and a weight set."""

from __future__ import annotations

import argparse
import math

from muarc.cli._common import Say, add_output_flags, input_limit, positive, sample_rate


def _feedforward(args, ws, model, say):
    from muarc.design import WeightSpecError, feedforward_settings

    if args.no_feedforward:
        return None
    # a [feedforward] table of the user's own weight file must work; the default
    # settings (the paper's section-5 table, rescaled to the model) are skipped without a beta
    own = args.weights not in ("auto", "paper") and bool(ws.feedforward)
    table = ws.feedforward
    if not table:
        from muarc.design import load_weights

        table = load_weights(None, require_model=False).feedforward
    est = model.data.get("time_domain") if isinstance(model.data, dict) else None
    try:
        ff = feedforward_settings(table, est, beta=args.beta)
    except WeightSpecError as exc:
        if not own and "needs beta" in str(exc):
            say(
                "no feedforward: the model has no time-domain estimate (identify with "
                "--record) and no --beta was given"
            )
            return None
        raise
    if args.static_feedforward:
        from dataclasses import replace

        ff = replace(ff, adaptive=False)
    say(
        f"feedforward: {'adaptive' if ff.adaptive else 'static'}, beta {ff.beta:.4g} s/m; "
        f"{ff.note}"
    )
    return ff


def _sample_rate(args, stage, ws_design) -> float:
    """--sample-rate, else the model's, else a user weight file's [design]; else an error."""
    from muarc.cli._common import require

    fs = args.sample_rate or stage.sample_rate_hz
    if fs is None and args.weights not in ("auto", "paper"):
        fs = ws_design.get("sample_rate_hz")
    require(
        fs is not None,
        "give --sample-rate HZ (the model file states no "
        "sampling rate, and the controller is checked and discretised at it)",
    )
    return float(fs)


def _setup(args, model, say):
    """(weight set, design table, G, full, variants, sampled plant, default weights or None)."""
    from muarc.design import WeightSet, load_weights
    from muarc.design.default_weights import (
        default_weights,
        sampled_design_plant,
        stage_model_from_file,
        w_plane,
    )

    stage = stage_model_from_file(model)
    variants = {k: v for k, v in model.systems.items() if k.startswith("variant_")}
    if args.weights != "auto":
        ws = load_weights(None if args.weights == "paper" else args.weights, model)
        fs = _sample_rate(args, stage, ws.design)
        say(f"weights: {ws.source} (structure {ws.structure})")
        table = {**ws.design, "sample_rate_hz": fs}
        return ws, table, model.system("nominal"), model.systems.get("full"), variants, None, None
    fs = _sample_rate(args, stage, {})
    dw = default_weights(stage, fs)
    for line in dw.lines():
        say(f"default weights: {line.strip()}")
    ws = WeightSet(
        structure="mixsyn",
        weights=dw.weights,
        specs=dw.specs,
        design=dw.design,
        source="default weights (derived from the model and the sample rate)",
    )
    # the variants are checked like the design model: sampled, with the delay, in the w-plane
    variants = {
        k: w_plane(sampled_design_plant(v, stage.delay_s, fs)[0]) for k, v in variants.items()
    }
    return ws, dict(dw.design), dw.G_design, None, variants, dw.G_sampled, dw


def _design_record(model, ws, G, dw, opt) -> dict:
    """What ``muarc analyze`` needs to analyse the design's own loop: weights, design plant."""
    facts: dict = {"kind": "model", "full": "full" in model.systems}
    if dw is not None:
        from muarc.design.default_weights import stage_model_from_file

        delay = stage_model_from_file(model).delay_s
        fs = float(opt.sample_rate_hz)
        facts = {
            "kind": "w_plane",
            "delay_s": delay,
            "pade_order": dw.pade_order,
            "computation_delay_samples": round((dw.effective_delay_s - delay) * fs - 0.5),
        }
    return {"weight_systems": dict(ws.weights), "design_plant": G, "design_plant_facts": facts}


def _fmt(x: float, unit: str = "", digits: int = 4) -> str:
    return "none" if x is None or x != x else f"{x:.{digits}g}{unit}"


def loop_lines(lp, fs) -> list[str]:
    """Crossover, both gain margins, phase, delay and disk margins of a ``loop_summary`` dict."""
    if not lp:
        return []
    out = []
    lo, hi = lp.get("gain_margin_lower", math.nan), lp.get("gain_margin_upper", math.nan)
    db = lambda x: f" ({20 * math.log10(x):+.1f} dB)" if 0 < x < math.inf else ""  # noqa: E731
    dm = lp.get("delay_margin_s", math.nan)
    out.append(
        f"loop ({lp.get('loop', '')}): crossover {_fmt(lp.get('crossover_hz'), ' Hz')}, "
        f"gain margins lower {_fmt(lo) if lo > 0 else 'none'}{db(lo)} / upper "
        f"{_fmt(hi) if hi < math.inf else 'none'}{db(hi)}, phase margin "
        f"{_fmt(lp.get('phase_margin_deg'), ' deg', 3)}, delay margin "
        + (
            f"{dm * 1e3:.3g} ms" + (f" ({dm * fs:.3g} samples)" if fs else "")
            if dm == dm and dm < math.inf
            else "none"
        )
    )
    g = lp.get("disk_gain_margin", [math.nan, math.nan])
    out.append(
        f"disk margin {_fmt(lp.get('disk_margin'), '', 3)} (gain {g[0]:.3g} .. "
        f"{g[1]:.3g}, phase +-{lp.get('disk_phase_margin_deg', math.nan):.3g} deg)"
    )
    return out


def summary_lines(d, dw=None) -> list[str]:
    """The design's numbers an engineer asks first (see :mod:`muarc.design.margins`)."""
    lp = dict(d.loop)
    fs = d.options.sample_rate_hz
    out = []
    if dw is not None:
        out.append(
            f"target crossover {dw.crossover_hz:.4g} Hz (limited by {dw.limited_by}), "
            f"|S| bandwidth target {dw.bandwidth_hz:.4g} Hz"
        )
    out += loop_lines(lp, fs)
    out.append(
        f"RS margin {d.rs_margin:.4g} (target {d.options.rs_target}), mu_NP "
        f"{d.mu_np:.4g}, rho {d.rho:.4g}"
    )
    out.append(
        f"controller order {d.order} (full {d.full_order}), sample rate "
        + (f"{fs:g} Hz" if fs else "none (continuous only)")
    )
    return out


def run(args: argparse.Namespace) -> int:
    from muarc.design import QUICK_OPTIONS, DesignOptions, design_controller
    from muarc.design.controller_file import controller_model_file
    from muarc.io import load_model, provenance, save_model
    from muarc.outputs import check_output_file

    say = Say("design", args.quiet)
    check_output_file(args.out, force=args.force, inputs=(args.model, args.weights))
    model = load_model(args.model, kind="plant")
    ws, table, G, full, variants, Gd, dw = _setup(args, model, say)
    if args.quick:
        table.update(QUICK_OPTIONS)
    opt = DesignOptions.from_table(
        table,
        rs_target=args.rs_target,
        max_order=args.max_order,
        sample_rate_hz=table["sample_rate_hz"],
    )
    ff = _feedforward(args, ws, model, say)
    u_max = args.u_max if args.u_max is not None else float(ws.controller.get("u_max", math.inf))
    if variants:
        say(f"the loop must also be stable on: {', '.join(sorted(variants))}")
    d = design_controller(
        G,
        ws.weights,
        structure=ws.structure,
        full=full,
        variants=variants,
        options=opt,
        progress=_progress(say),
        sampled_plant=Gd,
    )
    notes = _checked_notes(args, d, say)
    from dataclasses import replace

    d = replace(d, notes=tuple(notes))
    mf = controller_model_file(
        d,
        feedforward=ff,
        u_max=u_max,
        weights=ws.specs,
        name="K",
        provenance=provenance(
            (args.model,) + ((args.weights,) if args.weights not in ("auto", "paper") else ()),
            weights_source=ws.source,
        ),
        **_design_record(model, ws, G, dw, opt),
    )
    save_model(args.out, mf, force=args.force)
    say(f"wrote {args.out}")
    _print_summary(ws, d, dw, notes)
    return 0


def _progress(say):
    """The progress callback of the design: rho trials, reductions, the result."""

    def progress(stage: str, info: dict) -> None:
        if stage in ("rho_trial", "step_down"):
            say(
                f"rho {info['rho']:.4g}: RS margin {info['rs_margin']:.4g}, mu_NP "
                f"{info['mu_np']:.4g} ({'feasible' if info['feasible'] else 'infeasible'}, "
                f"order {info['order']})"
            )
        elif stage == "reduction":
            m = info.get("rs_margin", float("nan"))
            note = f"; rejected: {info['note']}" if info.get("note") else ""
            say(f"reduction ({info['method']}) at rho {info['rho']:.4g}: margin {m:.4g}{note}")
        elif stage == "done":
            say(
                f"done: order {info['order']}, rho {info['rho']:.4g}, RS margin "
                f"{info['rs_margin']:.4g}"
            )

    return progress


def _checked_notes(args, d, say) -> list[str]:
    """The design's notes (with ``--check-twin``'s); refuse a loop that is not stable."""
    notes = list(d.notes)
    if args.check_twin:
        from muarc.design import closed_loop_stable
        from muarc.studies.chen2013.twin import default_twin

        ok, mre = closed_loop_stable(default_twin().linearize(), d.K)
        notes.append(
            f"linearised twin (asked with --check-twin): "
            f"{'stable' if ok else 'UNSTABLE'} (max Re pole {mre:.4g})"
        )
        say(notes[-1])
    if not d.status.startswith("ok"):
        from muarc.design import DesignFailedError

        raise DesignFailedError(
            "the designed loop is not stable (nothing written): " + "; ".join(notes)
        )
    return notes


def _print_summary(ws, d, dw, notes: list[str]) -> None:
    """The result lines on stdout (``--quiet`` silences the progress on stderr only)."""
    print(
        f"{ws.structure} design: nominal loop {'stable' if d.stable_nominal else 'UNSTABLE'}"
        + (
            ""
            if d.stable_full is None
            else f", full model {'stable' if d.stable_full else 'UNSTABLE'}"
        )
        + (
            ""
            if d.stable_sampled is None
            else f", sampled {'stable' if d.stable_sampled else 'UNSTABLE'}"
        )
    )
    for line in summary_lines(d, dw) + [f"note: {n}" for n in notes]:
        print(f"  {line}")


def register(sub) -> None:
    p = sub.add_parser(
        "design",
        help="design a robust controller for a model file (default: weights derived from it)",
        description=(
            "rho search + H-infinity (mixsyn) or D-K (fig3) synthesis, reduction, discretisation "
            "and checks. By default (--weights auto) mixed-sensitivity weights are derived from "
            "the model and the sample rate (target bandwidth from the delay, the Nyquist "
            "frequency and the first non-collocated mode; integral action; roll-off; an "
            "uncertainty weight) and the design is made on the sampled model with its delay. "
            "--weights paper uses the paper's Fig. 3 weights (eq. 19); --weights FILE a weight "
            "TOML (docs/weights.md)."
        ),
    )
    p.add_argument("model", help="plant model file (muarc identify --out)")
    p.add_argument(
        "--weights",
        default="auto",
        help="'auto' (default: derived from the model), 'paper' (Fig. 3 / eq. 19) or a TOML file",
    )
    p.add_argument("--out", required=True, help="controller file to write (JSON)")
    p.add_argument("--quick", action="store_true", help="coarser grid, fewer D-K and rho steps")
    p.add_argument("--rs-target", type=positive, help="required RS margin 1/mu_RS")
    p.add_argument("--max-order", type=int, help="largest controller order")
    p.add_argument(
        "--sample-rate",
        type=sample_rate,
        help="sampling rate of K_discrete (Hz); required when the model file states none",
    )
    p.add_argument("--u-max", type=input_limit, help="input limit of the controller")
    p.add_argument("--beta", type=positive, help="friction arctan sharpness for the feedforward")
    p.add_argument(
        "--no-feedforward",
        action="store_true",
        help="feedback only (default: the weight file's [feedforward], else the "
        "paper's section-5 settings rescaled to the model's time-domain estimate)",
    )
    p.add_argument(
        "--static-feedforward", action="store_true", help="hold theta0 instead of adapting it"
    )
    p.add_argument(
        "--check-twin",
        action="store_true",
        help="also check the loop on the linearised digital twin of the paper",
    )
    add_output_flags(p)
    p.set_defaults(func=run)
