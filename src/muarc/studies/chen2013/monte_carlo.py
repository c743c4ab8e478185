"""Monte Carlo runs of the paper's cases (paper §5) over random twin parameters.

Each run draws the listed twin parameters uniformly from their intervals
(the rest keep the twin's defaults), runs
:func:`muarc.studies.chen2013.run_paper_case` and records
:func:`muarc.metrics.tracking_metrics`.  C1 uses the printed controller of
eq. 20 unless ``K=`` is given (e.g. the synthesised K of ``muarc reproduce``).
Settings are checked before the first run (:func:`monte_carlo_problems`):
a duration or a number of runs whose arrays would not fit in memory is
refused with the estimate.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from muarc.errors import MuarcInputError
from muarc.plant.twin import DigitalTwin, TwinParameters
from muarc.studies.chen2013.config import MEMORY_BUDGET, duration_problems
from muarc.studies.chen2013.twin import default_twin

__all__ = [
    "DEFAULT_SPREAD",
    "SPREAD_UNITS",
    "MonteCarloError",
    "MonteCarloResult",
    "describe_spread",
    "monte_carlo",
    "monte_carlo_problems",
]


class MonteCarloError(MuarcInputError):
    """Bad Monte Carlo settings (names the argument, what was expected and found)."""


#: default intervals: load up to 0.2 kg, disturbance +-0.2, friction +-33 %
DEFAULT_SPREAD: Mapping[str, tuple[float, float]] = {
    "load_mass": (0.0, 0.2),
    "Fdis": (-0.2, 0.2),
    "Af": (0.10, 0.20),
    "B": (0.15, 0.30),
}

#: units of the twin parameters a spread may vary (u is a force in N)
SPREAD_UNITS: Mapping[str, str] = {
    "load_mass": "kg",
    "M": "kg",
    "Fdis": "N",
    "Af": "N",
    "B": "N·s/m",
    "beta": "s/m",
    "lag_pole": "rad/s",
    "noise_std": "m",
    "ripple_amplitude": "N",
    "ripple_period": "m",
}

_METRICS = ("eM", "eF", "eS", "L2e", "L2u")


def describe_spread(spread: Mapping[str, tuple[float, float]] | None = None) -> str:
    """``"load_mass in [0, 0.2] kg, ..."``: the intervals with their units.

    Examples
    --------
    >>> describe_spread({"load_mass": (0.0, 0.2), "B": (0.15, 0.3)})
    'load_mass in [0, 0.2] kg, B in [0.15, 0.3] N·s/m'
    """
    spread = DEFAULT_SPREAD if spread is None else spread
    return ", ".join(
        f"{k} in [{lo:g}, {hi:g}]" + (f" {SPREAD_UNITS[k]}" if k in SPREAD_UNITS else "")
        for k, (lo, hi) in spread.items()
    )


def monte_carlo_problems(
    n_runs: object, duration: object = 20.0, seed: object = 0, n_params: int = 4
) -> list[tuple[str, str]]:
    """``[(argument, message)]`` for settings that cannot work (empty if all is well).

    ``duration`` (s) is checked against the memory a run needs
    (:func:`muarc.studies.chen2013.config.run_bytes`); ``n_runs`` against the
    memory of the per-run records.

    Examples
    --------
    >>> monte_carlo_problems(-3, duration=1e9, seed=-1)[0]
    ('n_runs', 'n_runs must be an integer >= 1, got -3')
    """
    out: list[tuple[str, str]] = []
    if isinstance(n_runs, bool) or not isinstance(n_runs, int | np.integer) or n_runs < 1:
        out.append(("n_runs", f"n_runs must be an integer >= 1, got {n_runs!r}"))
    elif n_runs * (n_params + len(_METRICS) + 1) * 8 > MEMORY_BUDGET:
        most = MEMORY_BUDGET // ((n_params + len(_METRICS) + 1) * 8)
        out.append(("n_runs", f"n_runs = {n_runs} does not fit in memory (at most {most})"))
    if isinstance(duration, bool) or not isinstance(duration, int | float | np.floating):
        out.append(("duration", f"duration must be a number of seconds, got {duration!r}"))
    elif not (np.isfinite(duration) and duration > 0):
        out.append(("duration", f"duration must be finite and > 0 (s), got {duration!r}"))
    else:
        out += [("duration", m) for m in duration_problems(float(duration), "duration")]
    if seed is not None and (
        isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0
    ):
        out.append(("seed", f"seed must be an integer >= 0 (a numpy seed), got {seed!r}"))
    return out


@dataclass(frozen=True)
class MonteCarloResult:
    """Per-run parameters and metrics of :func:`monte_carlo`.

    Attributes
    ----------
    controller, speed : str
        The case run.
    params : dict of ndarray
        Sampled value of every varied parameter, shape ``(n_runs,)``.
    metrics : dict of ndarray
        ``eM, eF, eS, L2e`` (m) and ``L2u`` (input units) per run; NaN for a
        diverged run.
    diverged : ndarray of bool
        Runs stopped by :class:`muarc.sim.SimulationDivergedError`.
    time_s : float
        Wall time of all runs (s).
    """

    controller: str
    speed: str
    params: dict[str, np.ndarray]
    metrics: dict[str, np.ndarray]
    diverged: np.ndarray
    time_s: float

    @property
    def n_runs(self) -> int:
        """Number of runs."""
        return int(self.diverged.size)

    def summary(self) -> dict[str, dict[str, float]]:
        """Mean, standard deviation and maximum of each metric over the finished runs."""
        out = {}
        for k, v in self.metrics.items():
            ok = v[np.isfinite(v)]
            out[k] = {
                "mean": float(ok.mean()) if ok.size else float("nan"),
                "std": float(ok.std()) if ok.size else float("nan"),
                "max": float(ok.max()) if ok.size else float("nan"),
            }
        return out


def _check_spread(spread: Mapping[str, tuple[float, float]]) -> None:
    names = {f.name for f in dataclasses.fields(TwinParameters)} - {"force_path"}
    problems = []
    for k, bounds in spread.items():
        if k not in names:
            problems.append(f"unknown twin parameter {k!r} (known: {', '.join(sorted(names))})")
            continue
        try:
            lo, hi = (float(b) for b in bounds)
        except (TypeError, ValueError):
            problems.append(f"{k}: expected an interval (low, high), got {bounds!r}")
            continue
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            problems.append(f"{k}: expected finite low <= high, got ({lo}, {hi})")
    if problems:
        raise MonteCarloError("invalid Monte Carlo spread: " + "; ".join(problems))


def monte_carlo(
    controller: str = "C1",
    speed: str = "low",
    n_runs: int = 100,
    *,
    spread: Mapping[str, tuple[float, float]] | None = None,
    rng: np.random.Generator | None = None,
    twin: DigitalTwin | None = None,
    final_window: float = 10.0,
    progress: Callable[[int, int], None] | None = None,
    **case_overrides: Any,
) -> MonteCarloResult:
    """Run one of the paper's cases ``n_runs`` times over random twin parameters.

    Parameters
    ----------
    controller, speed : str
        As in :func:`muarc.studies.chen2013.run_paper_case` (``"C1"``/``"C2"``,
        ``"low"``/``"high"``); C1 uses the printed K of eq. 20 unless
        ``K=`` is passed.
    n_runs : int
        Number of runs (>= 1).
    spread : mapping, optional
        ``{parameter: (low, high)}``: twin parameters drawn uniformly from
        these intervals (SI units); default :data:`DEFAULT_SPREAD`.
    rng : numpy.random.Generator, optional
        Source of the draws (default ``numpy.random.default_rng(0)``).
    twin : DigitalTwin, optional
        Nominal twin whose other parameters are kept.
    final_window : float
        Window of eF and eS (s).
    progress : callable, optional
        ``progress(done, n_runs)`` after each run.
    **case_overrides
        Passed to :func:`muarc.studies.chen2013.run_paper_case` (e.g. ``K``,
        ``duration`` in s).

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    MonteCarloError
        Unknown parameter names, bad intervals, ``n_runs < 1``, a duration
        or number of runs that does not fit in memory, a bad ``rng``
        (all before the first run).
    ValueError
        A draw the twin rejects (e.g. a negative mass).

    Examples
    --------
    Two shortened (2 s) runs of the low-speed C1 case:

    >>> import numpy as np
    >>> from muarc.studies.chen2013.monte_carlo import monte_carlo
    >>> mc = monte_carlo("C1", "low", n_runs=2, rng=np.random.default_rng(0), duration=2.0,
    ...                  final_window=0.5)
    >>> mc.metrics["eM"].shape, mc.diverged.tolist()
    ((2,), [False, False])
    """
    from muarc.metrics import tracking_metrics
    from muarc.sim import SimulationDivergedError
    from muarc.studies.chen2013.cases import PAPER_DURATION, run_paper_case

    spread = DEFAULT_SPREAD if spread is None else spread
    duration = case_overrides.get("duration", PAPER_DURATION)
    problems = monte_carlo_problems(n_runs, duration, None, n_params=len(spread))
    if problems:
        raise MonteCarloError("; ".join(m for _, m in problems))
    _check_spread(spread)
    rng = np.random.default_rng(0) if rng is None else rng
    if not isinstance(rng, np.random.Generator):
        raise MonteCarloError(
            f"rng must be a numpy.random.Generator (numpy.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    base = (default_twin() if twin is None else twin).params
    params = {k: rng.uniform(lo, hi, n_runs) for k, (lo, hi) in spread.items()}
    metrics = {k: np.full(n_runs, np.nan) for k in _METRICS}
    diverged = np.zeros(n_runs, dtype=bool)
    t0 = time.perf_counter()
    for i in range(n_runs):
        p = dataclasses.replace(base, **{k: float(v[i]) for k, v in params.items()})
        try:
            res = run_paper_case(controller, speed, twin=DigitalTwin(p), **case_overrides)
        except SimulationDivergedError:
            diverged[i] = True
        else:
            m = tracking_metrics(res, final_window=final_window)
            for k in _METRICS:
                metrics[k][i] = m[k]
        if progress is not None:
            progress(i + 1, n_runs)
    return MonteCarloResult(
        controller=controller,
        speed=speed,
        params=params,
        metrics=metrics,
        diverged=diverged,
        time_s=time.perf_counter() - t0,
    )
