"""Polish of the mixed-μ D,G upper bound in the coordinates of the LMI (X = Dᴴ D, G).

The D,G bound (Fan, Tits & Doyle 1991, IEEE TAC 36(1), Thm. 3.3) certifies
μ(M) ≤ β when, for commuting X ≻ 0 and G (Hermitian, on the real blocks),

    Φ_t(X, G) = Mᴴ X_l M + j(G M − Mᴴ Gᴴ) − t X_r ≼ 0,   t = β².

The D,G descent of :mod:`muarc.robust.mu.dg` minimises the generalized eigenvalue
in the scaled coordinates
A = D_l M D_r⁻¹, which need D⁻¹: when the optimal X is singular (seen for
repeated real scalars: one eigenvalue of X_i → 0 at the optimum) the search
slows down before reaching it and stops up to ~1e-2 above the LMI optimum.
Here the generalized eigenvalue is lowered by a Dinkelbach iteration
(Crouzeix, Ferland & Schaible 1985, J. Optim. Theory Appl. 47(1)) that never
inverts X:

1. at fixed t_k minimise f(X, G) = λ_max(Φ_{t_k}(X, G)) over tr X = 1 — a
   convex function of (X, G); X_i = L_i L_iᴴ / τ (L_i lower triangular,
   τ = Σ ‖L_i‖_F², the Burer–Monteiro factorisation: X may become singular
   at finite L), smoothed by log-sum-exp and minimised by the batched BFGS;
2. t_{k+1} = min{t : Φ_t(X_k, G_k) ≼ 0} by bisection on the eigenvalues.

Each t_{k+1} is certified by its (X, G); t never increases.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.batched_bfgs import BfgsState, batched_bfgs

__all__ = ["polish_dg"]


class _GIndex(NamedTuple):
    """θ columns of one kind of G entry (p, q), its positions in G and its mirror (q, p),
    and the positions of Q = M W (n × m) its gradient reads."""

    cols: np.ndarray
    g_rows: np.ndarray
    g_cols: np.ndarray
    mirror_rows: np.ndarray
    mirror_cols: np.ndarray
    q_rows: np.ndarray
    q_cols: np.ndarray
    q_mirror_rows: np.ndarray
    q_mirror_cols: np.ndarray


class _XGParam:
    """θ → (L_i per block, G) with X_i = L_i L_iᴴ / τ; gradients from W = Σ w_j x_j x_jᴴ."""

    def __init__(self, bs: BlockStructure) -> None:
        self.bs = bs
        self.l_entries: list[tuple[int, str, int, int]] = []  # (block, kind, row, col)
        self.g_entries: list[tuple[int, str, int, int]] = []
        for i, b in enumerate(bs.blocks):
            k = b.rows if b.is_scalar else 1
            for p in range(k):
                self.l_entries.append((i, "d", p, p))
                for q in range(p):
                    self.l_entries.append((i, "re", p, q))
                    self.l_entries.append((i, "im", p, q))
            if b.is_real:
                for p in range(b.rows):
                    self.g_entries.append((i, "d", p, p))
                    for q in range(p):
                        self.g_entries.append((i, "re", p, q))
                        self.g_entries.append((i, "im", p, q))
        self.nl = len(self.l_entries)
        self.size = self.nl + len(self.g_entries)
        self._index()

    def _index(self) -> None:
        """θ columns and matrix positions of each kind of entry (one scatter per kind).

        Every position is written by one kind at a time, in the order of the entry
        lists (real part, then j times the imaginary part): the same numbers as the
        entry-by-entry loops.
        """
        bs = self.bs

        def columns(entries, block, kind, offset=0):
            sel = [(offset + j, p, q) for j, (i, k, p, q) in enumerate(entries)
                   if kind == k and block in (None, i)]  # fmt: skip
            return tuple(np.array([e[c] for e in sel], dtype=int) for c in range(3))

        kinds = ("d", "re", "im")
        self._l_idx = [
            {kind: columns(self.l_entries, i, kind) for kind in kinds} for i in range(bs.nblocks)
        ]
        si = np.array([bs.in_slices[i].start for i, *_ in self.g_entries], dtype=int)
        so = np.array([bs.out_slices[i].start for i, *_ in self.g_entries], dtype=int)
        self._g_idx: dict[str, _GIndex] = {}
        for kind in kinds:
            c, p, q = columns(self.g_entries, None, kind)
            r, o = si[c], so[c]
            self._g_idx[kind] = _GIndex(self.nl + c, r + p, o + q, r + q, o + p,
                                        o + q, r + p, o + p, r + q)  # fmt: skip

    def _block_sizes(self) -> list[int]:
        return [b.rows if b.is_scalar else 1 for b in self.bs.blocks]

    def factors(self, th: np.ndarray) -> list[np.ndarray]:
        """L_i (nw, k, k) lower triangular (k = 1 for full blocks)."""
        nw = th.shape[0]
        L = [np.zeros((nw, k, k), dtype=complex) for k in self._block_sizes()]
        for Li, idx in zip(L, self._l_idx, strict=True):
            c, p, _ = idx["d"]
            Li[:, p, p] = th[:, c]
            c, p, q = idx["re"]
            if c.size:
                Li[:, p, q] += th[:, c]
                c, p, q = idx["im"]
                Li[:, p, q] += 1j * th[:, c]
        return L

    def g_matrix(self, th: np.ndarray) -> np.ndarray:
        """G (nw, Σr, Σc), Hermitian k×k on each real block."""
        G = np.zeros((th.shape[0], *self.bs.delta_shape), dtype=complex)
        d, re, im = (self._g_idx[kind] for kind in ("d", "re", "im"))
        G[:, d.g_rows, d.g_cols] = th[:, d.cols]
        if re.cols.size:
            G[:, re.g_rows, re.g_cols] += th[:, re.cols]
            G[:, re.mirror_rows, re.mirror_cols] += th[:, re.cols]
            G[:, im.g_rows, im.g_cols] += 1j * th[:, im.cols]
            G[:, im.mirror_rows, im.mirror_cols] -= 1j * th[:, im.cols]
        return G

    def x_matrices(self, L: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """X_l (nw, n, n), X_r (nw, m, m) of the normalised X = L Lᴴ / τ, and τ (nw,)."""
        bs = self.bs
        nw = L[0].shape[0]
        n, m = bs.m_shape
        tau = sum(np.sum(np.abs(Li) ** 2, axis=(1, 2)) for Li in L)
        Xl = np.zeros((nw, n, n), dtype=complex)
        Xr = np.zeros((nw, m, m), dtype=complex)
        for b, Li, so, si in zip(bs.blocks, L, bs.out_slices, bs.in_slices, strict=True):
            A = Li @ Li.conj().transpose(0, 2, 1) / tau[:, None, None]
            if b.is_scalar:
                Xl[:, so, so] = A
                Xr[:, si, si] = A
            else:
                Xl[:, so, so] = A[:, :1, :1] * np.eye(b.cols)
                Xr[:, si, si] = A[:, :1, :1] * np.eye(b.rows)
        return Xl, Xr, tau

    def theta_from(self, L: list[np.ndarray], G: np.ndarray) -> np.ndarray:
        """Parameters of given lower-triangular L_i and G (inverse of factors/g_matrix)."""
        bs = self.bs
        th = np.zeros((G.shape[0], self.size))
        for j, (i, kind, p, q) in enumerate(self.l_entries):
            v = L[i][:, p, q]
            th[:, j] = v.real if kind in ("d", "re") else v.imag
        for j, (i, kind, p, q) in enumerate(self.g_entries):
            v = G[:, bs.in_slices[i].start + p, bs.out_slices[i].start + q]
            th[:, self.nl + j] = v.real if kind in ("d", "re") else v.imag
        return th

    def gradient(
        self, L: list[np.ndarray], tau: np.ndarray, P: np.ndarray, W: np.ndarray, Q: np.ndarray,
        t: np.ndarray,
    ) -> np.ndarray:  # fmt: skip
        """∂φ/∂θ with P = M W Mᴴ (n, n), W (m, m), Q = M W (n, m).

        dφ = Σ_i tr(C_i dX_i), C_i = P_ii − t W_ii (traces of them for full blocks);
        through X_i = L_i L_iᴴ/τ: ∂φ/∂L_i = 2 C_i L_i/τ − 2 s L_i/τ², s = Σ tr(C_i L_i L_iᴴ).
        G part: dφ = −2 Im tr(dG Q).
        """
        bs = self.bs
        C = []
        for b, so, si in zip(bs.blocks, bs.out_slices, bs.in_slices, strict=True):
            if b.is_scalar:
                C.append(P[:, so, so] - t[:, None, None] * W[:, si, si])
            else:
                c = np.einsum("wii->w", P[:, so, so]) - t * np.einsum("wii->w", W[:, si, si])
                C.append(c[:, None, None].astype(complex))
        s = sum(
            np.einsum("wij,wji->w", Ci, Li @ Li.conj().transpose(0, 2, 1)).real
            for Ci, Li in zip(C, L, strict=True)
        )
        Gam = [
            2.0 * (Ci @ Li) / tau[:, None, None] - 2.0 * (s / tau**2)[:, None, None] * Li
            for Ci, Li in zip(C, L, strict=True)
        ]
        g = np.zeros((P.shape[0], self.size))
        for Gi, idx in zip(Gam, self._l_idx, strict=True):
            for kind, (c, p, q) in idx.items():
                v = Gi[:, p, q]
                g[:, c] = v.imag if kind == "im" else v.real
        d, re, im = (self._g_idx[kind] for kind in ("d", "re", "im"))
        g[:, d.cols] = -2.0 * Q[:, d.q_rows, d.q_cols].imag
        q_re = Q[:, re.q_rows, re.q_cols] + Q[:, re.q_mirror_rows, re.q_mirror_cols]
        g[:, re.cols] = -2.0 * q_re.imag
        q_im = Q[:, im.q_rows, im.q_cols] - Q[:, im.q_mirror_rows, im.q_mirror_cols]
        g[:, im.cols] = -2.0 * q_im.real
        return g


def _phi(M: np.ndarray, Xl: np.ndarray, Xr: np.ndarray, G: np.ndarray, t: np.ndarray):
    """Φ_t = Mᴴ X_l M + j(G M − Mᴴ Gᴴ) − t X_r (Hermitian part)."""
    return _phi_at(_phi_base(M, Xl, G), Xr, t)


def _phi_base(M: np.ndarray, Xl: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Mᴴ X_l M + j(G M − Mᴴ Gᴴ): the part of Φ_t that does not depend on t."""
    MH = M.conj().transpose(0, 2, 1)
    GM = G @ M
    return MH @ Xl @ M + 1j * (GM - GM.conj().transpose(0, 2, 1))


def _phi_at(base: np.ndarray, Xr: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Φ_t from its t-free part (the searches over t reuse the products with M)."""
    F = base - t[:, None, None] * Xr
    return 0.5 * (F + F.conj().transpose(0, 2, 1))


def _evaluate(M, par: _XGParam, th, t, temp, need_grad):
    L = par.factors(th)
    Xl, Xr, tau = par.x_matrices(L)
    G = par.g_matrix(th)
    F = _phi(M, Xl, Xr, G, t)
    if need_grad:
        lam, V = np.linalg.eigh(F)
    else:
        lam = np.linalg.eigvalsh(F)
    lmax = lam[:, -1]
    with np.errstate(over="ignore", under="ignore"):
        z = np.exp((lam - lmax[:, None]) / temp[:, None])
    zs = z.sum(axis=1)
    phi = lmax + temp * np.log(zs)
    if not need_grad:
        return phi, lmax, None
    w = z / zs[:, None]
    W = np.einsum("wij,wj,wkj->wik", V, w, V.conj())
    Q = M @ W
    P = Q @ M.conj().transpose(0, 2, 1)
    return phi, lmax, par.gradient(L, tau, P, W, Q, t)


def _gevp_value(base, Xr, t_hi, n_bisect: int = 60) -> np.ndarray:
    """min{t ∈ [0, t_hi] : Φ_t ≼ 0} by bisection (t_hi itself must be feasible).

    ``base`` is the t-free part of Φ_t (:func:`_phi_base`).
    """
    lo = np.zeros_like(t_hi)
    hi = t_hi.copy()
    zero_ok = np.linalg.eigvalsh(_phi_at(base, Xr, lo))[:, -1] <= 0.0
    for _ in range(n_bisect):
        mid = 0.5 * (lo + hi)
        ok = np.linalg.eigvalsh(_phi_at(base, Xr, mid))[:, -1] <= 0.0
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    return np.where(zero_ok, 0.0, hi)


def polish_dg(
    M: np.ndarray,
    bs: BlockStructure,
    D_left: np.ndarray,
    D_right: np.ndarray,
    G: np.ndarray,
    upper: np.ndarray,
    tol: float = 1e-6,
    outer: int = 6,
    max_iter: int = 100,
    lift: float = 1e-3,
    stages: tuple[float, ...] = (1e-3, 1e-5, 1e-7),
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Certify and lower a D,G bound; returns (upper, D_left, D_right, G, changed).

    Parameters
    ----------
    M : (nw, n, m) stack (normalised, σ̄ ≈ 1).
    bs : block structure.
    D_left, D_right, G : a certificate of ``upper`` (original coordinates of M).
    upper : (nw,) bounds certified by it.
    tol : relative change of β² that ends the outer iteration.
    outer : Dinkelbach iterations.
    max_iter : BFGS iterations per smoothing stage of the inner problem.
    lift : relative shift of the starting X away from singular blocks.
    stages : smoothing temperatures of the inner problem, relative to t.

    The returned ``upper`` is what the returned (X ≻ 0, G) certify, checked by
    the eigenvalues of Φ in the coordinates of M — also where the given bound
    was slightly optimistic.  Improved scalings are normalised to ``d = 1`` on
    the last block (as in ``mu_upper``); ``changed`` flags the frequencies whose
    bound or scalings changed.

    Examples
    --------
    From the trivial certificate D = I, G = 0 of σ̄(M) = 1 to μ/σ̄ for one real
    repeated scalar and one complex scalar (``mussv`` gives μ = 1.3891371907 for
    this M, σ̄(M) = 3.4028035):

    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> bs = BlockStructure.from_matlab([[-2, 0], [1, 1]])
    >>> M = np.random.default_rng(23).standard_normal((1, 3, 3)).astype(complex)
    >>> M /= np.linalg.norm(M[0], 2)
    >>> eye = np.eye(3, dtype=complex)[None]
    >>> up, Dl, Dr, G, changed = polish_dg(M, bs, eye, eye, 0 * eye, np.ones(1))
    >>> round(float(up[0]), 5), bool(changed[0])
    (0.40823, True)
    """
    par = _XGParam(bs)
    # the value the given scalings certify in the coordinates of M: the search that
    # produced them evaluated D M D⁻¹, which loses accuracy when D is nearly singular
    # (seen: a bound 1.7e-4 below what its own scalings certify)
    t_given = np.asarray(upper, dtype=float) ** 2
    Xl_in = D_left.conj().transpose(0, 2, 1) @ D_left
    Xr_in = D_right.conj().transpose(0, 2, 1) @ D_right
    pos = t_given > 0
    t0 = t_given.copy()
    if pos.any():
        t0[pos], Xl_in[pos], Xr_in[pos] = _regularised_value(
            M[pos], Xl_in[pos], Xr_in[pos], G[pos], (0.0, 1e-12, 1e-10, 1e-8, 1e-6)
        )
    active = pos.copy()
    th = _start_theta(par, bs, D_left, G, lift)
    t = t0.copy()
    best_th = th.copy()
    for _ in range(outer):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        Mi, ti = M[idx], t[idx]
        state = BfgsState(
            th[idx].copy(), th[idx].copy(), np.full(idx.size, np.inf),
            np.zeros(idx.size, dtype=int), np.zeros(idx.size, dtype=bool),
        )  # fmt: skip
        for rel in stages:
            temp = rel * ti

            def fun(sub, x, need_grad, temp=temp, Mi=Mi, ti=ti):
                return _evaluate(Mi[sub], par, x, ti[sub], temp[sub], need_grad)

            state = batched_bfgs(fun, state, max_iter, ftol=1e-3 * rel * ti)
        cand = state.best_theta
        L = par.factors(cand)
        Xl, Xr, _ = par.x_matrices(L)
        Gc = par.g_matrix(cand)
        base = _phi_base(Mi, Xl, Gc)
        feasible = np.linalg.eigvalsh(_phi_at(base, Xr, ti))[:, -1] <= 0.0
        t_new = np.where(feasible, _gevp_value(base, Xr, ti), ti)
        better = t_new < ti
        th[idx[better]] = cand[better]
        best_th[idx[better]] = cand[better]
        gain = (ti - t_new) / np.maximum(ti, 1e-300)
        t[idx] = np.minimum(ti, t_new)
        active[idx[~better | (gain <= tol)]] = False
    # start from the honest value of the given scalings (D kept where no shift was needed)
    out_up = np.sqrt(t0)
    Dl, Dr, Gout = D_left.copy(), D_right.copy(), G.copy()
    shifted = pos & ~np.all(np.isclose(Xl_in, D_left.conj().transpose(0, 2, 1) @ D_left,
                                       rtol=0.0, atol=0.0), axis=(1, 2))  # fmt: skip
    Dl[shifted], Dr[shifted] = _sqrt_psd(Xl_in[shifted]), _sqrt_psd(Xr_in[shifted])
    k = np.nonzero(pos & (t < t0))[0]
    if k.size:
        # the iterate may have a singular X, which certifies nothing along its null
        # space (X = 0 "certifies" t = 0): return X + eps·I ≻ 0 (eps relative, the
        # shift is block structured), with the value that this X certifies
        Xl, Xr, _ = par.x_matrices(par.factors(best_th[k]))
        Gk = par.g_matrix(best_th[k])
        best_t, Xl, Xr = _regularised_value(M[k], Xl, Xr, Gk, (1e-12, 1e-10, 1e-8, 1e-6, 1e-4))
        ok = best_t < t0[k]
        k, best_t, Xl, Xr, Gk = k[ok], best_t[ok], Xl[ok], Xr[ok], Gk[ok]
        if k.size:
            # D_i = X_i^(1/2); normalise d_last = 1 (G scales like X)
            last = bs.blocks[-1]
            kl = last.rows if last.is_scalar else 1
            Xlast = Xl[:, bs.out_slices[-1], bs.out_slices[-1]][:, :kl, :kl]
            norm = np.abs(np.linalg.det(Xlast)) ** (1.0 / kl)
            Xl, Xr, Gk = (A / norm[:, None, None] for A in (Xl, Xr, Gk))
            Dl[k], Dr[k], Gout[k] = _sqrt_psd(Xl), _sqrt_psd(Xr), Gk
            out_up[k] = np.sqrt(best_t)
    changed = out_up != np.asarray(upper, dtype=float)
    return out_up, Dl, Dr, Gout, changed


def _start_theta(par: _XGParam, bs: BlockStructure, D_left, G, lift: float) -> np.ndarray:
    """Parameters of the start X_i = D_iᴴ D_i (+ lift·max eig) = L_i L_iᴴ, normalised by τ.

    L_i is the Cholesky factor; G scales like X.  The lift moves the start off the
    boundary X_i ≈ 0: there ∂f/∂L_i ∝ L_i ≈ 0 (Burer–Monteiro), and a block the
    D-search drove to ~0 could not come back although the optimum has it positive.
    """
    Xs = []
    for b, so in zip(bs.blocks, bs.out_slices, strict=True):
        Db = D_left[:, so, so]
        X = Db.conj().transpose(0, 2, 1) @ Db
        X = X if b.is_scalar else X[:, :1, :1]
        Xs.append(0.5 * (X + X.conj().transpose(0, 2, 1)))
    xmax = np.max([np.linalg.eigvalsh(X)[:, -1] for X in Xs], axis=0)
    L0 = [np.linalg.cholesky(X + (lift * xmax)[:, None, None] * np.eye(X.shape[-1])) for X in Xs]
    tau0 = sum(np.sum(np.abs(Li) ** 2, axis=(1, 2)) for Li in L0)
    rt = np.sqrt(tau0)[:, None, None]
    return par.theta_from([Li / rt for Li in L0], G / tau0[:, None, None])


def _regularised_value(M, Xl, Xr, G, eps_list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best certified t over X + eps·λ_max(X)·I, eps in ``eps_list``; (t, X_l, X_r) used."""
    n, m = Xl.shape[-1], Xr.shape[-1]
    xmax = np.linalg.eigvalsh(Xl)[:, -1]
    best_t = np.full(M.shape[0], np.inf)
    best_l, best_r = Xl.copy(), Xr.copy()
    for eps in eps_list:
        sh = (eps * xmax)[:, None, None]
        Xle, Xre = Xl + sh * np.eye(n), Xr + sh * np.eye(m)
        te = _certified_value(M, Xle, Xre, G)
        take = te < best_t
        best_t = np.where(take, te, best_t)
        best_l = np.where(take[:, None, None], Xle, best_l)
        best_r = np.where(take[:, None, None], Xre, best_r)
    return best_t, best_l, best_r


def _certified_value(M, Xl, Xr, G) -> np.ndarray:
    """Smallest t (found) with Φ_t(X, G) ≼ 0 verified by eigvalsh, for X_r ≻ 0 (else inf).

    The generalized eigenvalue λ_max(C⁻¹ F0 C⁻ᴴ), X_r = C Cᴴ, nudged up until
    the eigenvalue check passes in floating point.
    """
    base = _phi_base(M, Xl, G)
    F0 = _phi_at(base, Xr, np.zeros(M.shape[0]))
    try:
        C = np.linalg.cholesky(0.5 * (Xr + Xr.conj().transpose(0, 2, 1)))
    except np.linalg.LinAlgError:
        return np.full(M.shape[0], np.inf)
    Y = np.linalg.solve(C, F0)
    Z = np.linalg.solve(C, Y.conj().transpose(0, 2, 1)).conj().transpose(0, 2, 1)
    t = np.maximum(np.linalg.eigvalsh(0.5 * (Z + Z.conj().transpose(0, 2, 1)))[:, -1], 0.0)
    bump = 1e-13
    ok = np.zeros(M.shape[0], dtype=bool)
    for _ in range(45):
        ok = np.linalg.eigvalsh(_phi_at(base, Xr, t))[:, -1] <= 0.0
        if ok.all():
            break
        t = np.where(ok, t, t * (1.0 + bump) + 1e-300)
        bump *= 2.0
    return np.where(ok & np.isfinite(t), t, np.inf)


def _sqrt_psd(X: np.ndarray) -> np.ndarray:
    """Hermitian square root D of a PSD X (Dᴴ D = X), block structure preserved."""
    lam, V = np.linalg.eigh(0.5 * (X + X.conj().transpose(0, 2, 1)))
    return np.einsum("wij,wj,wkj->wik", V, np.sqrt(np.maximum(lam, 0.0)), V.conj())
