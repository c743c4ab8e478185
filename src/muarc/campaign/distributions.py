"""Random parameters: the distributions of ``[random.NAME]`` tables and the seeds of draws.

Extension hook (uncertain models).  A distribution is a kind name with a
``check(args) -> problem | None`` and a ``draw(rng, args) -> float``
registered in :data:`DISTRIBUTIONS`.  ``usample`` (one sample of an
uncertain model per draw, in the spirit of MATLAB's ``usample``) is reserved
for the uncertain-model type of the toolbox: once it exists, its draw returns
the sampled model and the case receives it under the parameter's name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["DISTRIBUTIONS", "Distribution", "draw_seed"]


def _check_interval(args: tuple[float, ...]) -> str | None:
    lo, hi = args
    return None if lo <= hi else f"empty range [{lo:g}, {hi:g}] (need low <= high)"


def _check_normal(args: tuple[float, ...]) -> str | None:
    return None if args[1] >= 0 else f"normal standard deviation must be >= 0, got {args[1]:g}"


def _check_log(args: tuple[float, ...]) -> str | None:
    lo = args[0]
    if not lo > 0:
        return f"loguniform needs low > 0, got {lo:g}"
    return _check_interval(args)


def _usample(args: tuple[float, ...]) -> str | None:
    return "usample of an uncertain model is not available yet (see muarc.campaign.spec)"


#: kind -> (number of arguments, check(args) -> problem or None, draw(rng, args) -> float)
DISTRIBUTIONS: dict[str, tuple[int, Callable, Callable]] = {
    "uniform": (2, _check_interval, lambda rng, a: float(rng.uniform(a[0], a[1]))),
    "normal": (2, _check_normal, lambda rng, a: float(rng.normal(a[0], a[1]))),
    "loguniform": (
        2,
        _check_log,
        lambda rng, a: float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1])))),
    ),
    "usample": (1, _usample, lambda rng, a: float("nan")),
}


@dataclass(frozen=True)
class Distribution:
    """A random parameter's law: ``kind`` in :data:`DISTRIBUTIONS` and its arguments.

    Examples
    --------
    >>> import numpy as np
    >>> d = Distribution("uniform", (0.0, 0.2))
    >>> 0.0 <= d.draw(np.random.default_rng(1)) <= 0.2
    True
    """

    kind: str
    args: tuple[float, ...]

    def draw(self, rng: np.random.Generator) -> float:
        """One value from ``rng``."""
        return DISTRIBUTIONS[self.kind][2](rng, self.args)

    def describe(self) -> str:
        """E.g. ``uniform [0, 0.2]``."""
        return f"{self.kind} [{', '.join(f'{a:g}' for a in self.args)}]"


def draw_seed(root: int, draw: int) -> int:
    """The integer seed of draw ``draw``: ``SeedSequence(root).spawn(n)[draw]`` as 63 bits.

    Examples
    --------
    >>> import numpy as np
    >>> child = np.random.SeedSequence(7).spawn(3)[2]
    >>> draw_seed(7, 2) == int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
    True
    """
    child = np.random.SeedSequence(int(root), spawn_key=(int(draw),))
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
