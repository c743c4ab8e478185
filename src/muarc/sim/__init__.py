"""muarc.sim: trajectories and the fast sampled-data simulator of a linear-motor stage model.

:func:`simulate` runs any controller of the protocol in :mod:`muarc.sim.protocols`
on any plant in the form of :class:`StageModel` (``muarc.plant.DigitalTwin``
provides it); its loop is one numba kernel (:mod:`muarc.sim.loop_kernel`) that
also runs as plain Python.
"""

from muarc.sim.loop import (
    FLAG_LIMIT,
    KernelUnavailableError,
    SimResult,
    SimulationDivergedError,
    SimulationInputError,
    SimulationTypeError,
    plant_discretization,
    simulate,
)
from muarc.sim.model import StageModel, as_stage_model
from muarc.sim.trajectory import (
    DEFAULT_AMAX,
    DEFAULT_JMAX,
    BackAndForth,
    PointToPoint,
    SumOfCosines,
    TrajectoryLimitError,
    back_and_forth,
)

__all__ = [
    "DEFAULT_AMAX",
    "DEFAULT_JMAX",
    "FLAG_LIMIT",
    "BackAndForth",
    "KernelUnavailableError",
    "PointToPoint",
    "SimResult",
    "SimulationDivergedError",
    "SimulationInputError",
    "SimulationTypeError",
    "StageModel",
    "SumOfCosines",
    "TrajectoryLimitError",
    "as_stage_model",
    "back_and_forth",
    "plant_discretization",
    "simulate",
]
