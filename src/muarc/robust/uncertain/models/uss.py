"""Uncertain state-space systems (MATLAB ``uss``) and their interconnection.

``uss(A, B, C, D)`` pulls every uncertain entry out into one Δ: the
matrix [[A, B], [C, D]] is an uncertain matrix F_u(N, Δ); with the states
closed by 1/s this is the realisation of :mod:`muarc.robust.uncertain.models.lft`.
Systems compose like python-control systems: ``*`` is the series connection
(``G * H`` means H first), ``+`` parallel, :func:`feedback` negative feedback by
default, and they mix with ``control.StateSpace``/``TransferFunction``,
numbers, arrays and uncertain matrices on either side.

The class and the connections live in :mod:`muarc.robust.uncertain.models.system` (below the
uncertain matrices, which build systems when mixed with one); this module, above
both, holds the constructor and re-exports them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.lft import Realization
from muarc.robust.uncertain.models.system import USS, feedback
from muarc.robust.uncertain.models.umat import UMat, assemble, umat

__all__ = ["USS", "feedback", "uss"]


def _matrix_part(x: Any, what: str) -> UMat:
    try:
        return umat(x)
    except UncertainTypeError as exc:
        raise UncertainTypeError(f"uss: {what}: {exc}") from None


def uss(
    A: Any,
    B: Any = None,
    C: Any = None,
    D: Any = None,
    *,
    inputs: Any = None,
    outputs: Any = None,
) -> USS:
    """Uncertain state-space system ẋ = A x + B u, y = C x + D u.

    Parameters
    ----------
    A, B, C, D : nested lists, numpy arrays (numeric or object) or uncertain matrices
        Entries may be numbers or uncertain expressions.  ``D`` defaults to zeros.
        With only ``A`` given: a ``control.StateSpace``/``TransferFunction``, an
        uncertain matrix (a static gain), a number or an array is converted.
    inputs, outputs : list of str or str, optional
        Signal names (for :func:`muarc.uncertain.interconnect`).

    Returns
    -------
    USS

    Raises
    ------
    UncertainDimensionError
        A not square, or B/C/D sizes inconsistent with A.
    UncertainTypeError
        Entries that are neither numbers nor uncertain expressions.

    Examples
    --------
    >>> from muarc.uncertain import ureal, uss
    >>> k = ureal("k", 4.0, percentage=25)
    >>> c = ureal("c", 0.4, percentage=50)
    >>> G = uss([[0, 1], [-k, -c]], [[0], [1]], [[1, 0]], [[0]])
    >>> G.nstates, G.repetitions
    (2, {'c': 1, 'k': 1})
    >>> [round(float(abs(p)), 6) for p in G.nominal.poles()]
    [2.0, 2.0]
    """
    if B is None and C is None and D is None:
        o = USS._coerce(A)
        if o is None:
            raise UncertainTypeError(
                f"uss: expected (A, B, C, D) or a system/matrix, found {type(A).__name__}"
            )
        return o.with_labels(inputs, outputs) if (inputs or outputs) else o
    if B is None or C is None:
        raise UncertainTypeError("uss: give A, B and C (and optionally D)")
    Au, Bu, Cu = _matrix_part(A, "A"), _matrix_part(B, "B"), _matrix_part(C, "C")
    n = Au.shape[0]
    if Au.shape != (n, n):
        raise UncertainDimensionError(f"uss: A must be square, found {Au.shape}")
    if Bu.shape[0] != n:
        raise UncertainDimensionError(f"uss: B must have {n} rows (as A), found {Bu.shape[0]}")
    if Cu.shape[1] != n:
        raise UncertainDimensionError(f"uss: C must have {n} columns (as A), found {Cu.shape[1]}")
    m, p = Bu.shape[1], Cu.shape[0]
    Du = UMat.constant(np.zeros((p, m))) if D is None else _matrix_part(D, "D")
    if Du.shape != (p, m):
        raise UncertainDimensionError(
            f"uss: D must be {p}x{m} (C rows x B columns), found {Du.shape}"
        )
    big = assemble([[Au, Bu], [Cu, Du]])
    r = big._r  # static: rows [z; x'; y], cols [w; x; u]
    nw, nz = r.nw, r.nz
    d = r.d
    xr = slice(nz, nz + n)
    xc = slice(nw, nw + n)
    keep_r = np.r_[np.arange(nz), np.arange(nz + n, d.shape[0])]
    keep_c = np.r_[np.arange(nw), np.arange(nw + n, d.shape[1])]
    dyn = Realization(
        d[xr, xc], d[xr][:, keep_c], d[keep_r][:, xc], d[np.ix_(keep_r, keep_c)], nw, nz
    )
    return USS(dyn, big._blocks, inputs=inputs, outputs=outputs)
