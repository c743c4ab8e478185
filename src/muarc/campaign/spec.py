"""Campaign descriptions: TOML → a frozen, validated :class:`CampaignSpec`.

A campaign file::

    name = "my-sweep"              # default: the file's stem
    description = "one line"
    case = "my-case"               # a registered case (never a module to import)
    runs = 100                     # random draws per grid point (>= 1)
    seed = 2013                    # root of numpy.random.SeedSequence
    # batch_size = 200             # runs per task (default: chosen by the runner)

    [settings]                     # fixed settings of the case
    controller = "C1"

    [grid]                         # cartesian product, last name varies fastest
    amax = [5.0, 10.0, 20.0]
    jmax = { geomspace = [250.0, 2000.0, 4] }   # or linspace = [a, b, n]

    [random.load_mass]             # one table per randomly drawn parameter
    uniform = [0.0, 0.2]           # [low, high]; normal = [mean, std];
                                   # loguniform = [low, high] (low > 0)

    [report]                       # optional: paired comparison heat maps
    compare = "controller"         # a grid parameter ...
    values = ["C1", "C2"]          # ... and the two values compared (A vs B)
    heatmap = ["jmax", "amax"]     # two numeric grid parameters (x, y)
    facet = "speed"                # optional: one heat map per value
    metrics = ["eM", "eF"]         # metrics summarised and plotted

Runs.  With ``G`` grid points and ``runs = R`` draws, the campaign has
``R G`` runs; run ``r`` is grid point ``r % G`` of draw ``r // G`` (so more
draws extend a campaign without renumbering it).  Draw ``d`` has the seed
``SeedSequence(seed).spawn(R)[d]`` (as a 63-bit integer); every grid point of
a draw sees the same random parameters (common random numbers: a paired
comparison of two controllers on the same plants).

Every problem of a file (unknown names, wrong types, empty ranges, a
negative run count, a grid point the case rejects) is reported in one
:class:`~muarc.campaign.errors.CampaignSpecError`, before anything runs.

Random laws and the ``usample`` hook for uncertain models: :mod:`muarc.campaign.distributions`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from muarc.campaign.distributions import DISTRIBUTIONS, Distribution, draw_seed
from muarc.campaign.errors import CampaignSpecError
from muarc.campaign.registry import Case, get_case, known_cases

__all__ = [
    "DISTRIBUTIONS",
    "CampaignSpec",
    "Distribution",
    "ReportSpec",
    "draw_seed",
    "load_spec",
    "parse_spec",
]

_TOP_KEYS = {
    "name",
    "description",
    "case",
    "runs",
    "seed",
    "batch_size",
    "settings",
    "grid",
    "random",
    "report",
}
_REPORT_KEYS = {"compare", "values", "heatmap", "facet", "metrics"}
_MAX_LISTED = 12  # grid-point problems listed before "... and N more"


@dataclass(frozen=True)
class ReportSpec:
    """The ``[report]`` table: metrics shown and the optional paired heat map."""

    metrics: tuple[str, ...]
    compare: str | None = None
    values: tuple[Any, ...] = ()
    heatmap: tuple[str, ...] = ()
    facet: str | None = None


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign (see the module docstring for the file format).

    Attributes
    ----------
    name, description, case : str
    runs : int
        Random draws per grid point.
    seed : int
    settings : tuple of (name, value)
        Every setting of the case: its defaults overridden by ``[settings]``.
    grid : tuple of (name, values)
    random : tuple of (name, Distribution)
    report : ReportSpec
    batch_size : int or None
    source : str
        File (or ``"<dict>"``) the spec came from.
    """

    name: str
    case: str
    runs: int
    seed: int
    settings: tuple[tuple[str, Any], ...]
    grid: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    random: tuple[tuple[str, Distribution], ...] = ()
    report: ReportSpec = field(default_factory=lambda: ReportSpec(()))
    description: str = ""
    batch_size: int | None = None
    source: str = "<dict>"

    @property
    def n_points(self) -> int:
        """Number of grid points (1 without a grid)."""
        return math.prod(len(v) for _, v in self.grid)

    @property
    def n_runs(self) -> int:
        """Total runs: draws × grid points."""
        return self.runs * self.n_points

    @property
    def varied(self) -> tuple[str, ...]:
        """Names of the gridded and random parameters (the result's parameter columns)."""
        return tuple(n for n, _ in self.grid) + tuple(n for n, _ in self.random)

    def base_settings(self) -> dict[str, Any]:
        """The fixed settings as a dict."""
        return dict(self.settings)

    def point(self, g: int) -> dict[str, Any]:
        """Values of the grid parameters at grid point ``g`` (last name fastest)."""
        out: dict[str, Any] = {}
        for name, values in reversed(self.grid):
            g, k = divmod(g, len(values))
            out[name] = values[k]
        return dict(reversed(list(out.items())))

    def points(self) -> list[dict[str, Any]]:
        """Every grid point, in order."""
        names = [n for n, _ in self.grid]
        return [
            dict(zip(names, combo, strict=True))
            for combo in itertools.product(*(v for _, v in self.grid))
        ]

    def with_runs(self, runs: int) -> CampaignSpec:
        """The same campaign with ``runs`` draws per grid point."""
        if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
            raise CampaignSpecError([f"runs: expected an integer >= 1, got {runs!r}"], self.source)
        return replace(self, runs=runs)

    def identity(self) -> dict[str, Any]:
        """What the results depend on (not ``runs``, ``batch_size``, names or text)."""
        return {
            "case": self.case,
            "seed": self.seed,
            "settings": [[k, _jsonable(v)] for k, v in self.settings],
            "grid": [[k, [_jsonable(x) for x in v]] for k, v in self.grid],
            "random": [[k, d.kind, list(d.args)] for k, d in self.random],
        }

    def fingerprint(self) -> str:
        """SHA-256 (first 16 hex digits) of :meth:`identity`: same value, same results."""
        text = json.dumps(self.identity(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        """A TOML-like dict of the spec (written to ``campaign.json``)."""
        rep = self.report
        return {
            "name": self.name,
            "description": self.description,
            "case": self.case,
            "runs": self.runs,
            "seed": self.seed,
            "batch_size": self.batch_size,
            "settings": {k: _jsonable(v) for k, v in self.settings},
            "grid": {k: [_jsonable(x) for x in v] for k, v in self.grid},
            "random": {k: {d.kind: list(d.args)} for k, d in self.random},
            "report": {
                "metrics": list(rep.metrics),
                "compare": rep.compare,
                "values": list(rep.values),
                "heatmap": list(rep.heatmap),
                "facet": rep.facet,
            },
            "source": self.source,
        }


def _jsonable(v: Any) -> Any:
    return v if isinstance(v, str | bool | int | float) or v is None else repr(v)


# --------------------------------------------------------------------------- parsing


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_real(v: Any) -> bool:
    return (_is_int(v) or isinstance(v, float)) and math.isfinite(float(v))


def _coerce(case: Case, name: str, value: Any, where: str, problems: list[str]) -> Any:
    """``value`` converted to the type of the case's default, or a problem recorded."""
    default = case.settings[name]
    if isinstance(default, bool):
        ok, out = isinstance(value, bool), value
    elif isinstance(default, float):
        ok = _is_real(value)
        out = float(value) if ok else value
    elif _is_int(default):
        ok, out = _is_int(value), value
    elif isinstance(default, str):
        ok, out = isinstance(value, str), value
    else:  # an object setting (e.g. a model): any value, checked by the case
        ok, out = True, value
    if not ok:
        problems.append(f"{where}{name}: expected {type(default).__name__}, got {value!r}")
        return None
    allowed = case.choices.get(name)
    if allowed is not None and out not in allowed:
        problems.append(f"{where}{name}: expected one of {list(allowed)}, got {out!r}")
        return None
    return out


def _unknown(case: Case, name: str, table: str) -> str:
    known = ", ".join(sorted(case.settings))
    return f"{table}: unknown parameter {name!r} of case {case.name!r} (known: {known})"


def _unknown_case(name: Any) -> str:
    """The problem of a case name that is not registered (nothing is imported)."""
    shown = repr(name) if len(repr(name)) <= 80 else repr(name)[:77] + "..."
    registered = ", ".join(known_cases()) or "none"
    how = (
        "a campaign names a case registered through the 'muarc.campaigns' entry points, "
        "it never imports a module"
    )
    if not isinstance(name, str):
        return f"case: expected the name of a registered case ({registered}), got {shown}"
    return f"case: unknown case {shown} (registered: {registered}; {how})"


def _grid_values(case: Case, name: str, raw: Any, problems: list[str]) -> tuple[Any, ...]:
    where = "grid."
    if isinstance(raw, dict):
        if len(raw) != 1 or next(iter(raw)) not in ("linspace", "geomspace"):
            problems.append(
                f"{where}{name}: expected a list or {{linspace|geomspace = "
                f"[start, stop, num]}}, got {raw!r}"
            )
            return ()
        kind, args = next(iter(raw.items()))
        if not (
            isinstance(args, list)
            and len(args) == 3
            and all(map(_is_real, args[:2]))
            and _is_int(args[2])
        ):
            problems.append(f"{where}{name}: {kind} expects [start, stop, num], got {args!r}")
            return ()
        if args[2] < 1:
            problems.append(f"{where}{name}: empty range ({kind} with num = {args[2]})")
            return ()
        if kind == "geomspace" and not (args[0] > 0 and args[1] > 0):
            problems.append(f"{where}{name}: geomspace needs start, stop > 0, got {args[:2]}")
            return ()
        fn = np.linspace if kind == "linspace" else np.geomspace
        raw = [float(x) for x in fn(float(args[0]), float(args[1]), int(args[2]))]
    if not isinstance(raw, list):
        problems.append(f"{where}{name}: expected a list of values, got {raw!r}")
        return ()
    if not raw:
        problems.append(f"{where}{name}: empty range (no values)")
        return ()
    n0 = len(problems)
    values = tuple(_coerce(case, name, v, where, problems) for v in raw)
    if len(problems) > n0:
        return ()
    if len(set(map(repr, values))) != len(values):
        problems.append(f"{where}{name}: repeated values in {list(values)}")
    return values


def _distribution(case: Case, name: str, raw: Any, problems: list[str]) -> Distribution | None:
    where = f"random.{name}"
    if not isinstance(raw, dict) or len(raw) != 1:
        kinds = ", ".join(DISTRIBUTIONS)
        problems.append(
            f"{where}: expected one of {kinds} (e.g. uniform = [0.0, 0.2]), got {raw!r}"
        )
        return None
    kind, args = next(iter(raw.items()))
    if kind not in DISTRIBUTIONS:
        problems.append(
            f"{where}: unknown distribution {kind!r} (known: {', '.join(DISTRIBUTIONS)})"
        )
        return None
    n_args, check, _ = DISTRIBUTIONS[kind]
    if kind == "usample":
        problems.append(f"{where}: {check((0.0,))}")
        return None
    if not (isinstance(args, list) and len(args) == n_args and all(map(_is_real, args))):
        problems.append(f"{where}: {kind} expects {n_args} finite numbers, got {args!r}")
        return None
    default = case.settings[name]
    if isinstance(default, bool) or not isinstance(default, float):
        problems.append(
            f"{where}: only real-valued settings can be drawn at random "
            f"({name} is {type(default).__name__}); use [grid] instead"
        )
        return None
    d = Distribution(kind, tuple(float(a) for a in args))
    bad = check(d.args)
    if bad:
        problems.append(f"{where}: {bad}")
        return None
    return d


def _report(case: Case, data: Any, grid: dict[str, tuple], problems: list[str]) -> ReportSpec:
    standard = tuple(m for m in ("eM", "eF", "L2e") if m in case.metrics) or case.metrics
    if data is None:
        return ReportSpec(standard)
    if not isinstance(data, dict):
        problems.append(f"report: expected a table, got {data!r}")
        return ReportSpec(standard)
    for k in sorted(set(data) - _REPORT_KEYS):
        problems.append(f"report: unknown key {k!r} (known: {', '.join(sorted(_REPORT_KEYS))})")
    metrics = data.get("metrics", list(standard))
    if not (isinstance(metrics, list) and metrics and all(m in case.metrics for m in metrics)):
        problems.append(
            f"report.metrics: expected a non-empty list of {list(case.metrics)}, got {metrics!r}"
        )
        metrics = list(standard)
    compare, values, heat, facet = (data.get(k) for k in ("compare", "values", "heatmap", "facet"))
    if compare is None:
        if values is not None or heat is not None or facet is not None:
            problems.append("report: values, heatmap and facet need compare = GRID_PARAMETER")
        return ReportSpec(tuple(metrics))
    if compare not in grid:
        problems.append(
            f"report.compare: {compare!r} is not a grid parameter (grid: {sorted(grid)})"
        )
        return ReportSpec(tuple(metrics))
    values = list(grid[compare][:2]) if values is None else values
    if not (
        isinstance(values, list) and len(values) == 2 and all(v in grid[compare] for v in values)
    ):
        problems.append(f"report.values: expected two of {list(grid[compare])}, got {values!r}")
        values = []
    heat = [] if heat is None else heat
    numeric = [n for n, v in grid.items() if n not in (compare, facet) and all(map(_is_real, v))]
    if heat and not (
        isinstance(heat, list)
        and len(heat) == 2
        and all(h in numeric for h in heat)
        and heat[0] != heat[1]
    ):
        problems.append(
            f"report.heatmap: expected two numeric grid parameters of {numeric}, got {heat!r}"
        )
        heat = []
    if facet is not None and (facet not in grid or facet == compare):
        problems.append(
            f"report.facet: expected a grid parameter other than {compare!r}, got {facet!r}"
        )
        facet = None
    return ReportSpec(tuple(metrics), compare, tuple(values), tuple(heat), facet)


def parse_spec(data: Mapping[str, Any], *, name: str = "", source: str = "<dict>") -> CampaignSpec:
    """Validate a campaign given as a dict (the parsed TOML).

    Parameters
    ----------
    data : mapping
        The file's content.
    name : str
        Default name (e.g. the file's stem) if ``data`` has none.
    source : str
        Where it came from, for messages.

    Returns
    -------
    CampaignSpec

    Raises
    ------
    CampaignSpecError
        Listing every problem.

    Examples
    --------
    >>> from muarc.campaign.registry import Case, register_case
    >>> _ = register_case(Case("doc-gain", lambda s, p, seed: {"y": s["k"]},
    ...                        settings={"k": 1.0, "mode": "a"}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-gain", "runs": 3, "grid": {"mode": ["a", "b"]},
    ...                    "random": {"k": {"uniform": [0.0, 1.0]}}}, name="demo")
    >>> spec.n_runs, spec.varied
    (6, ('mode', 'k'))
    >>> parse_spec({"case": "doc-gain", "runs": -1, "grid": {"kk": [1.0]}})
    Traceback (most recent call last):
    ...
    muarc.campaign.errors.CampaignSpecError: invalid campaign <dict> (2 problems): runs: ...
    """
    problems: list[str] = []
    if not isinstance(data, Mapping):
        raise CampaignSpecError([f"expected a table of keys, got {type(data).__name__}"], source)
    for k in sorted(set(data) - _TOP_KEYS):
        problems.append(f"unknown key {k!r} (known: {', '.join(sorted(_TOP_KEYS))})")
    runs = data.get("runs", 1)
    if not _is_int(runs) or runs < 1:
        problems.append(f"runs: expected an integer >= 1, got {runs!r}")
    seed = data.get("seed", 0)
    if not _is_int(seed) or seed < 0:
        problems.append(f"seed: expected an integer >= 0, got {seed!r}")
    batch = data.get("batch_size")
    if batch is not None and (not _is_int(batch) or batch < 1):
        problems.append(f"batch_size: expected an integer >= 1, got {batch!r}")
    cname = data.get("name", name) or "campaign"
    desc = data.get("description", "")
    for key, v in (("name", cname), ("description", desc)):
        if not isinstance(v, str):
            problems.append(f"{key}: expected a string, got {v!r}")
    case_name = data.get("case")
    case = get_case(case_name) if isinstance(case_name, str) else None
    if case is None:
        problems.append(_unknown_case(case_name))
        raise CampaignSpecError(problems, source)
    settings, grid, random = _parameters(case, data, problems)
    report = _report(case, data.get("report"), grid, problems)
    if not problems and case.check is not None:
        problems += _grid_problems(case, settings, grid)
    if problems:
        raise CampaignSpecError(problems, source)
    return CampaignSpec(
        name=cname,
        case=case_name,
        runs=int(runs),
        seed=int(seed),
        settings=tuple(settings.items()),
        grid=tuple(grid.items()),
        random=tuple(random.items()),
        report=report,
        description=desc,
        batch_size=batch,
        source=source,
    )


def _parameters(case, data: Mapping[str, Any], problems: list[str]) -> tuple[dict, dict, dict]:
    """The case's settings, grid values and distributions from the three tables of ``data``."""
    tables = {}
    for key in ("settings", "grid", "random"):
        t = data.get(key, {})
        if not isinstance(t, dict):
            problems.append(f"{key}: expected a table, got {t!r}")
            t = {}
        tables[key] = t
    settings = dict(case.settings)
    for k, v in tables["settings"].items():
        if k not in case.settings:
            problems.append(_unknown(case, k, "settings"))
            continue
        settings[k] = _coerce(case, k, v, "settings.", problems)
    grid: dict[str, tuple[Any, ...]] = {}
    for k, raw in tables["grid"].items():
        if k not in case.settings:
            problems.append(_unknown(case, k, "grid"))
            continue
        if k in tables["settings"]:
            problems.append(f"grid.{k}: also fixed in [settings]; give it in one place")
        grid[k] = _grid_values(case, k, raw, problems)
    random: dict[str, Distribution] = {}
    for k, raw in tables["random"].items():
        if k not in case.settings:
            problems.append(_unknown(case, k, "random"))
            continue
        if k in tables["settings"] or k in tables["grid"]:
            problems.append(f"random.{k}: also given in [settings] or [grid]; give it once")
        d = _distribution(case, k, raw, problems)
        if d is not None:
            random[k] = d
    return settings, grid, random


def _grid_problems(case, settings: dict, grid: dict) -> list[str]:
    """The case's own check at every grid point (the first few listed)."""
    names = list(grid)
    bad: list[str] = []
    for combo in itertools.product(*grid.values()):
        point = dict(zip(names, combo, strict=True))
        for p in case.check({**settings, **point}):
            where = ", ".join(
                f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in point.items()
            )
            bad.append(f"{where}: {p}" if where else p)
    if len(bad) > _MAX_LISTED:
        bad = [*bad[:_MAX_LISTED], f"... and {len(bad) - _MAX_LISTED} more grid points"]
    return bad


def load_spec(source: str | Path | Mapping[str, Any]) -> CampaignSpec:
    """A campaign from a TOML file, a shipped campaign's name, or a dict.

    Parameters
    ----------
    source : str, Path or mapping
        A ``.toml`` path, the name of a shipped campaign, or the table itself.

    Returns
    -------
    CampaignSpec

    Raises
    ------
    CampaignSpecError
        Not a file nor a shipped name, invalid TOML, or any problem of
        :func:`parse_spec` (every problem of the campaign, one per line).

    Examples
    --------
    >>> from muarc.campaign import Case, register_case
    >>> from muarc.campaign.spec import load_spec
    >>> _ = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                        settings={"a": 1.0}, metrics=("y",)))
    >>> load_spec({"case": "doc-line", "runs": 3, "grid": {"a": [1.0, 2.0]}}).n_runs
    6
    """
    from muarc.campaign.registry import shipped_campaigns

    if isinstance(source, Mapping):
        return parse_spec(source)
    path = Path(source)
    if not path.is_file():
        shipped = shipped_campaigns()
        if str(source) not in shipped:
            names = ", ".join(shipped) or "none"
            raise CampaignSpecError(
                [
                    f"{source!s} is neither a campaign file nor a shipped campaign "
                    f"(shipped: {names})"
                ],
            )
        path = shipped[str(source)]
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise CampaignSpecError([f"not valid TOML: {exc}"], str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignSpecError([f"cannot read: {exc}"], str(path)) from None
    return parse_spec(data, name=path.stem, source=str(path))
