"""``muarc identify``: a stage model and its uncertainty from measured data."""

from __future__ import annotations

import argparse
from pathlib import Path

from muarc.cli._common import Say, add_output_flags, float_pair, int_pair, positive


def _read_data(path: str, args, say):
    """FRF from an FRF file, or from a multisine time record (a file with a 'u' column)."""
    from muarc.ident.from_data import frf_from_record
    from muarc.io import read_frf, read_time_record
    from muarc.io._table import read_table

    table_cols = set(read_table(path).columns)
    if "u" in table_cols:
        rec = read_time_record(path)
        frf, note = frf_from_record(rec, period=args.period,
                                    n_transient_periods=args.transient_periods)  # fmt: skip
        say(f"FRF from the multisine record {path}: {frf.omega.size} lines" +
            (f" ({note})" if note else ""))  # fmt: skip
        return frf
    frf = read_frf(path)
    say(f"read {path}: {frf.omega.size} lines, {frf.omega[0]:.4g} ... {frf.omega[-1]:.4g} rad/s")
    return frf


def _figures(folder: Path, res, rec) -> list[str]:
    import numpy as np

    from muarc.report.stageplots import plot_fit_quality, plot_time_fit, plot_weight_cover

    out = []
    w, H = res.frf.omega, res.frf.H
    models = {"full model": res.response(w)}
    if res.structure == "stage":
        models["nominal (rigid body + modes + lag)"] = res.nominal_response(w)
    out.append(plot_fit_quality(folder / "fit_frf.png", w, H, models, band=res.band,
                                coherence=res.frf.coherence,
                                std=None if res.frf.variance is None
                                else np.sqrt(res.frf.variance),
                                title=f"Fit quality: {res.fit_percent:.1f} % (weighted NRMSE) "
                                      "over the band"))  # fmt: skip
    if res.weight is not None:
        wt = res.weight
        out.append(plot_weight_cover(folder / "weight.png", wt.omega, wt.bound,
                                     {f"data-driven weight (order {wt.order})":
                                      wt.magnitude(wt.omega)}))  # fmt: skip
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


def run(args: argparse.Namespace) -> int:
    from muarc.ident.from_data import identify_from_data
    from muarc.io import (
        ModelFile,
        check_output_dir,
        check_output_file,
        provenance,
        read_time_record,
        save_model,
        staged_output_dir,
    )

    say = Say("identify", args.quiet)
    check_output_file(args.out, args.force)
    if args.figures:
        check_output_dir(args.figures, args.force)
    frf = _read_data(args.data, args, say)
    rec = None
    if args.record:
        rec = read_time_record(args.record)
        say(f"read {args.record}: {rec.n_samples} samples at {rec.fs:g} Hz")
    high = None if args.no_high else args.high_orders
    res = identify_from_data(
        frf, structure=args.structure, n_modes=args.modes, lag=not args.no_lag,
        high_orders=high, band=args.band, split=args.split, orders=args.orders,
        integrators=args.integrators, weight=not args.no_weight,
        weight_max_order=args.weight_order, k_sigma=args.k_sigma, record=rec, beta=args.beta,
        progress=say,
    )  # fmt: skip
    systems = {"nominal": res.nominal}
    desc = {"nominal": "design model (u -> position in m)" if res.structure == "rational" else
            "rigid body + flexible mode(s) + lag: G1 G2 (u -> position in m)"}  # fmt: skip
    if res.full is not res.nominal:
        systems["full"] = res.full
        desc["full"] = "nominal times the high-frequency factor: G1 G2 G3"
    from muarc.io.realization import tf_realization, zpk_realization

    if res.high is not None:
        hf = res.stage.high
        systems["high"] = zpk_realization(hf.zeros, hf.poles, hf.gain)
        desc["high"] = "high-frequency factor G3 (DC gain 1)"
    if res.weight is not None:
        systems["wunc"] = tf_realization(res.weight.tf)
        desc["wunc"] = "data-driven multiplicative uncertainty weight about 'nominal'"
    if res.rigid is not None and res.stage is not None:
        import control as ct

        st, r = res.stage, res.rigid
        s = ct.tf("s")
        # same stage with the large-motion friction of the time-domain estimate (eq. 1):
        # G1 = 1/(s (M s + B)) with (M, B) of the LS instead of the small-signal FRF values
        corr = ct.ss((st.M_fd * s + st.B_fd) / (r.M * s + r.B))
        systems["variant_large_motion"] = ct.series(corr, res.full)
        desc["variant_large_motion"] = (
            "full model with the time-domain (large-motion) mass "
            "and damping in G1: the design must stabilise it too"
        )
    data = {"identification": res.summary()}
    if "time_domain" in data["identification"]:
        data["time_domain"] = data["identification"].pop("time_domain")
    inputs = [args.data] + ([args.record] if args.record else [])
    mf = ModelFile(kind="plant", name=Path(args.data).stem, systems=systems,
                   units={"input": "u (plant input units)", "output": "m", "time": "s",
                          "frequency": "rad/s"}, data=data, descriptions=desc,
                   provenance=provenance(tuple(inputs)))  # fmt: skip
    figs = []
    if args.figures:
        with staged_output_dir(args.figures, args.force) as tmp:
            figs = _figures(Path(tmp), res, rec)
        figs = [str(Path(args.figures) / Path(f).name) for f in figs]
    save_model(args.out, mf, force=args.force)
    say(f"wrote {args.out}" + (f" and {len(figs)} figure(s) in {args.figures}" if figs else ""))
    # the result line on stdout (--quiet silences the progress on stderr only)
    print(f"fit {res.fit_percent:.2f} % over {res.band[0]:.4g} ... {res.band[1]:.4g} rad/s; "
          f"nominal order {res.nominal.nstates}, full order {res.full.nstates}")  # fmt: skip
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "identify",
        help="fit a stage model and its uncertainty weight to a measured FRF",
        description=(
            "Read a measured FRF (CSV with a header such as 'freq_hz,re,im', NPZ) or a "
            "closed-loop multisine record (columns u, y_m, r), fit the structured stage model "
            "(rigid body + flexible modes + lag + high-frequency factor) or a rational model, "
            "the data-driven uncertainty weight and, with --record, the time-domain estimate "
            "of mass and friction (paper eq. 1); write a muarc-model JSON file."
        ),
    )
    p.add_argument("data", help="FRF file (.csv/.npz) or multisine time record")
    p.add_argument("--out", required=True, help="model file to write (JSON)")
    p.add_argument("--record", help="tracking time record (u, y_m; fs) for the time-domain LS")
    p.add_argument("--structure", choices=["stage", "rational"], default="stage")
    p.add_argument("--modes", type=int, default=1, help="flexible modes of G2 (default 1)")
    p.add_argument("--no-lag", action="store_true", help="no first-order lag in G2")
    p.add_argument(
        "--high-orders",
        type=int_pair,
        default=(7, 8),
        metavar="Z,P",
        help="zeros,poles of the high-frequency factor G3 (default 7,8 as eq. 7)",
    )
    p.add_argument("--no-high", action="store_true", help="no high-frequency factor")
    p.add_argument("--band", type=float_pair, metavar="LO,HI", help="fit band (rad/s)")
    p.add_argument("--split", type=positive, help="split frequency (rad/s; default: from the "
                   "data, twice the highest modelled resonance)")  # fmt: skip
    p.add_argument(
        "--orders",
        type=int_pair,
        default=(4, 6),
        metavar="Z,P",
        help="zeros,poles of the rational fit (default 4,6)",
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
    p.add_argument("--beta", type=positive, help="arctan sharpness of the friction (s/m); "
                   "estimated from the record if omitted")  # fmt: skip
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
