"""Complex μ upper bound: min over D of σ̄(D_l M D_r⁻¹), batched over frequencies.

Scalings (Doyle 1982; Packard & Doyle 1993, Automatica 29(1), §9): for a full
block Δ_i (r_i×c_i) the commuting scaling is d_i·I_{c_i} on the output side of
M and d_i·I_{r_i} on the input side; for a repeated scalar block it is any
nonsingular D_i ∈ C^{k×k} on both sides.  Then
μ(M) ≤ inf_D σ̄(D_l M D_r⁻¹).

Algorithm (all frequencies at once, numpy batched linear algebra):

1. Osborne balancing of the block-norm matrix (minimises the Frobenius norm of
   D_l M D_r⁻¹ over log d; a convex log-sum-exp problem) as initialisation.
2. Two blocks with one scalar scaling each: log σ̄(e^X M e^{-X}) is convex in
   X diagonal (Sezginer & Overton 1990), so a safeguarded Newton search on the
   single free log d (derivatives from the eigen-decomposition of AᴴA, a step
   to the crossing of the top two singular values where they meet at a kink)
   gives the exact minimum; a golden-section search takes over where it does
   not converge (e.g. an infimum at d → 0 or ∞).
3. Otherwise: BFGS on the smooth Schatten-p surrogate
   φ_p = log σ̄ + (1/2p) log Σ_j (σ_j/σ̄)^{2p}, with p continued upwards
   (φ_p − log σ̄ ≤ log(n)/2p); the smallest σ̄ met is returned.  Repeated
   scalar blocks use D_i = e^{s_i} exp(S_i), S_i Hermitian with S_i[0, 0] = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.batched_bfgs import BfgsState, batched_bfgs
from muarc.robust.mu.dg_coords import sigma_max_stack as _sigma_max

__all__ = ["ComplexUpperResult", "complex_upper_bound", "osborne_log_scales", "unit_scale"]

_GOLD = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class ComplexUpperResult:
    """Batched complex upper bound (all arrays have leading dimension nw)."""

    upper: np.ndarray  # (nw,)
    d_scales: np.ndarray  # (nw, nblocks), last block = 1
    D_left: np.ndarray  # (nw, n, n)
    D_right: np.ndarray  # (nw, m, m)
    iterations: np.ndarray  # (nw,) int
    converged: np.ndarray  # (nw,) bool
    method: str
    # (nw, m) D_r⁻¹ v of the top right singular vector v of D_l M D_r⁻¹ (a start of the
    # power iteration), NaN rows where not kept; None when the solver keeps none
    input_vector: np.ndarray | None = None


def osborne_log_scales(M: np.ndarray, bs: BlockStructure, sweeps: int = 8) -> np.ndarray:
    """Log scalings s (nw, nblocks), s_last = 0, from Osborne balancing of block norms.

    Minimises Σ_ij e^{2(s_i − s_j)} ‖M_ij‖_F² by exact coordinate steps
    e^{4 s_i} = Σ_j e^{2 s_j} B_ji² / Σ_j e^{−2 s_j} B_ij²  (j ≠ i).

    Parameters
    ----------
    M : ndarray
        Stack (nw, n, m).
    bs : BlockStructure
        Block structure.
    sweeps : int
        Balancing sweeps.

    Returns
    -------
    ndarray
        Natural-log scalings, shape (nw, nblocks).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.upper import osborne_log_scales
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> osborne_log_scales(M, BlockStructure.from_matlab([[1, 1], [1, 1]])).round(4).tolist()
    [[-0.6931, 0.0]]
    """
    nw = M.shape[0]
    nb = bs.nblocks
    B2 = np.empty((nw, nb, nb))
    for i, so in enumerate(bs.out_slices):
        for j, si in enumerate(bs.in_slices):
            B2[:, i, j] = np.sum(np.abs(M[:, so, si]) ** 2, axis=(1, 2))
    floor = 1e-14 * np.maximum(B2.reshape(nw, -1).max(axis=1), 1e-300)
    B2 = B2 + floor[:, None, None]
    s = np.zeros((nw, nb))
    off = ~np.eye(nb, dtype=bool)
    # two blocks: φ depends on s_0 − s_1 only, so one coordinate step is exact
    for _ in range(sweeps if nb > 2 else nb - 1):
        for i in range(nb):
            w = off[i]
            num = np.sum(np.exp(2 * s[:, w]) * B2[:, w, i], axis=1)
            den = np.sum(np.exp(-2 * s[:, w]) * B2[:, i, w], axis=1)
            s[:, i] = 0.25 * np.log(num / den)
    s -= s[:, -1:]
    return np.clip(s, -30.0, 30.0)


# --------------------------------------------------------------------------
# parameterisation of the scalings
# --------------------------------------------------------------------------
def spectral_derivative(lam, V, C, f, df) -> np.ndarray:
    """Directional derivative of ``S -> V f(diag lam) V^H`` along Hermitian ``C``.

    Daleckii-Krein formula for a Hermitian ``S = V diag(lam) V^H`` (batched):
    ``V (F o V^H C V) V^H`` with ``F_ab = (f(a) - f(b))/(a - b)``, and
    ``F_ab = df((a + b)/2)`` where ``a ~ b``.
    """
    la, lb = lam[:, :, None], lam[:, None, :]
    diff = la - lb
    close = np.abs(diff) < 1e-9
    F = np.where(close, df(0.5 * (la + lb)), (f(la) - f(lb)) / np.where(close, 1.0, diff))
    Vh = V.conj().transpose(0, 2, 1)
    return V @ (F * (Vh @ C @ V)) @ Vh


class _Param:
    """θ → (D_left, D_right) and the gradient map for the log σ_j."""

    def __init__(self, bs: BlockStructure) -> None:
        self.bs = bs
        self.entries: list[tuple[int, str, int, int]] = []  # (block, kind, row, col)
        nb = bs.nblocks
        for i, b in enumerate(bs.blocks):
            if i < nb - 1:
                self.entries.append((i, "s", 0, 0))
            if b.is_scalar and b.rows > 1:
                k = b.rows
                for j in range(1, k):
                    self.entries.append((i, "l", j, j))
                for j in range(k):
                    for col in range(j):
                        self.entries.append((i, "re", j, col))
                        self.entries.append((i, "im", j, col))
        self.size = len(self.entries)
        # without repeated scalars D_l, D_r are diagonal: (θ column, block) of each log-scale
        self.diagonal = not bs.has_repeated_scalar
        self._s_cols = [k for k, e in enumerate(self.entries) if e[1] == "s"]
        self._s_blocks = [e[0] for e in self.entries if e[1] == "s"]
        self._out_index, self._in_index = bs.out_index, bs.in_index
        # per repeated scalar block: θ columns and positions of the entries of S_i
        self._herm: list[tuple[int, int, tuple[np.ndarray, ...]]] = []
        for i, b in enumerate(bs.blocks):
            if not (b.is_scalar and b.rows > 1):
                continue
            cols = {kind: [] for kind in ("l", "re", "im")}
            rows = {kind: [] for kind in ("l", "re", "im")}
            for k, (j, kind, r, c) in enumerate(self.entries):
                if j == i and kind != "s":
                    cols[kind].append(k)
                    rows[kind].append((r, c))
            lr = np.array([r for r, _ in rows["l"]], dtype=int)
            rr = np.array([r for r, _ in rows["re"]], dtype=int)
            rc = np.array([c for _, c in rows["re"]], dtype=int)
            idx = (np.array(cols["l"], int), lr, np.array(cols["re"], int),
                   np.array(cols["im"], int), rr, rc)  # fmt: skip
            self._herm.append((i, b.rows, idx))

    def scaled(self, M: np.ndarray, th: np.ndarray, mats: list | None = None) -> np.ndarray:
        """D_l M D_r⁻¹ for a stack M (nw, n, m).

        Diagonal scalings are applied as row and column factors: the same products as
        the matrix products with the diagonal D_l and D_r⁻¹ (the off-diagonal terms are
        exact zeros), without building the matrices.  ``mats`` are the
        :meth:`block_mats` of ``th`` when the caller has them already.
        """
        if not self.diagonal:
            Dl, _, Dri, _ = self.matrices(th, mats, need_right=False)
            return Dl @ M @ Dri
        e = np.ones((th.shape[0], self.bs.nblocks))
        e[:, self._s_blocks] = np.exp(th[:, self._s_cols])
        left = e[:, self._out_index]
        right = 1.0 / e[:, self._in_index]
        return (left[:, :, None] * M) * right[:, None, :]

    def initial(self, s0: np.ndarray) -> np.ndarray:
        th = np.zeros((s0.shape[0], self.size))
        for k, (i, kind, _, _) in enumerate(self.entries):
            if kind == "s":
                th[:, k] = s0[:, i]
        return th

    def block_mats(self, th: np.ndarray) -> list[list]:
        """Per block: [s_i (nw,), L_i, (λ, V)]: for repeated scalars L_i = exp(S_i) with
        S_i Hermitian, S_i[0, 0] = 0 (eigen-decomposition S_i = V diag(λ) Vᴴ kept for
        the gradient); L_i = None for full blocks."""
        nw = th.shape[0]
        out: list[list] = [[np.zeros(nw), None, None] for _ in self.bs.blocks]
        for k, i in zip(self._s_cols, self._s_blocks, strict=True):
            out[i][0] = th[:, k]
        for i, k, (l_cols, lr, re_cols, im_cols, rr, rc) in self._herm:
            # each entry of S_i is written once per kind (the real part, then j times the
            # imaginary part), so the scatter per kind adds the same numbers in the same order
            S = np.zeros((nw, k, k), dtype=complex)
            S[:, lr, lr] = th[:, l_cols]
            S[:, rr, rc] += th[:, re_cols]
            S[:, rc, rr] += th[:, re_cols]
            S[:, rr, rc] += 1j * th[:, im_cols]
            S[:, rc, rr] -= 1j * th[:, im_cols]
            lam, V = np.linalg.eigh(S)
            out[i][1] = np.einsum("wij,wj,wkj->wik", V, np.exp(lam), V.conj())
            out[i][2] = (lam, V)
        return out

    def matrices(
        self, th: np.ndarray, mats: list | None = None, need_right: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None]:
        """D_l (nw,n,n), D_r (nw,m,m), D_r⁻¹, d_scales (nw,nb) with d_last = 1.

        ``mats`` are the :meth:`block_mats` of ``th`` if known; with ``need_right``
        False only D_l and D_r⁻¹ are built (the scaled matrix needs no more) and
        D_r, d_scales are None.
        """
        bs = self.bs
        nw = th.shape[0]
        n, m = bs.m_shape
        Dl = np.zeros((nw, n, n), dtype=complex)
        Dr = np.zeros((nw, m, m), dtype=complex) if need_right else None
        Dri = np.zeros((nw, m, m), dtype=complex)
        logd = np.zeros((nw, bs.nblocks))
        mats = self.block_mats(th) if mats is None else mats
        for i, ((s, L, eig), so, si) in enumerate(
            zip(mats, bs.out_slices, bs.in_slices, strict=True)
        ):
            e = np.exp(s)[:, None, None]
            if L is None:
                Dl[:, so, so] = e * np.eye(so.stop - so.start)
                Dri[:, si, si] = np.eye(si.stop - si.start) / e
                if need_right:
                    Dr[:, si, si] = e * np.eye(si.stop - si.start)
                    logd[:, i] = s
            else:
                Dl[:, so, so] = e * L
                Dri[:, si, si] = np.linalg.inv(L) / e
                if need_right:
                    Dr[:, si, si] = e * L
                    logd[:, i] = s + np.mean(eig[0], axis=1)  # log|det D_i|^(1/k)
        if not need_right:
            return Dl, None, Dri, None
        logd -= logd[:, -1:]
        return Dl, Dr, Dri, np.exp(logd)

    def gradient(
        self, th: np.ndarray, Pu: np.ndarray, Pv: np.ndarray, mats: list | None = None
    ) -> np.ndarray:
        """∂φ/∂θ given Pu = U W Uᴴ (output side) and Pv = V W Vᴴ (input side).

        d log σ_j = Re tr(E u_j u_jᴴ) − Re tr(F v_j v_jᴴ), E = dD_l D_l⁻¹, F = dD_r D_r⁻¹.
        ``mats`` are the :meth:`block_mats` of ``th`` if known.
        """
        bs = self.bs
        g = np.zeros_like(th)
        # the log-scale entries need only traces: the block matrices only for L_i
        if not self.diagonal and mats is None:
            mats = self.block_mats(th)
        R_cache: dict[int, np.ndarray] = {}
        for k, (i, kind, r, c) in enumerate(self.entries):
            so, si = bs.out_slices[i], bs.in_slices[i]
            if kind == "s":
                tu = np.einsum("wii->w", Pu[:, so, so]).real
                tv = np.einsum("wii->w", Pv[:, si, si]).real
                g[:, k] = tu - tv
                continue
            if i not in R_cache:
                # dφ = Re tr(dL L⁻¹ Q); through L = exp(S) (Daleckii–Krein):
                # ∂φ/∂S = V (F ∘ Vᴴ C_h V) Vᴴ, C = L⁻¹ Q, F_ab = (e^a − e^b)/(a − b)
                Q = Pu[:, so, so] - Pv[:, si, si]
                C = np.linalg.solve(mats[i][1], Q)
                Ch = 0.5 * (C + C.conj().transpose(0, 2, 1))
                lam, V = mats[i][2]
                R_cache[i] = spectral_derivative(lam, V, Ch, np.exp, np.exp)
            R = R_cache[i]
            if kind == "l":
                g[:, k] = R[:, r, r].real
            elif kind == "re":
                g[:, k] = (R[:, c, r] + R[:, r, c]).real
            else:
                g[:, k] = (1j * (R[:, c, r] - R[:, r, c])).real
        return g


# --------------------------------------------------------------------------
# solvers
# --------------------------------------------------------------------------
def _golden_two_blocks(
    M: np.ndarray, bs: BlockStructure, s0: np.ndarray, tol: float, width: float = 15.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact minimum over the single free log d (two one-parameter blocks)."""
    mask_out = (bs.out_index == 0).astype(float)
    mask_in = (bs.in_index == 0).astype(float)

    def f(s: np.ndarray) -> np.ndarray:
        e = np.exp(s)[:, None]
        left = 1.0 + (e - 1.0) * mask_out[None, :]
        right = 1.0 + (1.0 / e - 1.0) * mask_in[None, :]
        return _sigma_max(left[:, :, None] * M * right[:, None, :])

    a = s0 - width
    b = s0 + width
    c = b - _GOLD * (b - a)
    d = a + _GOLD * (b - a)
    fc, fd = f(c), f(d)
    # interval shrinks by 0.618 per step; stop at |b − a| ≤ tol (log d units).
    nit = int(np.ceil(np.log(tol / (2 * width)) / np.log(_GOLD)))
    for _ in range(nit):
        left_better = fc < fd
        b = np.where(left_better, d, b)
        a = np.where(left_better, a, c)
        new_c = b - _GOLD * (b - a)
        new_d = a + _GOLD * (b - a)
        # reuse the kept interior point, evaluate one new point per frequency
        c_next = np.where(left_better, new_c, d)
        d_next = np.where(left_better, c, new_d)
        fnew = f(np.where(left_better, c_next, d_next))
        fc, fd = np.where(left_better, fnew, fd), np.where(left_better, fc, fnew)
        c, d = c_next, d_next
    s = np.where(fc < fd, c, d)
    val = np.minimum(fc, fd)
    sigma_m = _sigma_max(M)
    worse = sigma_m < val  # never return more than σ̄(M)
    s = np.where(worse, 0.0, s)
    val = np.where(worse, sigma_m, val)
    return s, val, np.full(M.shape[0], nit)


def _two_block_models(
    M: np.ndarray, mo: np.ndarray, mi: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, ...]:
    """Local models of φ(x) = log σ̄(e^{xE} M e^{−xF}) for the Newton search.

    E = diag(mo), F = diag(mi) are the 0/1 masks of the first block.  With
    H = AᴴA = V Λ Vᴴ (top eigenpair t, runner-up r) and A' = EA − AF:
    H' = 2K − (FH + HF), K = AᴴEA, and in the eigenbasis (P = VᴴFV, K̃ = VᴴKV)
    W = VᴴH'V = 2K̃ − P∘(λ_a + λ_b); λ_t' = W_tt and, by second-order
    perturbation theory, λ_t'' = (VᴴH''V)_tt + 2 Σ_k |W_kt|² / (λ_t − λ_k) with
    VᴴH''V = 4K̃ − 2(PK̃ + K̃P) − (PW + WP).  φ_j = ½ log λ_j, φ_j' = ½ λ_j'/λ_j.

    Returns (φ_t, φ_t', φ_t'', φ_r, φ_r', top eigenvector v_t, right scaling).
    """
    e = np.exp(x)[:, None]
    left = 1.0 + (e - 1.0) * mo[None, :]
    right = 1.0 + (1.0 / e - 1.0) * mi[None, :]
    A = left[:, :, None] * M * right[:, None, :]
    lam, V = np.linalg.eigh(A.conj().transpose(0, 2, 1) @ A)
    lam = np.maximum(lam, 1e-300)
    AV = A @ V
    EAV = AV * mo[None, :, None]
    Kt = EAV.conj().transpose(0, 2, 1) @ EAV
    P = (V.conj() * mi[None, :, None]).transpose(0, 2, 1) @ V
    W = 2.0 * Kt - P * (lam[:, :, None] + lam[:, None, :])
    t = -1
    PK = np.einsum("ij,ij->i", P[:, t, :], Kt[:, :, t]).real
    PW = np.einsum("ij,ij->i", P[:, t, :], W[:, :, t]).real
    h2 = 4.0 * Kt[:, t, t].real - 4.0 * PK - 2.0 * PW
    gap = lam[:, t, None] - lam[:, :t]
    coup = np.abs(W[:, :t, t]) ** 2 / np.maximum(gap, 1e-15 * lam[:, t, None])
    d1 = W[:, t, t].real / lam[:, t]
    d2 = (h2 + 2.0 * coup.sum(axis=1)) / lam[:, t]
    phi = 0.5 * np.log(lam)
    g_r = 0.5 * W[:, t - 1, t - 1].real / lam[:, t - 1]
    return phi[:, t], 0.5 * d1, 0.5 * (d2 - d1**2), phi[:, t - 1], g_r, V[:, :, t], right


def _newton_two_blocks(
    M: np.ndarray, bs: BlockStructure, s0: np.ndarray, tol: float, width: float = 15.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Minimum of the convex φ(x) = log σ̄(D M D⁻¹) over the single free log d.

    Safeguarded Newton iteration from the Osborne scaling ``s0``, batched over the
    frequencies still running.  Two local models are used (Sezginer & Overton 1990
    for convexity): the quadratic model of the top branch φ_t (Newton step), and
    the crossing of the linearised top two branches (the step to a kink where
    σ_1 = σ_2); the shorter step in the descent direction is taken.  A bracket
    [lo, hi] kept from the sign of φ' (convexity) bisects any step that leaves it.
    Iterates stop when the step is below 1e-4·tol (log d units); frequencies not
    converged in 40 steps are returned with ``converged`` False.

    Returns log d (nw,), the search value φ (nw,), evaluations (nw,), converged
    (nw,) and the top right singular vector mapped back, D_r⁻¹ v (nw, m).
    """
    nw, _, m = M.shape
    mo = (bs.out_index == 0).astype(float)
    mi = (bs.in_index == 0).astype(float)
    xtol = 1e-4 * tol
    x = s0.copy()
    lo, hi = s0 - width, s0 + width
    best_x, best_phi = s0.copy(), np.full(nw, np.inf)
    best_b = np.zeros((nw, m), dtype=complex)
    nit = np.zeros(nw, dtype=int)
    conv = np.zeros(nw, dtype=bool)
    act = np.arange(nw)
    for _ in range(40):
        phi, g, h, phi_r, g_r, v, right = _two_block_models(M[act], mo, mi, x[act])
        nit[act] += 1
        better = phi < best_phi[act]
        idx = act[better]
        best_phi[idx], best_x[idx] = phi[better], x[idx]
        best_b[idx] = right[better] * v[better]
        xa = x[act]
        lo[act] = np.where(g < 0, np.maximum(lo[act], xa), lo[act])
        hi[act] = np.where(g > 0, np.minimum(hi[act], xa), hi[act])
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = np.where(h > 0, -g / h, -np.sign(g) * np.inf)
            cross = (phi - phi_r) / (g_r - g)
            cross = np.where(np.isfinite(cross) & (cross * g < 0), cross, newton)
        step = np.where(np.abs(cross) < np.abs(newton), cross, newton)
        step = np.where(g == 0, 0.0, step)
        # a step below xtol ends the search; it is trusted at a smooth minimum
        # (φ' ≈ 0) or at a kink (the top two slopes, hence the subdifferential,
        # straddle 0); elsewhere (e.g. a spurious curvature from a repeated σ̄)
        # the golden section takes over
        done = (np.abs(step) <= xtol) | (hi[act] - lo[act] <= xtol)
        ok = (np.abs(g) <= 1e-6) | (g * g_r <= 0) | (hi[act] - lo[act] <= xtol)
        conv[act[done]] = ok[done]
        xn = xa + step
        out = ~((xn > lo[act]) & (xn < hi[act]))
        edge = np.where(step > 0, hi[act], lo[act])
        xn = np.where(out & ~done, 0.5 * (xa + edge), xn)
        x[act] = xn
        act = act[~done]
        if act.size == 0:
            break
    return best_x, best_phi, nit, conv, best_b


def _two_block_bound(
    M: np.ndarray, bs: BlockStructure, s0: np.ndarray, tol: float
) -> ComplexUpperResult:
    """Two one-parameter blocks: Newton search, golden section where it did not converge.

    The bound returned is σ̄(D M D⁻¹) from a full SVD at the returned D (the search
    values come from an eigen-decomposition of AᴴA), and never more than σ̄(M).
    """
    nw = M.shape[0]
    s, _, it, conv, b_top = _newton_two_blocks(M, bs, s0, tol)
    mo = (bs.out_index == 0).astype(float)
    mi = (bs.in_index == 0).astype(float)
    e = np.exp(s)[:, None]
    left = 1.0 + (e - 1.0) * mo[None, :]
    right = 1.0 + (1.0 / e - 1.0) * mi[None, :]
    val = _sigma_max(left[:, :, None] * M * right[:, None, :])
    method = "newton"
    if not conv.all():
        bad = np.flatnonzero(~conv)
        s_g, val_g, it_g = _golden_two_blocks(M[bad], bs, s0[bad], tol)
        take = val_g < val[bad]
        s[bad[take]], val[bad[take]] = s_g[take], val_g[take]
        b_top[bad[take]] = np.nan  # no singular vector kept: mussv recomputes it
        it[bad] += it_g
        method = "newton+golden"
    # never return more than σ̄(M) (D = I is admissible); σ̄(M) is at least
    # ‖M‖_F / √rank and the largest row and column norm, so the SVD of M is needed
    # only where the bound exceeds these
    a2 = np.abs(M) ** 2
    low = np.sqrt(
        np.maximum.reduce(
            [a2.sum(axis=(1, 2)) / min(M.shape[1:]), a2.sum(axis=1).max(1), a2.sum(axis=2).max(1)]
        )
    )
    chk = np.flatnonzero(val > low)
    if chk.size:
        sigma_m = _sigma_max(M[chk])
        worse = sigma_m < val[chk]
        s[chk[worse]], val[chk[worse]] = 0.0, sigma_m[worse]
        b_top[chk[worse]] = np.nan
    Dl, Dr, _, d = _Param(bs).matrices(s[:, None])
    return ComplexUpperResult(val, d, Dl, Dr, it, np.ones(nw, dtype=bool), method, b_top)


def _smooth_eval(
    M: np.ndarray, par: _Param, th: np.ndarray, p: float, need_grad: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    # one eigen-decomposition of the S_i serves the scaling and the gradient
    mats = None if par.diagonal else par.block_mats(th)
    A = par.scaled(M, th, mats)
    if not need_grad:
        sv = np.linalg.svd(A, compute_uv=False)
        U = Vh = None
    else:
        U, sv, Vh = np.linalg.svd(A, full_matrices=False)
    smax = np.maximum(sv[:, 0], 1e-300)
    rel = sv / smax[:, None]
    z = np.where(rel > 0, rel, 1e-300) ** (2 * p)
    zs = z.sum(axis=1)
    phi = np.log(smax) + np.log(zs) / (2 * p)
    if not need_grad:
        return phi, smax, None
    w = z / zs[:, None]
    Pu = np.einsum("wij,wj,wkj->wik", U, w, U.conj())
    V = Vh.conj().transpose(0, 2, 1)
    Pv = np.einsum("wij,wj,wkj->wik", V, w, V.conj())
    return phi, smax, par.gradient(th, Pu, Pv, mats)


def _bfgs_smoothed(
    M: np.ndarray, bs: BlockStructure, s0: np.ndarray, tol: float, max_iter: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, _Param]:
    par = _Param(bs)
    nw = M.shape[0]
    th0 = par.initial(s0)
    # D = I is always admissible: start the record there
    state = BfgsState(
        th0.copy(), np.zeros_like(th0), _sigma_max(M), np.zeros(nw, dtype=int), np.zeros(nw, bool)
    )
    for p in (1.0, 4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0, 16384.0, 65536.0, 262144.0):

        def fun(idx, th, need_grad, p=p):
            return _smooth_eval(M[idx], par, th, p, need_grad)

        state = batched_bfgs(fun, state, max_iter, ftol=1e-5 * tol)
    return state.best_theta, state.best_value, state.iterations, state.converged, par


def complex_upper_bound(
    M: np.ndarray, bs: BlockStructure, tol: float = 1e-6, max_iter: int = 200
) -> ComplexUpperResult:
    """Upper bound of complex μ for a stack M (nw, n, m); real blocks treated as complex.

    Parameters
    ----------
    M : (nw, n, m) complex array, n = Σ c_i, m = Σ r_i.
    bs : block structure.
    tol : relative tolerance of the bound (two blocks: 1e-4·tol is the final
          Newton step, golden section: the log d interval).
    max_iter : BFGS iterations per smoothing stage.

    Returns
    -------
    ComplexUpperResult
        ``upper`` (nw,) and the D-scales per frequency.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.upper import complex_upper_bound
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> r = complex_upper_bound(M, BlockStructure.from_matlab([[1, 1], [1, 1]]))
    >>> r.upper.round(6).tolist(), r.d_scales.round(4).tolist()
    ([2.0], [[0.5, 1.0]])
    """
    M = np.asarray(M, dtype=complex)
    nw = M.shape[0]
    n, m = bs.m_shape
    nb = bs.nblocks
    if nb == 1 and not bs.has_repeated_scalar:
        up = _sigma_max(M)
        return ComplexUpperResult(
            up,
            np.ones((nw, 1)),
            np.broadcast_to(np.eye(n, dtype=complex), (nw, n, n)).copy(),
            np.broadcast_to(np.eye(m, dtype=complex), (nw, m, m)).copy(),
            np.zeros(nw, dtype=int),
            np.ones(nw, dtype=bool),
            "sigma_max",
        )
    s0 = osborne_log_scales(M, bs)
    if nb == 2 and not bs.has_repeated_scalar:
        return _two_block_bound(M, bs, s0[:, 0], tol)
    th, val, it, conv, par = _bfgs_smoothed(M, bs, s0, tol, max_iter)
    Dl, Dr, _, d = par.matrices(th)
    return ComplexUpperResult(val, d, Dl, Dr, it, conv, "bfgs_smoothed")


def unit_scale(stack: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frequency scale c_w = σ̄(M_w) and M_w / c_w, computed without overflow.

    μ is positively homogeneous, μ(cM) = c μ(M), so the bounds are computed on
    σ̄ = 1 matrices (the optimisers' tolerances and floors are absolute) and
    scaled back; a zero matrix keeps c = 0, an overflowing σ̄ gives c = inf
    (the caller refuses it).

    Examples
    --------
    >>> import numpy as np
    >>> c, Mn = unit_scale(np.array([[[0.0, 3e200], [0.0, 0.0]]]))
    >>> float(c[0]), float(np.linalg.norm(Mn[0], 2))
    (3e+200, 1.0)
    """
    big = np.max(np.maximum(np.abs(stack.real), np.abs(stack.imag)), axis=(1, 2))
    pre = np.where(big > 0, big, 1.0)
    M1 = stack / pre[:, None, None]  # entries of modulus ≤ √2: the SVD cannot overflow
    s1 = np.linalg.svd(M1, compute_uv=False)[:, 0]
    with np.errstate(over="ignore"):
        c = np.where(big > 0, big * s1, 0.0)
    Mn = M1 / np.where(s1 > 0, s1, 1.0)[:, None, None]
    return c, Mn
