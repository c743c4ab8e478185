"""Late binding between the kinds of uncertain model (atom → UMat → USS → sampling).

An atom's arithmetic returns a :class:`~muarc.uncertain.umat.UMat`, a UMat combined
with a system returns a :class:`~muarc.uncertain.uss.USS`, and every uncertain object
offers ``usample``/``usubs``/``lftdata`` from :mod:`muarc.uncertain.sampling`: each
lives in a module *above* the one that needs it. Those modules register what they
define here when they are imported (``muarc.uncertain`` imports them all, and
importing any submodule runs the package first), so no module imports one above it
and the package's import graph has no cycle.
"""

from __future__ import annotations

from typing import Any

_REGISTRY: dict[str, Any] = {}


def register(name: str, obj: Any) -> Any:
    """Make ``obj`` available to the modules below under ``name``; returns ``obj``.

    Examples
    --------
    >>> from muarc.uncertain import kinds
    >>> kinds.lookup("UMat").__name__
    'UMat'
    """
    _REGISTRY[name] = obj
    return obj


def lookup(name: str) -> Any:
    """The object registered as ``name`` (``UMat``, ``USS``, ``usample``, ``usubs``,
    ``lftdata``).

    Examples
    --------
    >>> from muarc.uncertain import kinds
    >>> kinds.lookup("usample").__name__
    'usample'
    """
    try:
        return _REGISTRY[name]
    except KeyError:  # only if a module was imported without its package
        raise RuntimeError(
            f"muarc.uncertain: {name!r} is not registered (import muarc.uncertain first)"
        ) from None
