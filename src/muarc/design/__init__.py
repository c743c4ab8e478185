"""Controller design for any nominal model and weight set (toolbox wing).

Modules
-------
weights          weight sets in TOML (``fig3`` of Chen, Yao & Wang 2013 or ``mixsyn``);
                 the default file is the paper's eq. 19 (``default_weights.toml``)
plants           the generalised plants of both structures
options          the ``[design]`` settings (:class:`DesignOptions`)
synthesis        rho search, D-K / H-infinity, reduction, discretisation
checks           closed-loop stability (continuous, sampled), jw-pole helpers
analysis         mu_RS/NP/RP, classic and disk margins, S/T against 1/W
feedforward      adaptive-feedforward settings of a controller file
controller_file  a design to a ``muarc-model`` controller file and back
"""

from muarc.design.analysis import ControllerAnalysis, LoopMargins, analyze_controller, loop_margins
from muarc.design.errors import DesignError, DesignFailedError, WeightSpecError
from muarc.design.feedforward import Feedforward, feedforward_from_dict, feedforward_settings
from muarc.design.plants import (
    controller_to_metres,
    fig3_generalized_plant,
    generalized_plant,
    mixsyn_generalized_plant,
)
from muarc.design.synthesis import (
    QUICK_OPTIONS,
    ControllerDesign,
    DesignOptions,
    closed_loop_stable,
    design_controller,
    sampled_loop_stable,
)
from muarc.design.weights import WeightSet, default_weights_path, load_weights, weight_system

__all__ = [
    "QUICK_OPTIONS",
    "ControllerAnalysis",
    "ControllerDesign",
    "DesignError",
    "DesignFailedError",
    "DesignOptions",
    "Feedforward",
    "LoopMargins",
    "WeightSet",
    "WeightSpecError",
    "analyze_controller",
    "closed_loop_stable",
    "controller_to_metres",
    "default_weights_path",
    "design_controller",
    "feedforward_from_dict",
    "feedforward_settings",
    "fig3_generalized_plant",
    "generalized_plant",
    "load_weights",
    "loop_margins",
    "mixsyn_generalized_plant",
    "sampled_loop_stable",
    "weight_system",
]
