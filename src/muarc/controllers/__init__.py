"""muarc.controllers: discrete controller runtime, PID, feedback + adaptive feedforward loops.

Modules
-------
realization   SISO transfer function -> cascade of sections (:func:`cascade_realization`)
discrete      discretised controller runtime (:class:`DiscreteLTI`)
pid, loop     PID controllers; feedback + adaptive feedforward (:class:`LoopController`)
errors        the exception classes
"""

from muarc.controllers.discrete import DiscreteLTI
from muarc.controllers.errors import (
    ControllerInputError,
    ControllerTypeError,
    RealizationError,
    SamplingPeriodError,
    UnstableControllerError,
)
from muarc.controllers.loop import LoopController
from muarc.controllers.pid import pid_controller
from muarc.controllers.realization import cascade_realization, zpk_realization

__all__ = [
    "ControllerInputError",
    "ControllerTypeError",
    "DiscreteLTI",
    "LoopController",
    "RealizationError",
    "SamplingPeriodError",
    "UnstableControllerError",
    "cascade_realization",
    "pid_controller",
    "zpk_realization",
]
