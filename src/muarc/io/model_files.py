"""One versioned JSON format for models and controllers (``muarc-model``, version 1).

A file holds named linear systems plus units, free-form data and provenance::

    {
      "format": "muarc-model",
      "format_version": 1,
      "kind": "plant",                       # or "controller"
      "name": "stage",
      "units": {"input": "u (input units)", "output": "m", "time": "s"},
      "systems": {
        "nominal": {"dt": 0, "A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]],
                    "description": "rigid body + mode + lag (G1 G2)"},
        "K": {"dt": 0, "num": [9.75e7, ...], "den": [1.0, ...]}
      },
      "data": {...},                         # fit quality, design summary, settings
      "provenance": {"muarc_version": "0.1.0", "created_utc": "...", "command": "...",
                     "inputs": [{"path": "frf.csv", "sha256": "..."}]}
    }

Each system is a state space (``A, B, C, D`` as nested lists, rows first) or,
for SISO systems written by hand, a transfer function (``num``, ``den``,
coefficients of descending powers of ``s`` or ``z``); ``dt`` is 0 for
continuous time or the sampling period in seconds.  Numbers are written with
17 significant digits (exact round trip); non-finite numbers in ``data`` are
written as the strings ``"inf"``, ``"-inf"``, ``"nan"``.

Plant files (``muarc identify``) hold ``nominal`` (the design model: with the
modal structures, the modal model with its input delay as a Pade approximant),
``nominal_no_delay`` (modal structures: the same without the delay), ``full``
(nominal times the high-frequency dynamics, when fitted), ``high`` (that factor
G3, stage structure) and ``wunc`` (the data-driven uncertainty weight, when
fitted); ``data["plant"]`` is the physical reading a design starts from, the same
keys for every structure (SI units): ``kind`` ("free", "suspended" or
"rational"), ``mass_kg``, ``damping_n_s_per_m``, ``stiffness_n_per_m``,
``modes`` (each ``f_hz``, ``zeta``, ``collocated``, ``f_ar_hz``, ``rhp_zero``),
``first_mode_hz``, ``lag_pole_rad_s`` (NaN: none), ``delay_s``, ``pade_order``
(of the delay inside ``nominal``; 0: none), ``band_hz`` and ``status`` ("ok" or
"poor"); ``data["identification"]`` holds the fit details (structure chosen and
why, candidates, per-band errors).  Older plant files without these keys stay
readable: nothing of the format changed.  Controller files (``muarc
design``) hold ``K`` (continuous, input ``w = yd - y`` in metres, output ``u``)
and ``K_discrete`` (the same at the sampling period), see :mod:`muarc.design`.

A file of another ``format_version``, a corrupt file or a missing field is a
:class:`~muarc.io.errors.ModelFileError` naming the file and the field.

Examples
--------
>>> import control as ct
>>> from muarc.io import ModelFile, load_model, save_model
>>> m = ModelFile(kind="plant", name="demo", systems={"nominal": ct.ss(ct.tf([1.0], [1.0, 1.0]))})
>>> _ = save_model("demo.json", m)
>>> back = load_model("demo.json")
>>> back.kind, back.format_version, float(back.system("nominal").dcgain())
('plant', 1, 1.0)
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import math
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from muarc.errors import MuarcFileNotFoundError
from muarc.io.errors import ModelFileError
from muarc.outputs import write_file

if TYPE_CHECKING:  # python-control is imported where systems are made: a bad file needs none
    import control as ct

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "ModelFile",
    "file_digest",
    "load_model",
    "provenance",
    "save_model",
    "system_from_dict",
    "system_to_dict",
]

FORMAT_NAME = "muarc-model"
FORMAT_VERSION = 1
_KINDS = ("plant", "controller")


@dataclass(frozen=True)
class ModelFile:
    """Content of a ``muarc-model`` file.

    Attributes
    ----------
    kind : {"plant", "controller"}
    name : str
    systems : dict of str -> control.StateSpace
    units : dict of str -> str
    data : dict
        JSON-compatible extra content (fit quality, design summary, settings).
    descriptions : dict of str -> str
        One line per system (optional).
    provenance : dict
    format_version : int
    path : str
        File it was read from ("" if built in memory).
    """

    kind: str
    name: str
    systems: Mapping[str, ct.StateSpace]
    units: Mapping[str, str] = field(default_factory=dict)
    data: Mapping = field(default_factory=dict)
    descriptions: Mapping[str, str] = field(default_factory=dict)
    provenance: Mapping = field(default_factory=dict)
    format_version: int = FORMAT_VERSION
    path: str = ""

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ModelFileError(f"kind must be one of {_KINDS}, found {self.kind!r}")
        if not self.systems:
            raise ModelFileError("a model file needs at least one system")

    def system(self, name: str) -> ct.StateSpace:
        """The system ``name`` (a clear error listing the systems present if missing)."""
        try:
            return self.systems[name]
        except KeyError:
            where = f"{self.path}: " if self.path else ""
            raise ModelFileError(
                f"{where}{self.kind} file has no system {name!r}; it has {sorted(self.systems)}"
            ) from None

    def has(self, name: str) -> bool:
        """Whether the file holds system ``name``."""
        return name in self.systems


def system_to_dict(sys: ct.LTI, description: str = "") -> dict:
    """JSON-compatible state space of ``sys`` (``dt`` 0 for continuous time).

    Examples
    --------
    >>> import control as ct
    >>> d = system_to_dict(ct.tf([1.0], [1.0, 2.0]))
    >>> d["A"], d["dt"]
    ([[-2.0]], 0.0)
    """
    import control as ct

    ss = ct.ss(sys)
    a, b, c, d = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C, ss.D))
    n = ss.nstates
    a, b, c = a.reshape(n, n), b.reshape(n, ss.ninputs), c.reshape(ss.noutputs, n)
    d = d.reshape(ss.noutputs, ss.ninputs)
    for k, m in (("A", a), ("B", b), ("C", c), ("D", d)):
        if not np.all(np.isfinite(m)):
            raise ModelFileError(f"matrix {k} has non-finite entries: cannot be written")
    dt = 0.0 if not ss.isdtime(strict=True) else float(ss.dt)
    out = {
        "dt": dt,
        "n_inputs": ss.ninputs,
        "n_outputs": ss.noutputs,
        "A": a.tolist(),
        "B": b.tolist(),
        "C": c.tolist(),
        "D": d.tolist(),
    }
    if description:
        out["description"] = description
    return out


def _matrix(src: str, key: str, v: object, shape: tuple[int | None, int | None]) -> np.ndarray:
    try:
        m = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ModelFileError(f"{src}: {key} is not a matrix of numbers") from None
    if m.size == 0:
        m = m.reshape(shape[0] or 0, shape[1] or 0)
    if m.ndim != 2:
        raise ModelFileError(f"{src}: {key} must be a list of rows, found {m.ndim} dimension(s)")
    for i, (want, got) in enumerate(zip(shape, m.shape, strict=True)):
        if want is not None and want != got:
            dim = "rows" if i == 0 else "columns"
            raise ModelFileError(f"{src}: {key} has {got} {dim}, expected {want}")
    if not np.all(np.isfinite(m)):
        raise ModelFileError(f"{src}: {key} has non-finite entries")
    return m


def system_from_dict(d: Mapping, src: str = "system") -> ct.StateSpace:
    """A ``control.StateSpace`` from a system entry (state space or SISO transfer function).

    Examples
    --------
    >>> float(system_from_dict({"dt": 0, "num": [4.0], "den": [1.0, 2.0]}).dcgain())
    2.0
    """
    import control as ct

    if not isinstance(d, Mapping):
        raise ModelFileError(f"{src}: expected an object with A, B, C, D (or num, den)")
    dt = d.get("dt", 0.0)
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not math.isfinite(dt) or dt < 0:
        raise ModelFileError(f"{src}: dt must be 0 (continuous) or a period > 0 s, found {dt!r}")
    dt_arg = dt if dt > 0 else 0
    if "num" in d or "den" in d:
        try:
            num = np.atleast_1d(np.asarray(d["num"], float))
            den = np.atleast_1d(np.asarray(d["den"], float))
        except KeyError as exc:
            raise ModelFileError(
                f"{src}: transfer function needs 'num' and 'den', {exc.args[0]!r} missing"
            ) from None
        except (TypeError, ValueError):
            raise ModelFileError(f"{src}: num and den must be lists of numbers") from None
        if num.ndim != 1 or den.ndim != 1 or not den.size or not np.any(den):
            raise ModelFileError(f"{src}: num and den must be non-empty coefficient lists")
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise ModelFileError(f"{src}: num/den have non-finite coefficients")
        num, den = np.trim_zeros(num, "f"), np.trim_zeros(den, "f")
        if len(num) > len(den):
            raise ModelFileError(
                f"{src}: improper transfer function (num degree {len(num) - 1} > den degree "
                f"{len(den) - 1})"
            )
        tf = ct.tf(num if num.size else [0.0], den, dt_arg)
        if dt_arg == 0:
            from muarc.controllers.realization import cascade_realization

            return cascade_realization(tf)  # improper entries were refused above
        return ct.ss(tf)
    missing = [k for k in ("A", "B", "C", "D") if k not in d]
    if missing:
        raise ModelFileError(f"{src}: missing field(s) {missing} (a state space needs A, B, C, D)")
    a = _matrix(src, "A", d["A"], (None, None))
    n = a.shape[0]
    if a.shape != (n, n):
        raise ModelFileError(f"{src}: A must be square, found {a.shape}")
    dmat = _matrix(src, "D", d["D"], (None, None))
    ny, nu = dmat.shape
    b = _matrix(src, "B", d["B"], (n, nu))
    c = _matrix(src, "C", d["C"], (ny, n))
    return ct.ss(a, b, c, dmat, dt_arg)


def _jsonable(v: object) -> object:
    if isinstance(v, Mapping):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, bool | np.bool_):
        return bool(v)
    if isinstance(v, int | np.integer):
        return int(v)
    if isinstance(v, float | np.floating):
        f = float(v)
        return (
            f if math.isfinite(f) else ("nan" if math.isnan(f) else ("inf" if f > 0 else "-inf"))
        )
    if isinstance(v, complex | np.complexfloating):
        return {"re": _jsonable(v.real), "im": _jsonable(v.imag)}
    if v is None or isinstance(v, str):
        return v
    return str(v)


def file_digest(path: str | os.PathLike) -> str:
    """SHA-256 of a file (hex).

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path("e.txt").write_text("")
    >>> file_digest("e.txt")[:12]
    'e3b0c44298fc'
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def provenance(inputs: tuple[str | os.PathLike, ...] = (), **extra: object) -> dict:
    """Provenance record: muarc version, UTC time, command line, input files with SHA-256.

    Examples
    --------
    >>> sorted(provenance(note="x"))
    ['command', 'created_utc', 'inputs', 'muarc_version', 'note']
    """
    from muarc import __version__

    out: dict = {
        "muarc_version": __version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "command": " ".join(["muarc", *sys.argv[1:]]) if sys.argv else "",
        "inputs": [
            {"path": str(p), "sha256": file_digest(p)} for p in inputs if Path(p).is_file()
        ],
    }
    out.update(extra)
    return out


def save_model(path: str | os.PathLike, model: ModelFile, *, force: bool = False) -> Path:
    """Write ``model`` as a ``muarc-model`` JSON file (temporary sibling + atomic move).

    Examples
    --------
    >>> import control as ct
    >>> save_model("g.json", ModelFile("plant", "g", {"nominal": ct.ss(ct.tf([1.0], [1.0, 1.0]))}))
    PosixPath('g.json')
    """
    doc = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "kind": model.kind,
        "name": model.name,
        "units": dict(model.units),
        "systems": {
            k: system_to_dict(s, model.descriptions.get(k, "")) for k, s in model.systems.items()
        },
        "data": _jsonable(dict(model.data)),
        "provenance": _jsonable(dict(model.provenance)),
    }
    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    return write_file(path, text, force=force)


def load_model(path: str | os.PathLike, kind: str | None = None) -> ModelFile:
    """Read a ``muarc-model`` file; ``kind`` ("plant"/"controller") is checked when given.

    Raises
    ------
    ModelFileError
        Not JSON, not a muarc-model file, another format version, a wrong kind, or a
        missing/invalid field.
    FileNotFoundError

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path("v2.json").write_text('{"format": "muarc-model", "format_version": 2}')
    >>> try:
    ...     load_model("v2.json")
    ... except ModelFileError as exc:
    ...     print(exc)
    v2.json: format_version 2 is not supported; this muarc reads version 1
    """
    p = Path(path)
    src = str(p)
    if not p.exists():
        raise MuarcFileNotFoundError(f"model file {src!r} does not exist")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ModelFileError(f"{src}: not a text (JSON) file") from None
    except json.JSONDecodeError as exc:
        raise ModelFileError(
            f"{src}: corrupt JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise ModelFileError(f"{src}: not a {FORMAT_NAME} file (format field: {found!r})")
    ver = doc.get("format_version")
    if ver != FORMAT_VERSION:
        raise ModelFileError(
            f"{src}: format_version {ver!r} is not supported; this muarc reads version "
            f"{FORMAT_VERSION}"
        )
    k = doc.get("kind")
    if k not in _KINDS:
        raise ModelFileError(f"{src}: kind must be one of {_KINDS}, found {k!r}")
    if kind is not None and k != kind:
        raise ModelFileError(f"{src}: expected a {kind} file, found a {k} file")
    systems_doc = doc.get("systems")
    if not isinstance(systems_doc, dict) or not systems_doc:
        raise ModelFileError(f"{src}: 'systems' must be a non-empty object of named systems")
    systems = {}
    desc = {}
    for name, entry in systems_doc.items():
        systems[name] = system_from_dict(entry, f"{src}: system {name!r}")
        if isinstance(entry, dict) and entry.get("description"):
            desc[name] = str(entry["description"])
    for key in ("units", "data", "provenance"):
        if not isinstance(doc.get(key, {}), dict):
            raise ModelFileError(f"{src}: {key!r} must be an object")
    return ModelFile(
        kind=k,
        name=str(doc.get("name", "")),
        systems=systems,
        units=doc.get("units", {}),
        data=doc.get("data", {}),
        descriptions=desc,
        provenance=doc.get("provenance", {}),
        format_version=ver,
        path=src,
    )
