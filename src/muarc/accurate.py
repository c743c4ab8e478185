"""Twice-precise dot products (error-free transformations), for residuals that cancel.

A residual such as ``(M - lam N) v`` or ``C (jwI - A)^-1 B`` of an ill-conditioned
realisation loses ``cond * eps`` to rounding when it is summed in working precision;
summed with the error-free product and sum of Ogita, Rump & Oishi, "Accurate sum and
dot product", SIAM J. Sci. Comput. 26(6), 2005 (algorithm Dot2), it is as accurate
as if computed in twice the working precision and then rounded.
"""

from __future__ import annotations

import numpy as np

__all__ = ["dot2", "two_prod"]


def two_prod(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``a b = p + e`` exactly, elementwise (Dekker's splitting; no fused multiply-add).

    Examples
    --------
    >>> import numpy as np
    >>> p, e = two_prod(np.array([1.0 + 2.0**-30]), np.array([1.0 + 2.0**-30]))
    >>> bool(e[0] == 2.0**-60)
    True
    """
    p = a * b
    sa, sb = a * 134217729.0, b * 134217729.0  # 2^27 + 1
    ah, bh = sa - (sa - a), sb - (sb - b)
    al, bl = a - ah, b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def dot2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row sums of ``a * b`` as if in twice the working precision, then rounded (Dot2).

    Parameters
    ----------
    a, b : ndarray, shape (rows, n)
        Real factors; the sum runs along the second axis.

    Returns
    -------
    ndarray, shape (rows,)

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[1e16, 1.0, -1e16]])
    >>> float(dot2(a, np.ones((1, 3)))[0]), float((a @ np.ones(3))[0])
    (1.0, 0.0)
    """
    # the products of every column at once (elementwise, so the same numbers); the sum runs
    # column by column as Dot2's error-free additions must
    prod, err = two_prod(a, b)
    p, s = prod[:, 0], err[:, 0]
    for j in range(1, a.shape[1]):
        h = prod[:, j]
        x = p + h
        z = x - p
        s = s + (((p - (x - z)) + (h - z)) + err[:, j])
        p = x
    return p + s
