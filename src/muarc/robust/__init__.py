"""Robust control: structured singular value, H-infinity and mu-synthesis.

Main entry points
-----------------
mussv            mu upper/lower bounds with scalings and the worst perturbation
hinfsyn          gamma-optimal continuous-time H-infinity output feedback
musyn            mu-synthesis by D-K iteration (returns the best iterate)
robust_report    mu_RS / mu_NP / mu_RP of a closed loop
diskmargin       disk-based gain/phase margins (SISO, loop-at-a-time, multiloop, (P, C))
ureal, ultidyn, uss, usample, lftdata, robstab, wcgain, ...
                 uncertain models (the room muarc.robust.uncertain, loaded when first used)
reduce_controller  controller order reduction with closed-loop re-check
musyn_rs_target  performance-scale search for a robust-stability margin target
"""

from muarc.robust.blocks import (
    BlockStructure,
    BlockStructureError,
    ComplexFullBlock,
    ComplexScalarBlock,
    RealScalarBlock,
)
from muarc.robust.closed_loop import lft
from muarc.robust.dk.dfit import (
    DFitError,
    DScaleFit,
    MagnitudeFit,
    fit_d_scales,
    fit_d_scales_auto,
    fit_magnitude,
)
from muarc.robust.dk.musyn import MusynInputError, MusynIteration, MusynResult, musyn
from muarc.robust.dk.rs_target import RsTargetError, RsTargetResult, RsTrial, musyn_rs_target
from muarc.robust.errors import (
    HinfAssumptionError,
    HinfInfeasibleError,
    HinfNumericalError,
    PartitionError,
    ReductionError,
    RobustError,
)
from muarc.robust.genplant import GeneralizedPlant, build_generalized_plant, upper_lft
from muarc.robust.hinf.hinfsyn import HinfResult, hinf_fixed_gamma, hinfsyn
from muarc.robust.margins.diskmargin import (
    DiskMarginResult,
    LoopDiskMargins,
    MultiloopDiskMargin,
    diskmargin,
)
from muarc.robust.mu.mussv import MussvInputError, MussvResult, mussv
from muarc.robust.norms import hinfnorm
from muarc.robust.reduction import ReductionResult, reduce_controller
from muarc.robust.report import RobustReport, robust_report
from muarc.robust.tuning.hinfstruct import hinfstruct as hinfstruct

__all__ = [
    "BlockStructure",
    "BlockStructureError",
    "ComplexFullBlock",
    "ComplexScalarBlock",
    "DFitError",
    "DScaleFit",
    "DiskMarginResult",
    "GeneralizedPlant",
    "HinfAssumptionError",
    "HinfInfeasibleError",
    "HinfNumericalError",
    "HinfResult",
    "LoopDiskMargins",
    "MagnitudeFit",
    "MultiloopDiskMargin",
    "MussvInputError",
    "MussvResult",
    "MusynInputError",
    "MusynIteration",
    "MusynResult",
    "PartitionError",
    "RealScalarBlock",
    "ReductionError",
    "ReductionResult",
    "RobustError",
    "RobustReport",
    "RsTargetError",
    "RsTargetResult",
    "RsTrial",
    "build_generalized_plant",
    "diskmargin",
    "fit_d_scales",
    "fit_d_scales_auto",
    "fit_magnitude",
    "hinf_fixed_gamma",
    "hinfnorm",
    "hinfsyn",
    "lft",
    "musyn",
    "musyn_rs_target",
    "mussv",
    "reduce_controller",
    "robust_report",
    "upper_lft",
]

# the uncertain-model names are part of this face's published interface; they live in the
# robust.uncertain room, which is built on the others, so they are imported when first
# asked for (a user of mussv or hinfsyn alone does not load the uncertain models)
_UNCERTAIN_NAMES = (
    "feedback",
    "interconnect",
    "lftdata",
    "robstab",
    "ucomplex",
    "ultidyn",
    "umat",
    "ureal",
    "usample",
    "uss",
    "usubs",
    "wcgain",
)


def __getattr__(name: str):
    if name in _UNCERTAIN_NAMES:
        from muarc.robust import uncertain

        return getattr(uncertain, name)
    raise AttributeError(f"module 'muarc.robust' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_UNCERTAIN_NAMES))
