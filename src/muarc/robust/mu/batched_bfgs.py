"""Batched BFGS with Armijo backtracking: many small independent problems at once.

Used by the μ upper bounds, where each frequency is one problem in a few
scaling variables.  The objective callback works on a subset of problems so
that converged ones drop out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["BfgsState", "batched_bfgs"]

#: f(idx, theta, need_grad) -> (phi, value, grad | None) for the problems idx
Objective = Callable[[np.ndarray, np.ndarray, bool], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass
class BfgsState:
    theta: np.ndarray  # (N, P) current iterates
    best_theta: np.ndarray  # (N, P) iterate with the smallest true value
    best_value: np.ndarray  # (N,)
    iterations: np.ndarray  # (N,) int
    converged: np.ndarray  # (N,) bool (last call)


def batched_bfgs(
    fun: Objective,
    state: BfgsState,
    max_iter: int,
    ftol: float | np.ndarray,
    max_step: float = 2.0,
    stop: Callable[[np.ndarray], np.ndarray] | None = None,
    target: float | np.ndarray | None = None,
) -> BfgsState:
    """Minimise the smooth surrogate phi for all problems; track the best true value.

    Parameters
    ----------
    fun : objective on a subset ``idx`` of problems.
    state : iterates and best values, updated in place and returned.
    max_iter : iteration limit.
    ftol : absolute decrease of phi below which a problem counts as converged
        (scalar or one per problem).
    max_step : largest step (∞-norm) tried by the line search.
    stop : optional predicate on true values (subset) that ends a problem early.
    target : optional true value (scalar or one per problem) at or below which a
        problem ends: good enough for the caller.

    Returns
    -------
    BfgsState
        ``state``, updated: ``best_theta`` and ``best_value`` per problem.

    Examples
    --------
    Two independent quadratics ``(theta - c)^2`` minimised at once:

    >>> import numpy as np
    >>> from muarc.robust.mu.batched_bfgs import BfgsState, batched_bfgs
    >>> c = np.array([[1.0], [-2.0]])
    >>> def fun(idx, th, need_grad):
    ...     f = ((th - c[idx]) ** 2).sum(axis=1)
    ...     return f, f, 2 * (th - c[idx])
    >>> st = BfgsState(np.zeros((2, 1)), np.zeros((2, 1)), np.full(2, np.inf),
    ...                np.zeros(2, int), np.zeros(2, bool))
    >>> st = batched_bfgs(fun, st, max_iter=50, ftol=1e-12)
    >>> st.best_theta.round(6).ravel().tolist(), st.converged.tolist()
    ([1.0, -2.0], [True, True])
    """
    th = state.theta
    N, P = th.shape
    idx_all = np.arange(N)
    ftol_all = np.broadcast_to(np.asarray(ftol, dtype=float), (N,))
    tgt = np.broadcast_to(np.asarray(-np.inf if target is None else target, float), (N,))
    phi, val, g = fun(idx_all, th, True)
    _record(state, idx_all, th, val)
    H = np.broadcast_to(np.eye(P), (N, P, P)).copy()
    active = np.ones(N, dtype=bool)
    if stop is not None:
        active &= ~stop(val)
    active &= ~(val <= tgt)
    conv = ~active
    eye = np.eye(P)[None]
    for _ in range(max_iter):
        if not active.any():
            break
        idx = np.nonzero(active)[0]
        gi = g[idx]
        Hi = H[idx]
        d = -np.einsum("wij,wj->wi", Hi, gi)
        slope = np.einsum("wi,wi->w", gi, d)
        bad = slope >= 0
        if bad.any():  # not a descent direction: reset to steepest descent
            d[bad] = -gi[bad]
            slope[bad] = -np.einsum("wi,wi->w", gi[bad], gi[bad])
            H[idx[bad]] = Hi[bad] = np.eye(P)
        nrm = np.max(np.abs(d), axis=1)
        t = np.minimum(1.0, max_step / np.maximum(nrm, 1e-300))
        acc = np.zeros(idx.size, dtype=bool)
        thi, phii = th[idx], phi[idx]
        for _ls in range(40):
            todo = np.nonzero(~acc)[0]
            if todo.size == 0:
                break
            trial = thi[todo] + t[todo, None] * d[todo]
            ph, _, _ = fun(idx[todo], trial, False)
            ok = ph <= phii[todo] + 1e-4 * t[todo] * slope[todo]
            acc[todo[ok]] = True
            t[todo[~ok]] *= 0.5
        step = (t * acc)[:, None] * d
        th_new = thi + step
        phn, vn, gn = fun(idx, th_new, True)
        y = gn - gi
        sy = np.einsum("wi,wi->w", step, y)
        # (the Euclidean row norms, as np.linalg.norm(·, axis=1) computes them)
        nrm_sy = np.sqrt(np.add.reduce(step * step, axis=1)) * np.sqrt(
            np.add.reduce(y * y, axis=1)
        )
        upd = sy > 1e-14 * np.maximum(nrm_sy, 1e-300)
        if upd.any():
            rho = 1.0 / sy[upd]
            V = eye - rho[:, None, None] * np.einsum("wi,wj->wij", step[upd], y[upd])
            Hn = V @ Hi[upd] @ V.transpose(0, 2, 1) + rho[:, None, None] * np.einsum(
                "wi,wj->wij", step[upd], step[upd]
            )
            H[idx[upd]] = Hn
        dec = phii - phn
        th[idx] = th_new
        phi[idx] = phn
        g[idx] = gn
        state.iterations[idx] += 1
        _record(state, idx, th_new, vn)
        done = (~acc) | (dec <= ftol_all[idx]) | (np.max(np.abs(gn), axis=1) < 1e-12)
        if stop is not None:
            done |= stop(vn)
        done |= vn <= tgt[idx]
        conv[idx[done]] = True
        active[idx[done]] = False
    state.theta = th
    state.converged = conv
    return state


def _record(state: BfgsState, idx: np.ndarray, th: np.ndarray, val: np.ndarray) -> None:
    imp = val < state.best_value[idx]
    state.best_value[idx[imp]] = val[imp]
    state.best_theta[idx[imp]] = th[imp]
