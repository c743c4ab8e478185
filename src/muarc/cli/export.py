"""``muarc export``: C99 sources and coefficient files of a controller for a real-time target."""

from __future__ import annotations

import argparse
from pathlib import Path

from muarc.cli._common import Say, add_output_flags, positive

_README = """Controller exported by muarc ({name}, prefix {P}).

Files
  {P}.h                 declarations (include this); C99, only <math.h>, no dynamic memory
  {P}_ss.c, {P}_ss_f.c    feedback as state space, double / float
  {P}_sos.c, {P}_sos_f.c  feedback as second-order sections (DF2T), double / float
  {P}_ctrl.c            complete controller: feedback + feedforward + limit + estimator
  {P}_coefficients.json/.npz  the same numbers for other targets

Per sample (Ts = {Ts:g} s), with y measured and yd, vd, ad the desired position,
velocity and acceleration (SI units):
    static {P}_ctrl_state s;   {P}_ctrl_init(&s, y_initial);
    u = {P}_ctrl_step(&s, y, yd, vd, ad);
Feedback only: u = {P}_ss_step(&fb_state, yd - y);

Build: cc -std=c99 -O2 -c {P}_*.c   (link with -lm)
"""


def _ff_kind(ff) -> str:
    return "none" if ff is None else ("adaptive" if ff.adaptive else "static")


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from muarc.design.controller_file import read_controller
    from muarc.export import check_prefix, coefficient_files, controller_c_files
    from muarc.io import check_output_dir, load_model, staged_output_dir

    say = Say("export", args.quiet)
    P = check_prefix(args.prefix)
    check_output_dir(args.c, args.force)
    kf = load_model(args.controller, kind="controller")
    c = read_controller(kf, sample_rate_hz=args.sample_rate)
    if args.no_feedforward:
        c = replace(c, feedforward=None)
    say(
        f"{args.controller}: {c.discrete.n_states} states at Ts = {c.discrete.Ts:g} s, "
        f"feedforward {_ff_kind(c.feedforward)}"
    )
    files = controller_c_files(c, P)
    blobs = coefficient_files(c, P)
    if args.check_compile:
        import tempfile

        from muarc.export import compile_shared

        with tempfile.TemporaryDirectory() as td:
            for k, v in files.items():
                (Path(td) / k).write_text(v)
            compile_shared(sorted(Path(td).glob("*.c")), Path(td) / "check.so")
        say("compiled cleanly with -std=c99 -Wall -Wextra -pedantic -Werror")
    with staged_output_dir(args.c, args.force) as tmp:
        for k, v in files.items():
            (Path(tmp) / k).write_text(v)
        for k, v in blobs.items():
            (Path(tmp) / k).write_bytes(v)
        (Path(tmp) / "README.txt").write_text(_README.format(name=args.controller, P=P,
                                                              Ts=c.discrete.Ts))  # fmt: skip
    n = len(files) + len(blobs) + 1
    say(f"wrote {n} files in {args.c}")
    # the result line on stdout (--quiet silences the progress on stderr only)
    print(f"{args.c}: {', '.join(sorted(files))} and coefficients (.json, .npz)")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "export",
        help="write the controller as C99 (state space, sections, ARC estimator) + coefficients",
        description=("Generate C99 sources (double and float state space and second-order "
                     "sections, the adaptive feedforward and projection estimator, the complete "
                     "per-sample controller; only <math.h>, no dynamic memory) and JSON/NPZ "
                     "coefficient files of a controller file."),
    )  # fmt: skip
    p.add_argument("controller", help="controller file (muarc design --out)")
    p.add_argument("--c", required=True, metavar="DIR", help="output folder of the C code")
    p.add_argument("--prefix", default="muarc_K", help="C identifier prefix (default muarc_K)")
    p.add_argument("--sample-rate", type=positive, help="resample the continuous K (Hz)")
    p.add_argument("--no-feedforward", action="store_true", help="feedback only")
    p.add_argument(
        "--check-compile",
        action="store_true",
        help="compile the sources with the system C compiler before writing",
    )
    add_output_flags(p)
    p.set_defaults(func=run)
