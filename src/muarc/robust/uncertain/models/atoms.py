"""Uncertain atoms: real parameters, complex parameters and unmodelled LTI dynamics.

Each atom is normalised so that its uncertainty Δ lies in the unit ball, and
written as an upper LFT ``value = F_u(N, Δ) = N22 + N21 Δ (I − N11 Δ)⁻¹ N12``
(Zhou, Doyle & Glover 1996, §10.2):

- ``ureal``: a real scalar p = F_u(N, δ), δ ∈ [−1, 1] real.  For a range
  [lo, hi] around the nominal p₀ the map is the bilinear (Möbius) function

      p(δ) = p₀ + g δ / (1 + c δ),   c = (2p₀ − hi − lo)/(hi − lo),
      g = (hi − p₀)(1 + c),

  so p(0) = p₀, p(1) = hi, p(−1) = lo, monotone on [−1, 1] (its pole
  δ = −1/c lies outside, |c| < 1 because lo < p₀ < hi).  A symmetric range
  (p₀ the midpoint) gives c = 0, the affine p₀ + g δ.  Scaling the normalised
  uncertainty by α (what a stability margin does) covers p([−α, α]); for an
  asymmetric range this grows faster on the long side and becomes unbounded at
  α = 1/|c|.  N = [[−c, 1], [g, p₀]].
- ``ucomplex``: p = p₀ + r δ, δ ∈ C, |δ| ≤ 1; N = [[0, 1], [r, p₀]].
- ``ultidyn``: Δ(s) ny×nu stable with ‖Δ‖∞ ≤ bound; N = [[0, I_nu], [bound·I_ny, 0]],
  the normalised block is a complex full block ``[ny, nu]`` (MATLAB ``blk``).

The constructors return 1×1 (or ny×nu) uncertain matrices
(:class:`muarc.robust.uncertain.models.umat.UMat`) that take part in arithmetic.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from muarc.robust.uncertain.errors import AtomError, UncertainTypeError
from muarc.robust.uncertain.models.atom_types import (
    Atom,
    ComplexParameter,
    LTIDynamics,
    RealParameter,
    _check_name,
    _pair,
    _real_number,
)
from muarc.robust.uncertain.models.umat import UMat

__all__ = [
    "Atom",
    "ComplexParameter",
    "LTIDynamics",
    "RealParameter",
    "ucomplex",
    "ultidyn",
    "ureal",
]


def _as_umat(atom: Atom) -> UMat:
    return UMat._from_atom(atom)


def ureal(
    name: str,
    nominal: float,
    *,
    percentage: Any = None,
    plusminus: Any = None,
    range: Any = None,
):
    """Uncertain real parameter (MATLAB ``ureal``), a 1×1 uncertain matrix.

    Parameters
    ----------
    name : str
        A Python identifier; atoms with equal names are the same parameter.
    nominal : float
        Nominal value (δ = 0).
    percentage : float or (float, float), optional
        ±percentage of |nominal| (> 0), or an asymmetric pair (−pl, pu), pl, pu > 0.
    plusminus : float or (float, float), optional
        ±deviation (> 0), or an asymmetric pair (−dl, du).
    range : (float, float), optional
        (lo, hi) with lo < nominal < hi.

    Exactly one of ``percentage``, ``plusminus``, ``range`` is required.

    Returns
    -------
    UMat
        1×1 uncertain matrix; ``.nominal`` is ``[[nominal]]``.

    Raises
    ------
    AtomError
        Bad name, empty range, non-positive percentage, nominal 0 with a percentage, ….
    UncertainTypeError
        Non-string name or non-real numbers.

    Notes
    -----
    The normalised δ ∈ [−1, 1] maps to [lo, hi] by the bilinear map of the module
    docstring, with δ = 0 at the nominal; a symmetric range is the affine map.

    Examples
    --------
    >>> from muarc.uncertain import ureal
    >>> k = ureal("k", 2.0, percentage=20)
    >>> k.atoms["k"].lo, k.atoms["k"].hi
    (1.6, 2.4)
    >>> m = ureal("m", 1.0, range=(0.5, 2.0))   # asymmetric: bilinear normalisation
    >>> [round(float(m.atoms["m"].from_normalized(d)), 12) for d in (-1.0, 0.0, 1.0)]
    [0.5, 1.0, 2.0]
    """
    name = _check_name(name)
    nom = _real_number(nominal, f"ureal {name!r}: nominal")
    given = [
        (k, v)
        for k, v in (("percentage", percentage), ("plusminus", plusminus), ("range", range))
        if v is not None
    ]
    if len(given) != 1:
        found = ", ".join(k for k, _ in given) or "none"
        raise AtomError(
            f"ureal {name!r}: give exactly one of percentage=, plusminus=, range=; found {found}"
        )
    key, val = given[0]
    where = f"ureal {name!r}: {key}"
    if key == "range":
        pair = _pair(val, where)
        if not isinstance(pair, tuple):
            raise AtomError(f"{where}: expected a pair (lo, hi), found {val!r}")
        lo, hi = pair
        if not lo < hi:
            raise AtomError(f"{where}: expected lo < hi (a non-empty range), found ({lo}, {hi})")
        if not lo < nom < hi:
            raise AtomError(f"{where}: the nominal {nom} must lie strictly inside ({lo}, {hi})")
    else:
        pair = _pair(val, where)
        if isinstance(pair, tuple):
            dl, du = pair
            if not (dl < 0 < du):
                raise AtomError(
                    f"{where}: an asymmetric pair must be (-low, +high) with low, high > 0, "
                    f"found ({dl}, {du})"
                )
        else:
            if not pair > 0:
                raise AtomError(f"{where}: expected a value > 0, found {pair}")
            dl, du = -pair, pair
        if key == "percentage":
            if nom == 0.0:
                raise AtomError(
                    f"ureal {name!r}: percentage of a nominal 0 is an empty range; "
                    "use plusminus= or range="
                )
            dl, du = abs(nom) * dl / 100.0, abs(nom) * du / 100.0
        lo, hi = nom + dl, nom + du
    return _as_umat(RealParameter(name, nom, float(lo), float(hi)))


def ucomplex(name: str, nominal: complex, *, radius: Any = None, percentage: Any = None):
    """Uncertain complex parameter ``nominal + radius·δ``, |δ| ≤ 1 (MATLAB ``ucomplex``).

    Parameters
    ----------
    name : str
    nominal : complex
    radius : float, optional
        Radius of the disc (> 0).
    percentage : float, optional
        Radius as a percentage of |nominal| (> 0, nominal ≠ 0).

    Returns
    -------
    UMat
        1×1 uncertain matrix.

    Examples
    --------
    >>> from muarc.uncertain import ucomplex
    >>> a = ucomplex("a", 1 + 1j, radius=0.5)
    >>> a.nominal
    array([[1.+1.j]])
    """
    name = _check_name(name)
    if isinstance(nominal, bool) or not isinstance(nominal, numbers.Number):
        raise UncertainTypeError(
            f"ucomplex {name!r}: nominal: expected a complex number, found {nominal!r}"
        )
    nom = complex(nominal)
    if not np.isfinite(nom):
        raise AtomError(f"ucomplex {name!r}: nominal: expected a finite number, found {nom}")
    if (radius is None) == (percentage is None):
        raise AtomError(f"ucomplex {name!r}: give exactly one of radius=, percentage=")
    if radius is not None:
        r = _real_number(radius, f"ucomplex {name!r}: radius")
    else:
        p = _real_number(percentage, f"ucomplex {name!r}: percentage")
        if nom == 0:
            raise AtomError(f"ucomplex {name!r}: percentage of a nominal 0; use radius=")
        r = abs(nom) * p / 100.0
    if not r > 0:
        raise AtomError(f"ucomplex {name!r}: expected a radius > 0, found {r}")
    return _as_umat(ComplexParameter(name, nom, r))


def ultidyn(name: str, shape: Any = (1, 1), *, bound: Any = 1.0):
    """Unmodelled LTI dynamics Δ(s) of size ny×nu with ‖Δ‖∞ ≤ bound (MATLAB ``ultidyn``).

    Parameters
    ----------
    name : str
    shape : (int, int) or int
        (ny, nu): outputs × inputs of Δ; an int n means (n, n).
    bound : float
        Peak-gain bound (> 0).

    Returns
    -------
    UMat
        ny×nu uncertain matrix; in an uncertain system it stands for a dynamic Δ(s).

    Examples
    --------
    >>> from muarc.uncertain import ultidyn
    >>> D = ultidyn("D", (2, 1), bound=0.5)
    >>> D.shape
    (2, 1)
    """
    name = _check_name(name)
    if isinstance(shape, numbers.Integral) and not isinstance(shape, bool):
        shape = (int(shape), int(shape))
    try:
        vals = list(shape)
    except TypeError:
        vals = []
    ok = len(vals) == 2 and all(
        isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in vals
    )
    dims = [int(v) for v in vals] if ok else []
    if not ok:
        raise AtomError(f"ultidyn {name!r}: shape: expected (ny, nu) integers, found {shape!r}")
    if min(dims) < 1:
        raise AtomError(f"ultidyn {name!r}: shape: expected sizes >= 1, found {tuple(dims)}")
    b = _real_number(bound, f"ultidyn {name!r}: bound")
    if not b > 0:
        raise AtomError(f"ultidyn {name!r}: bound: expected a value > 0, found {b}")
    return _as_umat(LTIDynamics(name, dims[0], dims[1], b))
