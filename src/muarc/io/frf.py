"""Measured frequency responses in: CSV, NPZ, or ``control.FrequencyResponseData``.

CSV format (comma-separated, UTF-8, ``#`` comment lines allowed, one header line
naming the columns, then one row per frequency, increasing)::

    # stage FRF, u [force units] -> y [m]
    freq_hz,re,im
    1.0,-4.93e-2,-1.28e-3
    2.0,-1.24e-2,-1.60e-4

Columns (names are case-insensitive; the unit is part of the name):

============================  ===============================================
frequency (exactly one)       ``freq_hz`` (Hz) or ``omega_rad_s`` (rad/s)
response (one pair)           ``re, im``; or a magnitude ``mag`` (linear) or
                              ``mag_db`` (dB) with a phase ``phase_deg`` or
                              ``phase_rad``
optional                      ``coherence`` (0 ... 1), ``var`` (variance of the
                              complex response, in response units squared)
============================  ===============================================

Frequencies must be > 0, finite and strictly increasing; every value finite.
Anything else (a column without a unit such as ``freq`` or ``phase``, two
frequency columns, an unknown column, a NaN row, a wrong delimiter, ...) is a
:class:`~muarc.io.errors.DataFileError` naming the line or the column.  The
response is in output units per input unit (the stage model is metres per
input unit).

NPZ: the same names as 1-D arrays (``re``/``im`` may be replaced by one
complex array ``h``).

Examples
--------
>>> import numpy as np, control as ct
>>> from muarc.io import FRFData, read_frf, write_frf
>>> frd = ct.frd(1 / (1j * np.array([10.0, 20.0]) + 5.0), [10.0, 20.0])
>>> data = FRFData.from_frd(frd)
>>> path = write_frf("frf.csv", data)
>>> open("frf.csv").read().splitlines()[1]
'freq_hz,re,im'
>>> back = read_frf("frf.csv")
>>> bool(np.allclose(back.omega, [10.0, 20.0]) and np.allclose(back.H, data.H))
True
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from muarc.errors import quote
from muarc.io._table import Table, check_real, read_table, refuse_complex, write_csv_text
from muarc.io.errors import DataFileError
from muarc.outputs import write_file

if TYPE_CHECKING:  # python-control is imported where it is used: reading a file needs none
    import control as ct

__all__ = [
    "FREQUENCY_COLUMNS",
    "FRFData",
    "RESPONSE_COLUMNS",
    "as_frf_data",
    "read_frf",
    "write_frf",
]

#: accepted frequency columns and their factor to rad/s
FREQUENCY_COLUMNS = {"freq_hz": 2.0 * np.pi, "omega_rad_s": 1.0}
#: accepted response columns
RESPONSE_COLUMNS = ("re", "im", "mag", "mag_db", "phase_deg", "phase_rad", "h")
_OPTIONAL = ("coherence", "var")
_ACCEPTED = (*FREQUENCY_COLUMNS, *RESPONSE_COLUMNS, *_OPTIONAL)
_NO_UNIT = {
    "freq": "a frequency column needs its unit: 'freq_hz' (Hz) or 'omega_rad_s' (rad/s)",
    "frequency": "a frequency column needs its unit: 'freq_hz' (Hz) or 'omega_rad_s' (rad/s)",
    "f": "a frequency column needs its unit: 'freq_hz' (Hz) or 'omega_rad_s' (rad/s)",
    "omega": "a frequency column needs its unit: 'freq_hz' (Hz) or 'omega_rad_s' (rad/s)",
    "w": "a frequency column needs its unit: 'freq_hz' (Hz) or 'omega_rad_s' (rad/s)",
    "phase": "a phase column needs its unit: 'phase_deg' or 'phase_rad'",
    "magnitude": "a magnitude column needs its unit: 'mag' (linear) or 'mag_db' (dB)",
    "gain": "a magnitude column needs its unit: 'mag' (linear) or 'mag_db' (dB)",
    "amplitude": "a magnitude column needs its unit: 'mag' (linear) or 'mag_db' (dB)",
}


@dataclass(frozen=True)
class FRFData:
    """A measured SISO frequency response on a grid of increasing frequencies.

    Attributes
    ----------
    omega : ndarray
        Frequencies (rad/s), > 0, strictly increasing.
    H : ndarray
        Complex response (output units per input unit).
    variance : ndarray or None
        Variance of ``H`` per line (maximum-likelihood fit weights when given).
    coherence : ndarray or None
        Coherence per line (0 ... 1), informative.
    source : str
        Where the data came from (file name or ``"FrequencyResponseData"``).
    """

    omega: np.ndarray
    H: np.ndarray
    variance: np.ndarray | None = None
    coherence: np.ndarray | None = None
    source: str = ""

    def __post_init__(self) -> None:
        src = self.source or "FRF data"
        for k in ("omega", "variance", "coherence"):  # numpy would drop an imaginary part
            refuse_complex(src, k, getattr(self, k))
        w = np.asarray(self.omega, float)
        h = np.asarray(self.H, complex)
        if w.ndim != 1 or h.shape != w.shape:
            raise DataFileError(
                f"{src}: omega and H must be 1-D of equal length, found shapes {w.shape}, "
                f"{h.shape}"
            )
        if w.size == 0:
            raise DataFileError(f"{src}: no frequency lines")
        _check_finite(src, "omega", w)
        _check_finite(src, "H", h)
        _check_grid(src, w, None, "omega (rad/s)")
        object.__setattr__(self, "omega", w)
        object.__setattr__(self, "H", h)
        for k in ("variance", "coherence"):
            v = getattr(self, k)
            if v is None:
                continue
            v = np.asarray(v, float)
            if v.shape != w.shape:
                raise DataFileError(f"{src}: {k} has shape {v.shape}, omega has {w.shape}")
            _check_finite(src, k, v)
            if np.any(v < 0) or (k == "coherence" and np.any(v > 1)):
                i = int(np.flatnonzero((v < 0) | ((v > 1) if k == "coherence" else False))[0])
                rng = "in [0, 1]" if k == "coherence" else ">= 0"
                raise DataFileError(
                    f"{src}: {k} must be {rng}, found {float(v[i]):g} at index {i}"
                )
            object.__setattr__(self, k, v)

    @property
    def freq_hz(self) -> np.ndarray:
        """Frequencies (Hz)."""
        return self.omega / (2.0 * np.pi)

    @property
    def frd(self) -> ct.FrequencyResponseData:
        """As a continuous-time ``control.FrequencyResponseData``."""
        import control as ct

        return ct.frd(self.H, self.omega)

    @classmethod
    def from_frd(cls, frd: ct.FrequencyResponseData, source: str = "") -> FRFData:
        """From a SISO ``control.FrequencyResponseData`` (frequencies in rad/s)."""
        import control as ct

        if not isinstance(frd, ct.FrequencyResponseData):
            raise DataFileError(
                f"expected a control.FrequencyResponseData, found {type(frd).__name__}"
            )
        if (frd.noutputs, frd.ninputs) != (1, 1):
            raise DataFileError(
                f"only SISO responses are supported, found {frd.noutputs}x{frd.ninputs}"
            )
        h = np.asarray(frd.frdata if hasattr(frd, "frdata") else frd.fresp)[0, 0, :]
        return cls(np.asarray(frd.omega, float), h, source=source or "FrequencyResponseData")


def _check_finite(src: str, name: str, v: np.ndarray) -> None:
    bad = ~np.isfinite(v)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise DataFileError(f"{src}: {name} has a NaN/inf value at index {i}")


def _check_grid(src: str, w: np.ndarray, table: Table | None, label: str) -> None:
    def at(i: int) -> str:
        return table.where(i) if table is not None else f"index {i}"

    bad = np.flatnonzero(w <= 0)
    if bad.size:
        i = int(bad[0])
        kind = "zero (DC cannot be fitted)" if w[i] == 0 else "negative"
        raise DataFileError(
            f"{src} {at(i)}: frequency {w[i]:g} is {kind}; frequencies must be > 0"
        )
    d = np.diff(w)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0]) + 1
        what = "repeats" if d[i - 1] == 0 else "is lower than"
        raise DataFileError(
            f"{src} {at(i)}: {label} {w[i]:.10g} {what} the previous row's ({at(i - 1)}) "
            f"{w[i - 1]:.10g}; rows must have strictly increasing frequencies"
        )


def _frf_from_table(t: Table) -> FRFData:
    """The FRF held by a table whose columns were checked to be real (``h`` may be complex)."""
    src = t.source
    names = set(t.columns)
    for c in names:
        if c in _NO_UNIT:
            raise DataFileError(f"{src}: column {c!r}: {_NO_UNIT[c]}")
        if c not in _ACCEPTED:
            raise DataFileError(
                f"{src}: unknown column {quote(c)}; accepted columns: "
                f"{', '.join(_ACCEPTED[:-1])} and 'var'"
            )
    freq = [c for c in FREQUENCY_COLUMNS if c in names]
    if not freq:
        raise DataFileError(
            f"{src}: no frequency column; accepted: 'freq_hz' (Hz) or 'omega_rad_s' (rad/s)"
        )
    if len(freq) > 1:
        raise DataFileError(
            f"{src}: ambiguous frequency: both {freq[0]!r} and {freq[1]!r} given; keep one"
        )
    _check_grid(src, t.columns[freq[0]], t, freq[0])
    w = t.columns[freq[0]] * FREQUENCY_COLUMNS[freq[0]]
    H = _response(t, names)
    for col, lo, hi in (("var", 0.0, np.inf), ("coherence", 0.0, 1.0)):
        if col in t.columns:
            v = t.columns[col]
            bad = np.flatnonzero((v < lo) | (v > hi))
            if bad.size:
                i = int(bad[0])
                want = "in [0, 1]" if col == "coherence" else ">= 0"
                raise DataFileError(f"{src} {t.where(i)}, column {col!r}: {v[i]:g} is not {want}")
    return FRFData(
        w, H, variance=t.columns.get("var"), coherence=t.columns.get("coherence"), source=src
    )


def _response(t: Table, names: set[str]) -> np.ndarray:
    src = t.source
    cart = names & {"re", "im", "h"}
    mags = sorted(names & {"mag", "mag_db"})
    phases = sorted(names & {"phase_deg", "phase_rad"})
    if cart and (mags or phases):
        raise DataFileError(
            f"{src}: ambiguous response: both {sorted(cart)} and {mags + phases} given; give "
            "'re, im' or a magnitude and a phase"
        )
    if "h" in names:
        if cart != {"h"}:
            raise DataFileError(f"{src}: give either a complex 'h' or 're, im', not both")
        return np.asarray(t.columns["h"], complex)
    if cart:
        missing = {"re", "im"} - cart
        if missing:
            raise DataFileError(f"{src}: column {missing.pop()!r} missing (needs 're' and 'im')")
        return t.columns["re"] + 1j * t.columns["im"]
    if len(mags) > 1 or len(phases) > 1:
        raise DataFileError(
            f"{src}: ambiguous response: columns {mags + phases}; keep one of each"
        )
    if not mags or not phases:
        raise DataFileError(
            f"{src}: no response columns; accepted: 're, im', or 'mag'/'mag_db' with "
            "'phase_deg'/'phase_rad'"
        )
    m = t.columns[mags[0]]
    if mags[0] == "mag_db":
        m = 10.0 ** (m / 20.0)
    elif np.any(m < 0):
        i = int(np.flatnonzero(m < 0)[0])
        raise DataFileError(
            f"{src} {t.where(i)}, column 'mag': negative magnitude {m[i]:g} (for dB use 'mag_db')"
        )
    ph = t.columns[phases[0]]
    if phases[0] == "phase_deg":
        ph = np.deg2rad(ph)
    return m * np.exp(1j * ph)


def read_frf(path: str | os.PathLike) -> FRFData:
    """Read an FRF from a CSV or NPZ file (format in the module docstring).

    Raises
    ------
    DataFileError
        Any problem with the content, naming the line or the column.
    FileNotFoundError

    Parameters
    ----------
    path : str or PathLike
        A ``.csv`` or ``.npz`` file.

    Returns
    -------
    FRFData
        ``omega`` (rad/s) and ``H`` (output units per input unit).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.io import FRFData, read_frf, write_frf
    >>> _ = write_frf("two_lines.npz", FRFData(omega=np.array([1.0, 2.0]), H=np.array([1j, 0.5])))
    >>> back = read_frf("two_lines.npz")
    >>> back.omega.tolist(), back.H.tolist()
    ([1.0, 2.0], [1j, (0.5+0j)])
    """
    t = read_table(path)
    check_real(t, complex_ok=("h",))
    return _frf_from_table(t)


def as_frf_data(data: object) -> FRFData:
    """An :class:`FRFData` from a path, an ``FRFData``, a ``control.FrequencyResponseData``,
    or any object with ``omega`` and ``H`` (and optionally ``variance``, ``coherence``),
    such as :class:`muarc.ident.FRFEstimate`.

    Examples
    --------
    >>> import control as ct
    >>> as_frf_data(ct.frd([1.0, 0.5j], [1.0, 2.0])).omega.tolist()
    [1.0, 2.0]
    """
    if isinstance(data, FRFData):
        return data
    ct = sys.modules.get("control")  # without python-control imported, data is no FRD
    if ct is not None and isinstance(data, ct.FrequencyResponseData):
        return FRFData.from_frd(data)
    if isinstance(data, str | os.PathLike):
        return read_frf(data)
    if hasattr(data, "omega") and hasattr(data, "H"):
        return FRFData(
            np.asarray(data.omega, float),
            np.asarray(data.H, complex),
            variance=getattr(data, "variance", None),
            coherence=getattr(data, "coherence", None),
            source=type(data).__name__,
        )
    raise DataFileError(
        "FRF data must be a file path, muarc.io.FRFData, control.FrequencyResponseData or an "
        f"object with 'omega' and 'H' (e.g. muarc.ident.FRFEstimate), found {type(data).__name__}"
    )


def write_frf(path: str | os.PathLike, data: FRFData, *, force: bool = False) -> Path:
    """Write ``data`` as CSV (``freq_hz,re,im[,var][,coherence]``) or NPZ (by suffix).

    Parameters
    ----------
    path : str or PathLike
        Target file; ``.npz`` writes NPZ, anything else CSV.
    data : FRFData
        ``omega`` (rad/s) and ``H`` (output units per input unit).
    force : bool
        Overwrite an existing file.

    Returns
    -------
    Path
        The written file.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.io import FRFData, write_frf
    >>> data = FRFData(omega=np.array([2 * np.pi]), H=np.array([0.5 - 0.25j]))
    >>> write_frf("one_line.csv", data).read_text().splitlines()
    ['freq_hz,re,im', '1,0.5,-0.25']
    """
    cols = {"freq_hz": data.freq_hz, "re": data.H.real, "im": data.H.imag}
    if data.variance is not None:
        cols["var"] = data.variance
    if data.coherence is not None:
        cols["coherence"] = data.coherence
    p = Path(path)
    if p.suffix.lower() == ".npz":
        import io

        buf = io.BytesIO()
        np.savez(buf, **cols)
        return write_file(p, buf.getvalue(), force=force)
    comments = (f"FRF written by muarc from {data.source}",) if data.source else ()
    return write_file(p, write_csv_text(cols, comments), force=force)
