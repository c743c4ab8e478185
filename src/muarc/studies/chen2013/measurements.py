"""Measured data of the paper's digital twin, as a user with a real stage records it.

A closed-loop multisine FRF measurement (the quick variant of the study's
identification experiment, paper §3) and a PD tracking record for the
time-domain least squares of eq. 1. The own-stage commands (``muarc identify``,
``design``, ``analyze``, ``simulate``, ``export``) can be tried on these files
before a real stage is at hand::

    python -m muarc.studies.chen2013.measurements twin-data/
    muarc identify twin-data/frf.csv --record twin-data/track.npz --out model.json
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from muarc.errors import MuarcError
from muarc.ident import FRFEstimate, Multisine
from muarc.ident.experiment import pd_controller, simulate_closed_loop
from muarc.ident.frf import measure_frf
from muarc.io import FRFData, TimeRecord, write_frf, write_time_record
from muarc.sim.trajectory import smooth_back_and_forth

__all__ = ["TwinMeasurements", "frf_export", "twin_measurements", "write_twin_measurements"]


@dataclass(frozen=True)
class TwinMeasurements:
    """What a closed-loop identification session on the twin records.

    Attributes
    ----------
    frf : FRFEstimate
        The measured plant FRF (with variances and coherence).
    excitation : Multisine
        The multisine used (10 kHz, one period of 5000 samples).
    multisine_record : TimeRecord
        u, y, r of the FRF experiment (with its period).
    tracking : TimeRecord
        u, y of a PD tracking run at 5 kHz (0.4 and 1 m/s moves over 0.4 m).
    """

    frf: FRFEstimate
    excitation: Multisine
    multisine_record: TimeRecord
    tracking: TimeRecord


@lru_cache(maxsize=1)
def twin_measurements() -> TwinMeasurements:
    """Run the identification experiments on the default twin (seed 0, about 2 s).

    Returns
    -------
    TwinMeasurements
        The FRF and the time records; cached (the same object on every call).

    Examples
    --------
    >>> from muarc.studies.chen2013.measurements import twin_measurements
    >>> d = twin_measurements()  # doctest: +SKIP
    >>> d.tracking.fs  # doctest: +SKIP
    5000.0
    """
    from muarc.studies.chen2013 import default_twin, paper
    from muarc.studies.chen2013.identification import shaped_multisine

    twin = default_twin()
    rng = np.random.default_rng(0)
    ctrl = pd_controller()
    exc = shaped_multisine(paper.P(), ctrl, twin.params.beta, fs=10000.0, n_samples=5000, rng=rng)
    est, rec = measure_frf(
        twin, exc, n_periods=4, n_transient_periods=1, controller=ctrl, dither=0.02, rng=rng
    )
    ms = TimeRecord(
        rec.u, rec.y_meas, exc.fs, r=exc.repeat(5), period=exc.n_samples, source="multisine"
    )
    fs = 5000.0
    yd, _, _ = smooth_back_and_forth(fs, speeds=(0.4, 1.0), travel=0.4, dwell=0.05)
    trk = simulate_closed_loop(
        twin, len(yd), fs, pd_controller(2500.0, 100.0), y_ref=yd, n_sub=2, rng=rng
    )
    return TwinMeasurements(est, exc, ms, TimeRecord(trk.u, trk.y_meas, fs, source="tracking"))


def frf_export(d: TwinMeasurements) -> FRFData:
    """What a plain ``freq_hz,re,im`` export of the measurement holds (no variances).

    Parameters
    ----------
    d : TwinMeasurements
        The measurements (:func:`twin_measurements`).

    Returns
    -------
    FRFData
        ``omega`` (rad/s), ``H`` (m per input unit).

    Examples
    --------
    >>> from muarc.studies.chen2013.measurements import frf_export, twin_measurements
    >>> data = frf_export(twin_measurements())  # cached after the first call (about 2 s)
    >>> data.variance is None, data.omega.size == twin_measurements().frf.omega.size
    (True, True)
    """
    return FRFData(d.frf.omega, d.frf.H, source="twin FRF")


def write_twin_measurements(folder: str | Path, *, force: bool = False) -> list[Path]:
    """Write ``frf.csv`` (freq_hz, re, im) and ``track.npz`` (u, y_m, fs_hz) into ``folder``.

    Parameters
    ----------
    folder : str or Path
        Created if missing; existing files are refused unless ``force``.
    force : bool
        Replace existing ``frf.csv`` / ``track.npz``.

    Returns
    -------
    list of Path
        The two files written.

    Examples
    --------
    >>> from muarc.studies.chen2013.measurements import write_twin_measurements
    >>> [p.name for p in write_twin_measurements("twin_data")]  # uses the cached measurements
    ['frf.csv', 'track.npz']
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    d = twin_measurements()
    return [
        write_frf(folder / "frf.csv", frf_export(d), force=force),
        write_time_record(folder / "track.npz", d.tracking, force=force),
    ]


def main(argv: list[str] | None = None) -> int:
    """``python -m muarc.studies.chen2013.measurements FOLDER [--force]``."""
    ap = argparse.ArgumentParser(
        prog="python -m muarc.studies.chen2013.measurements",
        description="write the twin's measured FRF and tracking record (try the own-stage verbs)",
    )
    ap.add_argument("folder")
    ap.add_argument("--force", action="store_true", help="replace frf.csv / track.npz")
    args = ap.parse_args(argv)
    if not args.folder.strip():  # an unset shell variable: Path("") would be the current folder
        print("muarc: error: folder: expected a folder name, found ''", file=sys.stderr)
        return 2
    try:
        for p in write_twin_measurements(args.folder, force=args.force):
            print(p)
    except (MuarcError, OSError) as exc:  # one line, like the muarc command
        print(f"muarc: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
