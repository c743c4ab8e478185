"""Named-column tables from CSV or NPZ files (private helper of :mod:`muarc.io`).

CSV rules (documented in :mod:`muarc.io.frf` and :mod:`muarc.io.records`): UTF-8
text, comma-separated, ``#`` starts a comment line (``# key = value`` comment
lines are returned as metadata), the first other line is the header naming the
columns, every data row has one number per column.  Every error names the file
and the line (1-based, as an editor shows it) or the column.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from muarc.io.errors import DataFileError

_META = re.compile(r"^#\s*([A-Za-z_][A-Za-z0-9_]*)\s*[:=]\s*(\S.*?)\s*$")


@dataclass(frozen=True)
class Table:
    """Columns by (lower-case) name, the file line of each row, and ``# key = value`` metadata."""

    source: str
    columns: dict[str, np.ndarray]
    lines: np.ndarray | None  # file line of each row (CSV); None for NPZ (index = row)
    meta: dict[str, str] = field(default_factory=dict)

    def where(self, i: int) -> str:
        """``'line 7'`` (CSV) or ``'index 5'`` (NPZ) of row ``i``."""
        return f"line {int(self.lines[i])}" if self.lines is not None else f"index {i}"

    @property
    def n_rows(self) -> int:
        return len(next(iter(self.columns.values()))) if self.columns else 0


def read_csv_table(path: str | os.PathLike) -> Table:
    """Parse a comma-separated file with a header line into a :class:`Table`."""
    p = Path(path)
    name = str(p)
    try:
        raw = p.read_bytes()
    except IsADirectoryError:
        raise DataFileError(f"{name}: is a folder, expected a data file") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DataFileError(
            f"{name}: not a UTF-8 text file (byte {exc.start}); expected comma-separated text"
        ) from None
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    meta: dict[str, str] = {}
    for ln, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            m = _META.match(s)
            if m and header is None:
                meta[m.group(1).lower()] = m.group(2)
            continue
        if header is None:
            header = _header(name, ln, s)
            continue
        fields = [f.strip() for f in s.split(",")]
        if len(fields) != len(header):
            raise DataFileError(
                f"{name} line {ln}: {len(fields)} field(s), the header has {len(header)} "
                f"columns ({', '.join(header)})"
            )
        vals = []
        for col, f in zip(header, fields, strict=True):
            try:
                v = float(f)
            except ValueError:
                raise DataFileError(
                    f"{name} line {ln}, column {col!r}: {f!r} is not a number"
                ) from None
            if not math.isfinite(v):
                raise DataFileError(
                    f"{name} line {ln}, column {col!r}: {f!r} is not a finite number "
                    "(NaN/inf rows are not accepted: remove or repair the row)"
                )
            vals.append(v)
        rows.append(vals)
        lines.append(ln)
    if header is None:
        raise DataFileError(f"{name}: empty file: expected a header line naming the columns")
    if not rows:
        raise DataFileError(f"{name}: no data rows after the header ({','.join(header)})")
    arr = np.asarray(rows, float)
    cols = {c: arr[:, j].copy() for j, c in enumerate(header)}
    return Table(name, cols, np.asarray(lines), meta)


def _header(name: str, ln: int, s: str) -> list[str]:
    cols = [c.strip().lower() for c in s.split(",")]
    if len(cols) == 1:
        for delim, label in ((";", "';'"), ("\t", "a tab"), (" ", "spaces")):
            if delim in s.strip():
                raise DataFileError(
                    f"{name} line {ln}: the header {s!r} is separated by {label}; muarc reads "
                    "comma-separated values (e.g. 'freq_hz,re,im')"
                )
    try:
        float(cols[0])
    except ValueError:
        pass
    else:
        raise DataFileError(
            f"{name} line {ln}: the first line must be a header naming the columns "
            f"(e.g. 'freq_hz,re,im'), found numbers {s!r}"
        )
    for i, c in enumerate(cols):
        if not c:
            raise DataFileError(f"{name} line {ln}: header column {i + 1} has no name")
    dup = sorted({c for c in cols if cols.count(c) > 1})
    if dup:
        raise DataFileError(f"{name} line {ln}: column name(s) {dup} appear more than once")
    return cols


def read_npz_table(path: str | os.PathLike) -> Table:
    """Arrays of an NPZ file as a :class:`Table` (0-d arrays go to the metadata)."""
    name = str(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            items = {k.lower(): np.asarray(z[k]) for k in z.files}
    except (ValueError, OSError, EOFError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise DataFileError(f"{name}: not a readable NPZ archive ({exc})") from None
    if not items:
        raise DataFileError(f"{name}: empty NPZ archive (no arrays)")
    cols: dict[str, np.ndarray] = {}
    meta: dict[str, str] = {}
    for k, v in items.items():
        if v.ndim == 0:
            meta[k] = str(v.item())
        elif v.ndim == 1:
            cols[k] = v
        else:
            raise DataFileError(f"{name}: array {k!r} must be 1-D, found shape {v.shape}")
    lengths = {k: len(v) for k, v in cols.items()}
    if len(set(lengths.values())) > 1:
        desc = ", ".join(f"{k}: {n}" for k, n in lengths.items())
        raise DataFileError(f"{name}: arrays must have equal lengths, found {desc}")
    if cols and not next(iter(lengths.values())):
        raise DataFileError(f"{name}: arrays are empty (no rows)")
    for k, v in cols.items():
        if not (np.issubdtype(v.dtype, np.number) or v.dtype == bool):
            raise DataFileError(f"{name}: array {k!r} is not numeric (dtype {v.dtype})")
        bad = ~np.isfinite(v)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise DataFileError(
                f"{name}: array {k!r} has {int(bad.sum())} NaN/inf value(s), first at index {i}"
            )
    return Table(name, cols, None, meta)


def read_table(path: str | os.PathLike) -> Table:
    """CSV or NPZ by the file name (``.npz``: NumPy archive, anything else: CSV text)."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"data file {str(p)!r} does not exist")
    if p.suffix.lower() == ".npz":
        return read_npz_table(p)
    return read_csv_table(p)


def write_csv_text(columns: dict[str, np.ndarray], comments: tuple[str, ...] = ()) -> str:
    """CSV text with a header (17 significant digits: the numbers round-trip exactly)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[k], float) for k in names])
    out = [f"# {c}" for c in comments]
    out.append(",".join(names))
    out += [",".join(f"{v:.17g}" for v in row) for row in data]
    return "\n".join(out) + "\n"
