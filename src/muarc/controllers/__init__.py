"""muarc.controllers: discrete controller runtime, PID, feedback + adaptive feedforward loops."""

from muarc.controllers.discrete import (
    ControllerInputError,
    ControllerTypeError,
    DiscreteLTI,
    SamplingPeriodError,
    UnstableControllerError,
    cascade_realization,
)
from muarc.controllers.loop import LoopController
from muarc.controllers.pid import pid_controller

__all__ = [
    "ControllerInputError",
    "ControllerTypeError",
    "DiscreteLTI",
    "LoopController",
    "SamplingPeriodError",
    "UnstableControllerError",
    "cascade_realization",
    "pid_controller",
]
