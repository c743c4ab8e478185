"""``muarc identify``: a stage model and its uncertainty from measured data."""

from __future__ import annotations

import argparse
from pathlib import Path

from muarc.cli._common import Say, add_output_flags, float_pair, int_pair, positive


def _read_data(path: str, args, say):
    """FRF from an FRF file, or from a multisine time record (a file with a 'u' column)."""
    from muarc.io import TimeRecord, read_measurement

    data = read_measurement(path)
    if isinstance(data, TimeRecord):
        from muarc.ident.record_data import frf_from_record

        frf, note = frf_from_record(
            data, period=args.period, n_transient_periods=args.transient_periods
        )
        say(
            f"FRF from the multisine record {path}: {frf.omega.size} lines"
            + (f" ({note})" if note else "")
        )
        return frf
    w = data.omega
    say(f"read {path}: {w.size} lines, {w[0]:.4g} ... {w[-1]:.4g} rad/s")
    return data


def _figures(folder: Path, res, rec) -> list[str]:
    import numpy as np

    from muarc.report.stageplots import plot_fit_quality, plot_time_fit, plot_weight_cover

    out = []
    w, H = res.frf.omega, res.frf.H
    models = {"full model": res.response(w)}
    if res.structure == "stage":
        models["nominal (rigid body + modes + lag)"] = res.nominal_response(w)
    if res.structure == "modal" and res.pade_order:
        models[f"design model (delay as Pade order {res.pade_order})"] = res.nominal_response(w)
    marks = {
        f"mode {i} ({m['f_hz']:.4g} Hz)": 2 * np.pi * m["f_hz"]
        for i, m in enumerate(res.plant_summary()["modes"], 1)
    }
    out.append(
        plot_fit_quality(
            folder / "fit_frf.png",
            w,
            H,
            models,
            band=res.band,
            marks=marks,
            coherence=res.frf.coherence,
            std=None if res.frf.variance is None else np.sqrt(res.frf.variance),
            title=f"Fit quality: {res.fit_percent:.1f} % (weighted NRMSE) over the band",
        )
    )
    if res.weight is not None:
        wt = res.weight
        out.append(
            plot_weight_cover(
                folder / "weight.png",
                wt.omega,
                wt.bound,
                {f"data-driven weight (order {wt.order})": wt.magnitude(wt.omega)},
            )
        )
    if res.rigid is not None and rec is not None:
        from scipy import signal

        r = res.rigid
        fs = rec.fs
        b, a = signal.butter(2, min(200.0 / (fs / 2), 0.9))
        v = signal.filtfilt(b, a, np.gradient(rec.y) * fs)
        acc = np.gradient(v) * fs
        model = r.M * acc + r.B * v + r.Af * np.arctan(res.beta * v) - r.Fdis
        out.append(plot_time_fit(folder / "time_domain.png", rec.t, rec.u, model))
    return [str(p) for p in out]


def _read_spread(paths: list[str], say) -> list:
    """The further FRF files of ``--spread`` (the same reader and checks as the main file)."""
    from muarc.io import read_frf

    out = []
    for p in paths:
        out.append(read_frf(p))
        say(f"read {p}: {out[-1].omega.size} lines (spread of the stage)")
    return out


def run(args: argparse.Namespace) -> int:
    from muarc.io import read_time_record, save_model
    from muarc.outputs import check_output_dir, check_output_file, output_folder

    say = Say("identify", args.quiet)
    check_output_file(args.out, force=args.force, inputs=(args.data, args.record, *args.spread))
    plan = None
    if args.figures:
        plan = check_output_dir(
            args.figures,
            force=args.force,
            kind="identify-figures",
            inputs=(args.data, args.record, *args.spread),
        )
    frf = _read_data(args.data, args, say)
    rec = None
    if args.record:
        rec = read_time_record(args.record)
        say(f"read {args.record}: {rec.n_samples} samples at {rec.fs:g} Hz")
    high = None if args.no_high else args.high_orders
    # the identification's numerical stack is imported once the inputs read: a bad file is
    # reported in a fraction of a second
    from muarc.ident.from_data import identify_from_data

    res = identify_from_data(
        frf,
        structure=args.structure,
        n_modes=args.modes,
        lag=args.lag,
        delay=args.delay,
        pade=args.pade_order,
        high_orders=high,
        band=args.band,
        split=args.split,
        orders=args.orders,
        integrators=args.integrators,
        weight=not args.no_weight,
        weight_max_order=args.weight_order,
        k_sigma=args.k_sigma,
        record=rec,
        beta=args.beta,
        progress=say,
        spread=tuple(_read_spread(args.spread, say)),
    )
    inputs = [args.data] + ([args.record] if args.record else []) + list(args.spread)
    mf = res.model_file(Path(args.data).stem, inputs)
    figs = []
    if args.figures:
        # the model file is written last inside the staged folder: on an error neither is left
        with output_folder(
            args.figures, force=args.force, kind="identify-figures", plan=plan
        ) as out:
            figs = _figures(out.path, res, rec)
            save_model(args.out, mf, force=args.force)
        figs = [str(Path(args.figures) / Path(f).name) for f in figs]
    else:
        save_model(args.out, mf, force=args.force)
    say(f"wrote {args.out}" + (f" and {len(figs)} figure(s) in {args.figures}" if figs else ""))
    # the result on stdout (--quiet silences the progress on stderr only)
    print("\n".join(summary_lines(res)))
    print(
        f"fit {res.fit_percent:.2f} % over {res.band[0]:.4g} ... {res.band[1]:.4g} rad/s; "
        f"nominal order {res.nominal.nstates}, full order {res.full.nstates}"
    )
    return 0


def summary_lines(res) -> list[str]:
    """What an engineer reads first: structure and why, mass, modes, lag, delay, fit per band."""
    import numpy as np

    p = res.plant_summary()
    out = []
    if res.choice is not None:
        out.append(f"structure: {res.choice.reason}")
    elif res.vector is not None:
        vf = res.vector
        out.append(
            f"structure: rational, a vector fit of order {vf.order} (the lowest order "
            f"within 5 % of the best held-out error, {100 * vf.heldout:.2f} %, of orders "
            f"1 ... {vf.orders[-1][0]})"
        )
    else:
        told = [n for n in res.notes if n.startswith("structure: ")]
        out.append(told[0] if told else f"structure: {res.structure} (as asked)")
    if p["kind"] == "suspended":
        f0 = np.sqrt(p["stiffness_n_per_m"] / p["mass_kg"]) / (2 * np.pi)
        out.append(
            f"suspended mass {p['mass_kg']:.4g} kg on {p['stiffness_n_per_m']:.4g} N/m "
            f"({f0:.4g} Hz), damping {p['damping_n_s_per_m']:.4g} N s/m"
        )
    elif p["kind"] == "free":
        out.append(
            f"mass {p['mass_kg']:.4g} kg, viscous damping {p['damping_n_s_per_m']:.4g} N s/m"
        )
    for i, m in enumerate(p["modes"], 1):
        kind = "collocated" if m["collocated"] else "non-collocated"
        ar = f", anti-resonance {m['f_ar_hz']:.4g} Hz" if np.isfinite(m["f_ar_hz"]) else ""
        rhp = " (right-half-plane zero)" if m["rhp_zero"] else ""
        out.append(f"mode {i}: {m['f_hz']:.4g} Hz, damping {m['zeta']:.3g}, {kind}{ar}{rhp}")
    if p["kind"] != "rational":
        lag = p["lag_pole_rad_s"]
        out.append(
            "lag: "
            + (f"{lag / (2 * np.pi):.4g} Hz ({lag:.4g} rad/s)" if np.isfinite(lag) else "none")
        )
        tau = p["delay_s"]
        out.append(
            f"delay: {1e6 * tau:.1f} us (Pade order {p['pade_order']} in the design model)"
            if tau > 0
            else "delay: none"
        )
    q = res.quality
    if q is not None:
        out.append(f"fit per band (data noise {100 * q.noise:.2g} %):")
        for b in q.bands:
            flag = "  POOR" if b.poor else ""
            out.append(
                f"  {b.lo_hz:9.4g} - {b.hi_hz:<9.4g} Hz: {b.rms_db:5.2f} dB RMS "
                f"({b.max_db:5.2f} max), {b.rms_deg:5.2f} deg RMS ({b.max_deg:5.2f} max)"
                f"{flag}"
            )
        out.append(
            "fit: POOR in the band(s) marked: the model misses the data there"
            if q.poor
            else "fit: within the noise in every band"
        )
    return out


def register(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="fit a stage model and its uncertainty weight to a measured FRF",
        description=(
            "Read a measured FRF (CSV with a header such as 'freq_hz,re,im', NPZ) or a "
            "closed-loop multisine record (columns u, y_m, r), fit a stage model (structure "
            "and order chosen from the data on held-out lines: free or suspended mass, "
            "collocated or non-collocated modes, lag, input delay) or a rational model, "
            "the data-driven uncertainty weight and, with --record, the time-domain estimate "
            "of mass and friction (paper eq. 1); write a muarc-model JSON file."
        ),
    )
    p.add_argument("data", help="FRF file (.csv/.npz) or multisine time record")
    p.add_argument(
        "--spread",
        nargs="+",
        default=[],
        metavar="FRF",
        help="further FRF files of the same stage (other machines or positions): the "
        "uncertainty weight covers their deviation from the model too",
    )
    p.add_argument("--out", required=True, help="model file to write (JSON)")
    p.add_argument("--record", help="tracking time record (u, y_m; fs) for the time-domain LS")
    _add_structure_arguments(p)
    _add_fit_arguments(p)
    p.add_argument("--period", type=int, help="samples per excitation period (multisine record)")
    p.add_argument(
        "--transient-periods",
        type=int,
        default=1,
        help="leading periods discarded (multisine record, default 1)",
    )
    p.add_argument("--figures", help="folder for the fit-quality figures (PNG)")
    add_output_flags(p)
    p.set_defaults(func=run)


def _add_structure_arguments(p) -> None:
    """The model structure: modal, stage or rational, modes, lag, delay, G3."""
    p.add_argument(
        "--structure",
        choices=["auto", "modal", "rigid", "suspended", "stage", "rational"],
        default="auto",
        help="auto (default): the modal model (free or suspended mass, collocated or "
        "non-collocated modes, lag, input delay) chosen on held-out lines, or the paper's "
        "G1 G2 G3 if it predicts them better; modal: the modal model only; rigid / "
        "suspended: with the mass free / on a spring; stage: the paper's G1 G2 G3; "
        "rational: a generic rational fit (--orders)",
    )
    p.add_argument(
        "--modes",
        type=int,
        help="number of flexible modes (default: chosen from the data; the stage structure: 1)",
    )
    lag = p.add_mutually_exclusive_group()
    lag.add_argument(
        "--lag",
        dest="lag",
        action="store_true",
        default=None,
        help="fit a first-order actuator lag (default: chosen)",
    )
    lag.add_argument("--no-lag", dest="lag", action="store_false", help="no actuator lag")
    dl = p.add_mutually_exclusive_group()
    dl.add_argument(
        "--delay",
        dest="delay",
        action="store_true",
        default=None,
        help="fit an input delay (default: chosen; modal structures)",
    )
    dl.add_argument("--no-delay", dest="delay", action="store_false", help="no input delay")
    p.add_argument(
        "--pade-order",
        type=int,
        choices=range(1, 9),
        metavar="N",
        help="Pade order (1-8) of the delay in the design model 'nominal' (default: "
        "the smallest within 1 deg of the delay's phase over the band)",
    )
    p.add_argument(
        "--high-orders",
        type=int_pair,
        default=(7, 8),
        metavar="Z,P",
        help="zeros,poles of the high-frequency factor G3 (default 7,8 as eq. 7)",
    )
    p.add_argument(
        "--no-high",
        action="store_true",
        help="no high-frequency factor (stage "
        "structure; with auto: the stage structure is not tried)",
    )


def _add_fit_arguments(p) -> None:
    """The fit band, split, rational orders, uncertainty weight and friction sharpness."""
    p.add_argument("--band", type=float_pair, metavar="LO,HI", help="fit band (rad/s)")
    p.add_argument(
        "--split",
        type=positive,
        help="split frequency (rad/s; default: from the "
        "data, twice the highest modelled resonance)",
    )
    p.add_argument(
        "--orders",
        type=int_pair,
        metavar="Z,P",
        help="zeros,poles of the rational fit (default: a vector fit, its order chosen on "
        "held-out lines)",
    )
    p.add_argument("--integrators", type=int, default=0, help="poles at 0 of the rational fit")
    p.add_argument("--no-weight", action="store_true", help="no uncertainty weight")
    p.add_argument("--weight-order", type=int, default=4, help="largest weight order (4)")
    p.add_argument(
        "--k-sigma",
        type=positive,
        default=4.0,
        help="noise margin of the weight in standard deviations (4)",
    )
    p.add_argument(
        "--beta",
        type=positive,
        help="arctan sharpness of the friction (s/m); estimated from the record if omitted",
    )
