"""Exception classes of :mod:`muarc.controllers` (each a MuarcError and a built-in)."""

from __future__ import annotations

from muarc.errors import MuarcError, MuarcInputError, MuarcTypeError

__all__ = [
    "ControllerInputError",
    "ControllerTypeError",
    "RealizationError",
    "SamplingPeriodError",
    "UnstableControllerError",
]


class UnstableControllerError(MuarcError, ValueError):
    """The controller realisation is unstable or numerically wrong."""


class RealizationError(UnstableControllerError):
    """A transfer function cannot be realised: improper, or complex roots without conjugates."""


class SamplingPeriodError(MuarcError, ValueError):
    """The sampling period is not a finite positive number, or time bases do not match."""


class ControllerInputError(MuarcInputError):
    """A controller has the wrong shape (not SISO) or impossible entries."""


class ControllerTypeError(MuarcTypeError):
    """A controller is not a python-control model (or a DiscreteLTI where one is accepted)."""
