"""Exception classes shared by :mod:`muarc.robust`.

Every class derives from :class:`muarc.errors.MuarcError` and from a built-in
exception, so callers can catch the specific class, ``muarc.MuarcError`` or the
built-in (``ValueError``, ``TypeError``, ``RuntimeError``)::

    RobustError (MuarcError)
    ├── RobustInputError (ValueError)    bad value of an argument
    │   ├── PartitionError               channel counts / sizes inconsistent
    │   ├── TimeBaseError                discrete-time or mixed time bases
    │   ├── HinfAssumptionError          a standing H-inf assumption violated
    │   ├── HinfInfeasibleError          no controller reaches the bound asked for
    │   └── ReductionError               order reduction asked something impossible
    ├── RobustTypeError (TypeError)      argument of the wrong type
    └── HinfNumericalError (RuntimeError) the computation broke down
"""

from __future__ import annotations

from muarc.errors import MuarcError, MuarcInputError, MuarcTypeError

__all__ = [
    "HinfAssumptionError",
    "HinfInfeasibleError",
    "HinfNumericalError",
    "PartitionError",
    "ReductionError",
    "RobustError",
    "RobustInputError",
    "RobustTypeError",
    "TimeBaseError",
]


class RobustError(MuarcError):
    """Base class of every error raised by :mod:`muarc.robust`."""


class RobustInputError(RobustError, MuarcInputError):
    """An argument of a :mod:`muarc.robust` function has an impossible value."""


class RobustTypeError(RobustError, MuarcTypeError):
    """An argument of a :mod:`muarc.robust` function has the wrong type."""


class PartitionError(RobustInputError):
    """The channel partition of a plant is inconsistent (wrong sizes/counts)."""


class TimeBaseError(RobustInputError):
    """A discrete-time system where a continuous-time one is required (or mixed)."""


class HinfAssumptionError(RobustInputError):
    """A standing assumption of H-infinity synthesis is violated.

    Attributes
    ----------
    assumption : str
        Short tag of the violated assumption: ``"stabilizable"``,
        ``"detectable"``, ``"rank_D12"``, ``"rank_D21"``, ``"jw_zero_P12"``,
        ``"jw_zero_P21"``, ``"finite"``, ``"partition"``, ``"continuous"``,
        ``"states"``.
    frequency : float or None
        Frequency (rad/s) where a rank drops, when relevant.
    """

    def __init__(self, message: str, assumption: str = "", frequency: float | None = None):
        super().__init__(message)
        self.assumption = assumption
        self.frequency = frequency


class HinfInfeasibleError(RobustInputError):
    """No stabilising controller achieves the requested bound ``gamma``.

    Attributes
    ----------
    gamma : float
        The bound that was tested.
    reason : str
        Which condition failed (X/Y Riccati, X >= 0, Y >= 0, rho(XY) < gamma^2, ...).
    """

    def __init__(self, message: str, gamma: float = float("nan"), reason: str = ""):
        super().__init__(message)
        self.gamma = gamma
        self.reason = reason


class HinfNumericalError(RobustError, RuntimeError):
    """The gamma search or the controller formula broke down numerically."""


class ReductionError(RobustInputError):
    """Controller order reduction was asked something impossible."""
