"""Exception classes of :mod:`muarc.ident`.

Each class subclasses a built-in exception so that callers can catch either the
specific class or the built-in one.
"""

from __future__ import annotations

from muarc.errors import MuarcError

__all__ = [
    "FitError",
    "IdentError",
    "IdentInputError",
    "IdentTypeError",
    "LengthMismatchError",
    "MultisineDesignError",
    "NonFiniteDataError",
    "PeriodMismatchError",
]


class IdentError(MuarcError):
    """Base class of every error raised by :mod:`muarc.ident`."""


class IdentInputError(IdentError, ValueError):
    """An option of an identification function has an impossible value."""


class IdentTypeError(IdentError, TypeError):
    """An argument of an identification function has the wrong type."""


class NonFiniteDataError(IdentError, ValueError):
    """A record contains NaN or inf samples."""


class PeriodMismatchError(IdentError, ValueError):
    """A record is not a whole number of excitation periods."""


class LengthMismatchError(IdentError, ValueError):
    """Two records (or a record and its frequency grid) differ in length."""


class MultisineDesignError(IdentError, ValueError):
    """An excitation design is invalid (lines at/above Nyquist, bad amplitudes ...)."""


class FitError(IdentError, ValueError):
    """A fit cannot be set up (orders, structure, data) or failed to converge."""
