"""Experiment definitions for ``muarc reproduce``: frozen dataclasses loadable from TOML.

A TOML file may override any field; unknown keys, wrong types and impossible
values are all collected and reported together in one :class:`ConfigError`.

Example
-------
.. code-block:: toml

    [ident]
    periods = 10

    [design]
    rs_target = 1.13
    max_order = 9

    [experiments]
    duration_s = 24.0
"""

from __future__ import annotations

import math
import tomllib
import types
import typing
from dataclasses import MISSING, dataclass, field, fields, is_dataclass, replace
from numbers import Integral, Real
from pathlib import Path
from typing import Any

from muarc.errors import MuarcError

__all__ = [
    "ConfigError",
    "DesignConfig",
    "LIMITS",
    "design_setting_problems",
    "run_bytes",
    "ExperimentsConfig",
    "IdentConfig",
    "ReproduceConfig",
    "load_config",
]


class ConfigError(MuarcError, ValueError):
    """Invalid experiment configuration; ``problems`` lists every issue found."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        lines = "\n".join(f"  - {p}" for p in self.problems)
        super().__init__(f"invalid configuration ({len(self.problems)} problem(s)):\n{lines}")


@dataclass(frozen=True)
class IdentConfig:
    """Identification step (paper §3: multisine FRF, time-domain least squares).

    Parameters
    ----------
    periods : int
        Multisine periods recorded after the transient.
    velocity_target : float
        Excitation level as ``beta * rms(velocity)`` (keeps the friction in its
        small-signal range; see :func:`muarc.ident.identify_twin`).
    seed : int
        Seed of the random generator (phases, noise).
    """

    periods: int = 10
    velocity_target: float = 0.1
    seed: int = 1


@dataclass(frozen=True)
class DesignConfig:
    """mu-synthesis step (paper §4.2, Fig. 3, eqs. 19-20).

    Parameters
    ----------
    rs_target : float
        Required robust-stability margin 1/mu_RS (paper: 1.13).
    n_omega : int
        Frequency points of the mu grid (log-spaced ``omega_min``..``omega_max``).
    omega_min, omega_max : float
        Grid limits (rad/s).
    dk_iterations : int
        Maximum D-K iterations per design.
    d_order : int
        Order of the fitted D-scales.
    max_order : int
        Largest controller order after reduction (paper: 9).
    rho_iterations : int
        Bisection steps of the performance scale.
    use_data_weight : bool
        Use the data-driven uncertainty weight instead of the paper's wunc.
    """

    rs_target: float = 1.13
    n_omega: int = 221
    omega_min: float = 0.1
    omega_max: float = 1e5
    dk_iterations: int = 4
    d_order: int = 2
    max_order: int = 9
    rho_iterations: int = 6
    use_data_weight: bool = False


@dataclass(frozen=True)
class ExperimentsConfig:
    """Closed-loop experiments (paper §5).

    Parameters
    ----------
    duration_s : float
        Length of each run (s); eF is taken over the last ``final_window_s``.
    final_window_s : float
        Window of the final tracking accuracy eF (paper: 10 s).
    speeds : tuple of str
        Which of ``"low"`` (0.4 m/s) and ``"high"`` (1 m/s) to run.
    """

    duration_s: float = 24.0
    final_window_s: float = 10.0
    speeds: tuple[str, ...] = ("low", "high")


@dataclass(frozen=True)
class ReproduceConfig:
    """Everything ``muarc reproduce`` does; defaults reproduce the paper."""

    ident: IdentConfig = field(default_factory=IdentConfig)
    design: DesignConfig = field(default_factory=DesignConfig)
    experiments: ExperimentsConfig = field(default_factory=ExperimentsConfig)
    quick: bool = False

    def validate(self) -> list[str]:
        """Impossible values (types are checked when loading); one message per problem."""
        p: list[str] = []
        i, d, e = self.ident, self.design, self.experiments
        p += _range("ident.periods", i.periods, "periods", "noise variance needs 2")
        if i.periods >= 2:
            need = (i.periods + 1) * _IDENT_SAMPLES * _IDENT_BYTES_PER_SAMPLE
            if need > MEMORY_BUDGET:
                p.append(
                    f"ident.periods = {i.periods} needs about {need / 2**30:.1f} GiB "
                    f"(limit {MEMORY_BUDGET / 2**30:.0f} GiB: at most "
                    f"{_max_periods()} periods of {_IDENT_SAMPLES} samples)"
                )
        p += _range("ident.velocity_target", i.velocity_target, "velocity_target",
                    "beta * rms(velocity); above 10 the friction is saturated")  # fmt: skip
        p += _range("ident.seed", i.seed, "seed", "a numpy seed")
        p += design_setting_problems(
            rs_target=d.rs_target,
            n_omega=d.n_omega,
            omega_min=d.omega_min,
            omega_max=d.omega_max,
            dk_iterations=d.dk_iterations,
            d_order=d.d_order,
            max_order=d.max_order,
            rho_iterations=d.rho_iterations,
            prefix="design.",
        )
        if not e.final_window_s > 0:
            p.append(f"experiments.final_window_s must be > 0, got {e.final_window_s}")
        if not e.duration_s > e.final_window_s:
            p.append(
                f"experiments.duration_s must exceed final_window_s "
                f"({e.final_window_s}), got {e.duration_s}"
            )
        else:
            p += duration_problems(e.duration_s, "experiments.duration_s")
        bad = [s for s in e.speeds if s not in ("low", "high")]
        if bad or not e.speeds:
            p.append(
                "experiments.speeds must be a non-empty subset of ['low', 'high'], "
                f"got {list(e.speeds)}"
            )
        return p


#: memory a single step may use (bytes); settings that need more are refused up front
MEMORY_BUDGET = 4 * 2**30
#: samples per multisine period at fs = 10 kHz (1 Hz line spacing, paper §3)
_IDENT_SAMPLES = 10000
#: peak memory of the identification per recorded sample (bytes): the peak RSS of
#: identify_twin grows by 113 B per sample (2 -> 32 periods of 10 000 samples), doubled
_IDENT_BYTES_PER_SAMPLE = 250
#: memory of one closed-loop run per control sample at 5 kHz (bytes): the peak RSS of
#: run_paper_case grows by 186 B per sample (20 s -> 200 s; the result holds 141), doubled
_RUN_BYTES_PER_SAMPLE = 400
_FS_CONTROL = 5000.0

#: admissible settings: name -> (lowest, highest, lowest excluded); integers where
#: the lowest value is an int.  The one definition of these limits (config and design).
LIMITS: dict[str, tuple[float, float, bool]] = {
    "periods": (2, math.inf, False),
    "velocity_target": (0.0, 10.0, True),
    "seed": (0, math.inf, False),
    "rs_target": (0.0, 10.0, True),
    "n_omega": (20, 5000, False),
    "omega_min": (1e-4, math.inf, False),
    "omega_max": (0.0, 1e7, True),
    "dk_iterations": (1, 20, False),
    "d_order": (0, 8, False),
    "max_order": (1, 200, False),
    "rho_iterations": (0, 30, False),
}


def _max_periods() -> int:
    return int(MEMORY_BUDGET // (_IDENT_SAMPLES * _IDENT_BYTES_PER_SAMPLE)) - 1


def run_bytes(duration_s: float) -> float:
    """Estimated memory (bytes) of one closed-loop run of ``duration_s`` seconds at 5 kHz.

    The per-sample figure is the measured growth of the peak memory of
    ``run_paper_case`` with the duration (every recorded signal, the trajectory
    and the estimator history), doubled.

    Examples
    --------
    >>> round(run_bytes(24.0) / 2**20)
    46
    """
    return float(duration_s) * _FS_CONTROL * _RUN_BYTES_PER_SAMPLE


def duration_problems(duration_s: float, name: str) -> list[str]:
    """``[message]`` if a run of ``duration_s`` s would not fit :data:`MEMORY_BUDGET`.

    Examples
    --------
    >>> duration_problems(24.0, "duration")
    []
    >>> duration_problems(1e4, "--duration")
    ['--duration = 10000 s needs about 18.6 GiB at 5 kHz (limit 4 GiB: at most 2147 s)']
    """
    need = run_bytes(duration_s)
    if need <= MEMORY_BUDGET:
        return []
    most = MEMORY_BUDGET / (_FS_CONTROL * _RUN_BYTES_PER_SAMPLE)
    return [
        f"{name} = {duration_s:g} s needs about {need / 2**30:.3g} GiB at 5 kHz "
        f"(limit {MEMORY_BUDGET / 2**30:.0f} GiB: at most {most:.0f} s)"
    ]


def _range(name: str, value: Any, key: str, why: str = "") -> list[str]:
    """``[message]`` if ``value`` is outside the limits ``LIMITS[key]``."""
    lo, hi, open_lo = LIMITS[key]
    integer = isinstance(lo, int)
    # numbers.Integral / Real also admit numpy scalars (np.int64(9) is a valid order)
    ok_type = not isinstance(value, bool) and isinstance(value, Integral if integer else Real)
    if (
        ok_type
        and math.isfinite(value)
        and (lo < value if open_lo else lo <= value)
        and value <= hi
    ):
        return []
    span = f"{'>' if open_lo else '>='} {lo:g}" + ("" if hi == math.inf else f" and <= {hi:g}")
    note = "; ".join(x for x in ("an integer" if integer else "", why) if x)
    return [f"{name} must be {span}{f' ({note})' if note else ''}, got {value!r}"]


def design_setting_problems(
    *,
    rs_target: float = 1.13,
    n_omega: int = 221,
    omega_min: float = 0.1,
    omega_max: float = 1e5,
    dk_iterations: int = 4,
    d_order: int = 2,
    max_order: int = 9,
    rho_iterations: int = 6,
    prefix: str = "",
) -> list[str]:
    """Every problem with the μ-design settings (the one definition of their limits).

    Used by :meth:`ReproduceConfig.validate` (``prefix="design."``) and by
    :func:`muarc.studies.chen2013.design.design_mu_controller`.

    Returns
    -------
    list of str
        One message per problem (empty if the settings are admissible).

    Examples
    --------
    >>> for problem in design_setting_problems(max_order=0, omega_max=1e300):
    ...     print(problem)
    omega_max must be > 0 and <= 1e+07 (rad/s; the twin has no dynamics above 1e5), got 1e+300
    max_order must be >= 1 and <= 200 (an integer), got 0
    """
    p = _range(f"{prefix}rs_target", rs_target, "rs_target",
               "the margin 1/mu_RS; above 10 no performance is left")  # fmt: skip
    p += _range(f"{prefix}n_omega", n_omega, "n_omega")
    grid = _range(f"{prefix}omega_min", omega_min, "omega_min", "rad/s")
    grid += _range(f"{prefix}omega_max", omega_max, "omega_max",
                   "rad/s; the twin has no dynamics above 1e5")  # fmt: skip
    if not grid and not omega_min < omega_max:
        grid.append(
            f"{prefix}omega_min < {prefix}omega_max expected, got {omega_min} and {omega_max}"
        )
    p += grid
    for name, v in (
        ("dk_iterations", dk_iterations),
        ("d_order", d_order),
        ("max_order", max_order),
        ("rho_iterations", rho_iterations),
    ):
        p += _range(f"{prefix}{name}", v, name)
    return p


def _quick(cfg: ReproduceConfig) -> ReproduceConfig:
    """Coarser grids and shorter runs, same steps (settings already smaller are kept)."""
    return replace(
        cfg,
        quick=True,
        ident=replace(cfg.ident, periods=min(cfg.ident.periods, 4)),
        design=replace(
            cfg.design,
            n_omega=min(cfg.design.n_omega, 61),
            dk_iterations=min(cfg.design.dk_iterations, 3),
            rho_iterations=min(cfg.design.rho_iterations, 3),
        ),
        experiments=replace(
            cfg.experiments,
            duration_s=min(cfg.experiments.duration_s, 12.0),
            final_window_s=min(cfg.experiments.final_window_s, 4.0),
        ),
    )


def _check_type(value: Any, tp: Any) -> bool:
    origin = typing.get_origin(tp)
    if origin is tuple:
        (inner, *_rest) = typing.get_args(tp)
        return isinstance(value, (list, tuple)) and all(_check_type(v, inner) for v in value)
    if origin in (types.UnionType, typing.Union):
        return any(_check_type(value, a) for a in typing.get_args(tp))
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, tp)


def _build(cls: type, data: dict[str, Any], prefix: str, problems: list[str]) -> Any:
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key not in known:
            problems.append(f"unknown key '{name}' (known: {', '.join(sorted(known))})")
            continue
        tp = hints[key]
        if is_dataclass(tp):
            if not isinstance(value, dict):
                problems.append(f"'{name}' must be a table, got {type(value).__name__}")
                continue
            kwargs[key] = _build(tp, value, f"{name}.", problems)
        elif not _check_type(value, tp):
            tname = getattr(tp, "__name__", str(tp))
            problems.append(f"'{name}' must be {tname}, got {type(value).__name__} {value!r}")
        elif isinstance(value, float) and not math.isfinite(value):
            problems.append(f"'{name}' must be finite, got {value!r}")
        else:
            if typing.get_origin(tp) is tuple:
                value = tuple(value)
            elif tp is float:
                value = float(value)
            kwargs[key] = value
    for f in fields(cls):
        if f.name not in kwargs and f.default is MISSING and f.default_factory is MISSING:
            problems.append(f"missing key '{prefix}{f.name}'")
    return cls(**kwargs)


def load_config(
    path: str | Path | None = None,
    *,
    quick: bool = False,
    overrides: dict[str, Any] | None = None,
) -> ReproduceConfig:
    """Load a :class:`ReproduceConfig` from TOML (or the defaults).

    Parameters
    ----------
    path : str or Path, optional
        TOML file; ``None`` gives the defaults.
    quick : bool
        Apply the ``--quick`` reductions after loading.
    overrides : dict, optional
        Nested dict merged over the file's content (same schema).

    Raises
    ------
    ConfigError
        Listing every unknown key, wrong type and impossible value.
    FileNotFoundError, PermissionError
        If ``path`` does not exist or cannot be read (a folder or a binary
        file is a :class:`ConfigError`).
    """
    data: dict[str, Any] = {}
    if path is not None:
        p = Path(path)
        if p.is_dir():
            raise ConfigError([f"--config {str(p)!r} is a folder, expected a TOML file"])
        try:
            text = p.read_text(encoding="utf-8")  # FileNotFoundError passes through
        except UnicodeDecodeError as exc:
            raise ConfigError(
                [f"--config {str(p)!r} is not a text file (not UTF-8 at byte {exc.start})"]
            ) from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError([f"{path}: not valid TOML: {exc}"]) from None
    for key, value in (overrides or {}).items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    problems: list[str] = []
    cfg = _build(ReproduceConfig, data, "", problems)
    # values are checked too: fields with a wrong type fell back to their defaults
    problems.extend(cfg.validate())
    if problems:
        raise ConfigError(problems)
    if quick or cfg.quick:
        cfg = _quick(cfg)
    return cfg
