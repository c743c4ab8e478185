"""Measured data of the paper's digital twin, shared by the own-stage tests.

The generator lives in the study (:mod:`muarc.studies.chen2013.measurements`) so that
users can write the same files; these names keep the tests short.
"""

from muarc.studies.chen2013.measurements import TwinMeasurements as TwinData
from muarc.studies.chen2013.measurements import frf_export as frf_without_variance
from muarc.studies.chen2013.measurements import twin_measurements as twin_data

__all__ = ["TwinData", "frf_without_variance", "twin_data"]
