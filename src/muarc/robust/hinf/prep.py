"""Preparation kernels for H-infinity synthesis (numpy in, numpy out).

- state balancing (SLICOT TB01ID, fallback ``scipy.linalg.matrix_balance``),
- regularisation of imaginary-axis poles (shift to ``Re = -eps``),
- PBH tests for the standing assumptions (stabilisability, detectability,
  imaginary-axis zeros of P12 / P21; Zhou-Doyle-Glover 1996, sec. 17.1).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from muarc.robust.errors import RobustInputError

__all__ = ["balance_states", "jw_axis_mask", "jw_rank_drop", "pbh_rank_drop", "shift_jw_poles"]


def balance_states(a, b, c):
    """Diagonal state scaling ``(D^-1 A D, D^-1 B, C D)`` balancing ``[A B; C 0]``.

    Parameters
    ----------
    a, b, c : ndarray
        State-space matrices.

    Returns
    -------
    a, b, c : ndarray
        The balanced matrices (same transfer function).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.prep import balance_states
    >>> a, b, c = balance_states(np.array([[-1.0, 1e4], [0.0, -2.0]]), np.ones((2, 1)),
    ...                          np.ones((1, 2)))
    >>> a.tolist(), b.ravel().tolist(), c.ravel().tolist()
    ([[-1.0, 10.0], [0.0, -2.0]], [0.01, 10.0], [100.0, 0.1])
    """
    if a.shape[0] == 0:
        return a, b, c
    try:
        from slycot import tb01id

        _, ab, bb, cb, _ = tb01id(
            a.shape[0], b.shape[1], c.shape[0], 1e12, a.copy(), b.copy(), c.copy(), job="A"
        )
        return ab, bb, cb
    except ImportError:  # pragma: no cover - slycot is a dependency
        _, (sc, _) = sla.matrix_balance(a, permute=False, separate=True)
        return a * (1 / sc)[:, None] * sc[None, :], b / sc[:, None], c * sc[None, :]


def jw_axis_mask(a: np.ndarray, ev: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``a`` and a mask of those on the imaginary axis to rounding accuracy.

    ``lam`` counts as an imaginary-axis eigenvalue when
    ``|Re lam| <= 10 eps ||A||_F kappa(lam) + 1e-8 |lam|``, with
    ``kappa = 1 / |w^H v|`` its condition number (unit left / right
    eigenvectors): the first term is the first-order rounding error of a
    computed eigenvalue (Wilkinson), so a Jordan pair at 0 (a double
    integrator, computed as +-1e-8 ||A||) is caught, while a simple unstable
    pole at +1e-3 next to a pole at -1e6 (error ~1e-10) is not; the second
    term takes modes damped below 1e-8 as undamped.

    Parameters
    ----------
    a : ndarray
        Square matrix.
    ev : ndarray, optional
        Its eigenvalues, if already known.

    Returns
    -------
    ev : ndarray
        Eigenvalues of ``a``.
    mask : ndarray of bool
        True where the eigenvalue is on the imaginary axis.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.prep import jw_axis_mask
    >>> ev, on = jw_axis_mask(np.diag([-1.0, 0.0]))
    >>> ev.real.tolist(), on.tolist()
    ([-1.0, 0.0], [False, True])
    """
    if ev is None:
        ev, wl, vr = sla.eig(a, left=True, right=True)
    else:
        _, wl, vr = sla.eig(a, left=True, right=True)
    wl = wl / np.linalg.norm(wl, axis=0, keepdims=True)
    vr = vr / np.linalg.norm(vr, axis=0, keepdims=True)
    kappa = 1.0 / np.maximum(np.abs(np.sum(wl.conj() * vr, axis=0)), 1e-300)
    err = 10.0 * np.finfo(float).eps * np.linalg.norm(a) * kappa
    return ev, np.abs(ev.real) <= err + 1e-8 * np.abs(ev)


def shift_jw_poles(a, shift):
    """Move imaginary-axis eigenvalues of ``a`` to Re = -eps (A - eps Z1 Z1').

    The eigenvalues selected are those of :func:`jw_axis_mask`; ``Z1`` is an
    orthonormal basis of their invariant subspace (ordered real Schur form).
    Default ``eps`` (``shift=None``): 1e-3 x the smallest nonzero |eigenvalue|.

    Parameters
    ----------
    a : ndarray
        Square matrix.
    shift : float or None
        ``eps``; None picks a default from the size of ``a``.

    Returns
    -------
    a_shifted : ndarray
    eps : float
        The shift used.
    moved : tuple of complex
        The eigenvalues that were on the axis.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.prep import shift_jw_poles
    >>> a_s, eps, moved = shift_jw_poles(np.array([[0.0, 1.0], [-1.0, 0.0]]), None)
    >>> np.linalg.eigvals(a_s).real.round(6).tolist(), eps, moved
    ([-0.001, -0.001], 0.001, (1j, -1j))
    """
    n = a.shape[0]
    if shift is not None:
        eps = float(shift)
        if not np.isfinite(eps) or eps < 0:
            raise RobustInputError(f"shift must be None or a finite float >= 0, got {shift!r}")
    if n == 0 or (shift is not None and eps == 0.0):
        return a, 0.0, ()  # nothing to move, or asked not to move anything
    ev, on = jw_axis_mask(a)
    if not on.any():
        return a, 0.0, ()
    anorm = max(np.linalg.norm(a, 1), 1e-300)
    if shift is None:
        nz = np.abs(ev[~on])
        nz = nz[nz > 1e-8 * anorm]
        base = float(nz.min()) if nz.size else max(float(np.abs(ev).max()), 1.0)
        eps = 1e-3 * base
    flagged = ev[on]

    def sel(re, im):
        lam = complex(re, im)
        return bool(on[int(np.argmin(np.abs(ev - lam)))])

    _, z, sdim = sla.schur(a, output="real", sort=sel)
    z1 = z[:, :sdim]
    return a - eps * (z1 @ z1.T), eps, tuple(complex(x) for x in flagged)


def pbh_rank_drop(a, m, side):
    """First closed-right-half-plane eigenvalue of ``a`` that ``m`` does not reach / see.

    PBH test: ``[a - lam I, m]`` (``side='right'``, controllability) or
    ``[a - lam I; m]`` (``side='left'``, observability) loses rank.  A mode is
    flagged only when both (i) the smallest singular value of that matrix is
    below ``1e-9 ||[a, m]||`` and (ii) the unit left (right) eigenvector ``w``
    has ``||w^H m|| <= 1e-10 ||m||`` (``||m v||``): with a fast pole or zero in
    the plant (a D-scale zero at 1e5 rad/s) ``||a||`` is so large that (i) alone
    flags a well-controllable integrator, and (ii) alone is unreliable for
    nearly defective eigenvalues.  Modes with ``Re lam < -(1e-8 |lam| + 1e-12
    ||a||)`` are stable and skipped (relative to the mode: a slow stable pole
    of a stiff plant is not mistaken for an unstable one).  Returns None if
    every such mode passes.

    Parameters
    ----------
    a : ndarray
        Square matrix.
    m : ndarray
        Input matrix (side ``"right"``: stabilisability) or output matrix
        (side ``"left"``: detectability).
    side : str
        ``"left"`` or ``"right"``.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.prep import pbh_rank_drop
    >>> complex(pbh_rank_drop(np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), "right"))
    (1+0j)
    """
    n = a.shape[0]
    if n == 0:
        return None
    anorm = np.linalg.norm(a, 1) + (np.linalg.norm(m, 1) if m.size else 0.0) + 1e-300
    mnorm = np.linalg.norm(m, 2) if m.size else 0.0
    ev, wl, vr = sla.eig(a, left=True, right=True)
    for k, lam in enumerate(ev):
        if lam.real < -(1e-8 * abs(lam) + 1e-12 * anorm):
            continue
        if mnorm == 0.0:
            return lam
        blk = (
            np.hstack([a - lam * np.eye(n), m])
            if side == "right"
            else np.vstack([a - lam * np.eye(n), m])
        )
        s = np.linalg.svd(blk, compute_uv=False)
        if s[-1] > 1e-9 * anorm:
            continue
        if side == "right":
            w = wl[:, k] / np.linalg.norm(wl[:, k])
            res = np.linalg.norm(w.conj() @ m)
        else:
            v = vr[:, k] / np.linalg.norm(vr[:, k])
            res = np.linalg.norm(m @ v)
        if res <= 1e-10 * mnorm:
            return lam
    return None


def jw_rank_drop(a, m, side):
    """Imaginary-axis eigenvalue of a where the PBH matrix with m loses rank.

    Eigenvalues count as imaginary-axis ones when ``|Re| <= 1e-7 |lam| + 1e-12 ||a||``
    (relative: slow but genuinely stable poles, e.g. 0.2 rad/s D-scale poles
    next to 1e5 rad/s weights, are not flagged).  A rank drop needs both the
    smallest singular value of the PBH matrix below ``1e-8 ||[a; m]||`` and the
    eigenvector test ``||m v|| <= 1e-6 ||m||`` (``||v|| = 1``): with fast
    D-scale zeros (~1e6 rad/s) ``||a||`` is so large that the singular-value test
    alone flags a weakly but genuinely observable integrator.

    Parameters
    ----------
    a : ndarray
        Square matrix (n x n).
    m : ndarray
        Output matrix (side "left": ``[A - lam I; m]``) or input matrix
        (side "right": ``[A - lam I, m]``).
    side : str
        ``"left"`` or ``"right"``.

    Returns
    -------
    complex or None
        The first such eigenvalue, None if there is none.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.prep import jw_rank_drop
    >>> a = np.array([[0.0, 1.0], [-1.0, 0.0]])  # poles +-1j
    >>> jw_rank_drop(a, np.array([[1.0, 0.0]]), "left") is None  # observable
    True
    >>> jw_rank_drop(a, np.zeros((1, 2)), "left")
    1j
    """
    n = a.shape[0]
    if n == 0:
        return None
    an = np.linalg.norm(a, 1) + 1e-300
    mn = np.linalg.norm(m, 1) if m.size else 0.0
    for lam in np.linalg.eigvals(a):
        if abs(lam.real) > 1e-7 * abs(lam) + 1e-12 * an:
            continue
        lam_j = 1j * lam.imag
        if m.size == 0 or mn == 0.0:
            return lam_j
        blk = (
            np.hstack([a - lam_j * np.eye(n), m])
            if side == "right"
            else np.vstack([a - lam_j * np.eye(n), m])
        )
        s, vh = np.linalg.svd(blk)[1:]
        if s[-1] > 1e-8 * (an + mn):
            continue
        if side == "right":  # left null vector w of [a - lam I, m]
            u = np.linalg.svd(blk)[0]
            w = u[:, -1]
            res = np.linalg.norm(w.conj() @ m)
        else:  # right null vector v of [a - lam I; m]
            v = vh[-1].conj()
            res = np.linalg.norm(m @ v)
        if res <= 1e-6 * np.linalg.norm(m, 2):
            return lam_j
    return None
