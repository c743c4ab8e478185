"""Small dense least-squares solvers of the modal and vector fits (private to ident).

Normal equations of a tall, thin Jacobian, column-scaled, and a box-bounded
Levenberg-Marquardt on them: the fits have few parameters and many lines.
"""

from __future__ import annotations

import numpy as np

from muarc.blas_threads import one_blas_thread
from muarc.ident.errors import FitError


def _gram(J: np.ndarray) -> np.ndarray:
    """``J^T J`` (of each matrix of a stack).  Call it under :func:`one_blas_thread`: a
    threaded GEMM on a tall, thin matrix stalls for tens of ms when the cores are shared,
    one BLAS thread takes microseconds."""
    return np.swapaxes(J, -1, -2) @ J


@one_blas_thread()
def _normal_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Least squares ``min |A c - b|`` by the column-scaled normal equations (see _gram).

    ``A`` may be a stack ``(k, rows, cols)`` of problems with the one ``b``: one ``c``
    per problem (zeros for a singular one).
    """
    sc = np.sqrt(np.einsum("...ki,...ki->...i", A, A))
    sc[sc == 0] = 1.0
    As = A / sc[..., None, :]
    G = _gram(As) + 1e-12 * np.eye(A.shape[-1])
    try:
        return np.linalg.solve(G, (np.swapaxes(As, -1, -2) @ b)[..., None])[..., 0] / sc
    except np.linalg.LinAlgError:
        if A.ndim == 3:
            return np.array([_normal_solve(a, b) for a in A])
        return np.zeros(A.shape[-1])


@one_blas_thread()
def _levenberg_marquardt(resid, jac, x0, lb, ub, label, max_iter=150):
    """Box-bounded Levenberg-Marquardt (Nocedal & Wright, *Numerical Optimization*, 2nd
    ed., section 10.3, Marquardt's diagonal scaling), steps projected onto the bounds.

    The step solves the small normal equations (parameters x parameters): LAPACK on
    the tall Jacobian is slow under BLAS thread oversubscription and the scaled
    problem needs no more accuracy.
    """
    x = np.asarray(x0, float)
    r = resid(x)
    cost = float(r @ r)
    if not np.isfinite(cost):
        raise FitError(f"the modal fit of '{label}' has a non-finite start (cost {cost!r})")
    lam = 1e-3
    for _ in range(max_iter):
        J = jac(x)
        A, g = _gram(J), J.T @ r
        d = np.maximum(np.diag(A), 1e-12 * max(float(np.max(np.diag(A))), 1e-300))
        improved = False
        for _ in range(12):
            try:
                dx = np.linalg.solve(A + lam * np.diag(d), -g)
            except np.linalg.LinAlgError:
                lam *= 10.0
                continue
            xn = np.clip(x + dx, lb, ub)
            rn = resid(xn)
            cn = float(rn @ rn)
            if np.isfinite(cn) and cn < cost:
                improved = True
                break
            lam *= 4.0
        if not improved:
            break
        rel = (cost - cn) / max(cost, 1e-300)
        x, r, cost = xn, rn, cn
        lam = max(lam / 3.0, 1e-12)
        if rel < 1e-8:
            break
    return x


def _memo_last(f):
    """``f`` of an array that remembers its last argument and value.

    The least-squares solvers ask for the Jacobian at the point whose residual they
    evaluated last; a Jacobian built on the model's value then reuses it.  The value
    is shared: callers must not modify it.
    """
    last: list = [None, None]

    def g(x: np.ndarray):
        if last[0] is None or not np.array_equal(x, last[0]):
            last[:] = [np.array(x, copy=True), f(x)]
        return last[1]

    return g
