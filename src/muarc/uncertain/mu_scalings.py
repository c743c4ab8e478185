"""Upper bounds of mixed μ from given scalings, a G-only step, and cheap relaxations.

Any commuting D ≻ 0 and Hermitian G (nonzero on the real scalar blocks only)
certify (Fan, Tits & Doyle 1991, IEEE TAC 36(1), Thm. 3.3)

    μ_Δ(M) ≤ β(D, G) = sqrt(max(0, λ_max(Mᴴ X_l M + j(G M − Mᴴ Gᴴ), X_r))),

the largest generalised eigenvalue of the pencil, X = Dᴴ D.  This module
evaluates β for scalings found at another frequency (so a single
:func:`muarc.robust.mussv` solve bounds μ on a whole neighbourhood), and
improves a complex D-scaling by the convex minimisation over G alone
(D fixed): with A = D_l M D_r⁻¹, λ_max(Aᴴ A + j(G̃ A − Aᴴ G̃)) is convex in
the Hermitian block-diagonal G̃.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize

from muarc.robust.blocks import BlockStructure, ComplexFullBlock, ComplexScalarBlock
from muarc.robust.mussv import mussv

__all__ = [
    "UpperBound",
    "complex_relaxation",
    "fast_relaxation",
    "fixed_scaling_bound",
    "g_step_bound",
    "safe_upper",
]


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
    >>> from muarc.uncertain.mu_scalings import safe_upper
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
    >>> from muarc.uncertain.mu_scalings import complex_relaxation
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
    >>> from muarc.uncertain.mu_scalings import fast_relaxation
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
    >>> from muarc.uncertain.mu_scalings import fixed_scaling_bound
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
    Dl = np.broadcast_to(D_left, (nw, *np.shape(D_left)[-2:]))
    Dr = np.broadcast_to(D_right, (nw, *np.shape(D_right)[-2:]))
    out = np.empty(nw)
    for k in range(nw):
        if G is None:
            A = Dl[k] @ M[k] @ np.linalg.inv(Dr[k])
            out[k] = np.linalg.norm(A, 2)
            continue
        Gk = np.broadcast_to(G, (nw, *np.shape(G)[-2:]))[k]
        Xl = Dl[k].conj().T @ Dl[k]
        Xr = Dr[k].conj().T @ Dr[k]
        H = M[k].conj().T @ Xl @ M[k] + 1j * (Gk @ M[k] - M[k].conj().T @ Gk.conj().T)
        H = 0.5 * (H + H.conj().T)
        try:
            lam = sla.eigh(H, 0.5 * (Xr + Xr.conj().T), eigvals_only=True)
            out[k] = np.sqrt(max(float(lam[-1]), 0.0))
        except (np.linalg.LinAlgError, ValueError):
            out[k] = np.inf
    return out


def _g_basis(bs: BlockStructure) -> list[np.ndarray]:
    """Real basis of the Hermitian block-diagonal G̃ (Δ layout, real blocks only)."""
    basis = []
    shape = bs.delta_shape
    for b, si, so in zip(bs.blocks, bs.in_slices, bs.out_slices, strict=True):
        if not b.is_real:
            continue
        k = b.rows
        for p in range(k):
            E = np.zeros(shape, dtype=complex)
            E[si.start + p, so.start + p] = 1.0
            basis.append(E)
        for p in range(k):
            for q in range(p):
                E = np.zeros(shape, dtype=complex)
                E[si.start + p, so.start + q] = 1.0
                E[si.start + q, so.start + p] = 1.0
                basis.append(E)
                E = np.zeros(shape, dtype=complex)
                E[si.start + p, so.start + q] = 1j
                E[si.start + q, so.start + p] = -1j
                basis.append(E)
    return basis


def _d_generators(bs: BlockStructure) -> tuple[list, list, int]:
    """Directions of the D-scaling polish.

    Returns (log_scale_masks, additive_dirs, n_theta): one log-scale θ_i per full
    or 1×1 block (the last such block fixed), and for every repeated scalar block
    δ·I_k the 2k² real directions of an additive complex change X_i of its k×k
    D_i (any invertible D_i commutes with δ·I_k).
    """
    n, m = bs.m_shape
    logs, adds = [], []
    simple = [i for i, b in enumerate(bs.blocks) if not (b.is_scalar and b.rows > 1)]
    for i in simple[:-1] if simple else []:
        P = np.zeros(n)
        Q = np.zeros(m)
        P[bs.out_slices[i]] = 1.0
        Q[bs.in_slices[i]] = 1.0
        logs.append((P, Q))
    for i, b in enumerate(bs.blocks):
        if b.is_scalar and b.rows > 1:
            so, si = bs.out_slices[i], bs.in_slices[i]
            for p_ in range(b.rows):
                for q in range(b.rows):
                    for e in (1.0, 1j):
                        El = np.zeros((n, n), complex)
                        Er = np.zeros((m, m), complex)
                        El[so.start + p_, so.start + q] = e
                        Er[si.start + p_, si.start + q] = e
                        adds.append((El, Er))
    return logs, adds, len(logs)


def g_step_bound(
    M: np.ndarray,
    D_left: np.ndarray,
    D_right: np.ndarray,
    bs: BlockStructure,
    *,
    polish_d: bool = True,
    max_iter: int = 60,
    G0: np.ndarray | None = None,
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Improve a D-scaling by G and a local polish of D, for one matrix M.

    ``G0`` (coordinates of M, e.g. a neighbouring frequency's certificate) is a
    warm start for G; the polish then starts at the sharper temperature only.

    Variables: G̃ (Hermitian on each real block) and, if ``polish_d``, the
    D-changes of :func:`_d_generators` (block log-scales; full k×k changes on
    repeated scalars): D_l = T_l D_l0, D_r = T_r D_r0 with T block-diagonal and
    commuting with Δ.  With A = T_l D_l0 M D_r0⁻¹ T_r⁻¹ the objective
    λ_max(AᴴA + j(G̃A − AᴴG̃ᴴ)) is minimised by BFGS on a log-sum-exp smoothing
    at two temperatures (convex in G̃; a local polish in T).  The returned β is
    the exact λ_max at the final point: a valid bound whatever the optimiser did.

    Returns
    -------
    (beta, D_left, D_right, G) with G in the coordinates of M.


    Parameters
    ----------
    M : ndarray
        Matrix (n x m).
    D_left, D_right : ndarray
        Starting D-scaling.
    bs : BlockStructure
    polish_d : bool
        Polish D locally too.
    max_iter : int
        Iteration limit.
    G0 : ndarray, optional
        Starting G.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.uncertain.mu_scalings import g_step_bound
    >>> M, D = np.array([[1.0, 2.0], [0.5, 1.0]]), np.diag([0.5, 1.0])
    >>> beta, Dl, Dr, G = g_step_bound(M, D, D, BlockStructure.from_matlab([[-1, 0], [1, 1]]))
    >>> round(beta, 4)
    2.0
    """
    M = np.asarray(M, dtype=complex)
    A0 = D_left @ M @ np.linalg.inv(D_right)
    n, m = A0.shape
    basis = _g_basis(bs)
    nb = len(basis)
    Bst = np.array(basis) if nb else np.zeros((0, *bs.delta_shape), complex)
    logs, adds = ([], []) if not polish_d else _d_generators(bs)[:2]
    nth, nad = len(logs), len(adds)
    Pm = np.array([p for p, _ in logs]) if nth else np.zeros((0, n))
    Qm = np.array([q for _, q in logs]) if nth else np.zeros((0, m))
    Ad_l = np.array([a for a, _ in adds]) if nad else np.zeros((0, n, n), complex)
    Ad_r = np.array([b for _, b in adds]) if nad else np.zeros((0, m, m), complex)

    def transforms(x: np.ndarray):
        el = np.exp(x[:nth] @ Pm) if nth else np.ones(n)
        er = np.exp(x[:nth] @ Qm) if nth else np.ones(m)
        Tl = np.diag(el).astype(complex)
        Tr = np.diag(er).astype(complex)
        if nad:
            Tl = Tl + np.tensordot(x[nth : nth + nad], Ad_l, axes=1)
            Tr = Tr + np.tensordot(x[nth : nth + nad], Ad_r, axes=1)
        return Tl, Tr

    def parts(x: np.ndarray):
        Tl, Tr = transforms(x)
        Tri = np.linalg.inv(Tr)
        A = Tl @ A0 @ Tri
        Gt = np.tensordot(x[nth + nad :], Bst, axes=1) if nb else None
        H = A.conj().T @ A
        if Gt is not None:
            H = H + 1j * (Gt @ A - A.conj().T @ Gt.conj().T)
        return A, 0.5 * (H + H.conj().T), Gt, Tl, Tri

    def lam_max(x: np.ndarray) -> float:
        try:
            return float(np.linalg.eigvalsh(parts(x)[1])[-1])
        except np.linalg.LinAlgError:
            return np.inf

    npar = nth + nad + nb
    x = np.zeros(npar)
    scale = max(float(np.linalg.norm(A0, 2)) ** 2, 1e-300)
    taus = (1e-2, 1e-4)
    if G0 is not None and nb:
        # G̃0 = D_r0⁻ᴴ G0 D_l0⁻¹ expressed in the Hermitian basis (least squares)
        Gt0 = np.linalg.inv(D_right).conj().T @ G0 @ np.linalg.inv(D_left)
        Bmat = np.concatenate([Bst.reshape(nb, -1).real, Bst.reshape(nb, -1).imag], axis=1).T
        rhs = np.concatenate([Gt0.ravel().real, Gt0.ravel().imag])
        g0 = np.linalg.lstsq(Bmat, rhs, rcond=None)[0]
        x0 = x.copy()
        x0[nth + nad :] = g0
        if lam_max(x0) < lam_max(x):
            x = x0
            taus = (1e-2, 1e-4)
    if npar:
        for tau in taus:
            t = tau * scale

            def fun(x: np.ndarray, t: float = t) -> tuple[float, np.ndarray]:
                try:
                    A, H, Gt, Tl, Tri = parts(x)
                    lam, V = np.linalg.eigh(H)
                except np.linalg.LinAlgError:
                    return np.inf, np.zeros_like(x)
                if lam[-1] < -scale:  # μ = 0 certified
                    return float(lam[-1]), np.zeros_like(x)
                w = np.exp((lam - lam[-1]) / t)
                p = w / w.sum()
                val = lam[-1] + t * np.log(w.sum())
                Vp = V * np.sqrt(p)[None, :]
                W = Vp @ Vp.conj().T  # gradient: Re tr(dH W)
                grad = np.empty_like(x)

                def dH_of(dA: np.ndarray) -> np.ndarray:
                    dH = dA.conj().T @ A + A.conj().T @ dA
                    if Gt is not None:
                        dH = dH + 1j * (Gt @ dA - dA.conj().T @ Gt.conj().T)
                    return dH

                Tli = np.linalg.inv(Tl) if nad else None
                for i in range(nth):  # dT T⁻¹ = P_i (left), Q_i (right)
                    dA = Pm[i][:, None] * A - A * Qm[i][None, :]
                    grad[i] = float(np.real(np.trace(dH_of(dA) @ W)))
                for j in range(nad):  # dA = (dT_l T_l⁻¹) A − A (dT_r T_r⁻¹)
                    dA = Ad_l[j] @ Tli @ A - A @ (Ad_r[j] @ Tri)
                    grad[nth + j] = float(np.real(np.trace(dH_of(dA) @ W)))
                for j in range(nb):
                    E = Bst[j]
                    dH = 1j * (E @ A - A.conj().T @ E.conj().T)
                    grad[nth + nad + j] = float(np.real(np.trace(dH @ W)))
                return float(val), grad

            res = minimize(
                fun,
                x,
                jac=True,
                method="BFGS",
                options={"maxiter": max_iter, "gtol": 1e-9 * scale},
            )
            if lam_max(res.x) <= lam_max(x):
                x = res.x
            if lam_max(x) < 0:
                break
    beta = float(np.sqrt(max(lam_max(x), 0.0)))
    Tl, Tr = transforms(x)
    Dl, Dr = Tl @ D_left, Tr @ D_right
    Gt = np.tensordot(x[nth + nad :], Bst, axes=1) if nb else np.zeros(bs.delta_shape, complex)
    G = Dr.conj().T @ Gt @ Dl
    return beta, Dl, Dr, G
