"""Exception classes of :mod:`muarc.uncertain`.

Every class derives from :class:`muarc.errors.MuarcError` and a built-in
(``ValueError`` or ``TypeError``), so callers may catch either.

Examples
--------
>>> from muarc.uncertain import ureal
>>> from muarc.robust.uncertain.errors import AtomError
>>> try:
...     ureal("k", 0.0, percentage=10)
... except AtomError as exc:
...     print(isinstance(exc, ValueError))
True
"""

from __future__ import annotations

from muarc.errors import MuarcError

__all__ = [
    "AtomConflictError",
    "AtomError",
    "IllPosedError",
    "UncertainDimensionError",
    "UncertainError",
    "UncertainTypeError",
]


class UncertainError(MuarcError):
    """Base class of every error raised by :mod:`muarc.uncertain`."""


class AtomError(UncertainError, ValueError):
    """An uncertain atom (ureal/ucomplex/ultidyn) is specified inconsistently."""


class AtomConflictError(UncertainError, ValueError):
    """Two different atoms share one name in one expression (or a value names no atom)."""


class UncertainDimensionError(UncertainError, ValueError):
    """Operand sizes do not match (rows/columns, inputs/outputs)."""


class IllPosedError(UncertainError, ValueError):
    """An interconnection or a substitution is ill-posed (a singular I − M Δ or D-loop)."""


class UncertainTypeError(UncertainError, TypeError):
    """An operand or argument has a type the uncertain layer cannot use."""
