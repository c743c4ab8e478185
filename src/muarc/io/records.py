"""Measured time records in: plant input ``u``, position ``y``, optional excitation ``r``.

CSV format (comma-separated, ``#`` comment lines, one header line, one row per
sample at a constant rate)::

    # fs_hz = 5000
    # period = 10000
    u,y_m,r
    0.0,0.0,0.12
    ...

Columns: ``u`` (plant input, input units), the position with its unit
``y_m``, ``y_mm`` or ``y_um`` (converted to metres), optional ``r`` (the
excitation added at the plant input of a closed-loop multisine experiment)
and optional ``t_s`` (sample times, s).  The sampling rate comes from a
``# fs_hz = ...`` comment (NPZ: a scalar ``fs_hz``) or from a uniform ``t_s``
column (both: they must agree).  An optional ``# period = N`` (NPZ: scalar
``period``) gives the samples per excitation period.

Examples
--------
>>> import numpy as np
>>> from muarc.io import TimeRecord, read_time_record, write_time_record
>>> rec = TimeRecord(u=np.ones(4), y=np.arange(4) * 1e-6, fs=1000.0)
>>> _ = write_time_record("rec.csv", rec)
>>> back = read_time_record("rec.csv")
>>> back.fs, float(back.y[-1])
(1000.0, 3e-06)
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from muarc.errors import quote
from muarc.io._table import Table, check_real, read_table, refuse_complex, write_csv_text
from muarc.io.errors import DataFileError
from muarc.io.frf import FRFData, _frf_from_table
from muarc.outputs import write_file

__all__ = [
    "POSITION_COLUMNS",
    "TimeRecord",
    "read_measurement",
    "read_time_record",
    "write_time_record",
]

#: accepted position columns and their factor to metres
POSITION_COLUMNS = {"y_m": 1.0, "y_mm": 1e-3, "y_um": 1e-6}
_ACCEPTED = ("t_s", "u", *POSITION_COLUMNS, "r")


@dataclass(frozen=True)
class TimeRecord:
    """A sampled record of a stage experiment.

    Attributes
    ----------
    u : ndarray
        Plant input (input units), held over each sample.
    y : ndarray
        Measured position (m).
    fs : float
        Sampling rate (Hz).
    r : ndarray or None
        Excitation added at the plant input (multisine experiments).
    period : int or None
        Samples per excitation period.
    source : str
    """

    u: np.ndarray
    y: np.ndarray
    fs: float
    r: np.ndarray | None = None
    period: int | None = None
    source: str = ""

    def __post_init__(self) -> None:
        src = self.source or "time record"
        for k in ("u", "y", "r", "fs"):  # numpy would drop an imaginary part
            refuse_complex(src, k, getattr(self, k))
        u, y = np.asarray(self.u, float), np.asarray(self.y, float)
        if u.ndim != 1 or y.shape != u.shape:
            raise DataFileError(
                f"{src}: u and y must be 1-D of equal length, found {u.shape} and {y.shape}"
            )
        if u.size < 2:
            raise DataFileError(f"{src}: need at least 2 samples, found {u.size}")
        if not (np.isfinite(self.fs) and self.fs > 0):
            raise DataFileError(
                f"{src}: sampling rate fs must be finite and > 0 Hz, found {quote(self.fs)}"
            )
        for k, v in (("u", u), ("y", y)):
            bad = ~np.isfinite(v)
            if bad.any():
                raise DataFileError(
                    f"{src}: {k} has a NaN/inf value at index {int(np.flatnonzero(bad)[0])}"
                )
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "fs", float(self.fs))
        if self.r is not None:
            r = np.asarray(self.r, float)
            if r.shape != u.shape:
                raise DataFileError(f"{src}: r has {r.size} samples, u has {u.size}")
            object.__setattr__(self, "r", r)
        if self.period is not None:
            p = int(self.period)
            if p != self.period or p < 4 or p > u.size:
                raise DataFileError(
                    f"{src}: period must be an integer in [4, {u.size}] samples, found "
                    f"{quote(self.period)}"
                )
            object.__setattr__(self, "period", p)

    @property
    def n_samples(self) -> int:
        return int(self.u.size)

    @property
    def t(self) -> np.ndarray:
        """Sample times (s) from 0."""
        return np.arange(self.n_samples) / self.fs


def _record_from_table(t: Table) -> TimeRecord:
    src = t.source
    check_real(t)
    names = set(t.columns)
    for c in sorted(names):
        if c == "y":
            raise DataFileError(f"{src}: column 'y' needs its unit: 'y_m', 'y_mm' or 'y_um'")
        if c in ("t", "time"):
            raise DataFileError(f"{src}: column {c!r} needs its unit: 't_s' (seconds)")
        if c in ("fs_hz", "period"):
            continue
        if c not in _ACCEPTED:
            raise DataFileError(
                f"{src}: unknown column {quote(c)}; accepted: {', '.join(_ACCEPTED)}"
            )
    ys = [c for c in POSITION_COLUMNS if c in names]
    if "u" not in names:
        raise DataFileError(f"{src}: column 'u' (plant input) missing")
    if not ys:
        raise DataFileError(f"{src}: no position column; accepted: 'y_m', 'y_mm' or 'y_um'")
    if len(ys) > 1:
        raise DataFileError(f"{src}: ambiguous position: both {ys[0]!r} and {ys[1]!r}; keep one")
    if not np.any(t.columns["u"]):
        raise DataFileError(
            f"{src}: column 'u' is 0 at every one of its {t.n_rows} samples: expected the "
            "applied plant input (a record without input identifies nothing)"
        )
    fs = _rate(t)
    period = t.meta.get("period")
    if period is not None:
        try:
            period = int(float(period))
        except ValueError:
            raise DataFileError(f"{src}: period {quote(period)} is not an integer") from None
    return TimeRecord(
        t.columns["u"],
        t.columns[ys[0]] * POSITION_COLUMNS[ys[0]],
        fs,
        r=t.columns.get("r"),
        period=period,
        source=src,
    )


def _rate(t: Table) -> float:
    src = t.source
    fs = None
    if "fs_hz" in t.meta:
        try:
            fs = float(t.meta["fs_hz"])
        except ValueError:
            raise DataFileError(f"{src}: fs_hz {quote(t.meta['fs_hz'])} is not a number") from None
        if not (np.isfinite(fs) and fs > 0):
            raise DataFileError(f"{src}: fs_hz must be > 0, found {fs!r}")
    if "t_s" in t.columns:
        ts = t.columns["t_s"]
        d = np.diff(ts)
        if ts.size < 2 or np.any(d <= 0):
            i = int(np.flatnonzero(d <= 0)[0]) + 1 if ts.size >= 2 else 0
            raise DataFileError(
                f"{src} {t.where(i)}: column 't_s' must increase strictly "
                f"(found {ts[i]:g} after {ts[max(i - 1, 0)]:g})"
            )
        dt = (ts[-1] - ts[0]) / (ts.size - 1)
        j = int(np.argmax(np.abs(d - dt)))
        if abs(d[j] - dt) > 1e-6 * dt:
            raise DataFileError(
                f"{src} {t.where(j + 1)}: column 't_s' is not uniformly sampled (step "
                f"{d[j]:.6g} s, mean step {dt:.6g} s)"
            )
        if fs is not None and abs(fs * dt - 1.0) > 1e-6:
            raise DataFileError(
                f"{src}: fs_hz = {fs:g} disagrees with the 't_s' column (1/step = {1 / dt:.6g} Hz)"
            )
        fs = 1.0 / dt
    if fs is None:
        raise DataFileError(
            f"{src}: sampling rate unknown: add a '# fs_hz = ...' comment line (NPZ: a scalar "
            "'fs_hz') or a 't_s' column"
        )
    return float(fs)


def read_time_record(path: str | os.PathLike) -> TimeRecord:
    """Read a time record from CSV or NPZ (format in the module docstring).

    Parameters
    ----------
    path : str or PathLike
        A ``.csv`` or ``.npz`` file.

    Returns
    -------
    TimeRecord
        ``u`` (input units), ``y`` (m), ``fs`` (Hz).

    Raises
    ------
    DataFileError
        Any problem with the content, naming the line or the column.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.io import TimeRecord, read_time_record, write_time_record
    >>> rec = TimeRecord(u=np.array([0.0, 1.0, 0.5]), y=np.array([0.0, 1e-6, 2e-6]), fs=1000.0)
    >>> _ = write_time_record("run.csv", rec)
    >>> back = read_time_record("run.csv")
    >>> back.fs, back.y.tolist()
    (1000.0, [0.0, 1e-06, 2e-06])
    """
    return _record_from_table(read_table(path))


def read_measurement(path: str | os.PathLike) -> FRFData | TimeRecord:
    """Read a measured FRF or a time record, whichever the file holds (parsed once).

    A file with a ``u`` column is a time record (the format of this module), any
    other an FRF (the format of :mod:`muarc.io.frf`).

    Parameters
    ----------
    path : str or PathLike
        A ``.csv`` or ``.npz`` file.

    Returns
    -------
    FRFData or TimeRecord

    Raises
    ------
    DataFileError
        Any problem with the content, naming the line or the column.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.io import FRFData, TimeRecord, write_frf, write_time_record
    >>> _ = write_time_record("steps.csv", TimeRecord(u=np.ones(3), y=np.zeros(3), fs=500.0))
    >>> _ = write_frf("bode.csv", FRFData(omega=np.array([1.0, 2.0]), H=np.array([1j, 0.5])))
    >>> type(read_measurement("steps.csv")).__name__, read_measurement("steps.csv").fs
    ('TimeRecord', 500.0)
    >>> read_measurement("bode.csv").H.tolist()
    [1j, (0.5+0j)]
    """
    t = read_table(path)
    if "u" in t.columns:
        return _record_from_table(t)
    check_real(t, complex_ok=("h",))
    return _frf_from_table(t)


def write_time_record(path: str | os.PathLike, rec: TimeRecord, *, force: bool = False) -> Path:
    """Write ``rec`` as CSV (``u,y_m[,r]`` with ``# fs_hz``) or NPZ (by suffix).

    Parameters
    ----------
    path : str or PathLike
        Target file; ``.npz`` writes NPZ, anything else CSV.
    rec : TimeRecord
        ``u`` (input units), ``y`` (m), ``fs`` (Hz).
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The written file.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.io import TimeRecord, write_time_record
    >>> rec = TimeRecord(u=np.array([0.0, 1.0]), y=np.array([0.0, 1e-6]), fs=1000.0)
    >>> write_time_record("written.npz", rec).name
    'written.npz'
    >>> write_time_record("written.csv", rec).read_text().splitlines()[0]
    '# fs_hz = 1000.0'
    """
    cols = {"u": rec.u, "y_m": rec.y}
    if rec.r is not None:
        cols["r"] = rec.r
    p = Path(path)
    if p.suffix.lower() == ".npz":
        buf = io.BytesIO()
        extra = {} if rec.period is None else {"period": np.int64(rec.period)}
        np.savez(buf, fs_hz=np.float64(rec.fs), **cols, **extra)
        return write_file(p, buf.getvalue(), force=force)
    comments = [f"fs_hz = {rec.fs!r}"]
    if rec.period is not None:
        comments.append(f"period = {rec.period}")
    return write_file(p, write_csv_text(cols, tuple(comments)), force=force)
