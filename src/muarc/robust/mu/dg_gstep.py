"""The D-G-K driver's G step: a local polish of a complex D-scaling by G and D.

:func:`g_step_bound` improves a complex D (from ``mussv``) by the convex
minimisation over G and a local polish of D, in additive coordinates relative
to the starting D (scipy BFGS, Wolfe line search).  It stays close to the
start, which keeps the scalings smooth across frequency for the rational fits
of :mod:`muarc.robust.dk.dgk_scaling`; the global descent of
:func:`muarc.robust.mu.dg.dg_upper_bound` (used by the analyses) moves further
in its log/Cholesky coordinates and its scalings can jump between near-optimal
points, which a low-order fit cannot follow.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

from muarc.robust.blocks import BlockStructure

__all__ = ["g_step_bound"]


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
    warm start for G, kept if it lowers the bound of the start; the polish then
    runs at the sharper temperature only (1e-4 of λ_max; else 1e-2, then 1e-4).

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
    >>> from muarc.robust.mu.dg_gstep import g_step_bound
    >>> M, D = np.array([[1.0, 2.0], [0.5, 1.0]]), np.diag([0.5, 1.0])
    >>> beta, Dl, Dr, G = g_step_bound(M, D, D, BlockStructure.from_matlab([[-1, 0], [1, 1]]))
    >>> round(beta, 4)
    2.0
    """
    M = np.asarray(M, dtype=complex)
    pb = _GStepProblem(D_left @ M @ np.linalg.inv(D_right), bs, polish_d)
    x = np.zeros(pb.npar)
    lam = pb.lam_max(x)  # λ_max at the current x, kept in step with it
    taus = (1e-2, 1e-4)
    if G0 is not None and pb.nb:
        x0 = pb.warm_g(G0, D_left, D_right)
        lam0 = pb.lam_max(x0)
        if lam0 < lam:
            # the start is a D,G point already: only the sharper temperature
            x, lam = x0, lam0
            taus = (1e-4,)
    if pb.npar:
        for tau in taus:
            res = minimize(
                pb.smoothed,
                x,
                args=(tau * pb.scale,),
                jac=True,
                method="BFGS",
                options={"maxiter": max_iter, "gtol": 1e-9 * pb.scale},
            )
            lam_res = pb.lam_max(res.x)
            if lam_res <= lam:
                x, lam = res.x, lam_res
            if lam < 0:
                break
    beta = float(np.sqrt(max(lam, 0.0)))
    Tl, Tr = pb.transforms(x)
    Dl, Dr = Tl @ D_left, Tr @ D_right
    Gt = pb.g_tilde(x)
    Gt = np.zeros(bs.delta_shape, complex) if Gt is None else Gt
    G = Dr.conj().T @ Gt @ Dl
    return beta, Dl, Dr, G


class _GStepProblem:
    """λ_max(AᴴA + j(G̃A − AᴴG̃ᴴ)), A = T_l A0 T_r⁻¹, and its smoothing over x = (θ, D, G̃).

    x holds the block log-scales θ, the additive changes of the repeated blocks'
    D and the coordinates of G̃ in the Hermitian basis (:func:`_g_basis`).
    """

    def __init__(self, A0: np.ndarray, bs: BlockStructure, polish_d: bool) -> None:
        self.A0 = A0
        n, m = A0.shape
        self.n, self.m = n, m
        basis = _g_basis(bs)
        self.nb = len(basis)
        self.Bst = np.array(basis) if self.nb else np.zeros((0, *bs.delta_shape), complex)
        self.delta_shape = bs.delta_shape
        # G̃(x) is evaluated at every BFGS step: the (nb, Σr·Σc) matrix that
        # np.tensordot(x, Bst, axes=1) would reshape Bst to, and the G̃ basis's ᴴ, made once
        self.B2 = self.Bst.reshape(self.nb, int(np.prod(bs.delta_shape)))
        self.BstH = [E.conj().T for E in self.Bst]
        logs, adds = ([], []) if not polish_d else _d_generators(bs)[:2]
        self.nth, self.nad = len(logs), len(adds)
        self.Pm = np.array([p for p, _ in logs]) if self.nth else np.zeros((0, n))
        self.Qm = np.array([q for _, q in logs]) if self.nth else np.zeros((0, m))
        self.Ad_l = np.array([a for a, _ in adds]) if self.nad else np.zeros((0, n, n), complex)
        self.Ad_r = np.array([b for _, b in adds]) if self.nad else np.zeros((0, m, m), complex)
        self.npar = self.nth + self.nad + self.nb
        self.scale = max(float(np.linalg.norm(A0, 2)) ** 2, 1e-300)

    def transforms(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """T_l, T_r of x (block-diagonal, commuting with Δ)."""
        nth, nad = self.nth, self.nad
        el = np.exp(x[:nth] @ self.Pm) if nth else np.ones(self.n)
        er = np.exp(x[:nth] @ self.Qm) if nth else np.ones(self.m)
        Tl = np.diag(el).astype(complex)
        Tr = np.diag(er).astype(complex)
        if nad:
            Tl = Tl + np.tensordot(x[nth : nth + nad], self.Ad_l, axes=1)
            Tr = Tr + np.tensordot(x[nth : nth + nad], self.Ad_r, axes=1)
        return Tl, Tr

    def g_tilde(self, x: np.ndarray) -> np.ndarray | None:
        """G̃ of x (None without real blocks)."""
        if not self.nb:
            return None
        return np.dot(x[None, self.nth + self.nad :], self.B2).reshape(self.delta_shape)

    def parts(self, x: np.ndarray):
        """(A, H, G̃, T_l, T_r⁻¹, Aᴴ) at x, H the Hermitian matrix whose λ_max is the bound²."""
        Tl, Tr = self.transforms(x)
        Tri = np.linalg.inv(Tr)
        A = Tl @ self.A0 @ Tri
        Ah = A.conj().T
        Gt = self.g_tilde(x)
        H = Ah @ A
        if Gt is not None:
            H = H + 1j * (Gt @ A - Ah @ Gt.conj().T)
        return A, 0.5 * (H + H.conj().T), Gt, Tl, Tri, Ah

    def lam_max(self, x: np.ndarray) -> float:
        try:
            return float(np.linalg.eigvalsh(self.parts(x)[1])[-1])
        except np.linalg.LinAlgError:
            return np.inf

    def warm_g(self, G0: np.ndarray, D_left: np.ndarray, D_right: np.ndarray) -> np.ndarray:
        """x with no D change and G̃0 = D_r0⁻ᴴ G0 D_l0⁻¹ in the Hermitian basis (least squares)."""
        nb, Bst = self.nb, self.Bst
        Gt0 = np.linalg.inv(D_right).conj().T @ G0 @ np.linalg.inv(D_left)
        Bmat = np.concatenate([Bst.reshape(nb, -1).real, Bst.reshape(nb, -1).imag], axis=1).T
        rhs = np.concatenate([Gt0.ravel().real, Gt0.ravel().imag])
        x0 = np.zeros(self.npar)
        x0[self.nth + self.nad :] = np.linalg.lstsq(Bmat, rhs, rcond=None)[0]
        return x0

    def smoothed(self, x: np.ndarray, t: float) -> tuple[float, np.ndarray]:
        """Log-sum-exp of the eigenvalues of H at temperature t, and its gradient."""
        try:
            A, H, Gt, Tl, Tri, Ah = self.parts(x)
            lam, V = np.linalg.eigh(H)
        except np.linalg.LinAlgError:
            return np.inf, np.zeros_like(x)
        if lam[-1] < -self.scale:  # μ = 0 certified
            return float(lam[-1]), np.zeros_like(x)
        w = np.exp((lam - lam[-1]) / t)
        p = w / w.sum()
        val = lam[-1] + t * np.log(w.sum())
        Vp = V * np.sqrt(p)[None, :]
        W = Vp @ Vp.conj().T  # gradient: Re tr(dH W)
        return float(val), self._gradient(x, A, Ah, Gt, Tl, Tri, W)

    def _gradient(self, x, A, Ah, Gt, Tl, Tri, W) -> np.ndarray:
        nth, nad = self.nth, self.nad
        grad = np.empty_like(x)
        Gth = None if Gt is None else Gt.conj().T

        def dH_of(dA: np.ndarray) -> np.ndarray:
            dAh = dA.conj().T
            dH = dAh @ A + Ah @ dA
            if Gt is not None:
                dH = dH + 1j * (Gt @ dA - dAh @ Gth)
            return dH

        Tli = np.linalg.inv(Tl) if nad else None
        for i in range(nth):  # dT T⁻¹ = P_i (left), Q_i (right)
            dA = self.Pm[i][:, None] * A - A * self.Qm[i][None, :]
            grad[i] = (dH_of(dA) @ W).trace().real
        for j in range(nad):  # dA = (dT_l T_l⁻¹) A − A (dT_r T_r⁻¹)
            dA = self.Ad_l[j] @ Tli @ A - A @ (self.Ad_r[j] @ Tri)
            grad[nth + j] = (dH_of(dA) @ W).trace().real
        for j in range(self.nb):
            dH = 1j * (self.Bst[j] @ A - Ah @ self.BstH[j])
            grad[nth + nad + j] = (dH @ W).trace().real
        return grad
