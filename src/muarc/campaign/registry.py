"""Cases and shipped campaigns: the campaign engine is extended by registrations.

The engine imports no provider by name.  A provider (any package) describes what
one run of its experiment is as a :class:`Case` and registers it under a name
with :func:`register_case`; a campaign file names the case (``case =
"my-case"``).  Registration happens when the provider's module is imported:
installed packages list that module under the entry-point group
``muarc.campaigns`` (``[project.entry-points."muarc.campaigns"]`` in
``pyproject.toml``), and :func:`load_providers` imports every one of them
(a program may also call :func:`register_case` itself).  A provider whose
case needs heavy imports registers it by reference with
:func:`register_case_reference` instead: the module defining the case is
imported when the case is first looked up, so discovering the plug-ins costs
a process running another case nothing.

A campaign file only *names* a registered case: a name is looked up, never
imported, so reading a campaign file runs no code it names (a value such as
``"package.module:attribute"`` is an unknown name like any other).

A provider may also ship ready campaign files with
:func:`register_campaigns` (``muarc campaign --list`` names them).

Examples
--------
>>> def square(settings, params, seed):
...     return {"y": (settings["gain"] * params.get("x", 1.0)) ** 2}
>>> case = Case("doc-square", square, settings={"gain": 2.0}, metrics=("y",))
>>> register_case(case) is case
True
>>> get_case("doc-square").run({"gain": 2.0}, {"x": 3.0}, 0)
{'y': 36.0}
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from muarc.errors import MuarcInputError, MuarcTypeError

__all__ = [
    "ENTRY_POINT_GROUP",
    "Case",
    "get_case",
    "known_cases",
    "load_providers",
    "register_campaigns",
    "register_case",
    "register_case_reference",
    "shipped_campaigns",
]

#: entry-point group whose modules register cases and campaigns when imported
ENTRY_POINT_GROUP = "muarc.campaigns"

RunFunction = Callable[[Mapping[str, Any], Mapping[str, float], int], Mapping[str, float]]


@dataclass(frozen=True)
class Case:
    """What one run of a campaign computes.

    Parameters
    ----------
    name : str
        Name used by campaign files (``case = NAME``).
    run : callable
        ``run(settings, params, seed) -> {metric: float}``, a pure function:
        ``settings`` holds every setting of the run (the case's defaults,
        the campaign's ``[settings]``, the grid point and, after
        :attr:`prepare`, prepared objects), ``params`` the random draws of
        the run (also merged into ``settings``), ``seed`` the run's integer
        seed.  The engine draws ``params`` from
        ``numpy.random.default_rng(seed)``; a case needing random numbers of
        its own should use ``numpy.random.default_rng([seed, 1])``.  Must be
        importable by reference (a module-level function) to run on Dask.
    settings : mapping
        Every setting the case accepts with its default; a campaign may fix,
        grid or draw only these names.  The default's type is the setting's
        type (numbers may be drawn at random, strings only gridded).
    metrics : tuple of str
        Names of the metrics ``run`` returns (the result columns).
    description : str
        One line for ``--list`` and the report.
    units : mapping, optional
        Unit of a setting or metric as stored (e.g. ``{"amax": "m/s²", "eM": "m"}``).
    display : mapping, optional
        ``{metric: (scale, unit)}`` for tables and figures (e.g. ``(1e6, "µm")``).
    choices : mapping, optional
        Allowed values of string settings.
    prepare : callable, optional
        ``prepare(settings, cache_dir) -> settings``: run once per grid
        point in the client before the runs (e.g. to design or load a
        controller); the result is shipped to the workers.  ``cache_dir`` is
        a folder inside the campaign's output folder for expensive results.
    check : callable, optional
        ``check(settings) -> [problem, ...]`` on every grid point before
        anything starts (e.g. an infeasible trajectory).
    diverged : tuple of exception types
        Errors of ``run`` that mean "this run diverged" (recorded as
        ``diverged=True``); any other :class:`muarc.MuarcError` is recorded as
        a failed run; any other exception stops the campaign.
    """

    name: str
    run: RunFunction
    settings: Mapping[str, Any]
    metrics: tuple[str, ...]
    description: str = ""
    units: Mapping[str, str] = field(default_factory=dict)
    display: Mapping[str, tuple[float, str]] = field(default_factory=dict)
    choices: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    prepare: Callable[[Mapping[str, Any], Path], Mapping[str, Any]] | None = None
    check: Callable[[Mapping[str, Any]], Sequence[str]] | None = None
    diverged: tuple[type[BaseException], ...] = ()

    def __post_init__(self) -> None:
        if not callable(self.run):
            raise MuarcTypeError(f"Case.run must be callable, got {type(self.run).__name__}")
        if not self.metrics or not all(isinstance(m, str) and m for m in self.metrics):
            raise MuarcInputError(f"Case.metrics must be non-empty names, got {self.metrics!r}")
        clash = set(self.metrics) & set(self.settings)
        if clash:
            raise MuarcInputError(f"Case metrics and settings share names: {sorted(clash)}")

    def unit(self, name: str) -> str:
        """Stored unit of a setting or metric (``""`` if dimensionless or unknown)."""
        return self.units.get(name, "")


_CASES: dict[str, Case] = {}
_REFERENCES: dict[str, str] = {}  # name -> "module:attribute" of a case not imported yet
_CAMPAIGN_DIRS: list[Path] = []
_PROVIDERS_LOADED = False


def register_case(case: Case) -> Case:
    """Register ``case`` under ``case.name`` (a later registration replaces it).

    Parameters
    ----------
    case : Case

    Returns
    -------
    Case
        ``case`` itself.

    Examples
    --------
    >>> from muarc.campaign.registry import Case, register_case
    >>> case = Case("doc-register", lambda s, p, seed: {"y": 2.0}, settings={}, metrics=("y",))
    >>> register_case(case) is case
    True
    """
    if not isinstance(case, Case):
        raise MuarcTypeError(f"register_case expects a Case, got {type(case).__name__}")
    _REFERENCES.pop(case.name, None)
    _CASES[case.name] = case
    return case


def register_case_reference(name: str, reference: str) -> None:
    """Register ``name`` as the :class:`Case` at ``reference``, imported on first look-up.

    The provider names the module itself (a campaign file still only names a
    case), so the look-up imports no code a campaign file chose.  Until then
    :func:`known_cases` lists ``name`` and nothing is imported; a later
    :func:`register_case` of the same name replaces the reference.

    Parameters
    ----------
    name : str
        Name used by campaign files (``case = NAME``).
    reference : str
        ``"package.module:ATTRIBUTE"``, a module-level :class:`Case` named ``name``.

    Examples
    --------
    A provider module (here built in memory) defines the case; only its name is registered:

    >>> import sys, types
    >>> from muarc.campaign.registry import Case, get_case, known_cases, register_case_reference
    >>> provider = sys.modules["doc_provider"] = types.ModuleType("doc_provider")
    >>> provider.CASE = Case("doc-ref", lambda s, p, seed: {"y": 1.0}, settings={},
    ...                      metrics=("y",))
    >>> register_case_reference("doc-ref", "doc_provider:CASE")
    >>> "doc-ref" in known_cases(), get_case("doc-ref").metrics
    (True, ('y',))
    """
    module, sep, attribute = reference.partition(":") if isinstance(reference, str) else ("",) * 3
    if not (isinstance(name, str) and name and sep and module and attribute):
        raise MuarcInputError(
            f"register_case_reference expects a name and 'module:attribute', got "
            f"{name!r}, {reference!r}"
        )
    _CASES.pop(name, None)
    _REFERENCES[name] = reference


def _resolve(name: str) -> None:
    """Import the case registered by reference as ``name`` (it replaces the reference)."""
    import importlib

    module, _, attribute = _REFERENCES[name].partition(":")
    case = getattr(importlib.import_module(module), attribute)
    if not isinstance(case, Case) or case.name != name:
        raise MuarcTypeError(
            f"{_REFERENCES[name]} should be the Case {name!r}, got {type(case).__name__}"
        )
    register_case(case)


def register_campaigns(folder: str | Path) -> None:
    """Ship every ``*.toml`` in ``folder`` as a campaign named after the file's stem.

    Parameters
    ----------
    folder : str or Path
        Folder of campaign TOML files.

    Examples
    --------
    >>> from pathlib import Path
    >>> from muarc.campaign.registry import register_campaigns, shipped_campaigns
    >>> Path("shipped").mkdir()
    >>> _ = Path("shipped", "doc-sweep.toml").write_text('case = "doc-line"')
    >>> register_campaigns("shipped")
    >>> shipped_campaigns()["doc-sweep"].name
    'doc-sweep.toml'
    """
    p = Path(folder)
    if p not in _CAMPAIGN_DIRS:
        _CAMPAIGN_DIRS.append(p)


def load_providers() -> list[str]:
    """Import the modules of the ``muarc.campaigns`` entry points; returns their names.

    A provider that fails to import is skipped (its name is returned with
    the error, ``"name: error"``), so one broken plug-in does not hide the others.

    Returns
    -------
    list of str
        Module names imported (depends on the installed distributions).

    Examples
    --------
    >>> from muarc.campaign.registry import load_providers
    >>> isinstance(load_providers(), list)
    True
    """
    global _PROVIDERS_LOADED
    from importlib import metadata

    out = []
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            ep.load()
        except Exception as exc:
            out.append(f"{ep.name}: {type(exc).__name__}: {exc}")
        else:
            out.append(ep.name)
    _PROVIDERS_LOADED = True
    return out


def get_case(name: str) -> Case | None:
    """The case registered as ``name``; None if unknown (a name is never imported).

    Parameters
    ----------
    name : str
        A name registered with :func:`register_case` (by an entry-point provider).

    Returns
    -------
    Case or None

    Examples
    --------
    >>> from muarc.campaign.registry import Case, get_case, register_case
    >>> _ = register_case(Case("doc-get", lambda s, p, seed: {"y": 1.0}, settings={},
    ...                        metrics=("y",)))
    >>> get_case("doc-get").name, get_case("no-such-case"), get_case("this:s")
    ('doc-get', None, None)
    """
    if not isinstance(name, str) or not name:
        return None
    if name not in _CASES and name not in _REFERENCES and not _PROVIDERS_LOADED:
        load_providers()
    if name in _REFERENCES:
        _resolve(name)
    return _CASES.get(name)


def known_cases() -> list[str]:
    """Names of the registered cases (the entry points' providers loaded first), sorted.

    Returns
    -------
    list of str

    Examples
    --------
    >>> from muarc.campaign.registry import Case, known_cases, register_case
    >>> _ = register_case(Case("doc-known", lambda s, p, seed: {"y": 1.0}, settings={},
    ...                        metrics=("y",)))
    >>> "doc-known" in known_cases()
    True
    """
    if not _PROVIDERS_LOADED:
        load_providers()
    return sorted({*_CASES, *_REFERENCES})


def shipped_campaigns() -> dict[str, Path]:
    """``{name: path}`` of every shipped campaign file, sorted by name.

    Returns
    -------
    dict
        ``{name: path of the TOML file}``.

    Examples
    --------
    >>> from muarc.campaign.registry import shipped_campaigns
    >>> all(p.suffix == ".toml" for p in shipped_campaigns().values())
    True
    """
    if not _PROVIDERS_LOADED:
        load_providers()
    found: dict[str, Path] = {}
    for folder in _CAMPAIGN_DIRS:
        for f in sorted(folder.glob("*.toml")):
            found.setdefault(f.stem, f)
    return dict(sorted(found.items()))
