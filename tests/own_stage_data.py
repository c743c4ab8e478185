"""Measured data of the paper's digital twin, as a user with a real stage would record it.

Shared by the tests of the "own stage" path (identification, CLI, end to end): a
closed-loop multisine FRF measurement (the quick variant of the study's
identification experiment) and a tracking record for the time-domain LS.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from muarc.ident import FRFEstimate, Multisine
from muarc.ident.experiment import pd_controller, simulate_closed_loop, smooth_back_and_forth
from muarc.ident.frf import measure_frf
from muarc.io import FRFData, TimeRecord


@dataclass(frozen=True)
class TwinData:
    frf: FRFEstimate
    excitation: Multisine
    multisine_record: TimeRecord  # u, y, r of the FRF experiment (with its period)
    tracking: TimeRecord  # u, y of a PD tracking run at 5 kHz


@lru_cache(maxsize=1)
def twin_data() -> TwinData:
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
    return TwinData(est, exc, ms, TimeRecord(trk.u, trk.y_meas, fs, source="tracking"))


def frf_without_variance(d: TwinData) -> FRFData:
    """What a plain ``freq_hz,re,im`` export of the measurement holds."""
    return FRFData(d.frf.omega, d.frf.H, source="twin FRF")
