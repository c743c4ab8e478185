"""Measured data of the paper's digital twin, shared by the own-stage tests.

The generator lives in the study (:mod:`muarc.studies.chen2013.measurements`) so that
users can write the same files; these names keep the tests short.
"""

from __future__ import annotations

from pathlib import Path

from muarc.studies.chen2013.measurements import TwinMeasurements as TwinData
from muarc.studies.chen2013.measurements import frf_export as frf_without_variance
from muarc.studies.chen2013.measurements import twin_measurements as twin_data

__all__ = ["TwinData", "frf_without_variance", "paper_plant_files", "twin_data"]


def paper_plant_files(tmp_path_factory) -> Path:
    """The paper's plant P as a user's files, once per test session (read-only: write beside).

    ``FRF.csv``: P's exact response at 1, 5, ... 4997 Hz (header ``freq_hz,re,im``);
    ``model.json``: ``muarc identify`` of it with the defaults; ``K03.json``: ``muarc design
    --quick --sample-rate 5000 --u-max 0.3`` of that model (derived weights); ``K.json``: the
    same file with no limit on u.  The limit is only recorded (``data.controller.u_max``),
    it does not enter the design, so ``K.json`` is what the design without ``--u-max``
    writes, up to its timings and time stamp: one design serves both.
    """
    import json

    import control as ct
    import numpy as np

    from muarc.io import FRFData, write_frf
    from muarc.studies.chen2013 import paper
    from tests.session_artefacts import run_cli, shared_folder

    def build(wd: Path) -> None:
        w = 2 * np.pi * np.arange(1.0, 5000.0, 4.0)
        H = np.asarray(ct.frequency_response(paper.P(), w).complex).ravel()
        write_frf(wd / "FRF.csv", FRFData(w, H))
        run_cli(["identify", str(wd / "FRF.csv"), "--out", str(wd / "model.json"), "--quiet"])
        run_cli(["design", str(wd / "model.json"), "--out", str(wd / "K03.json"), "--quick",
                 "--quiet", "--sample-rate", "5000", "--u-max", "0.3"])  # fmt: skip
        k = json.loads((wd / "K03.json").read_text())
        k["data"]["controller"]["u_max"] = "inf"  # as the design writes it without --u-max
        (wd / "K.json").write_text(json.dumps(k, indent=1) + "\n")

    return shared_folder(tmp_path_factory, "paper_plant_files", build)
