"""``muarc info``: versions of muarc and its dependencies, and the simulator kernel in use."""

from __future__ import annotations

import argparse
import sys

from muarc import __version__


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"muarc": __version__, "python": sys.version.split()[0]}
    for dist in ("numpy", "scipy", "control", "slycot", "numba", "matplotlib"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def run(args: argparse.Namespace) -> int:
    from muarc._jit import kernel_status

    for name, ver in _versions().items():
        print(f"{name:<11} {ver}")
    print(f"simulator kernel: {kernel_status()}")
    return 0


def register(sub) -> None:
    p = sub.add_parser("info", help="print versions of muarc and its dependencies")
    p.set_defaults(func=run)
