"""The root of muarc's exceptions.

Every exception that a muarc public function raises on bad input or on a
failed computation derives from :class:`MuarcError` *and* from a built-in
exception (``ValueError``, ``TypeError``, ``RuntimeError``, ...), so callers can
catch either ``muarc.MuarcError`` or the built-in they already expect.

Examples
--------
>>> import muarc
>>> from muarc.robust import mussv
>>> try:
...     mussv("not a matrix", [[1, 1]])
... except muarc.MuarcError as exc:
...     print(isinstance(exc, ValueError))
True
"""

from __future__ import annotations

__all__ = ["MuarcError", "MuarcFileNotFoundError", "MuarcInputError", "MuarcTypeError"]


class MuarcError(Exception):
    """Base class of every exception raised by muarc."""


class MuarcInputError(MuarcError, ValueError):
    """An argument has the right type but an impossible value."""


class MuarcTypeError(MuarcError, TypeError):
    """An argument has the wrong type."""


class MuarcFileNotFoundError(MuarcError, FileNotFoundError):
    """A file named by the user does not exist."""
