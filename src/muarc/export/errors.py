"""Exception classes of :mod:`muarc.export`."""

from __future__ import annotations

from muarc.errors import MuarcError

__all__ = ["CompilerNotFoundError", "ExportError"]


class ExportError(MuarcError, ValueError):
    """A controller cannot be exported (non-finite coefficients, bad prefix, ...)."""


class CompilerNotFoundError(MuarcError, RuntimeError):
    """No C compiler was found, or compiling the generated code failed."""
