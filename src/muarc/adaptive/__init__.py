"""muarc.adaptive: projection-type least squares and the ARC feedforward.

Chen, Yao & Wang (2013), section 3, eqs. 9-17.
"""

from muarc.adaptive.estimator import (
    EstimatorHistory,
    EstimatorSettings,
    EstimatorSettingsError,
    ProjectionLSEstimator,
    filter_matrices,
    lambda_max,
    ls_step,
    proj_box,
    projection_ls_step,
    regressor,
    sf,
)
from muarc.adaptive.feedforward import arc_feedforward, desired_regressor

__all__ = [
    "EstimatorHistory",
    "EstimatorSettings",
    "EstimatorSettingsError",
    "ProjectionLSEstimator",
    "arc_feedforward",
    "desired_regressor",
    "filter_matrices",
    "lambda_max",
    "ls_step",
    "proj_box",
    "projection_ls_step",
    "regressor",
    "sf",
]
