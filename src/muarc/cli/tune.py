"""``muarc tune``: a fixed-structure controller tuned directly on measured FRFs (no model).

Every FRF file (the CSV/NPZ format ``muarc identify`` reads, each on its own
lines) is one loop the controller must close: disk margin, certified stability
(Nyquist count on the lines) and the largest |S| bandwidth, all on the measured
lines with the zero-order hold and one sample of computation delay at
``--sample-rate`` (:mod:`muarc.design.frf_tune_opt`).  The output is a controller
file like ``muarc design`` writes (``K``, ``K_discrete`` and a ``design`` record),
so ``muarc analyze``, ``simulate`` and ``export`` take it.
"""

from __future__ import annotations

import argparse
import math

from muarc.cli._common import Say, add_output_flags, integer_at_least, positive, sample_rate


def _margin(text: str) -> float:
    v = positive(text)
    if not v < 2.0:
        raise argparse.ArgumentTypeError(f"expected a disk margin in (0, 2), got {text!r}")
    return v


def frf_lines(i: int, path: str, m, c, between: float) -> list[str]:
    """What is printed per FRF: crossover, margins, |S| bandwidth and the certificate."""
    lo, hi = m.gain_margin_lower, m.gain_margin_upper
    db = lambda x: f"{20 * math.log10(x):+.1f} dB" if 0 < x < math.inf else "none"  # noqa: E731
    return [
        f"FRF {i} ({path}): crossover {m.crossover_hz:.4g} Hz, |S| bandwidth "
        f"{m.s_bandwidth_hz:.4g} Hz, peak |S| {m.peak_sensitivity_db:.2f} dB",
        f"  disk margin {m.disk_margin:.3f} on the lines ({between:.3f} with points between "
        f"them), gain margins {db(lo)} / {db(hi)}, phase margin {m.phase_margin_deg:.3g} deg",
        f"  {c.line()}",
    ]


def _model_file(res, args):
    import control as ct

    from muarc.design.controller_file import CONVENTION
    from muarc.io import ModelFile, provenance

    T = 1.0 / res.sample_rate_hz
    # the loop K was tuned for, so that muarc analyze rebuilds it from a model file: the
    # measured plant, a zero-order hold and one sample of computation (frf_tune.frf_loop)
    facts = {
        "kind": "frf_tuned",
        "computation_delay_samples": 1,
        "hold": "zoh",
        "loop": "P(jw) ZOH z^-1 K_discrete; K is the w-plane prototype (Tustin)",
    }
    design = {**res.summary(), "structure": f"frf_tune:{res.structure}",
              "frf_files": list(args.frf), "design_plant": facts}  # fmt: skip
    return ModelFile(
        kind="controller", name="K",
        systems={"K": res.K, "K_discrete": ct.ss(res.K_discrete)},
        units={"input": "m (yd - y)", "output": "u", "time": "s"},
        data={"controller": {"convention": CONVENTION, "u_max": math.inf}, "design": design,
              "weights": {}},
        descriptions={"K": "continuous (w-plane) prototype tuned on FRFs, " + CONVENTION,
                      "K_discrete": f"sampled controller (Ts = {T:g} s, Tustin of K), "
                                    + CONVENTION},
        provenance=provenance(tuple(args.frf)),
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    from muarc.design.frf_tune_opt import DEFAULT_STRUCTURE, tune_on_frfs
    from muarc.io import read_frf, save_model
    from muarc.outputs import check_output_file

    if args.structure is None:
        args.structure = DEFAULT_STRUCTURE
    say = Say("tune", args.quiet)
    check_output_file(args.out, force=args.force, inputs=tuple(args.frf))
    frfs = []
    for path in args.frf:
        d = read_frf(path)
        frfs.append((d.omega, d.H))
        say(f"{path}: {d.omega.size} lines, {d.freq_hz[0]:.4g} ... {d.freq_hz[-1]:.4g} Hz")
    say(f"tuning {args.structure} at {args.sample_rate:g} Hz for a disk margin {args.margin:g} "
        f"on {len(frfs)} FRF(s), seed {args.seed}")  # fmt: skip
    res = tune_on_frfs(
        frfs, args.sample_rate, structure=args.structure, margin=args.margin,
        unstable_poles=args.unstable_poles, integrators=args.integrators,
        max_sensitivity_db=args.max_sensitivity_db, seed=args.seed, n_starts=args.starts,
    )  # fmt: skip
    save_model(args.out, _model_file(res, args), force=args.force)
    say(f"wrote {args.out}")
    print(f"tuned {res.structure} on {len(frfs)} FRF(s) at {res.sample_rate_hz:g} Hz "
          f"(order {res.K.nstates}; notches started at "
          f"{', '.join(f'{f:.4g}' for f in res.notches_hz) or 'none'} Hz)")  # fmt: skip
    for i, (p, m, c, b) in enumerate(zip(args.frf, res.metrics, res.certificates,
                                         res.disk_margin_between_lines, strict=True)):  # fmt: skip
        for line in frf_lines(i, p, m, c, b):
            print(f"  {line}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "tune",
        help="tune a fixed-structure controller directly on measured FRFs (no model)",
        description=(
            "Tune a PID with notches and a roll-off (or another block list) so that the "
            "sampled loop on every measured FRF (zero-order hold, one sample of computation "
            "delay) reaches the disk margin, is certified stable by a Nyquist count on the "
            "lines, and has the highest |S| bandwidth. Writes a controller file as muarc "
            "design does. See docs/tune.md."
        ),
    )
    p.add_argument("frf", nargs="+", help="measured FRF files (CSV/NPZ as muarc identify reads)")
    p.add_argument("--out", required=True, help="controller file to write (JSON)")
    p.add_argument("--sample-rate", type=sample_rate, required=True,
                   help="rate of the controller (Hz), above twice every top line")  # fmt: skip
    # the default is resolved in run(): the parser must not import the numerical stack
    p.add_argument("--structure", default=None,
                   help="comma-separated blocks: pid|pi|gain, notch:K, lowpass|lowpass2, "
                        "leadlag (default: a PID, a notch at each of the two largest "
                        "resonances, a second-order low-pass)")  # fmt: skip
    p.add_argument("--margin", type=_margin, default=0.5,
                   help="disk margin every loop must reach (balanced; default 0.5)")  # fmt: skip
    p.add_argument("--unstable-poles", type=integer_at_least(0), default=0,
                   help="open-loop plant poles in Re s > 0 (default 0)")  # fmt: skip
    p.add_argument(
        "--integrators",
        type=integer_at_least(0),
        help="plant poles at s = 0 (default: counted from the low-frequency slope)",
    )
    p.add_argument(
        "--max-sensitivity-db",
        type=float,
        help="bound on |S| on every line (dB; default: the disk margin's only)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the perturbed starts")
    p.add_argument(
        "--starts", type=integer_at_least(0), default=4, help="local searches (default 4)"
    )
    add_output_flags(p)
    p.set_defaults(func=run)
