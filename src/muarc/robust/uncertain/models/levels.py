"""Uncertainty level: the same model with every normalised uncertainty scaled (MATLAB ``ULevel``).

Every atom of an uncertain object is normalised to the unit ball (see
:mod:`muarc.robust.uncertain.models.atoms`), so "level α" means |δ_i| ≤ α and ‖Δ_j‖∞ ≤ α
in those normalised units.  :func:`at_level` returns the model whose atoms
*state* those larger (or smaller) ranges, so that its own unit ball is the
α-ball of the original: every analysis (robstab, wcgain, usample) of the
returned object is the analysis of the original at uncertainty level α.

The realisation keeps the original normalisation and the Δ-fed inputs w are
scaled by α (w = Δ z = α Δ̃ z with Δ̃ in the unit ball), and the atoms are
replaced by atoms of the same name whose own normalisation is δ ↦ p(αδ):

- ``ureal``: the bilinear map p(δ) = p₀ + g δ/(1 + c δ) of the atom is fixed by
  its three points (−1, lo), (0, p₀), (1, hi); p(αδ) is again such a map, through
  (−1, p(−α)), (0, p₀), (1, p(α)), so the scaled atom is the ``ureal`` with range
  [p(−α), p(α)].  An asymmetric range (c ≠ 0) has a pole at δ = −1/c: levels
  α ≥ 1/|c| have no finite range and are refused.
- ``ucomplex``: radius α·r.
- ``ultidyn``: bound α·b.

Values given to ``usubs`` of the returned object are in atom units as usual
(the scaled atoms map them back to the original parameter).
"""

from __future__ import annotations

import numbers
from dataclasses import replace
from typing import Any

import numpy as np

from muarc.robust.uncertain.errors import AtomError, UncertainTypeError
from muarc.robust.uncertain.models.atoms import ComplexParameter, LTIDynamics, RealParameter
from muarc.robust.uncertain.models.lft import Realization
from muarc.robust.uncertain.models.umat import UMat
from muarc.robust.uncertain.models.uncertain_base import DeltaBlock
from muarc.robust.uncertain.models.uss import USS

__all__ = ["at_level", "check_level", "scale_atom"]


def scale_atom(atom: Any, level: float) -> Any:
    """The atom whose normalised unit ball is the ``level``-ball of ``atom``.

    Parameters
    ----------
    atom : RealParameter, ComplexParameter or LTIDynamics
        One entry of ``obj.atoms``.
    level : float
        Uncertainty level α > 0 (normalised units).

    Returns
    -------
    The same kind of atom, same name, with range [p(−α), p(α)] (real), radius α·r
    (complex) or bound α·b (LTI dynamics).

    Raises
    ------
    AtomError
        An asymmetric real range whose normalisation has no finite value at ±α.

    Examples
    --------
    >>> from muarc.uncertain import ureal
    >>> from muarc.robust.uncertain.models.levels import scale_atom
    >>> k = ureal("k", 2.0, plusminus=0.5).atoms["k"]
    >>> a = scale_atom(k, 2.0)
    >>> a.lo, a.nominal, a.hi
    (1.0, 2.0, 3.0)
    """
    if isinstance(atom, RealParameter):
        c = atom.c
        if level * abs(c) >= 1.0:
            raise AtomError(
                f"level: the asymmetric range [{atom.lo:g}, {atom.hi:g}] of {atom.name!r} "
                f"(nominal {atom.nominal:g}) is unbounded at level {level:g}; expected a level "
                f"below 1/|c| = {1.0 / abs(c):g}"
            )
        lo = float(atom.from_normalized(-level))
        hi = float(atom.from_normalized(level))
        return replace(atom, lo=lo, hi=hi)
    if isinstance(atom, ComplexParameter):
        return replace(atom, radius=level * atom.radius)
    if isinstance(atom, LTIDynamics):
        return replace(atom, bound=level * atom.bound)
    raise UncertainTypeError(
        f"atom: expected a RealParameter, ComplexParameter or LTIDynamics, "
        f"found {type(atom).__name__}"
    )


def check_level(level: Any, expected: str = "a finite number > 0") -> float:
    """``level`` as a float, checked to be a finite real number > 0.

    Examples
    --------
    >>> from muarc.robust.uncertain.models.levels import check_level
    >>> check_level(2)
    2.0
    """
    if isinstance(level, bool) or not isinstance(level, numbers.Real):
        raise UncertainTypeError(f"level: expected a real number, found {level!r:.200}")
    lv = float(level)
    if not (np.isfinite(lv) and lv > 0.0):
        raise AtomError(f"level: expected {expected}, found {lv}")
    return lv


def at_level(sys: Any, level: float) -> UMat | USS:
    """The uncertain object whose stated ranges are its normalised ranges scaled by ``level``.

    Parameters
    ----------
    sys : UMat or USS
    level : float
        Uncertainty level α > 0 in normalised units: 1 is ``sys`` itself, 2 twice
        the stated (normalised) ranges (MATLAB's ``ULevel`` option).

    Returns
    -------
    UMat or USS (the type of ``sys``), with the same atom names and signal labels.

    Raises
    ------
    UncertainTypeError
        ``sys`` is not an uncertain object, or ``level`` is not a real number.
    AtomError
        ``level`` ≤ 0, or an asymmetric ``ureal`` range is unbounded at that level.

    Examples
    --------
    >>> from muarc.uncertain import robstab, ureal, uss
    >>> from muarc.robust.uncertain.models.levels import at_level
    >>> c = ureal("c", 0.3, plusminus=0.2)
    >>> G = uss([[0, 1], [-4, -c]], [[0], [1]], [[1, 0]], [[0]])
    >>> G2 = at_level(G, 2.0)
    >>> round(G2.atoms["c"].lo, 12), round(G2.atoms["c"].hi, 12)
    (-0.1, 0.7)
    >>> round(robstab(G2).lower, 3)        # robstab(G) is 1.5: half of it
    0.75
    """
    if not isinstance(sys, UMat | USS):
        raise UncertainTypeError(
            f"sys: expected an uncertain matrix or system (UMat/USS), found {type(sys).__name__}"
        )
    lv = check_level(level)
    r = sys.realization
    b = np.array(r.b, dtype=np.result_type(r.b, float))
    d = np.array(r.d, dtype=np.result_type(r.d, float))
    b[:, : r.nw] *= lv
    d[:, : r.nw] *= lv
    scaled = Realization(r.a, b, r.c, d, r.nw, r.nz)
    blocks = tuple(DeltaBlock(scale_atom(blk.atom, lv), blk.rows, blk.cols) for blk in sys.blocks)
    if isinstance(sys, UMat):
        return UMat(scaled, blocks, reduce=False)
    return USS(scaled, blocks, inputs=sys.input_labels, outputs=sys.output_labels, reduce=False)
