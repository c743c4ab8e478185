"""``muarc simulate``: a controller file in closed loop with a user's model or the twin."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from muarc.cli._common import Say, add_figures_flag, add_output_flags, positive
from muarc.cli._motion import _default_motion, _lowest_resonance_hz, motion_spec
from muarc.errors import MuarcFileNotFoundError


def _save_signals(folder: Path, res, *extra: str) -> None:
    """The run's signals in ``folder/signals.npz`` (``extra`` fields after the error)."""
    import numpy as np

    names = ("t", "y", "y_meas", "yd", "vd", "ad", "e", *extra, "u")
    np.savez(folder / "signals.npz", **{k: getattr(res, k) for k in names})


def _twin(params: str | None):
    """The study's twin (application layer), with TwinParameters overrides from a TOML file."""
    import tomllib
    from dataclasses import fields

    from muarc.errors import MuarcInputError
    from muarc.plant.twin import TwinParameters
    from muarc.studies.chen2013.twin import default_twin, twin_parameters

    if not params:
        return default_twin()
    p = Path(params)
    if not p.exists():
        raise MuarcFileNotFoundError(f"twin parameter file {params!r} does not exist")
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise MuarcInputError(f"{params}: invalid TOML: {exc}") from None
    names = {f.name for f in fields(TwinParameters)}
    unknown = sorted(set(raw) - names)
    if unknown:
        raise MuarcInputError(
            f"{params}: unknown twin parameter(s) {unknown}; accepted: {sorted(names)}"
        )
    if "force_path" in raw:
        raw["force_path"] = tuple((tuple(n), tuple(d)) for n, d in raw["force_path"])
    from muarc.plant.twin import DigitalTwin

    return DigitalTwin(twin_parameters(**raw))


def _compiled_step(c, c_dir: str | None, td: Path, say):
    """The exported C of ``c`` (or the verified files of ``c_dir``) compiled in ``td``."""
    from muarc.export import CompiledController, compile_shared, controller_c_files
    from muarc.export.cbuild import exported_sources

    if c_dir:  # only what muarc export wrote: the manifest's files, their SHA-256 checked
        prefix, files = exported_sources(c_dir)
    else:
        prefix = "muarc_K"
        files = {k: v.encode() for k, v in controller_c_files(c, prefix).items()}
    for k, v in files.items():
        (td / k).write_bytes(v)
    srcs = sorted(td / k for k in files if k.endswith(".c"))
    lib = compile_shared(srcs, td / "libcontroller.so")
    say(f"compiled {len(srcs)} C file(s) of prefix {prefix}" + (f" from {c_dir}" if c_dir else ""))
    return CompiledController(lib.resolve(), prefix)


def _run_c(c, args, traj, twin, rng, y0, say):
    """``--runtime c``: compile in a temporary folder, removed on every path (signals too)."""
    import shutil
    import tempfile

    from muarc.signals import signals_blocked
    from muarc.sim.stepwise import run_closed_loop

    td = Path(tempfile.mkdtemp(prefix="muarc-sim-c-"))
    try:
        cc = _compiled_step(c, args.c_dir, td, say)
        cc.reset(y0)
        return run_closed_loop(
            cc.ctrl_step, traj, twin=twin, Ts=c.discrete.Ts, n_sub=args.n_sub, rng=rng
        )
    finally:  # the loaded library stays mapped; its file is not needed any more
        with signals_blocked():
            shutil.rmtree(td, ignore_errors=True)


def _settling(res, parked, stage):
    """:func:`muarc.sim.settling.check_settling` of a run on ``stage`` (its noise and encoder)."""
    from types import SimpleNamespace

    import numpy as np

    from muarc.sim.settling import check_settling, settling_floor

    floor = settling_floor(
        stage.noise_std, stage.encoder_resolution, float(np.max(np.abs(res.e_true)))
    )
    return check_settling(SimpleNamespace(t=res.t, e_true=res.e_true, parked=parked), floor=floor)


def _raise_unless_settled(chk, out: str | None) -> None:
    if not chk.settled:
        from muarc.sim.settling import LoopNotSettledError

        raise LoopNotSettledError(chk.message() + (f" (signals in {out})" if out else ""))


def _settling_dict(chk) -> dict:
    return {
        "kind": chk.kind,
        "amplitude_m": chk.amplitude_last,
        "peak_m": chk.peak_last,
        "frequency_hz": chk.frequency_hz,
        "floor_m": chk.floor,
    }


def _run_twin(args: argparse.Namespace, say) -> int:
    import numpy as np

    from muarc.design.controller_file import read_controller
    from muarc.io import load_model
    from muarc.metrics import tracking_metrics
    from muarc.outputs import check_output_dir
    from muarc.sim import as_stage_model
    from muarc.studies.chen2013.cases import paper_trajectory

    if args.duration is None:
        args.duration = 20.0
    ins = (args.controller, args.twin, args.c_dir)  # never replaced by the output
    plan = (
        None
        if not args.out
        else check_output_dir(args.out, force=args.force, kind="simulate", inputs=ins)
    )
    kf = load_model(args.controller, kind="controller")
    twin = _twin(args.twin)
    c = read_controller(kf)
    if args.no_feedforward:
        from dataclasses import replace

        c = replace(c, feedforward=None)
    traj = paper_trajectory(args.speed, duration=args.duration)
    Ts = c.discrete.Ts
    y0 = float(traj.evaluate(np.zeros(1))[0][0])
    rng = np.random.default_rng(args.seed)
    lim = "no input limit" if c.u_max == math.inf else f"input limit u_max = {c.u_max:g}"
    say(f"{args.runtime} runtime, {args.duration:g} s at {args.speed} speed, Ts = {Ts:g} s, {lim}")
    res = _twin_run(c, args, traj, twin, rng, y0, say)
    fw = min(10.0, args.duration / 2)
    m = tracking_metrics(res, final_window=fw)
    chk = _settling(res, traj.parked(res.t), as_stage_model(twin))
    say("done")
    if args.out:
        _write_twin_outputs(args, plan, res, m, chk, fw, Ts)
    _raise_unless_settled(chk, args.out)  # after the outputs: they show what the loop does
    # the result line on stdout (--quiet silences the progress on stderr only)
    print(
        f"eM {1e6 * m['eM']:.3f} um, eF {1e6 * m['eF']:.3f} um, L2e {1e6 * m['L2e']:.3f} "
        f"um, L2u {m['L2u']:.4g}, c_u {m['c_u']:.4g} ({args.runtime} runtime)"
    )
    return 0


def _twin_run(c, args, traj, twin, rng, y0, say):
    """The closed loop on the twin in the runtime ``args.runtime``: sim kernel, Python or C."""
    if args.runtime == "sim":
        from muarc.sim import simulate

        return simulate(
            c.loop_controller(), traj, twin=twin, n_sub=args.n_sub, rng=rng, check_limits=False
        )
    if args.runtime == "python":
        from muarc.sim.stepwise import run_closed_loop

        return run_closed_loop(
            c.runtime(y0=y0).step, traj, twin=twin, Ts=c.discrete.Ts, n_sub=args.n_sub, rng=rng
        )
    return _run_c(c, args, traj, twin, rng, y0, say)


def _write_twin_outputs(args, plan, res, m, chk, fw: float, Ts: float) -> None:
    """metrics.json, signals.npz and tracking.png (unless --no-figures) of a run on the twin."""

    from muarc.outputs import output_folder
    from muarc.report.timefigures import plot_tracking

    with output_folder(args.out, force=args.force, kind="simulate", plan=plan) as out:
        tmp = out.path
        (Path(tmp) / "metrics.json").write_text(
            json.dumps(
                {
                    "runtime": args.runtime,
                    "speed": args.speed,
                    "duration_s": args.duration,
                    "final_window_s": fw,
                    "Ts": Ts,
                    **{k: float(v) for k, v in m.items()},
                    "settling": _settling_dict(chk),
                },
                indent=1,
            )
            + "\n"
        )
        _save_signals(Path(tmp), res)
        if args.no_figures:
            return
        plot_tracking(
            Path(tmp) / "tracking.png",
            res.t,
            res.yd,
            {args.runtime: res.e},
            title=f"{args.controller} on the twin ({args.speed} speed)",
        )


# --- --model: the closed loop on the user's own identified model ----------------------------


def _split_delay(delay_s: float, Ts: float, computation: bool) -> tuple[float, bool]:
    """(delay realised as a Pade approximant, one-sample shift of the simulator).

    The simulator's one-sample shift (``delay=True``) is exact for a held input; it takes
    the computation delay, or else one whole sample of the model's delay when there is
    one, and a Pade approximant (phase within 1 deg up to Nyquist) takes the rest.
    """
    if computation:
        return delay_s, True
    if delay_s >= Ts:
        return delay_s - Ts, True
    return delay_s, False


def _friction(model, say) -> tuple[float, float, float]:
    """``(Af, beta, Fdis)`` of the model's time-domain fit (``identify --record``), else 0s."""
    td = model.data.get("time_domain") if isinstance(model.data, dict) else None
    if not isinstance(td, dict):
        return 0.0, 1.0, 0.0
    vals = [td.get(k) for k in ("Af", "beta_s_per_m", "Fdis")]
    if not all(isinstance(v, int | float) and math.isfinite(v) for v in vals) or vals[1] <= 0:
        say(f"friction: the time-domain fit has no usable Af, beta, Fdis ({vals}); none used")
        return 0.0, 1.0, 0.0
    af, beta, fdis = (float(v) for v in vals)
    if af < 0:
        say(f"friction: the time-domain fit has Af = {af:.4g} < 0; Coulomb friction not used")
        af = 0.0
    say(f"friction of the time-domain fit: Af {af:.4g}, beta {beta:.4g} s/m, Fdis {fdis:.4g}")
    return af, beta, fdis


def _plant(model):
    """(nominal without delay, input delay in s) through the design's reading of the file."""
    from muarc.design.default_weights import stage_model_from_file

    st = stage_model_from_file(model)
    P = st.nominal
    if st.delay_s > 0 and "nominal_no_delay" in model.systems:
        P = model.systems["nominal_no_delay"]  # 'nominal' holds the Pade of the delay
    return P, float(st.delay_s)


def _model_trajectory(args, lf, f_low, budget, friction, say):
    from muarc.sim import BackAndForth, PointToPoint, TrajectoryLimitError

    mo = _default_motion(lf, f_low, budget, friction, args.trajectory or {})
    move = PointToPoint(mo["travel"], mo["vmax"], mo["amax"], mo["jmax"])
    n_moves = 2 * max(round(mo["cycles"]), 1)
    start = 0.1
    duration = args.duration or start + n_moves * (move.duration + mo["dwell"])
    traj = BackAndForth(move, mo["dwell"], duration, start)
    need = lf.mass * mo["amax"] + lf.damping * mo["vmax"] + lf.stiffness * mo["travel"] + friction
    if need > budget:
        raise TrajectoryLimitError(
            f"the motion needs about {need:.4g} input units (m amax + c "
            f"vmax + k travel + friction), more than the input limit "
            f"{budget:g}: lower --trajectory amax/travel"
        )
    say(
        f"motion: {1e3 * mo['travel']:.4g} mm back and forth, vmax {mo['vmax']:.3g} m/s "
        f"(reached {abs(move.peak_velocity):.3g}), amax {mo['amax']:.3g} m/s^2, jmax "
        f"{mo['jmax']:.3g} m/s^3, move {move.duration:.3g} s, dwell {mo['dwell']:.3g} s, "
        f"{duration:.3g} s; peak force about {need:.3g} input units"
    )
    return traj, mo, move


def _describe(lf, f_low, P, delay_s) -> str:
    kind = (
        f"free mass {lf.mass:.4g} kg"
        if lf.free
        else f"suspended mass {lf.mass:.4g} kg on {lf.stiffness:.4g} N/m"
    )
    res = f", lowest resonance {f_low:.4g} Hz" if math.isfinite(f_low) else ""
    return f"model: {kind}, damping {lf.damping:.4g} N s/m{res}, order {P.nstates}, " + (
        f"input delay {1e6 * delay_s:.4g} us" if delay_s > 0 else "no input delay"
    )


def _write_model_outputs(args, plan, res, info: dict, zoom: tuple[float, float]) -> None:
    """metrics.json, signals.npz, tracking.png (error, zoom on the first move) and signals.png
    (the figures unless --no-figures)."""

    from muarc.outputs import output_folder
    from muarc.report.timefigures import plot_signals, plot_tracking

    title = f"{args.controller} on {args.model}"
    with output_folder(args.out, force=args.force, kind="simulate", plan=plan) as out:
        tmp = Path(out.path)
        (tmp / "metrics.json").write_text(json.dumps(info, indent=1, default=float) + "\n")
        _save_signals(tmp, res, "e_true")
        if args.no_figures:
            return
        plot_tracking(
            tmp / "tracking.png", res.t, res.yd, {"tracking error": res.e}, title=title, zoom=zoom
        )
        plot_signals(
            tmp / "signals.png",
            res.t,
            {
                "position": ({"y_d": 1e3 * res.yd, "y": 1e3 * res.y}, "mm"),
                "error e": ({"e": 1e6 * res.e}, "um"),
                "input u": ({"u": res.u}, "input units"),
            },
            title=title,
        )


def _run_model(args, say) -> int:
    import numpy as np

    from muarc.design.controller_file import read_controller
    from muarc.io import load_model
    from muarc.metrics import tracking_metrics
    from muarc.outputs import check_output_dir
    from muarc.sim import simulate
    from muarc.sim.lti_stage import low_frequency_dynamics

    _check_model_runtime(args)
    ins = (args.controller, args.model)
    plan = (
        None
        if not args.out
        else check_output_dir(args.out, force=args.force, kind="simulate", inputs=ins)
    )
    c = read_controller(load_model(args.controller, kind="controller"))
    model = load_model(args.model, kind="plant")
    if args.no_feedforward:
        from dataclasses import replace

        c = replace(c, feedforward=None)
    Ts = c.discrete.Ts
    P, delay_s = _plant(model)
    lf, f_low = low_frequency_dynamics(P), _lowest_resonance_hz(P)
    say(_describe(lf, f_low, P, delay_s))
    af, beta, fdis = _friction(model, say) if not args.no_friction else (0.0, 1.0, 0.0)
    traj, mo, move = _model_trajectory(args, lf, f_low, c.u_max, af * math.pi / 2, say)
    pade_s, shift = _split_delay(delay_s, Ts, args.computation_delay)
    stage, n_pade = _model_stage(args, P, pade_s, shift, Ts, (af, beta, fdis), say)
    res = simulate(
        c.loop_controller(),
        traj,
        twin=stage,
        n_sub=args.n_sub,
        delay=shift,
        rng=np.random.default_rng(args.seed),
        e_max=10.0 * mo["travel"],
        check_limits=False,
    )
    fw = min(2.0 * (move.duration + mo["dwell"]), traj.duration)
    m = tracking_metrics(res, final_window=fw, settle=min(0.2, mo["dwell"] / 2))
    chk = _settling(res, res.parked, stage)
    if args.out:
        info = {
            "model": args.model,
            "Ts": Ts,
            "final_window_s": fw,
            "motion": mo,
            "duration_s": traj.duration,
            "computation_delay": args.computation_delay,
            "input_delay_s": delay_s,
            "pade_delay_s": pade_s,
            "pade_order": n_pade,
            "sample_shift": shift,
            "encoder_resolution_m": args.encoder_resolution,
            "noise_std_m": args.noise_std,
            "friction": {"Af": af, "beta": beta, "Fdis": fdis},
            "mass": lf.mass,
            "damping": lf.damping,
            "stiffness": lf.stiffness,
            "settling": _settling_dict(chk),
        }
        t0 = float(traj.move_starts[0])
        zoom = (t0 - 0.02, t0 + move.duration + min(mo["dwell"], 0.2))
        _write_model_outputs(
            args, plan, res, {**info, **{k: float(v) for k, v in m.items()}}, zoom
        )
    _raise_unless_settled(chk, args.out)  # after the outputs: they show what the loop does
    print(
        f"eM {1e6 * m['eM']:.4g} um, eF {1e6 * m['eF']:.4g} um, eS {1e6 * m['eS']:.4g} um, "
        f"L2e {1e6 * m['L2e']:.4g} um, L2u {m['L2u']:.4g}, c_u {m['c_u']:.4g} (on "
        f"{args.model})"
    )
    return 0


def _check_model_runtime(args) -> None:
    """Refuse the Python and C runtimes: ``--model`` runs on the muarc.sim kernel only."""
    if args.runtime != "sim" or args.c_dir:
        from muarc.errors import MuarcInputError

        raise MuarcInputError(
            f"--model runs on the muarc.sim kernel only, got --runtime "
            f"{args.runtime}{' --c-dir' if args.c_dir else ''}: use --twin "
            "for the Python and C runtimes"
        )


def _model_stage(args, P, pade_s: float, shift: bool, Ts: float, friction, say):
    """The stage of the model (friction, delay, encoder, noise) and its Pade order."""
    from muarc.sim.lti_stage import stage_model_from_lti

    af, beta, fdis = friction
    stage = stage_model_from_lti(
        P,
        delay_s=pade_s,
        delay_omega_max=math.pi / Ts,
        coulomb=af,
        beta=beta,
        disturbance=fdis,
        encoder_resolution=args.encoder_resolution,
        noise_std=args.noise_std,
    )
    n_pade = stage.n_states - P.nstates
    parts = [f"1 sample shift ({'computation' if args.computation_delay else 'input delay'})"]
    parts = (parts if shift else []) + (
        [f"Pade order {n_pade} of {1e6 * pade_s:.4g} us of input delay"] if pade_s > 0 else []
    )
    say(
        f"Ts = {Ts:g} s; delay: {' + '.join(parts) or 'none'}; encoder "
        f"{args.encoder_resolution:g} m, noise {args.noise_std:g} m rms"
    )
    return stage, n_pade


def run(args: argparse.Namespace) -> int:
    from muarc.errors import MuarcInputError

    if (args.twin is None) == (args.model is None):
        raise MuarcInputError(
            "give --twin [PARAMS.toml] (the paper's digital twin) or --model "
            "MODEL.json (your identified stage), found " + ("both" if args.model else "neither")
        )
    say = Say("simulate", args.quiet)
    return _run_twin(args, say) if args.twin is not None else _run_model(args, say)


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="run a controller file in closed loop with your identified model or the paper's twin",
        description=(
            "Run the controller (feedback + feedforward of the file) in closed loop "
            "and print eM, eF, eS, L2e, L2u, c_u.  --model MODEL.json: on your "
            "identified model (its linear part with the input delay, the friction of "
            "its time-domain fit, the encoder, the noise, one sample of computation "
            "delay) along a back-and-forth motion scaled to the stage; a loop that "
            "diverges, grows or oscillates through the final dwell exits 1 with one "
            "line.  --twin: on the paper's digital twin along the paper's motion; "
            "--runtime python/c run the per-sample Python runtime or the exported C "
            "(compiled with the system compiler, called via ctypes)."
        ),
    )
    p.add_argument("controller", help="controller file")
    p.add_argument(
        "--model", metavar="MODEL.json", help="your plant model file (muarc identify --out)"
    )
    p.add_argument(
        "--twin",
        nargs="?",
        const="",
        default=None,
        metavar="PARAMS.toml",
        help="the paper's twin, optionally with TwinParameters overrides (TOML)",
    )
    p.add_argument(
        "--speed",
        choices=["low", "high"],
        default="low",
        help="--twin: the paper's low or high speed",
    )
    p.add_argument(
        "--duration",
        type=positive,
        default=None,
        help="seconds (default: 20 with --twin, two cycles with --model)",
    )
    _add_model_arguments(p)
    p.add_argument(
        "--runtime",
        choices=["sim", "python", "c"],
        default="sim",
        help="muarc.sim kernel (default), Python runtime, or compiled exported C (--twin only)",
    )
    p.add_argument(
        "--c-dir",
        help="with --runtime c: a folder written by muarc export --c (only the files its "
        "manifest lists, unchanged, are compiled; default: export now)",
    )
    p.add_argument("--no-feedforward", action="store_true", help="feedback only")
    p.add_argument("--n-sub", type=int, default=1, help="plant sub-steps per sample")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise (if any)")
    p.add_argument("--out", help="folder for metrics.json, signals.npz and the figures")
    add_figures_flag(p, "metrics.json and signals.npz")
    add_output_flags(p)
    p.set_defaults(func=run)


def _add_model_arguments(p) -> None:
    """The ``--model`` options: motion, encoder, noise, computation delay, friction."""
    p.add_argument(
        "--trajectory",
        type=motion_spec,
        metavar="KEY=VALUE,...",
        help="--model: the motion, keys travel (m), vmax (m/s), amax (m/s^2), jmax "
        "(m/s^3), dwell (s), cycles; default derived from the model (printed)",
    )
    p.add_argument(
        "--encoder-resolution",
        type=_nonnegative,
        default=0.0,
        metavar="M",
        help="--model: encoder quantum (m; default 0: none)",
    )
    p.add_argument(
        "--noise-std",
        type=_nonnegative,
        default=0.0,
        metavar="M",
        help="--model: measurement noise before the encoder (m rms; default 0)",
    )
    p.add_argument(
        "--computation-delay",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="--model: one sample between measurement and output (default: on, "
        "as the design assumes)",
    )
    p.add_argument(
        "--no-friction",
        action="store_true",
        help="--model: leave out the friction of the time-domain fit",
    )


def _nonnegative(text: str) -> float:
    """A finite number >= 0 (argparse type)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}"[:240]) from None
    if not (v >= 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}"[:240])
    return v
