"""Input checks and scaling for the LMI H-infinity kernel (:mod:`muarc.robust.hinf.lmi`).

numpy in, numpy out.  The scalings leave the H-infinity norm unchanged up to a
known factor (``gscale``) and the controller up to known input/output scalings
and a time scale (undone in :func:`muarc.robust.hinf.lmi.hinf_lmi_synthesis`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from muarc.errors import MuarcInputError

__all__ = ["Scaled", "check_plant", "null_basis", "recoordinate", "scale_plant"]


def _as_matrix(x, name):
    try:
        m = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise MuarcInputError(f"{name} must be a real 2-D array, got {type(x).__name__}") from exc
    if m.ndim != 2:
        raise MuarcInputError(f"{name} must be a 2-D array, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise MuarcInputError(f"{name} must be finite, found nan/inf")
    return m


def check_plant(a, b, c, d, nmeas, ncont):
    """Validated float ``(A, B, C, D)`` of an LMI H-inf problem (raises on bad input).

    Parameters
    ----------
    a, b, c, d : array_like
        State-space matrices of the plant (at least one state).
    nmeas, ncont : int
        Number of measurements (last outputs) and controls (last inputs), each
        at least 1 and less than the total.

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)`` as 2-D float arrays.

    Raises
    ------
    MuarcInputError
        Wrong shapes or partition.

    Examples
    --------
    >>> from muarc.robust.hinf.lmi_prep import check_plant
    >>> a, b, c, d = check_plant([[1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 1], [1, 0]], 1, 1)
    >>> a.shape, d.dtype
    ((1, 1), dtype('float64'))
    """
    a, b, c, d = (_as_matrix(x, nm) for x, nm in zip((a, b, c, d), "abcd", strict=True))
    n = a.shape[0]
    if a.shape != (n, n) or n == 0:
        raise MuarcInputError(f"a must be square with at least one state, got shape {a.shape}")
    if b.shape[0] != n or c.shape[1] != n:
        raise MuarcInputError(
            f"b must have {n} rows and c {n} columns, got b {b.shape}, c {c.shape}"
        )
    if d.shape != (c.shape[0], b.shape[1]):
        raise MuarcInputError(f"d must be {c.shape[0]}x{b.shape[1]}, got {d.shape}")
    for name, v, tot in (("nmeas", nmeas, c.shape[0]), ("ncont", ncont, b.shape[1])):
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise MuarcInputError(f"{name} must be an int, got {v!r}")
        if not 1 <= v < tot:
            raise MuarcInputError(f"{name} must satisfy 1 <= {name} < {tot}, got {v}")
    return a, b, c, d


def _balance(a, b, c):
    from slycot import tb01id

    _, ab, bb, cb, _ = tb01id(
        a.shape[0], b.shape[1], c.shape[0], 1e12, a.copy(), b.copy(), c.copy(), job="A"
    )
    return ab, bb, cb


def _lqg_balance(a, b1, b2, c1, c2):
    """LQG-balanced state coordinates (Jonckheere & Silverman 1983, IEEE TAC 28(10)).

    The filter and control Riccati solutions of ``(A, [B1 B2], [C1; C2])`` with unit
    weights are made equal and diagonal; the LMI variables R, S (inverses of the
    H-infinity Riccati solutions up to gamma) are then far better conditioned than
    in the plant's own coordinates.  Kept as is when a Riccati solve fails or the
    transformation is ill-conditioned.
    """
    b = np.hstack([b1, b2])
    c = np.vstack([c1, c2])
    try:
        pf = sla.solve_continuous_are(a.T, c.T, b @ b.T, np.eye(c.shape[0]))
        qc = sla.solve_continuous_are(a, b, c.T @ c, np.eye(b.shape[1]))
        lo = np.linalg.cholesky(0.5 * (pf + pf.T))
        w, u = np.linalg.eigh(lo.T @ qc @ lo)
    except (np.linalg.LinAlgError, ValueError):
        return a, b1, b2, c1, c2
    sig = np.sqrt(np.clip(w, 1e-16 * max(w.max(), 1e-300), None))
    t = lo @ u / np.sqrt(np.sqrt(sig))[None, :]
    if not np.all(np.isfinite(t)) or np.linalg.cond(t) > 1e10:
        return a, b1, b2, c1, c2
    ti = np.linalg.inv(t)
    return ti @ a @ t, ti @ b1, ti @ b2, c1 @ t, c2 @ t


def recoordinate(p: Scaled, r: np.ndarray) -> Scaled | None:
    """Plant in coordinates x = T x~ with T = U |L|^(1/4) (R = U L U'): eig(R~) ~ sqrt(eig R).

    Parameters
    ----------
    p : Scaled
        Scaled plant (:func:`scale_plant`).
    r : ndarray
        Symmetric positive definite matrix R (n x n).

    Returns
    -------
    Scaled or None
        The plant in the new coordinates, or None if the change is not worth it.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.lmi_prep import recoordinate, scale_plant
    >>> p = scale_plant(np.eye(1), np.ones((1, 3)), np.ones((3, 1)),
    ...                 np.array([[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]), 1, 1)
    >>> recoordinate(p, np.eye(1)) is None  # already well conditioned
    True
    """
    w, u = np.linalg.eigh(0.5 * (r + r.T))
    w = np.abs(w)
    if not w.min() > 0 or w.max() / w.min() < 1e4:
        return None
    t = u * np.sqrt(np.sqrt(w))[None, :]
    ti = (u / np.sqrt(np.sqrt(w))[None, :]).T
    return Scaled(
        ti @ p.a @ t,
        ti @ p.b1,
        ti @ p.b2,
        p.c1 @ t,
        p.c2 @ t,
        p.d11,
        p.d12,
        p.d21,
        p.w0,
        p.su,
        p.sy,
        p.gscale,
    )


def null_basis(m, n_rows):
    """Orthonormal basis (n_rows x k) of ker(m).

    Parameters
    ----------
    m : ndarray
        Matrix with ``n_rows`` columns.
    n_rows : int
        Dimension of the space (rows of the basis).

    Returns
    -------
    ndarray
        Orthonormal columns spanning ``ker(m)``.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.lmi_prep import null_basis
    >>> z = null_basis(np.array([[1.0, 1.0]]), 2)
    >>> z.shape, round(abs(float(z[0, 0])), 4)
    ((2, 1), 0.7071)
    """
    if m.size == 0:
        return np.eye(n_rows)
    return sla.null_space(m, rcond=1e-10 * max(1.0, np.linalg.norm(m, 2)))


@dataclass
class Scaled:
    a: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    d11: np.ndarray
    d12: np.ndarray
    d21: np.ndarray
    w0: float  # time scale, s = w0 s~
    su: np.ndarray  # u = su u~
    sy: np.ndarray  # y~ = sy y
    gscale: float  # gamma~ = gscale gamma


def scale_plant(a, b, c, d, nmeas, ncont) -> Scaled:
    """Balanced, time-scaled plant with unit-norm control and measurement channels.

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices of the plant.
    nmeas, ncont : int
        Number of measurements and controls.

    Returns
    -------
    Scaled
        Partitioned matrices with the scalings ``w0`` (rad/s), ``su``, ``sy``
        and ``gscale`` that map the result back.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.lmi_prep import scale_plant
    >>> p = scale_plant(np.array([[-4.0]]), np.ones((1, 3)), np.ones((3, 1)),
    ...                 np.array([[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]), 1, 1)
    >>> p.w0, p.b1.shape, p.b2.shape
    (4.0, (1, 2), (1, 1))
    """
    nw, nz = b.shape[1] - ncont, c.shape[0] - nmeas
    a, b, c = _balance(a, b, c)
    # time scale: geometric mean of the extreme nonzero |eigenvalues| of A
    lam = np.abs(np.linalg.eigvals(a))
    lam = lam[lam > 1e-12 * max(1.0, float(np.linalg.norm(a, 1)))]
    w0 = float(np.sqrt(lam.max() * lam.min())) if lam.size else 1.0
    a, b = a / w0, b / w0
    b1, b2, c1, c2 = b[:, :nw], b[:, nw:], c[:nz], c[nz:]
    d11, d12, d21 = d[:nz, :nw], d[:nz, nw:], d[nz:, :nw]
    cu = np.linalg.norm(np.vstack([b2, d12]), axis=0)
    su = np.diag(1.0 / np.where(cu > 0, cu, 1.0))
    ry = np.linalg.norm(np.hstack([c2, d21]), axis=1)
    sy = np.diag(1.0 / np.where(ry > 0, ry, 1.0))
    b2, d12 = b2 @ su, d12 @ su
    c2, d21 = sy @ c2, sy @ d21
    a, b1, b2, c1, c2 = _lqg_balance(a, b1, b2, c1, c2)
    # scalar scalings of w and z (the norm scales by alpha*beta)
    nb = np.linalg.norm(np.vstack([b1, d21]), 2)
    nc = np.linalg.norm(np.hstack([c1, d12]), 2)
    alpha = 1.0 / nb if nb > 0 else 1.0
    beta = 1.0 / nc if nc > 0 else 1.0
    b1, d21, d11 = b1 * alpha, d21 * alpha, d11 * alpha * beta
    c1, d12 = c1 * beta, d12 * beta
    return Scaled(a, b1, b2, c1, c2, d11, d12, d21, w0, su, sy, alpha * beta)
