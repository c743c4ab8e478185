"""The study of Chen, Yao & Wang (2013), end to end on a digital twin.

*μ-Synthesis Based Adaptive Robust Control of Linear-Motor-Driven Stages with
High-Frequency Flexible Modes*, 6th IFAC Symposium on Mechatronic Systems,
Hangzhou, 2013.

Modules
-------
paper              every number printed in the paper, with its equation
twin               the paper's stage as a :class:`muarc.plant.DigitalTwin`
generalized_plant  the generalised plant of Fig. 3 with the weights of eq. 19
controllers        C1 (μ feedback + adaptive feedforward) and C2 (PID + static feedforward)
cases              the experiments of section 5 (`run_paper_case`)
identification     the identification of section 2 on the twin (`identify_twin`)
design             the μ design of section 4 (ρ search, D-K, reduction, checks)
reproduce          the whole study and its report (`muarc reproduce`)
monte_carlo        a paper case over random twin parameters

The public names below are imported from their module on first access (a
module ``__getattr__``), so importing one module of the study does not
import the others.

Examples
--------
>>> from muarc.studies.chen2013 import transfer_functions
>>> sorted(transfer_functions())
['G1', 'G2', 'G3', 'K', 'P']
"""

from __future__ import annotations

import importlib

#: the module of each public name, imported on first access (a module ``__getattr__``):
#: a process that imports one module of the study (the campaign plug-in, the twin)
#: does not pay for the others (python-control, the μ design, identification)
_HOMES = {
    "C1_ESTIMATOR": "controllers",
    "PAPER_DURATION": "cases",
    "TWIN_PARAMETERS": "twin",
    "TwinIdentification": "identification",
    "c1_controller": "controllers",
    "c2_controller": "controllers",
    "controller_from_metres": "generalized_plant",
    "controller_to_metres": "generalized_plant",
    "default_twin": "twin",
    "identify_twin": "identification",
    "paper_blk": "generalized_plant",
    "paper_generalized_plant": "generalized_plant",
    "paper_trajectory": "cases",
    "run_paper_case": "cases",
    "transfer_functions": "paper",
    "twin_parameters": "twin",
}

__all__ = sorted(_HOMES)


def __getattr__(name: str):
    if name in _HOMES:
        value = getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
