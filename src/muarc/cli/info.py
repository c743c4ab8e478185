"""``muarc info``: versions of muarc and its dependencies, and the simulator kernel in use;
``--compile`` compiles the kernels once (numba's disk cache), ahead of the first run."""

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
    if args.compile:
        import os

        from muarc.sim.warmup import compile_kernels

        # numba compiles in one thread: a second core compiles the other half side by side
        took = compile_kernels(processes=min(2, os.cpu_count() or 1))
        print(f"kernels compiled or loaded from the cache in {took:.1f} s")
    return 0


def register(sub) -> None:
    p = sub.add_parser("info", help="print versions of muarc and its dependencies")
    p.add_argument(
        "--compile",
        action="store_true",
        help="compile the simulator's kernels now (once per install; later runs load them)",
    )
    p.set_defaults(func=run)
