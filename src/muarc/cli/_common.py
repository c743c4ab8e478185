"""Shared pieces of the verbs of the "own stage" path (progress, outputs, option parsing)."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

from muarc.errors import MuarcError, MuarcInputError

__all__ = [
    "Say",
    "add_figures_flag",
    "add_output_flags",
    "float_pair",
    "input_limit",
    "int_pair",
    "integer_at_least",
    "sample_rate",
]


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
    p.add_argument(
        "--force",
        action="store_true",
        help="overwrite an existing output file, or replace a previous muarc output folder "
        "(a folder muarc did not write is never replaced)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress output on stderr")


def add_figures_flag(p: argparse.ArgumentParser, files: str) -> None:
    """``--no-figures``: the verb writes ``files`` into its output folder, no PNG figures."""
    p.add_argument(
        "--no-figures",
        action="store_true",
        help=f"write {files} only, no figures (quicker: for batches of runs)",
    )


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


def integer_at_least(minimum: int) -> Callable[[str], int]:
    """The argparse type of an integer >= ``minimum`` (a count: 0, a number of workers: 1).

    Examples
    --------
    >>> integer_at_least(1)("4")
    4
    >>> integer_at_least(0)("-1")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: expected an integer >= 0, got '-1'
    """

    def integer(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or v < minimum:
            raise argparse.ArgumentTypeError(f"expected an integer >= {minimum}, got {text!r}")
        return v

    return integer


def positive(text: str) -> float:
    """A number > 0 (argparse type)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not v > 0 or v == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def _checked(text: str, check, what: str) -> float:
    # the checks of the controller file (muarc.design.controller_file): one rule for the
    # file's value and the option's; imported here only when the option is given
    try:
        v = float(text)
    except ValueError:
        v = text  # the check's message names it
    try:
        return check(v, what)
    except MuarcError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def sample_rate(text: str) -> float:
    """A sampling rate in Hz within 1 Hz ... 10 MHz (argparse type).

    Examples
    --------
    >>> sample_rate("5000")
    5000.0
    >>> sample_rate("1e-9")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: the sampling rate must be a number of Hz in [1, 1e+07], found 1e-09
    """
    from muarc.design.controller_file import check_sample_rate

    return _checked(text, check_sample_rate, "the sampling rate")


def input_limit(text: str) -> float:
    """An input limit ``u_max``: a number > 0, or ``inf`` for none (argparse type).

    Examples
    --------
    >>> input_limit("0.3"), input_limit("inf")
    (0.3, inf)
    >>> input_limit("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: the input limit must be a number > 0 (input units) ... found 0.0
    """
    from muarc.design.controller_file import check_u_max

    return _checked(text, check_u_max, "the input limit")


def require(cond: bool, msg: str) -> None:
    """Raise a one-line input error unless ``cond``."""
    if not cond:
        raise MuarcInputError(msg)
