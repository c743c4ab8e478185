"""Loader of the H-infinity benchmark set ``benchmarks/data/hinf_problems.json``.

Used by ``benchmarks/bench_hinf_suite.py`` and ``tests/robust/test_hinf_benchmarks.py``.
The data are built by ``benchmarks/data/make_hinf_problems.py`` (sources named per entry).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import control as ct
import numpy as np

DATA = Path(__file__).with_name("data") / "hinf_problems.json"

__all__ = ["DATA", "HinfProblem", "load_problems"]


@dataclass(frozen=True)
class HinfProblem:
    """One benchmark plant ``P = (A, B, C, D)``, inputs ``[w, u]``, outputs ``[z, y]``."""

    name: str
    source: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    nmeas: int
    ncont: int
    gamma_published: float | None
    gamma_published_digits: int | None
    tags: tuple[str, ...]

    @property
    def sys(self) -> ct.StateSpace:
        return ct.ss(self.a, self.b, self.c, self.d)

    @property
    def arrays(self):
        return self.a, self.b, self.c, self.d


def load_problems(names=None) -> list[HinfProblem]:
    """All problems (or those whose name is in ``names``), in file order."""
    raw = json.loads(DATA.read_text())["problems"]
    out = []
    for p in raw:
        if names is not None and p["name"] not in names:
            continue
        n = len(p["A"])
        a = np.asarray(p["A"], float).reshape(n, n)
        b = np.asarray(p["B"], float).reshape(n, -1)
        c = np.asarray(p["C"], float).reshape(-1, n)
        d = np.asarray(p["D"], float).reshape(c.shape[0], b.shape[1])
        out.append(
            HinfProblem(
                p["name"],
                p["source"],
                a,
                b,
                c,
                d,
                int(p["nmeas"]),
                int(p["ncont"]),
                p["gamma_published"],
                p["gamma_published_digits"],
                tuple(p["tags"]),
            )
        )
    return out
