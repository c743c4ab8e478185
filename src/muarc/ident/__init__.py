"""System identification of a motion stage: FRF, rational and structured fits, time-domain LS.

Multisine excitation (:mod:`.multisine`), closed-loop FRF measurement with
the indirect method (:mod:`.frf`), band-weighted structured rational fit
(:mod:`.ratfit`, :mod:`.stagefit`), time-domain least squares of eq. 1
(:mod:`.timedomain`), data-driven uncertainty weight (:mod:`.uncertainty`),
identification from a user's measured data (:mod:`.from_data`),
and a sampled-data twin simulation for identification experiments
(:mod:`.experiment`).  The paper's one-call pipeline ``identify_twin`` lives in
:mod:`muarc.studies.chen2013`.
"""

from muarc.ident.errors import (
    FitError,
    IdentError,
    LengthMismatchError,
    MultisineDesignError,
    NonFiniteDataError,
    PeriodMismatchError,
)
from muarc.ident.experiment import (
    ClosedLoopRecord,
    pd_controller,
    simulate_closed_loop,
    smooth_back_and_forth,
)
from muarc.ident.frf import Distortion, FRFEstimate, estimate_frf, measure_frf, zoh_factor
from muarc.ident.from_data import (
    DataIdentification,
    estimate_frf_variance,
    frf_from_record,
    identify_from_data,
)
from muarc.ident.multisine import Multisine, crest_factor, line_design, multisine, schroeder_phases
from muarc.ident.ratfit import (
    RationalFit,
    band_errors,
    fit_percent,
    fit_rational,
)
from muarc.ident.ratfit_refine import refine_product
from muarc.ident.stagefit import StageModel, fit_stage_model
from muarc.ident.timedomain import RigidBodyEstimate, filter_lti, fit_rigid_body
from muarc.ident.uncertainty import UncertaintyWeight, error_bound, fit_uncertainty_weight

__all__ = [
    "ClosedLoopRecord",
    "DataIdentification",
    "Distortion",
    "FRFEstimate",
    "FitError",
    "IdentError",
    "LengthMismatchError",
    "Multisine",
    "MultisineDesignError",
    "NonFiniteDataError",
    "PeriodMismatchError",
    "RationalFit",
    "RigidBodyEstimate",
    "StageModel",
    "UncertaintyWeight",
    "band_errors",
    "crest_factor",
    "error_bound",
    "estimate_frf",
    "estimate_frf_variance",
    "filter_lti",
    "fit_percent",
    "fit_rational",
    "fit_rigid_body",
    "fit_stage_model",
    "fit_uncertainty_weight",
    "frf_from_record",
    "identify_from_data",
    "line_design",
    "measure_frf",
    "multisine",
    "pd_controller",
    "refine_product",
    "schroeder_phases",
    "simulate_closed_loop",
    "smooth_back_and_forth",
    "zoh_factor",
]
