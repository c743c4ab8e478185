"""System identification of a motion stage: FRF, rational and structured fits, time-domain LS.

Multisine excitation (:mod:`.multisine`), closed-loop FRF measurement with
the indirect method (:mod:`.frf`), band-weighted structured rational fit
(:mod:`.ratfit`, :mod:`.stagefit`), time-domain least squares of eq. 1
(:mod:`.timedomain`), data-driven uncertainty weight (:mod:`.uncertainty`),
the modal model of a stage of any common kind (free or suspended mass,
collocated or non-collocated modes, lag, input delay; :mod:`.modal`) with its
structure chosen on held-out lines (:mod:`.select`, :mod:`.resonances`), vector
fitting (:mod:`.vectfit`), data checks and per-band fit quality
(:mod:`.quality`), identification from a user's measured data (:mod:`.from_data`;
its data preparation: :mod:`.record_data`; its result: :mod:`.identification`),
and a sampled-data twin simulation for identification experiments
(:mod:`.experiment`).
"""

from muarc.ident.errors import (
    FitError,
    IdentError,
    LengthMismatchError,
    MultisineDesignError,
    NonFiniteDataError,
    PeriodMismatchError,
)
from muarc.ident.experiment import ClosedLoopRecord, pd_controller, simulate_closed_loop
from muarc.ident.frf import Distortion, FRFEstimate, estimate_frf, measure_frf, zoh_factor
from muarc.ident.from_data import identify_from_data
from muarc.ident.identification import DataIdentification
from muarc.ident.modal import ModalMode, ModalModel, ModalStructure, fit_modal
from muarc.ident.multisine import Multisine, crest_factor, line_design, multisine, schroeder_phases
from muarc.ident.quality import FitQuality, check_stage_frf, fit_quality
from muarc.ident.ratfit import (
    RationalFit,
    band_errors,
    fit_percent,
    fit_rational,
)
from muarc.ident.ratfit_refine import refine_product
from muarc.ident.record_data import estimate_frf_variance, frf_from_record
from muarc.ident.resonances import Resonances, detect_resonances
from muarc.ident.select import StructureChoice, select_structure
from muarc.ident.stagefit import StageModel, fit_stage_model
from muarc.ident.timedomain import RigidBodyEstimate, filter_lti, fit_rigid_body
from muarc.ident.uncertainty import UncertaintyWeight, error_bound, fit_uncertainty_weight
from muarc.ident.vectfit import VectorFit, fit_vector, select_vector_fit
from muarc.robust.delay import pade_order
from muarc.sim.trajectory import smooth_back_and_forth

__all__ = [
    "ClosedLoopRecord",
    "DataIdentification",
    "Distortion",
    "FRFEstimate",
    "FitError",
    "FitQuality",
    "IdentError",
    "LengthMismatchError",
    "ModalMode",
    "ModalModel",
    "ModalStructure",
    "Multisine",
    "MultisineDesignError",
    "NonFiniteDataError",
    "PeriodMismatchError",
    "RationalFit",
    "Resonances",
    "RigidBodyEstimate",
    "StageModel",
    "StructureChoice",
    "UncertaintyWeight",
    "VectorFit",
    "band_errors",
    "check_stage_frf",
    "crest_factor",
    "detect_resonances",
    "error_bound",
    "estimate_frf",
    "estimate_frf_variance",
    "filter_lti",
    "fit_modal",
    "fit_percent",
    "fit_quality",
    "fit_rational",
    "fit_rigid_body",
    "fit_stage_model",
    "fit_uncertainty_weight",
    "fit_vector",
    "frf_from_record",
    "identify_from_data",
    "line_design",
    "measure_frf",
    "multisine",
    "pade_order",
    "pd_controller",
    "refine_product",
    "schroeder_phases",
    "select_structure",
    "select_vector_fit",
    "simulate_closed_loop",
    "smooth_back_and_forth",
    "zoh_factor",
]
