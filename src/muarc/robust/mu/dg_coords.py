"""Real coordinates of the D,G scalings of mixed μ (used by :mod:`muarc.robust.mu.dg`).

The D,G upper bound (Fan, Tits & Doyle 1991, IEEE TAC 36(1), Thm. 3.3)
β² = λ_max(Aᴴ X_l A + j(G A − Aᴴ Gᴴ), X_r) over block-diagonal X ≻ 0 commuting
with Δ and Hermitian G on the real blocks, evaluated with its log-sum-exp
smoothing and gradient for a whole stack of matrices at once.
"""

from __future__ import annotations

import numpy as np

from muarc.robust.blocks import BlockStructure

__all__ = ["DGParam", "ct", "sigma_max_stack"]


class DGParam:
    """Real coordinates of block-diagonal X = L Lᴴ (commuting with Δ) and of G.

    One log-scale per full or 1×1 block (X_i = e^θ I; the last such block fixed,
    the bound being scale invariant), a lower-triangular L_i (positive diagonal
    e^φ, complex below) per repeated scalar block (X_i = L_i L_iᴴ is any
    Hermitian positive definite k×k matrix), and a Hermitian G_i per real block
    (k² reals).  (X, G) ↦ λ_max(Aᴴ X_l A + j(G A − Aᴴ Gᴴ), X_r) is quasiconvex
    (a generalised eigenvalue of a pencil affine in X, G; Boyd & El Ghaoui 1993),
    so a descent method in these coordinates does not stall at spurious minima.
    The entries are scattered with precomputed flat indices (no per-call loops).

    Parameters
    ----------
    bs : BlockStructure
    polish_d : bool
        D coordinates too (False: G only, D fixed at I).

    Examples
    --------
    At x = 0 (X = I, G = 0) the value is σ̄(A)²:

    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.dg_coords import DGParam
    >>> par = DGParam(BlockStructure.from_matlab([[-1, 0], [1, 1]]), True)
    >>> A = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> par.size, round(float(par.value(A, np.zeros((1, par.size)), None)[0]), 4)
    (2, 6.25)
    """

    def __init__(self, bs: BlockStructure, polish_d: bool):
        n, m = bs.m_shape
        self.n, self.m = n, m
        blocks = bs.blocks
        simple = [i for i, b in enumerate(blocks) if not (b.is_scalar and b.rows > 1)]
        logs = simple[:-1] if polish_d else []
        reps = [i for i, b in enumerate(blocks) if b.is_scalar and b.rows > 1] if polish_d else []
        reals = [i for i, b in enumerate(blocks) if b.is_real]
        self.nl = len(logs)
        self.Pm = np.zeros((self.nl, n))
        self.Qm = np.zeros((self.nl, m))
        for j, i in enumerate(logs):
            self.Pm[j, bs.out_slices[i]] = 1.0
            self.Qm[j, bs.in_slices[i]] = 1.0
        off = self.nl
        # repeated blocks: diagonal (exp) and strict lower (re, im) entries of L_i
        d_l, d_r, d_p, o_l, o_r, o_re, o_im = [], [], [], [], [], [], []
        for i in reps:
            k, so, si = blocks[i].rows, bs.out_slices[i].start, bs.in_slices[i].start
            for a in range(k):
                d_l.append((so + a) * n + so + a)
                d_r.append((si + a) * m + si + a)
                d_p.append(off)
                off += 1
            for a in range(k):
                for b in range(a):
                    o_l.append((so + a) * n + so + b)
                    o_r.append((si + a) * m + si + b)
                    o_re.append(off)
                    o_im.append(off + 1)
                    off += 2
        # G (m × n, Δ layout): Hermitian k×k on each real block
        g_d, g_dp, g_lo, g_up, g_re, g_im = [], [], [], [], [], []
        for i in reals:
            k, si, so = blocks[i].rows, bs.in_slices[i].start, bs.out_slices[i].start
            for a in range(k):
                g_d.append((si + a) * n + so + a)
                g_dp.append(off)
                off += 1
            for a in range(k):
                for b in range(a):
                    g_lo.append((si + a) * n + so + b)
                    g_up.append((si + b) * n + so + a)
                    g_re.append(off)
                    g_im.append(off + 1)
                    off += 2
        arr = lambda v: np.asarray(v, dtype=int)  # noqa: E731
        self.d_l, self.d_r, self.d_p = arr(d_l), arr(d_r), arr(d_p)
        self.o_l, self.o_r, self.o_re, self.o_im = arr(o_l), arr(o_r), arr(o_re), arr(o_im)
        self.g_d, self.g_dp = arr(g_d), arr(g_dp)
        self.g_lo, self.g_up, self.g_re, self.g_im = arr(g_lo), arr(g_up), arr(g_re), arr(g_im)
        self.has_g = bool(reals)
        # no repeated-scalar coordinates: L_l, L_r are diagonal (row / column factors)
        self.diagonal = self.d_p.size == 0
        self.size = off
        # bounded log-scales keep X well conditioned (the optimum of a repeated real
        # block can lie at a singular X, where the whitening would lose digits):
        # x = b tanh(z / b) on these coordinates, z free
        self.bnd = np.full(off, np.inf)
        self.bnd[: self.nl] = 12.0
        self.bnd[self.d_p] = 5.0
        self.capped = np.isfinite(self.bnd)
        self._cap_idx = np.flatnonzero(self.capped)
        self._cap_b = self.bnd[self._cap_idx]
        # a contiguous run of bounded coordinates (no repeated blocks) is indexed by a
        # slice: the same entries, without the gather and scatter of fancy indexing
        ci = self._cap_idx
        if ci.size and np.array_equal(ci, np.arange(ci[0], ci[0] + ci.size)):
            self._cap_idx = slice(int(ci[0]), int(ci[0]) + ci.size)
        self._placements()

    def _placements(self) -> None:
        """0/±1/±j matrices that scatter the coordinates: one product per factor.

        flat L_l = [e_l, e_d, x] K_l with e_l the n diagonal log-scales and e_d the
        exponentiated diagonals of the repeated blocks (K_r likewise), flat G = x K_g.
        Every entry is one coordinate times 1 or j (exact), the call overhead of a
        scatter per kind of entry avoided.
        """
        n, m, nd, P = self.n, self.m, self.d_p.size, self.size

        def factor(k: int, d: np.ndarray, o: np.ndarray) -> np.ndarray:
            K = np.zeros((k + nd + P, k * k), complex)
            K[np.arange(k), np.arange(k) * (k + 1)] = 1.0
            K[d // (k + 1), d] = 0.0  # repeated blocks' diagonals: e_d instead
            K[k + np.arange(nd), d] = 1.0
            K[k + nd + self.o_re, o] = 1.0
            K[k + nd + self.o_im, o] = 1j
            return K

        self._Kl, self._Kr = factor(n, self.d_l, self.o_l), factor(m, self.d_r, self.o_r)
        Kg = np.zeros((P, m * n), complex)
        Kg[self.g_dp, self.g_d] = 1.0
        Kg[self.g_re, self.g_lo] = 1.0
        Kg[self.g_im, self.g_lo] = 1j
        Kg[self.g_re, self.g_up] = 1.0
        Kg[self.g_im, self.g_up] = -1j
        self._Kg = Kg

    def unpack(self, x: np.ndarray):
        """(L_l, L_r, G) of a stack x (N, P): X_l = L_l L_lᴴ, X_r = L_r L_rᴴ, G (N, m, n)."""
        N, n, m = x.shape[0], self.n, self.m
        el = np.exp(0.5 * (x[:, : self.nl] @ self.Pm)) if self.nl else np.ones((N, n))
        er = np.exp(0.5 * (x[:, : self.nl] @ self.Qm)) if self.nl else np.ones((N, m))
        e = np.exp(x[:, self.d_p])
        Ll = np.concatenate([el, e, x], axis=1) @ self._Kl
        Lr = np.concatenate([er, e, x], axis=1) @ self._Kr
        G = x @ self._Kg if self.has_g else np.zeros((N, m * n), complex)
        return Ll.reshape(N, n, n), Lr.reshape(N, m, m), G.reshape(N, m, n)

    def pack_g(self, G: np.ndarray, x: np.ndarray) -> np.ndarray:
        """x (N, P) with its G coordinates set from the Hermitian part of G (N, m, n)."""
        x = x.copy()
        Gf = np.asarray(G, complex).reshape(x.shape[0], -1)
        x[:, self.g_dp] = Gf[:, self.g_d].real
        if self.g_re.size:
            z = 0.5 * (Gf[:, self.g_lo] + Gf[:, self.g_up].conj())
            x[:, self.g_re], x[:, self.g_im] = z.real, z.imag
        return x

    def pencil(self, A0: np.ndarray, x: np.ndarray) -> tuple:
        """The whitened pencil H = L_r⁻¹ (Aᴴ X_l A + j(G A − Aᴴ Gᴴ)) L_r⁻ᴴ of a stack x.

        Returns (H, L_l, L_r, R) with R = L_r⁻¹ (L_l, L_r None and R the diagonal of
        L_r⁻¹ when the scalings are diagonal), what :meth:`value` needs of the point.
        """
        if self.diagonal:
            Ll = Lr = None
            el, ri, G = self._diagonal_factors(x)
            LA = el[:, :, None] * A0
        else:
            Ll, Lr, G = self.unpack(x)
            LA = ct(Ll) @ A0
        GA = G @ A0
        Aq = ct(LA) @ LA + 1j * (GA - ct(GA))
        if self.diagonal:
            H = (ri[:, :, None] * Aq) * ri[:, None, :]
            Ri = ri
        else:
            Ri = np.linalg.inv(Lr)
            H = Ri @ Aq @ ct(Ri)
        return 0.5 * (H + ct(H)), Ll, Lr, Ri

    def value(
        self,
        A0: np.ndarray,
        x: np.ndarray,
        t: np.ndarray | None,
        need_grad: bool = True,
        pencil: tuple | None = None,
    ):
        """λ_max per problem (t None), or (log-sum-exp at temperatures t, λ_max, gradient).

        ``need_grad`` False (a line-search trial): the gradient is None and only the
        eigenvalues of the pencil are computed.  ``pencil``: :meth:`pencil` of
        (A0, x) if the caller has it already.
        """
        H, Ll, Lr, Ri = self.pencil(A0, x) if pencil is None else pencil
        if t is None or not need_grad:
            lam = np.linalg.eigvalsh(H)
            if t is None:
                return lam[:, -1]
            V = None
        else:
            lam, V = np.linalg.eigh(H)
        top = lam[:, -1]
        t = np.asarray(t, float)[:, None]
        w = np.exp((lam - top[:, None]) / t)
        s = w.sum(axis=1)
        phi = top + t[:, 0] * np.log(s)
        if V is None:
            return phi, top, None
        return phi, top, self._gradient(A0, x, Ll, Lr, Ri, lam, V, w / s[:, None])

    def _diagonal_factors(self, x: np.ndarray):
        """(diag L_l, diag L_r⁻¹, G) of a stack x without repeated-scalar coordinates.

        The products with the diagonal L_l and L_r⁻¹ are the row and column factors
        they apply (the off-diagonal terms are exact zeros): the same numbers as the
        matrix products of :meth:`unpack`'s matrices, without building them.
        """
        N, n, m = x.shape[0], self.n, self.m
        if self.nl:
            el = np.exp(0.5 * (x[:, : self.nl] @ self.Pm))
            ri = 1.0 / np.exp(0.5 * (x[:, : self.nl] @ self.Qm))
        else:
            el, ri = np.ones((N, n)), np.ones((N, m))
        G = x @ self._Kg if self.has_g else np.zeros((N, m * n), complex)
        return el, ri, G.reshape(N, m, n)

    def _gradient(self, A0, x, Ll, Lr, Ri, lam, V, p) -> np.ndarray:
        """∂(log-sum-exp)/∂x from the eigenvectors V and the softmax weights p.

        ``Ri`` is L_r⁻¹, or the diagonal of it (N, m) when the scalings are diagonal.
        """
        # the X_r-normalised eigenvectors
        RV = Ri[:, :, None] * V if self.diagonal else ct(Ri) @ V
        RVh = ct(RV)
        Wh = (RV * p[:, None, :]) @ RVh
        N = x.shape[0]
        g = np.zeros((N, self.size))
        AW = A0 @ Wh  # shared by ∂/∂X_l and ∂/∂G
        if self.nl or self.d_p.size:
            Q = AW @ ct(A0)  # ∂/∂X_l = A0 Wh A0ᴴ; ∂/∂X_r is −Wl
            Wl = (RV * (p * lam)[:, None, :]) @ RVh
        if self.nl:
            dq = np.real(np.diagonal(Q, axis1=1, axis2=2))
            dw = np.real(np.diagonal(Wl, axis1=1, axis2=2))
            g[:, : self.nl] = np.exp(x[:, : self.nl]) * (dq @ self.Pm.T - dw @ self.Qm.T)
        if self.d_p.size:  # d(L Lᴴ) = dL Lᴴ + L dLᴴ: ∂/∂L = 2 (Lᴴ C)ᵀ
            Yl = 2.0 * (ct(Ll) @ Q).transpose(0, 2, 1).reshape(N, -1)
            Yr = -2.0 * (ct(Lr) @ Wl).transpose(0, 2, 1).reshape(N, -1)
            g[:, self.d_p] = np.real(Yl[:, self.d_l] + Yr[:, self.d_r]) * np.exp(x[:, self.d_p])
            if self.o_re.size:
                y = Yl[:, self.o_l] + Yr[:, self.o_r]
                g[:, self.o_re], g[:, self.o_im] = y.real, -y.imag
        if self.has_g:  # d = Re Σ dG_ab C_ab
            C = (2j * AW).transpose(0, 2, 1).reshape(N, -1)
            g[:, self.g_dp] = np.real(C[:, self.g_d])
            if self.g_re.size:
                lo, up = C[:, self.g_lo], C[:, self.g_up]
                g[:, self.g_re] = np.real(lo + up)
                g[:, self.g_im] = -np.imag(lo) + np.imag(up)
        return g

    def from_free(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """x(z) and dx/dz (the bounded coordinates through b tanh(z/b))."""
        x, dx = z.copy(), np.ones_like(z)
        c, b = self._cap_idx, self._cap_b
        th = np.tanh(z[:, c] / b)
        x[:, c] = b * th
        dx[:, c] = 1.0 - th * th
        return x, dx

    def to_free(self, x: np.ndarray) -> np.ndarray:
        z = x.copy()
        b = self.bnd[self.capped]
        z[:, self.capped] = b * np.arctanh(np.clip(x[:, self.capped] / b, -0.999999, 0.999999))
        return z


def ct(a: np.ndarray) -> np.ndarray:
    """Conjugate transpose of the last two axes.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.mu.dg_coords import ct
    >>> ct(np.array([[1j, 2.0], [0.0, 3.0]])).imag.tolist()
    [[-1.0, -0.0], [-0.0, -0.0]]
    """
    return a.conj().swapaxes(-1, -2)


def sigma_max_stack(a: np.ndarray) -> np.ndarray:
    """Largest singular value of each matrix of a stack ``a`` (..., n, m), n, m ≥ 1.

    Parameters
    ----------
    a : ndarray
        Matrices in the last two axes.

    Returns
    -------
    ndarray
        Shape ``a.shape[:-2]`` (a 0-d array for one matrix).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.mu.dg_coords import sigma_max_stack
    >>> sigma_max_stack(np.array([[[3.0, 0.0], [0.0, 1.0]], [[0.0, 2.0], [0.0, 0.0]]])).tolist()
    [3.0, 2.0]
    """
    # LAPACK returns the singular values in descending order: the first is the largest
    return np.linalg.svd(a, compute_uv=False)[..., 0]
