"""The ``muarc`` command: one module per verb.

Each verb module defines ``register(subparsers)``, which adds its parser and
sets ``func`` (a callable taking the parsed arguments and returning an exit
code).  :func:`main` is the one error boundary: a :class:`muarc.MuarcError`
(or an ``OSError``) ends in one line on stderr, ``muarc: error: ...``, and exit
code 2 (1 for a failed computation); ``--debug`` shows the traceback instead;
Ctrl-C exits 130 with one line.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from muarc import __version__
from muarc.errors import MuarcError

__all__ = ["build_parser", "main"]

#: verb modules, in the order ``muarc --help`` lists them
VERBS = ("info", "reproduce", "montecarlo", "campaign")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``muarc`` command."""
    import importlib

    parser = argparse.ArgumentParser(
        prog="muarc",
        description=(
            "Robust precision motion control: mu-analysis, D-K synthesis, adaptive "
            "robust feedforward, and the paper reproduction on a digital twin."
        ),
    )
    parser.add_argument("--version", action="version", version=f"muarc {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the full traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for verb in VERBS:
        importlib.import_module(f"muarc.cli.{verb}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``muarc`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        if args.debug:
            raise
        print("muarc: interrupted", file=sys.stderr)
        return 130
    except (MuarcError, OSError) as exc:
        if args.debug:
            raise
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"muarc: error: {msg}", file=sys.stderr)
        return 1 if isinstance(exc, RuntimeError) else 2
