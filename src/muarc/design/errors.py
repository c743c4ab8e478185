"""Exception classes of :mod:`muarc.design`."""

from __future__ import annotations

from muarc.errors import MuarcError

__all__ = ["DesignError", "DesignFailedError", "WeightSpecError"]


class DesignError(MuarcError):
    """Base class of every error raised by :mod:`muarc.design`."""


class WeightSpecError(DesignError, ValueError):
    """A weight file or weight specification is invalid (names the key and what is accepted)."""


class DesignFailedError(DesignError, RuntimeError):
    """No controller meeting the requirements was found (the message says what was tried)."""
