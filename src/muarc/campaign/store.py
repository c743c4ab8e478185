"""The campaign folder: its safety check, manifest and the Parquet dataset of results.

Layout of ``DIR``::

    campaign.json          manifest: the spec, its fingerprint, status, sessions
    results.parquet/       Parquet dataset, one file per completed batch
        part-000000.parquet
    cache/                 expensive prepared objects (e.g. a synthesised controller)
    report.html, report.md, figures/*.png

``pyarrow.parquet.read_table("DIR/results.parquet")`` and
``pandas.read_parquet("DIR/results.parquet")`` read the whole dataset, one
row per run.  A batch file is written under a hidden temporary name and
renamed when complete (readers skip names starting with ``.``), so a killed
client never leaves a half-written file in the dataset.

Folder rule (see :func:`inspect_folder`): muarc writes into a missing or
empty folder (refused as by :func:`muarc.outputs.check_output_dir`: an empty
name, ``.``, the home folder, a root, a symbolic link, a read-only parent),
or into a folder holding a previous campaign of the same spec when resuming;
it refuses anything else and never deletes a file it did not write, nor
writes or deletes through a symbolic link.  Results are written as they
complete (not staged and moved at the end as
:func:`muarc.outputs.output_folder` does), so that nothing done is lost; a
campaign holds the folder's writer lock (:func:`lock_folder`, the lock of
every muarc output) from its check to its end, so a second muarc writing the
same folder at the same time is refused and writes nothing.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from muarc.campaign.errors import CampaignFolderError
from muarc.campaign.registry import Case
from muarc.campaign.spec import CampaignSpec
from muarc.errors import MuarcError

__all__ = [
    "MANIFEST",
    "RESULTS",
    "FolderState",
    "ResultWriter",
    "inspect_folder",
    "lock_folder",
    "read_manifest",
    "read_results",
    "require_pyarrow",
    "result_schema",
    "write_manifest",
]

MANIFEST = "campaign.json"
RESULTS = "results.parquet"
CACHE = "cache"
_FORMAT = 1
_PART = re.compile(r"^part-(\d{6,})\.parquet$")
_TMP = re.compile(r"^\.part-\d{6,}\.parquet\.tmp$")
# what a campaign writes at the top of its folder (report.py: figures, summary and report)
_OWN = (
    MANIFEST,
    f".{MANIFEST}.tmp",
    RESULTS,
    CACHE,
    "figures",
    "summary.json",
    "report.html",
    "report.md",
)


class PyarrowMissingError(MuarcError, ImportError):
    """pyarrow is needed to write or read campaign results."""


def require_pyarrow():
    """Import pyarrow (and pyarrow.parquet) or raise a clear error.

    Returns
    -------
    module
        ``pyarrow``.

    Raises
    ------
    ImportError
        pyarrow is not installed (with the extra to install).

    Examples
    --------
    >>> from muarc.campaign.store import require_pyarrow
    >>> require_pyarrow().__name__
    'pyarrow'
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet
    except ImportError:
        raise PyarrowMissingError(
            "campaign results are written with pyarrow, which is not installed: "
            "pip install 'muarc[dask]' (or pip install pyarrow)"
        ) from None
    return pa


@dataclass(frozen=True)
class FolderState:
    """What :func:`inspect_folder` found.

    Attributes
    ----------
    path : Path
    previous : bool
        The folder holds a previous campaign of the same spec.
    done : numpy.ndarray
        Sorted run indices already in the results (empty if none).
    manifest : dict
        The previous manifest (empty if none).
    """

    path: Path
    previous: bool
    done: np.ndarray
    manifest: dict


def read_manifest(folder: str | Path) -> dict:
    """The manifest of a campaign folder (``{}`` if there is none).

    Parameters
    ----------
    folder : str or Path

    Returns
    -------
    dict

    Examples
    --------
    >>> from pathlib import Path
    >>> from muarc.campaign.store import read_manifest, write_manifest
    >>> Path("with_manifest").mkdir()
    >>> write_manifest("with_manifest", {"name": "doc"})
    >>> read_manifest("with_manifest")["name"], read_manifest("no_such_folder")
    ('doc', {})
    """
    p = Path(folder) / MANIFEST
    if not p.is_file():
        return {}
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise CampaignFolderError(f"{p}: unreadable campaign manifest ({exc})") from None
    if not isinstance(data, dict) or data.get("format") != _FORMAT:
        raise CampaignFolderError(f"{p} is not a muarc campaign manifest (format {_FORMAT})")
    return data


def write_manifest(folder: str | Path, data: dict) -> None:
    """Write the manifest atomically.

    Parameters
    ----------
    folder : str or Path
        Existing folder.
    data : dict
        JSON-serialisable content.

    Examples
    --------
    >>> import json
    >>> from pathlib import Path
    >>> from muarc.campaign.store import write_manifest
    >>> Path("manifest_dir").mkdir()
    >>> write_manifest("manifest_dir", {"name": "doc"})
    >>> json.loads(Path("manifest_dir", "campaign.json").read_text())["name"]
    'doc'
    """
    p = Path(folder) / MANIFEST
    tmp = p.with_name("." + MANIFEST + ".tmp")
    tmp.write_text(json.dumps({"format": _FORMAT, **data}, indent=2), encoding="utf-8")
    os.replace(tmp, p)


def _done_runs(folder: Path) -> np.ndarray:
    ds = folder / RESULTS
    if not ds.is_dir() or not any(_PART.match(f.name) for f in ds.iterdir()):
        return np.zeros(0, dtype=np.int64)
    import pyarrow.parquet as pq

    return np.unique(pq.read_table(ds, columns=["run"]).column("run").to_numpy())


@contextlib.contextmanager
def lock_folder(path: str | Path) -> Iterator[None]:
    """Hold the writer lock of the campaign folder ``path`` (its parents are created).

    Raises
    ------
    muarc.outputs.OutputBusyError
        Another muarc is writing ``path``: "folder ... is being written by
        another muarc (pid N)"; nothing is written.

    Examples
    --------
    >>> from muarc.campaign.store import lock_folder
    >>> with lock_folder("locked/c"):
    ...     with lock_folder("locked/c"):
    ...         pass
    Traceback (most recent call last):
    ...
    muarc.outputs.OutputBusyError: folder 'locked/c' is being written by another muarc (pid ...)
    """
    from muarc.output_guards import WriterLock

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with WriterLock(path):
        yield


def _linked(path: Path) -> str | None:
    """The first of the campaign's own entries in ``path`` that is a symbolic link."""
    for name in _OWN:
        p = path / name
        if p.is_symlink():
            return name
        if p.is_dir():
            for dirpath, dirs, files in os.walk(p):  # links to folders are not followed
                for n in dirs + files:
                    q = Path(dirpath) / n
                    if q.is_symlink():
                        return q.relative_to(path).as_posix()
    return None


def inspect_folder(out: str | Path, spec: CampaignSpec, resume: bool) -> FolderState:
    """Check that ``out`` may receive ``spec``'s results; nothing is written.

    Raises
    ------
    CampaignFolderError
        ``out`` is a file; not empty and not a muarc campaign; a campaign of
        another spec; this campaign without ``resume``; or it holds more
        runs than ``spec`` asks for.

    Parameters
    ----------
    out : str or Path
        Output folder.
    spec : CampaignSpec
    resume : bool
        Continue a previous run of the same campaign.

    Returns
    -------
    FolderState

    Raises
    ------
    CampaignFolderError
        ``out`` holds other data, or a previous run and ``resume`` is False.

    Examples
    --------
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.store import inspect_folder
    >>> _ = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                        settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]}})
    >>> state = inspect_folder("fresh", spec, resume=False)
    >>> state.previous, state.done.size
    (False, 0)
    """
    from muarc.output_guards import check_free
    from muarc.outputs import OutputError, check_output_dir

    if not os.fspath(out).strip():  # Path("") would be the current folder
        try:
            check_output_dir(out, kind="campaign")
        except OutputError as exc:
            raise CampaignFolderError(f"--out: {exc}") from None
    path = Path(out)
    if path.is_symlink():
        raise CampaignFolderError(
            f"--out {path} is a symbolic link; give the folder itself or a new name"
        )
    if path.exists() and not path.is_dir():
        raise CampaignFolderError(f"--out {path} is a file, expected a folder")
    if not path.exists() or not any(path.iterdir()):
        # a new folder: the rules of every muarc output (no '', '.', home, root,
        # symbolic link, read-only parent), see muarc.outputs.check_output_dir
        try:
            path = check_output_dir(path, kind="campaign").path
        except OutputError as exc:
            raise CampaignFolderError(f"--out: {exc}") from None
        return FolderState(path, False, np.zeros(0, dtype=np.int64), {})
    check_free(path)
    man = read_manifest(path)
    linked = _linked(path) if man else None
    if linked:
        raise CampaignFolderError(
            f"--out {path} holds {linked!r} as a symbolic link; muarc never writes or deletes "
            "through a symbolic link: move it away first"
        )
    if not man:
        raise CampaignFolderError(
            f"--out {path} is not empty and holds no muarc campaign ({MANIFEST}); choose an "
            "empty or new folder (muarc never deletes files it did not write)"
        )
    if man.get("fingerprint") != spec.fingerprint():
        raise CampaignFolderError(
            f"--out {path} holds another campaign ({man.get('name')!r}, fingerprint "
            f"{man.get('fingerprint')}; this one is {spec.fingerprint()}): choose another folder"
        )
    done = _done_runs(path)
    if not resume:
        raise CampaignFolderError(
            f"--out {path} already holds this campaign ({done.size} of {spec.n_runs} runs "
            "done): pass --resume to compute only the missing runs, or choose another folder"
        )
    if done.size and done[-1] >= spec.n_runs:
        have = int(done[-1]) // spec.n_points + 1
        raise CampaignFolderError(
            f"--out {path} holds runs up to draw {have} but the campaign asks for "
            f"{spec.runs} draws per grid point: resume with --runs {have} or more"
        )
    return FolderState(path, True, done, man)


def _column_type(pa, values: tuple[Any, ...]):
    if all(isinstance(v, bool) for v in values):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return pa.int64()
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return pa.float64()
    return pa.string()


def result_schema(spec: CampaignSpec, case: Case):
    """Arrow schema of the results: run, point, draw, seed, parameters, metrics, status.

    Units of parameters and metrics are in each field's metadata (``unit``);
    the schema's metadata ``muarc.campaign`` holds the name and fingerprint.

    Parameters
    ----------
    spec : CampaignSpec
    case : Case

    Returns
    -------
    pyarrow.Schema

    Examples
    --------
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.store import result_schema
    >>> case = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                           settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]}})
    >>> result_schema(spec, case).names
    ['run', 'point', 'draw', 'seed', 'a', 'y', 'diverged', 'status', 'message']
    """
    pa = require_pyarrow()

    def fld(name, typ, unit=""):
        return pa.field(name, typ, metadata={"unit": unit} if unit else None)

    fields = [
        fld("run", pa.int64()),
        fld("point", pa.int64()),
        fld("draw", pa.int64()),
        fld("seed", pa.int64()),
    ]
    fields += [fld(n, _column_type(pa, v), case.unit(n)) for n, v in spec.grid]
    fields += [fld(n, pa.float64(), case.unit(n)) for n, _ in spec.random]
    fields += [fld(m, pa.float64(), case.unit(m)) for m in case.metrics]
    fields += [
        fld("diverged", pa.bool_()),
        fld("status", pa.string()),
        fld("message", pa.string()),
    ]
    meta = {"name": spec.name, "fingerprint": spec.fingerprint(), "case": spec.case}
    return pa.schema(fields, metadata={"muarc.campaign": json.dumps(meta)})


class ResultWriter:
    """Writes one Parquet file per completed batch into ``DIR/results.parquet/``."""

    def __init__(self, folder: str | Path, schema, metrics: tuple[str, ...]) -> None:
        self.dir = Path(folder) / RESULTS
        self.dir.mkdir(parents=True, exist_ok=True)
        self.schema = schema
        self.metrics = frozenset(metrics)
        for f in self.dir.iterdir():  # our own leftovers of a killed client
            if _TMP.match(f.name) and f.is_file() and not f.is_symlink():
                f.unlink()
        taken = [int(m.group(1)) for f in self.dir.iterdir() if (m := _PART.match(f.name))]
        self._next = max(taken, default=-1) + 1

    def table(self, columns: dict[str, Any]):
        """The batch as an Arrow table (metrics of diverged/failed runs as nulls)."""
        pa = require_pyarrow()
        null = np.asarray(columns["status"]) != "ok"
        arrays = []
        for f in self.schema:
            v = columns[f.name]
            if f.name in self.metrics:
                arrays.append(pa.array(np.asarray(v, float), type=f.type, mask=null))
            else:
                arrays.append(pa.array(list(v) if isinstance(v, tuple) else v, type=f.type))
        return pa.Table.from_arrays(arrays, schema=self.schema)

    def write(self, columns: dict[str, Any]) -> Path:
        """Write a batch (its columns as from :func:`muarc.campaign.runner.run_batch`)."""
        import pyarrow.parquet as pq

        name = f"part-{self._next:06d}.parquet"
        self._next += 1
        tmp = self.dir / f".{name}.tmp"
        final = self.dir / name
        pq.write_table(self.table(columns), tmp)
        with open(tmp, "rb+") as fh:  # on disk before it is visible
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        return final


def read_results(folder: str | Path):
    """All results of a campaign folder as one Arrow table sorted by run (duplicates dropped).

    Raises
    ------
    CampaignFolderError
        No results dataset in ``folder``.

    Parameters
    ----------
    folder : str or Path

    Returns
    -------
    pyarrow.Table

    Examples
    --------
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.runner import run_campaign
    >>> from muarc.campaign.store import read_results
    >>> _ = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                        settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]}})
    >>> _ = run_campaign(spec, "res", workers=1, quiet=True, report=False)
    >>> t = read_results("res")
    >>> t.num_rows, t.column("y").to_pylist()
    (4, [1.0, 2.0, 1.0, 2.0])
    """
    pa = require_pyarrow()
    import pyarrow.parquet as pq

    ds = Path(folder) / RESULTS
    if not ds.is_dir():
        raise CampaignFolderError(f"{folder} holds no campaign results ({RESULTS})")
    t = pq.read_table(ds).sort_by("run")
    runs = t.column("run").to_numpy()
    if runs.size > 1 and np.any(runs[1:] == runs[:-1]):
        keep = np.concatenate([[True], runs[1:] != runs[:-1]])
        t = t.filter(pa.array(keep))
    return t


def now() -> str:
    """Local time stamp for the manifest."""
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")
