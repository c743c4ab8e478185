"""``muarc design``: a robust controller for a model file and a weight set."""

from __future__ import annotations

import argparse
import math

from muarc.cli._common import Say, add_output_flags, positive


def _feedforward(args, ws, model, say):
    from muarc.design import WeightSpecError, feedforward_settings

    if args.no_feedforward:
        return None
    # a [feedforward] table of the user's own weight file must work; the default file's
    # (the paper's section-5 settings, rescaled to the model) is skipped without a beta
    own = args.weights is not None and bool(ws.feedforward)
    table = ws.feedforward
    if not table:
        from muarc.design import load_weights

        table = load_weights(None, require_model=False).feedforward
    est = model.data.get("time_domain") if isinstance(model.data, dict) else None
    try:
        ff = feedforward_settings(table, est, beta=args.beta)
    except WeightSpecError as exc:
        if not own and "needs beta" in str(exc):
            say("no feedforward: the model has no time-domain estimate (identify with "
                "--record) and no --beta was given")  # fmt: skip
            return None
        raise
    if args.static_feedforward:
        from dataclasses import replace

        ff = replace(ff, adaptive=False)
    say(f"feedforward: {'adaptive' if ff.adaptive else 'static'}, beta {ff.beta:.4g} s/m; "
        f"{ff.note}")  # fmt: skip
    return ff


def run(args: argparse.Namespace) -> int:
    from muarc.design import QUICK_OPTIONS, DesignOptions, design_controller, load_weights
    from muarc.design.controller_file import controller_model_file
    from muarc.io import check_output_file, load_model, provenance, save_model

    say = Say("design", args.quiet)
    check_output_file(args.out, args.force)
    model = load_model(args.model, kind="plant")
    ws = load_weights(args.weights, model)
    say(f"weights: {ws.source} (structure {ws.structure})")
    table = dict(ws.design)
    if args.quick:
        table.update(QUICK_OPTIONS)
    opt = DesignOptions.from_table(table, rs_target=args.rs_target, max_order=args.max_order,
                                   sample_rate_hz=args.sample_rate)  # fmt: skip
    G = model.system("nominal")
    full = model.systems.get("full")
    ff = _feedforward(args, ws, model, say)
    u_max = args.u_max if args.u_max is not None else float(ws.controller.get("u_max", math.inf))

    def progress(stage: str, info: dict) -> None:
        if stage in ("rho_trial", "step_down"):
            say(
                f"rho {info['rho']:.4g}: RS margin {info['rs_margin']:.4g} "
                f"({'feasible' if info['feasible'] else 'infeasible'}, order {info['order']})"
            )
        elif stage == "reduction":
            m = info.get("rs_margin", float("nan"))
            note = f"; rejected: {info['note']}" if info.get("note") else ""
            say(f"reduction ({info['method']}) at rho {info['rho']:.4g}: margin {m:.4g}{note}")
        elif stage == "done":
            say(f"done: order {info['order']}, rho {info['rho']:.4g}, RS margin "
                f"{info['rs_margin']:.4g}")  # fmt: skip

    variants = {k: v for k, v in model.systems.items() if k.startswith("variant_")}
    if variants:
        say(f"the loop must also be stable on: {', '.join(sorted(variants))}")
    d = design_controller(G, ws.weights, structure=ws.structure, full=full, variants=variants,
                          options=opt, progress=progress)  # fmt: skip
    notes = list(d.notes)
    if args.check_twin:
        from muarc.design import closed_loop_stable
        from muarc.studies.chen2013.twin import default_twin

        ok, mre = closed_loop_stable(default_twin().linearize(), d.K)
        notes.append(f"linearised twin (asked with --check-twin): "
                     f"{'stable' if ok else 'UNSTABLE'} (max Re pole {mre:.4g})")  # fmt: skip
        say(notes[-1])
    if not d.status.startswith("ok"):
        from muarc.design import DesignFailedError

        raise DesignFailedError("the designed loop is not stable (nothing written): "
                                + "; ".join(notes))  # fmt: skip
    from dataclasses import replace

    d = replace(d, notes=tuple(notes))
    mf = controller_model_file(d, feedforward=ff, u_max=u_max, weights=ws.specs,
                               name="K", provenance=provenance((args.model,) + (
                                   (args.weights,) if args.weights else ()),
                                   weights_source=ws.source))  # fmt: skip
    save_model(args.out, mf, force=args.force)
    say(f"wrote {args.out}")
    # the result line on stdout (--quiet silences the progress on stderr only)
    print(f"{ws.structure} design: order {d.order} (full {d.full_order}), rho {d.rho:.4g}, "
          f"RS margin {d.rs_margin:.4g} (target {opt.rs_target}), mu_NP {d.mu_np:.4g}; "
          f"nominal loop {'stable' if d.stable_nominal else 'UNSTABLE'}"
          + ("" if d.stable_full is None else
             f", full model {'stable' if d.stable_full else 'UNSTABLE'}")
          + ("" if d.stable_sampled is None else
             f", sampled {'stable' if d.stable_sampled else 'UNSTABLE'}"))  # fmt: skip
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "design",
        help="design a robust controller for a model file (default: the paper's Fig. 3 weights)",
        description=(
            "rho search + D-K (fig3) or H-infinity (mixsyn) synthesis, reduction, discretisation "
            "and checks on the model's nominal and full systems. Without --weights the paper's "
            "Fig. 3 weights (eq. 19; wunc = 2 (G3 - 1) from the model) are used and their "
            "performance channels scaled by the rho search."
        ),
    )
    p.add_argument("model", help="plant model file (muarc identify --out)")
    p.add_argument("--weights", help="weight set (TOML); default: paper Fig. 3 / eq. 19")
    p.add_argument("--out", required=True, help="controller file to write (JSON)")
    p.add_argument("--quick", action="store_true", help="coarser grid, fewer D-K and rho steps")
    p.add_argument("--rs-target", type=positive, help="required RS margin 1/mu_RS")
    p.add_argument("--max-order", type=int, help="largest controller order")
    p.add_argument("--sample-rate", type=positive, help="sampling rate of K_discrete (Hz)")
    p.add_argument("--u-max", type=positive, help="input limit of the controller")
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
