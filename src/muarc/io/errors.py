"""Exception classes of :mod:`muarc.io`.

Each class subclasses :class:`muarc.MuarcError` and a built-in exception, so
callers can catch either.
"""

from __future__ import annotations

from muarc.errors import MuarcError

__all__ = ["DataFileError", "IOFormatError", "ModelFileError", "OutputExistsError"]


class IOFormatError(MuarcError):
    """Base class of every error raised by :mod:`muarc.io`."""


class DataFileError(IOFormatError, ValueError):
    """A measured-data file (FRF or time record) cannot be read: the message names the
    file, the line or column, what was found and what is accepted."""


class ModelFileError(IOFormatError, ValueError):
    """A model/controller JSON file is corrupt, of another format version, or incomplete."""


class OutputExistsError(IOFormatError, FileExistsError):
    """An output file or folder exists already and ``force`` was not given."""
