"""Frequency response of a series of tunable SISO blocks and its derivatives in ``theta``.

A block of :mod:`muarc.robust.tuning.structures` realises ``r(s) = c (sI - a)^-1 b + d``
with matrices analytic in its parameters' unbounded coordinates ``theta``.  With
``X = (sI - a)^-1 b`` and ``Y = c (sI - a)^-1`` the derivative is exact:

    dr = dc X + Y da X + Y db + dd,

the matrix derivatives ``da ... dd`` taken by the complex step of
:meth:`~muarc.robust.tuning.structures.Tunable.jacobian` (Squire & Trapp 1998: exact to
rounding).  A series ``K = prod_j r_j`` has ``dK = (prod_{i != j} r_i) dr_j``.  Blocks of at
most two states are inverted in closed form on all points at once: the cost is a few
array operations per block, whatever the number of points.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from muarc.robust.tuning.structures import _CSTEP, Block

__all__ = ["block_response", "series_response"]


def _xy(a: np.ndarray, b: np.ndarray, c: np.ndarray, s: np.ndarray):
    """Columns of ``X = (sI - a)^-1 b`` and ``Y = c (sI - a)^-1`` on the points ``s``.

    Closed forms up to two states (elementwise on 1-D arrays: numpy's stacked matmul of
    complex by real is a slow generic loop), a batched inverse above.
    """
    k = a.shape[0]
    b, c = b[:, 0], c[0]
    if k == 1:
        e = 1.0 / (s - a[0, 0])
        return [b[0] * e], [c[0] * e]
    if k == 2:
        p, q = s - a[0, 0], s - a[1, 1]
        e = 1.0 / (p * q - a[0, 1] * a[1, 0])
        x = [(q * b[0] + a[0, 1] * b[1]) * e, (a[1, 0] * b[0] + p * b[1]) * e]
        y = [(c[0] * q + c[1] * a[1, 0]) * e, (c[0] * a[0, 1] + c[1] * p) * e]
        return x, y
    m = np.linalg.inv(s[:, None, None] * np.eye(k) - a)
    return list((m * b).sum(axis=2).T), list((c[:, None] * m).sum(axis=1).T)


def _values(block: Block, theta) -> list:
    return [p.value(t) for p, t in zip(block.params, theta, strict=True)]


def block_response(block: Block, theta, s, grad: bool = True):
    """``r(s)`` of one block at its unbounded parameters ``theta``, and ``dr / dtheta``.

    Parameters
    ----------
    block : Block
        A tunable block (or a series / parallel composition of blocks).
    theta : array_like
        Its parameters' unbounded coordinates (:meth:`Param.value` maps them).
    s : array_like of complex
        Points of the Laplace variable.
    grad : bool
        Also return the derivative.

    Returns
    -------
    r : numpy.ndarray of complex, shape (N,)
    dr : numpy.ndarray of complex, shape (len(theta), N), or None without ``grad``

    Examples
    --------
    >>> from muarc.robust.tuning.structures import LowPass1
    >>> blk = LowPass1(10.0)
    >>> r, dr = block_response(blk, [np.log(10.0)], np.array([10j]))
    >>> # d/dtheta with wc = e^theta: wc s / (s + wc)^2
    >>> complex(np.round(r[0], 12)), complex(np.round(dr[0, 0], 12))
    ((0.5-0.5j), (0.5+0j))
    """
    s = np.asarray(s, complex).ravel()
    theta = np.asarray(theta, float)
    a, b, c, d = (np.asarray(m, float) for m in block.realize(_values(block, theta)))
    k = a.shape[0]
    x, y = _xy(a, b, c, s) if k else ([], [])
    r = np.full(s.shape, d[0, 0], complex)
    for j in range(k):
        r += c[0, j] * x[j]
    if not grad:
        return r, None
    dr = np.empty((theta.size, s.size), complex)
    for q in range(theta.size):
        t = theta.astype(complex)
        t[q] += 1j * _CSTEP
        da, db, dc, dd = (np.imag(m) / _CSTEP for m in block.realize(_values(block, t)))
        dr[q] = dd[0, 0]
        for j in np.flatnonzero(dc[0]):
            dr[q] += dc[0, j] * x[j]
        for i in np.flatnonzero(db[:, 0]):
            dr[q] += db[i, 0] * y[i]
        for i, j in zip(*np.nonzero(da), strict=True):
            dr[q] += da[i, j] * (y[i] * x[j])
    return r, dr


def series_response(blocks: Sequence[Block], theta, s, grad: bool = True):
    """``K(s) = prod_j r_j(s)`` of blocks in series and ``dK / dtheta`` (``theta`` concatenated).

    Returns
    -------
    K : numpy.ndarray of complex, shape (N,)
    dK : numpy.ndarray of complex, shape (len(theta), N), or None without ``grad``

    Examples
    --------
    >>> from muarc.robust.tuning.structures import Gain, LowPass1
    >>> K, dK = series_response([Gain(2.0), LowPass1(10.0)], [2.0, np.log(10.0)], [10j])
    >>> complex(np.round(K[0], 12)), complex(np.round(dK[0, 0], 12))  # dK/dk = K / k
    ((1-1j), (0.5-0.5j))
    """
    s = np.asarray(s, complex).ravel()
    theta = np.asarray(theta, float)
    parts, i = [], 0
    for blk in blocks:
        n = len(blk.params)
        parts.append(block_response(blk, theta[i : i + n], s, grad))
        i += n
    rs = [r for r, _ in parts]
    K = np.prod(rs, axis=0) if rs else np.ones(s.shape, complex)
    if not grad:
        return K, None
    dK = np.empty((theta.size, s.size), complex)
    i = 0
    for j, (_, dr) in enumerate(parts):
        others = np.prod(rs[:j] + rs[j + 1 :], axis=0) if len(rs) > 1 else 1.0
        dK[i : i + dr.shape[0]] = dr * others
        i += dr.shape[0]
    return K, dK
