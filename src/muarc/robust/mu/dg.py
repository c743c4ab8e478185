"""The D,G-scaling engine of mixed μ: bound of given scalings, batched descent, relaxations.

Any commuting D ≻ 0 and Hermitian G (nonzero on the real scalar blocks only)
certify (Fan, Tits & Doyle 1991, IEEE TAC 36(1), Thm. 3.3)

    μ_Δ(M) ≤ β(D, G) = sqrt(max(0, λ_max(Mᴴ X_l M + j(G M − Mᴴ Gᴴ), X_r))),

the largest generalised eigenvalue of the pencil, X = Dᴴ D.  This module
evaluates β for given scalings (:func:`fixed_scaling_bound`: the cheap
certificate check, and the bound of scalings found at another frequency), and
minimises it over (X, G) in the coordinates of
:class:`~muarc.robust.mu.dg_coords.DGParam` — :func:`dg_bound_stack` for a
frequency stack in one batched descent, :func:`dg_upper_bound` for one matrix.
``mussv``, the frequency sweeps of :mod:`muarc.robust.mu.sweep` (robstab,
wcgain) and the complex step of :mod:`muarc.robust.dk.dgk_scaling` use this one
optimiser; only the D-G-K G step keeps a local polish
(:mod:`muarc.robust.mu.dg_gstep`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from muarc.robust.blocks import BlockStructure, ComplexFullBlock, ComplexScalarBlock
from muarc.robust.mu.batched_bfgs import BfgsState, batched_bfgs
from muarc.robust.mu.dg_coords import DGParam, ct

__all__ = [
    "complex_relaxation",
    "fast_relaxation",
    "fixed_scaling_bound",
    "dg_bound_stack",
    "dg_upper_bound",
]


def complex_relaxation(bs: BlockStructure) -> BlockStructure:
    """Every real scalar block δ·I_k replaced by a complex scalar (a larger Δ set).

    Parameters
    ----------
    bs : BlockStructure

    Returns
    -------
    BlockStructure

    Examples
    --------
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.dg import complex_relaxation
    >>> complex_relaxation(BlockStructure.from_matlab([[-2, 0], [1, 1]])).to_matlab().tolist()
    [[2, 0], [1, 1]]
    """
    return BlockStructure(tuple(ComplexScalarBlock(b.rows) if b.is_real else b for b in bs.blocks))


def fast_relaxation(bs: BlockStructure) -> BlockStructure:
    """Real → complex, and repeated scalars k > 1 → full k×k blocks (cheapest valid bound).

    Parameters
    ----------
    bs : BlockStructure

    Returns
    -------
    BlockStructure

    Examples
    --------
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.dg import fast_relaxation
    >>> fast_relaxation(BlockStructure.from_matlab([[-2, 0], [1, 1]])).to_matlab().tolist()
    [[2, 2], [1, 1]]
    """
    out = []
    for b in bs.blocks:
        if b.is_scalar and b.rows > 1:
            out.append(ComplexFullBlock(b.rows, b.rows))
        elif b.is_real:
            out.append(ComplexScalarBlock(1))
        else:
            out.append(b)
    return BlockStructure(tuple(out))


def fixed_scaling_bound(
    M: np.ndarray, D_left: np.ndarray, D_right: np.ndarray, G: np.ndarray | None
) -> np.ndarray:
    """β(D, G) for a stack M (nw, n, m) and scalings broadcastable to it (see module doc).

    Parameters
    ----------
    M : ndarray
        Stack (nw, n, m).
    D_left, D_right : ndarray
        Scalings.
    G : ndarray or None
        G scaling (None: D only).

    Returns
    -------
    ndarray
        The bound per frequency, shape (nw,).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.mu.dg import fixed_scaling_bound
    >>> M, D = np.array([[[1.0, 2.0], [0.5, 1.0]]]), np.diag([0.5, 1.0])
    >>> fixed_scaling_bound(M, np.eye(2), np.eye(2), None).round(4).tolist()
    [2.5]
    >>> fixed_scaling_bound(M, D, D, None).round(4).tolist()
    [2.0]
    """
    M = np.asarray(M, dtype=complex)
    if M.ndim == 2:
        M = M[None]
    nw = M.shape[0]
    Dl = np.broadcast_to(np.asarray(D_left, complex), (nw, *np.shape(D_left)[-2:]))
    Dr = np.broadcast_to(np.asarray(D_right, complex), (nw, *np.shape(D_right)[-2:]))
    out = np.full(nw, np.inf)
    with np.errstate(all="ignore"):
        try:
            Dri = np.linalg.inv(Dr)
        except np.linalg.LinAlgError:
            return out
        # whitened by D_r itself (not a Cholesky factor of D_rᴴ D_r, whose condition is
        # squared): λ(H, D_rᴴ D_r) = λ(Aᴴ A + j(Ĝ A − Aᴴ Ĝᴴ)), A = D_l M D_r⁻¹,
        # Ĝ = D_r⁻ᴴ G D_l⁻¹
        A = Dl @ M @ Dri
        if G is None:
            s = np.linalg.svd(A, compute_uv=False)
            return np.where(np.all(np.isfinite(s), axis=1), s[:, 0], np.inf)
        Gb = np.broadcast_to(np.asarray(G, complex), (nw, *np.shape(G)[-2:]))
        try:
            Gh = Dri.conj().transpose(0, 2, 1) @ Gb @ np.linalg.inv(Dl)
        except np.linalg.LinAlgError:
            return out
        GA = Gh @ A
        H = A.conj().transpose(0, 2, 1) @ A + 1j * (GA - GA.conj().transpose(0, 2, 1))
        H = 0.5 * (H + H.conj().transpose(0, 2, 1))
        ok = np.all(np.isfinite(H), axis=(1, 2))
        if np.any(ok):
            lam = np.linalg.eigvalsh(H[ok])[:, -1]
            out[ok] = np.sqrt(np.maximum(lam, 0.0))
    return out


def dg_bound_stack(
    M: np.ndarray,
    D_left: np.ndarray,
    D_right: np.ndarray,
    bs: BlockStructure,
    *,
    polish_d: bool = True,
    max_iter: int = 60,
    G0: np.ndarray | None = None,
    taus: tuple[float, ...] = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6),
    target: float | np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`dg_upper_bound` on a stack (N, n, m), all problems in one batched BFGS.

    Parameters
    ----------
    M : ndarray
        Stack (N, n, m).
    D_left, D_right : ndarray
        Starting D-scalings (N, n, n), (N, m, m), commuting with Δ.
    bs : BlockStructure
    polish_d : bool
        Optimise D too (False: G only).
    max_iter : int
        Iterations per temperature.
    G0 : ndarray, optional
        Starting G (N, m, n), coordinates of M.
    taus : tuple of float
        Smoothing temperatures relative to λ_max.
    target : float or ndarray, optional
        A bound (scalar or (N,)) at or below which a problem's descent ends (a
        frequency the sweep prunes anyway); default: every problem descends fully.

    Returns
    -------
    (beta, D_left, D_right, G), stacked.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.dg import dg_bound_stack
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]], [[2.0, 4.0], [1.0, 2.0]]])
    >>> D = np.array([np.diag([0.5, 1.0])] * 2)
    >>> bs = BlockStructure.from_matlab([[-1, 0], [1, 1]])
    >>> dg_bound_stack(M, D, D, bs)[0].round(4).tolist()
    [2.0, 4.0]
    """
    M = np.asarray(M, dtype=complex)
    N = M.shape[0]
    Dl0 = np.broadcast_to(np.asarray(D_left, complex), (N, *np.shape(D_left)[-2:]))
    Dr0 = np.broadcast_to(np.asarray(D_right, complex), (N, *np.shape(D_right)[-2:]))
    with np.errstate(all="ignore"):
        Dr0i = np.linalg.inv(Dr0)
        A0 = Dl0 @ M @ Dr0i
        # unit scale: G and the log-scales of order one for the line search
        sc = np.linalg.norm(A0, 2, axis=(1, 2))
        sc = np.where(np.isfinite(sc) & (sc > 0), sc, 1.0)
        A0 = A0 / sc[:, None, None]
        par = DGParam(bs, polish_d)
        x = np.zeros((N, par.size))
        lam = par.value(A0, x, None)
        if G0 is not None and par.has_g:
            # Ĝ0 = D_r0⁻ᴴ G0 D_l0⁻¹ / scale (the certificate in the balanced coordinates)
            Gh0 = ct(Dr0i) @ np.asarray(G0, complex) @ np.linalg.inv(Dl0) / sc[:, None, None]
            xg = par.pack_g(np.nan_to_num(Gh0), x)
            lg = par.value(A0, xg, None)
            take = lg < lam
            x[take], lam[take] = xg[take], lg[take]
        todo = np.isfinite(lam) & (lam > 0)
        # the target in the descent's units: λ = (β / scale)²
        tgt = -np.inf if target is None else (np.asarray(target, float) / sc) ** 2
        tgt = np.broadcast_to(tgt, (N,))
        todo &= ~(lam <= tgt)
        if par.size and todo.any():
            x[todo] = _descend(par, A0[todo], x[todo], lam[todo], max_iter, taus, tgt[todo])
        Ll, Lr, Gh = par.unpack(x)
    Dl, Dr = ct(Ll) @ Dl0, ct(Lr) @ Dr0
    G = ct(Dr0) @ Gh @ Dl0 * sc[:, None, None]
    beta = fixed_scaling_bound(M, Dl, Dr, G)
    return beta, Dl, Dr, G


class _BoundIsZero(Exception):
    """Raised inside the one-variable descent at a point whose bound is 0 (its ``z``)."""

    def __init__(self, z: np.ndarray):
        super().__init__()
        self.z = z


class _TrialPencils:
    """The pencil of each problem's last line-search trial, by the point's bits.

    The batched BFGS evaluates the gradient at the accepted trial point, whose
    pencil the trial assembled already; the same point (bit for bit) has the same
    pencil, so it is reused instead of assembled again.
    """

    def __init__(self, n: int):
        self.n = n
        self.z: np.ndarray | None = None
        self.parts: list | None = None
        self.valid = np.zeros(n, bool)

    def put(self, idx: np.ndarray, zz: np.ndarray, pen: tuple) -> None:
        if self.parts is None:
            self.z = np.empty((self.n, zz.shape[1]), np.int64)
            self.parts = [
                None if a is None else np.empty((self.n, *a.shape[1:]), a.dtype) for a in pen
            ]
        self.z[idx] = np.ascontiguousarray(zz).view(np.int64)
        self.valid[idx] = True
        for a, b in zip(self.parts, pen, strict=True):
            if a is not None:
                a[idx] = b

    def get(self, par: DGParam, A0: np.ndarray, idx: np.ndarray, zz: np.ndarray, xx: np.ndarray):
        """The pencil of the points zz of problems idx: stored where the bits match."""
        if self.parts is None:
            return par.pencil(A0[idx], xx)
        bits = np.ascontiguousarray(zz).view(np.int64)
        hit = self.valid[idx] & np.all(self.z[idx] == bits, axis=1)
        if not hit.any():
            return par.pencil(A0[idx], xx)
        out = [None if a is None else a[idx] for a in self.parts]
        miss = ~hit
        if miss.any():
            fresh = par.pencil(A0[idx[miss]], xx[miss])
            for a, b in zip(out, fresh, strict=True):
                if a is not None:
                    a[miss] = b
        return tuple(out)


def _descend(par: DGParam, A0, x, lam, max_iter: int, taus, target=None) -> np.ndarray:
    """Smoothed λ_max minimised at temperatures decreasing (best point kept).

    One problem: scipy's BFGS (Wolfe line search: converges on the repeated-real
    structures where plain backtracking stalls ~1 % high); a stack: the batched
    BFGS of :mod:`muarc.robust.mu.batched_bfgs` (one numpy call per step for all).
    """
    z = par.to_free(x)
    for tau in taus:
        if target is not None and np.all(lam <= target):
            break
        t = tau * np.abs(lam)
        if len(z) == 1:
            z, lam, stop = _descend_one(par, A0, z, lam, max_iter, t)
            if stop:
                break
            continue

        trials = _TrialPencils(len(z))

        def fun(idx, zz, need_grad, t=t, trials=trials):
            xx, dx = par.from_free(zz)
            if need_grad:
                pen = trials.get(par, A0, idx, zz, xx)
            else:
                pen = par.pencil(A0[idx], xx)
                trials.put(idx, zz, pen)
            phi, top, g = par.value(A0[idx], xx, t[idx], need_grad, pen)
            bad = ~np.isfinite(phi)
            phi, top = np.where(bad, np.inf, phi), np.where(bad, np.inf, top)
            return phi, top, None if g is None else np.nan_to_num(g * dx)

        st = BfgsState(
            z.copy(),
            z.copy(),
            np.full(len(z), np.inf),
            np.zeros(len(z), int),
            np.zeros(len(z), bool),
        )
        st = batched_bfgs(fun, st, max_iter=max_iter, ftol=1e-3 * t, max_step=1.0, target=target)
        imp = st.best_value < lam
        z[imp], lam[imp] = st.best_theta[imp], st.best_value[imp]
        if np.all(lam <= 0.0):
            break
    return par.from_free(z)[0]


def _descend_one(par: DGParam, A0, z, lam, max_iter: int, t):
    """One temperature of the one-problem descent: scipy's BFGS on the smoothing at ``t``.

    Returns the better of the start and the end point, (z, λ_max), and whether the
    descent is over (no step taken, or the bound is 0).  The objective is a pure
    function of the point, so its values are memoised: scipy's line searches
    revisit points already evaluated (a failed Wolfe search and its fallback), and
    those get the values computed there before.
    """
    memo: dict[bytes, tuple[float, np.ndarray]] = {}

    def f1(zz):
        key = zz.tobytes()
        hit = memo.get(key)
        if hit is not None:
            return hit[0], hit[1].copy()
        xx, dx = par.from_free(zz[None])
        phi, _, g = par.value(A0, xx, t)
        if not np.isfinite(phi[0]):
            out = np.inf, np.zeros_like(zz)
        elif phi[0] < 0.0:
            # the smoothing is an upper bound of λ_max, so λ_max < 0 here and the
            # bound β = sqrt(max(0, λ_max)) is 0 already; past this point the
            # pencil is unbounded below (G → ∞ when μ = 0) and a line search
            # would extrapolate G towards overflow
            raise _BoundIsZero(zz.copy())
        else:
            out = float(phi[0]), (g * dx)[0]
        memo[key] = out[0], out[1].copy()
        return out

    try:
        res = minimize(
            f1,
            z[0],
            jac=True,
            method="BFGS",
            options={"maxiter": max_iter, "gtol": 1e-10 * float(lam[0])},
        )
        zn = res.x[None]
    except _BoundIsZero as stop:
        res, zn = None, stop.z[None]
    ln = par.value(A0, par.from_free(zn)[0], None) if np.all(np.isfinite(zn)) else lam
    if ln[0] <= lam[0]:
        z, lam = zn, ln
    # no step: at the smoothed optimum already
    return z, lam, res is None or res.nit == 0 or lam[0] <= 0.0


def dg_upper_bound(
    M: np.ndarray,
    D_left: np.ndarray,
    D_right: np.ndarray,
    bs: BlockStructure,
    *,
    polish_d: bool = True,
    max_iter: int = 60,
    G0: np.ndarray | None = None,
    taus: tuple[float, ...] = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6),
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """D,G upper bound of mixed μ for one matrix, started from a D-scaling (and a G).

    With A = D_l M D_r⁻¹ (the start balances M), the bound
    β² = λ_max(Aᴴ X_l A + j(G A − Aᴴ Gᴴ), X_r) is minimised over the block-diagonal
    X ≻ 0 commuting with Δ and the Hermitian G on the real blocks (Fan, Tits &
    Doyle 1991, Thm. 3.3) — see :class:`DGParam` — by BFGS on the log-sum-exp
    smoothing of the pencil's eigenvalues at temperatures decreasing from 1e-2 to
    1e-6 of λ_max.  The returned β is the exact λ_max at the final point (a valid
    bound whatever the optimiser did).

    Parameters
    ----------
    M : ndarray
        Matrix (n × m).
    D_left, D_right : ndarray
        Starting D-scaling (n × n, m × m), commuting with Δ.
    bs : BlockStructure
    polish_d : bool
        Optimise D too (False: G only, D fixed: a convex problem).
    max_iter : int
        BFGS iterations per temperature.
    G0 : ndarray, optional
        Starting G (Δ's shape, coordinates of M), e.g. a neighbouring frequency's.
    taus : tuple of float
        Smoothing temperatures relative to λ_max (a start that is already a D,G
        optimum at 1e-3 can skip 1e-2).

    Returns
    -------
    (beta, D_left, D_right, G)
        The bound and its certificate in the coordinates of M:
        Mᴴ D_lᴴ D_l M + j(G M − Mᴴ Gᴴ) ≼ β² D_rᴴ D_r.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.dg import dg_upper_bound
    >>> M, D = np.array([[1.0, 2.0], [0.5, 1.0]]), np.diag([0.5, 1.0])
    >>> beta, Dl, Dr, G = dg_upper_bound(M, D, D, BlockStructure.from_matlab([[-1, 0], [1, 1]]))
    >>> round(beta, 4)
    2.0
    """
    b, Dl, Dr, G = dg_bound_stack(
        np.asarray(M, complex)[None],
        np.asarray(D_left)[None],
        np.asarray(D_right)[None],
        bs,
        polish_d=polish_d,
        max_iter=max_iter,
        G0=None if G0 is None else np.asarray(G0)[None],
        taus=taus,
    )
    return float(b[0]), Dl[0], Dr[0], G[0]
