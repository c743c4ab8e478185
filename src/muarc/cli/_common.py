"""Shared pieces of the verbs of the "own stage" path (progress, outputs, option parsing)."""

from __future__ import annotations

import argparse
import sys
import time

from muarc.errors import MuarcInputError

__all__ = ["Say", "add_output_flags", "float_pair", "int_pair"]


class Say:
    """Progress lines on stderr (nothing with ``--quiet``), with the elapsed time."""

    def __init__(self, verb: str, quiet: bool) -> None:
        self.verb, self.quiet, self.t0 = verb, quiet, time.perf_counter()

    def __call__(self, msg: str) -> None:
        if not self.quiet:
            dt = time.perf_counter() - self.t0
            print(f"muarc {self.verb} [{dt:6.1f} s] {msg}", file=sys.stderr, flush=True)


def add_output_flags(p: argparse.ArgumentParser) -> None:
    """``--force`` and ``--quiet``."""
    p.add_argument("--force", action="store_true", help="overwrite existing output files")
    p.add_argument("--quiet", action="store_true", help="no progress output on stderr")


def _pair(text: str, conv, what: str) -> tuple:
    parts = [t.strip() for t in str(text).split(",")]
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected two {what} separated by a comma, got {text!r}")
    try:
        return conv(parts[0]), conv(parts[1])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected two {what}, got {text!r}") from None


def float_pair(text: str) -> tuple[float, float]:
    """``"5,5000"`` -> ``(5.0, 5000.0)`` (argparse type)."""
    return _pair(text, float, "numbers")


def int_pair(text: str) -> tuple[int, int]:
    """``"7,8"`` -> ``(7, 8)`` (argparse type)."""
    return _pair(text, int, "integers")


def positive(text: str) -> float:
    """A number > 0 (argparse type)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def require(cond: bool, msg: str) -> None:
    """Raise a one-line input error unless ``cond``."""
    if not cond:
        raise MuarcInputError(msg)
