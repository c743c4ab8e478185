"""``mussv``'s upper bound on a frequency stack, robust to its numerical failures.

The D,G engine (:mod:`muarc.robust.mu.dg`) is below ``mussv``; this wrapper is above
it, for the sweeps (:mod:`muarc.robust.mu.sweep`) and the worst-case gain, which need a
bound at every frequency even where the scaling search breaks down.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.mussv import mussv

__all__ = ["UpperBound", "safe_upper"]


@dataclass(frozen=True)
class UpperBound:
    """Stacked μ upper bound with its scalings (G None for complex structures)."""

    upper: np.ndarray  # (nw,)
    D_left: np.ndarray  # (nw, n, n)
    D_right: np.ndarray  # (nw, m, m)
    G: np.ndarray | None


def safe_upper(M: np.ndarray, bs: BlockStructure) -> UpperBound:
    """``mussv(M, bs, lower=False)`` on a stack, robust to its numerical failures.

    ``mussv`` can fail (seen: "SVD did not converge" in the complex D-scale search
    when μ = 0 drives D to overflow, e.g. M(j∞) = 0).  The stack is then solved
    one frequency at a time, and a frequency that still fails gets the plain
    bound μ ≤ σ̄(M) with D = I, G = 0.  Non-finite results are replaced likewise.

    Parameters
    ----------
    M : ndarray
        Stack (nw, n, m).
    bs : BlockStructure

    Returns
    -------
    UpperBound

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.safe import safe_upper
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> safe_upper(M, BlockStructure.from_matlab([[-1, 0], [1, 1]])).upper.round(4).tolist()
    [2.0]
    """
    M = np.asarray(M, dtype=complex)
    nw, n, m = M.shape
    try:
        with np.errstate(all="ignore"):
            r = mussv(M, bs, lower=False)
        up = np.atleast_1d(np.asarray(r.upper, float))
        G = None if r.G is None else np.asarray(r.G)
        out = UpperBound(up, np.asarray(r.D_left), np.asarray(r.D_right), G)
        bad = (
            ~np.isfinite(up)
            | ~np.all(np.isfinite(out.D_left), axis=(1, 2))
            | ~np.all(np.isfinite(out.D_right), axis=(1, 2))
        )
        if not bad.any():
            return out
        idx = np.flatnonzero(bad)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        if nw > 1:
            parts = [safe_upper(M[k : k + 1], bs) for k in range(nw)]
            Gs = None if any(p.G is None for p in parts) else np.concatenate([p.G for p in parts])
            return UpperBound(
                np.concatenate([p.upper for p in parts]),
                np.concatenate([p.D_left for p in parts]),
                np.concatenate([p.D_right for p in parts]),
                Gs,
            )
        out = UpperBound(
            np.zeros(1),
            np.eye(n)[None].astype(complex),
            np.eye(m)[None].astype(complex),
            None if not bs.has_real else np.zeros((1, *bs.delta_shape), complex),
        )
        idx = np.array([0])
    up, Dl, Dr = out.upper.copy(), out.D_left.copy(), out.D_right.copy()
    G = None if out.G is None else out.G.copy()
    for k in idx:  # μ ≤ σ̄(M) with D = I, G = 0
        up[k] = float(np.linalg.norm(np.nan_to_num(M[k]), 2))
        Dl[k], Dr[k] = np.eye(n), np.eye(m)
        if G is not None:
            G[k] = 0.0
    return UpperBound(up, Dl, Dr, G)
