"""Reference μ upper bound by LMI bisection (cvxpy; optional extra ``muarc[lmi]``).

Slow, one frequency at a time; used by the tests to cross-check the fast
bounds.  For a structure with complex and real blocks the D,G-scaling bound
(Fan, Tits & Doyle 1991, IEEE TAC 36(1); Young, Newlin & Doyle 1995) is

    μ(M) ≤ β  if  ∃ D = Dᴴ ≻ 0, G = Gᴴ :
    Mᴴ D_l M + j(G M − Mᴴ Gᴴ) − β² D_r ≼ 0,

with D_l, D_r the commuting scalings (d_i I on full blocks, Hermitian D_i on
scalar blocks) and G (shape of Δ) nonzero only on real scalar blocks.  For
purely complex structures G = 0 and this is σ̄(D_l^{1/2} M D_r^{-1/2}) ≤ β.
β is found by bisection on the feasibility problem.
"""

from __future__ import annotations

import numpy as np

from muarc.errors import MuarcInputError
from muarc.robust.blocks import BlockStructure

__all__ = ["lmi_feasible", "lmi_upper_bound"]


def _cvxpy():
    try:
        import cvxpy as cp
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "the LMI reference needs cvxpy: install muarc[lmi] (pip install 'muarc[lmi]')"
        ) from exc
    return cp


def _block_diag(cp, parts: list) -> object:
    """Block-diagonal cvxpy expression of ``parts`` (variables or numpy arrays)."""
    shapes = [p.shape for p in parts]
    return cp.bmat(
        [
            [
                parts[i] if i == j else np.zeros((shapes[i][0], shapes[j][1]))
                for j in range(len(parts))
            ]
            for i in range(len(parts))
        ]
    )


#: compiled problems of the last few (M, structure, solver): the bisection and a
#: bracketing pair of lmi_feasible calls change only β, a cvxpy parameter, so cvxpy's
#: compilation (most of the cost of a solve of these small LMIs) runs once per M
_COMPILED: dict = {}
_COMPILED_MAX = 4


def _compiled(cp, M: np.ndarray, bs: BlockStructure, solver: str | None):
    """(problem, β² parameter) of the D,G LMI of M, built once per (M, structure, solver)."""
    key = (M.shape, M.tobytes(), tuple(map(tuple, bs.to_matlab())), solver)
    if key in _COMPILED:
        return _COMPILED[key]
    M = M.copy()  # the problem keeps its data: a caller's later change must not reach it
    # D_l, D_r and G built block-diagonal from one variable per block: the structure
    # holds by construction (two matrix constraints, no equality constraints)
    dl_parts, dr_parts, g_parts = [], [], []
    for b in bs.blocks:
        if b.is_scalar:
            X = cp.Variable((b.rows, b.rows), hermitian=True)
            dl_parts.append(X)
            dr_parts.append(X)
        else:
            d = cp.Variable()
            dl_parts.append(d * np.eye(b.cols))
            dr_parts.append(d * np.eye(b.rows))
        if b.is_real:
            g_parts.append(cp.Variable((b.rows, b.rows), hermitian=True))
        else:
            g_parts.append(np.zeros((b.rows, b.cols)))
    Dl, Dr = _block_diag(cp, dl_parts), _block_diag(cp, dr_parts)
    beta2 = cp.Parameter(nonneg=True)
    lhs = M.conj().T @ Dl @ M - beta2 * Dr
    if bs.has_real:
        Gfull = _block_diag(cp, g_parts)
        lhs = lhs + 1j * (Gfull @ M - M.conj().T @ Gfull.H)
    lhs = (lhs + lhs.H) / 2
    prob = cp.Problem(cp.Minimize(0), [Dl >> np.eye(M.shape[0]), lhs << 0])
    if len(_COMPILED) >= _COMPILED_MAX:
        _COMPILED.pop(next(iter(_COMPILED)))
    _COMPILED[key] = prob, beta2
    return prob, beta2


def _feasible(cp, M: np.ndarray, bs: BlockStructure, beta: float, solver: str | None) -> bool:
    prob, beta2 = _compiled(cp, M, bs, solver)
    beta2.value = beta**2
    try:
        prob.solve(solver=solver)
    except Exception:  # solver failure counts as infeasible at this β
        return False
    return prob.status in ("optimal", "optimal_inaccurate")


def lmi_feasible(M: np.ndarray, blk, beta: float, solver: str | None = "CLARABEL") -> bool:
    """True if the D,G LMI certifies μ(M) ≤ β (one cvxpy solve).

    Parameters
    ----------
    M : ndarray
        Matrix (n x m).
    blk : array_like or BlockStructure
        Block structure.
    beta : float
        Level to certify.
    solver : str or None
        cvxpy solver name.

    Returns
    -------
    bool

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.mu.lmi import lmi_feasible
    >>> M = np.array([[1.0, 2.0], [0.5, 1.0]])  # mu = 2 for two 1x1 blocks
    >>> lmi_feasible(M, [[1, 1], [1, 1]], 2.01), lmi_feasible(M, [[1, 1], [1, 1]], 1.9)
    (True, False)
    """
    cp = _cvxpy()
    bs = BlockStructure.from_matlab(blk)
    M = np.asarray(M, dtype=complex)
    bs.check_matrix_shape(M.shape)
    return _feasible(cp, M, bs, float(beta), solver)


def lmi_upper_bound(
    M: np.ndarray,
    blk,
    rtol: float = 1e-6,
    solver: str | None = "CLARABEL",
    atol: float | None = None,
) -> float:
    """μ upper bound of one matrix M (n, m) by LMI bisection on β.

    Parameters
    ----------
    M : (n, m) complex matrix, n = Σ c_i, m = Σ r_i.
    blk : MATLAB-style block list or BlockStructure.
    rtol : relative bisection tolerance on β, in (0, 1).
    solver : cvxpy solver name.
    atol : absolute tolerance on β (same units as M); default ``1e-9·σ̄(M)``.  The
        bisection stops when ``hi − lo ≤ rtol·hi + atol``, so a problem with
        μ = 0 ends after about log2(1/1e-9) ≈ 30 solves instead of running until
        β underflows.

    Returns
    -------
    float
        The smallest β found feasible: ``atol`` when β = atol is already
        feasible (e.g. μ = 0), 0.0 for M = 0.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.mu.lmi import lmi_upper_bound
    >>> round(lmi_upper_bound(np.diag([1.0, 2.0]), [[1, 1], [1, 1]], rtol=1e-4), 3)
    2.0
    """
    cp = _cvxpy()
    bs = BlockStructure.from_matlab(blk)
    try:
        M = np.asarray(M, dtype=complex)
    except (TypeError, ValueError):
        raise MuarcInputError(f"M: expected a complex matrix, found {type(M).__name__}") from None
    if M.ndim != 2 or not np.all(np.isfinite(M)):
        raise MuarcInputError(
            f"M: expected a finite 2-D matrix, found shape {M.shape}"
            + ("" if M.ndim != 2 else " with NaN or inf entries")
        )
    bs.check_matrix_shape(M.shape)
    if not (isinstance(rtol, int | float) and 0.0 < rtol < 1.0):
        raise MuarcInputError(f"rtol: expected a number in (0, 1), found {rtol!r}")
    smax = float(np.linalg.norm(M, 2))
    if smax == 0.0:
        return 0.0
    if atol is None:
        atol = 1e-9 * smax
    elif not (isinstance(atol, int | float) and 0.0 < atol < np.inf):
        raise MuarcInputError(f"atol: expected a positive finite number, found {atol!r}")
    # the LMI is homogeneous: solve for M/σ̄(M) (well scaled for the solver), scale back
    Mn = M / smax
    atol_n = float(atol) / smax
    hi = 1.0 + 1e-9
    lo = 0.0
    if not _feasible(cp, Mn, bs, hi, solver):
        hi *= 1.01
    if _feasible(cp, Mn, bs, atol_n, solver):
        return atol_n * smax
    lo = atol_n
    while hi - lo > rtol * hi + atol_n:
        mid = 0.5 * (lo + hi)
        if _feasible(cp, Mn, bs, mid, solver):
            hi = mid
        else:
            lo = mid
    return hi * smax
