"""Strict JSON: NaN and ±inf become ``null``, and every replacement is reported.

Python's :mod:`json` writes ``NaN`` and ``Infinity`` by default, which is not
JSON (RFC 8259); results files must parse with any strict parser.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["strict_json"]


def strict_json(
    obj: Any,
    *,
    reasons: Mapping[str, str] | None = None,
    default: Callable[[Any], Any] | None = None,
    indent: int | None = 2,
) -> tuple[str, dict[str, str]]:
    """Serialise to strict JSON: NaN and ±inf become ``null``, each one reported.

    Parameters
    ----------
    obj : object
        dicts, lists, tuples, str, int, float, bool, None, numpy scalars and
        arrays, paths.
    reasons : mapping, optional
        ``{dotted key: why}`` for values expected to be non-finite (the key of
        a list item is its index); other replacements get a generic reason.
    default : callable, optional
        Converter for other types (``json.dumps``' ``default``).
    indent : int or None
        Indentation of the text.

    Returns
    -------
    text : str
        Strict JSON (parses with ``parse_constant`` raising).
    nulls : dict
        ``{dotted key: reason}`` of every value written as ``null``.

    Examples
    --------
    >>> text, nulls = strict_json({"a": float("nan"), "b": [1.0, float("inf")]}, indent=None)
    >>> text
    '{"a": null, "b": [1.0, null]}'
    >>> nulls["b.1"]
    'not a finite number (inf)'
    """
    import numpy as np

    reasons = dict(reasons or {})
    nulls: dict[str, str] = {}

    def walk(o: Any, key: str) -> Any:
        if isinstance(o, np.ndarray):
            o = o.tolist()
        elif isinstance(o, np.generic):
            o = o.item()
        if isinstance(o, bool) or o is None or isinstance(o, str | int):
            return o
        if isinstance(o, float):
            if math.isfinite(o):
                return o
            nulls[key] = reasons.get(key, f"not a finite number ({o!r})")
            return None
        if isinstance(o, Mapping):
            return {str(k): walk(v, f"{key}.{k}" if key else str(k)) for k, v in o.items()}
        if isinstance(o, list | tuple):
            return [walk(v, f"{key}.{i}" if key else str(i)) for i, v in enumerate(o)]
        if isinstance(o, os.PathLike):
            return os.fspath(o)
        if isinstance(o, complex):
            raise TypeError(f"{key}: complex values are not JSON, got {o!r}")
        if default is not None:
            return walk(default(o), key)
        raise TypeError(f"{key}: not JSON serialisable: {type(o).__name__}")

    clean = walk(obj, "")
    return json.dumps(clean, indent=indent, allow_nan=False), nulls
