"""Mixed real/complex μ upper bound (D,G scalings), batched over frequencies.

Fan, Tits & Doyle (1991), IEEE TAC 36(1), Thm. 3.3; Young, Newlin & Doyle
(1995): μ(M) ≤ β if there are commuting D ≻ 0 and Hermitian G (nonzero only
on the real scalar blocks) with

    Mᴴ X_l M + j(G M − Mᴴ Gᴴ) − β² X_r ≼ 0,   X = Dᴴ D.

With A = D_l M D_r⁻¹ and G̃ = D_r⁻ᴴ G D_l⁻¹ (again Hermitian per real block)
this is the eigenvalue problem

    β² = min over (D, G̃) of λ_max(Aᴴ A + j(G̃ A − Aᴴ G̃ᴴ)),

which is solved here with the batched BFGS of ``batched_bfgs`` on a
log-sum-exp smoothing of λ_max whose temperature is driven to zero
(derivatives from the eigenvectors: dλ_j = x_jᴴ dH x_j).  A negative λ_max
certifies μ = 0.  These coordinates need D⁻¹; where the optimal X = DᴴD is
singular (repeated real scalars) the search slows down before the optimum,
so the bound is finished in the LMI coordinates (``mu_mixed_polish``).
Each matrix is first normalised to σ̄(M) = 1 (the temperatures and
tolerances are relative, the floors are not) and the bound scaled back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.robust.batched_bfgs import BfgsState, batched_bfgs
from muarc.robust.blocks import BlockStructure
from muarc.robust.errors import RobustInputError
from muarc.robust.mu_mixed_polish import polish_dg
from muarc.robust.mu_upper import _Param, osborne_log_scales, spectral_derivative, unit_scale

__all__ = ["MixedUpperResult", "mixed_upper_bound"]


@dataclass(frozen=True)
class MixedUpperResult:
    upper: np.ndarray  # (nw,)
    d_scales: np.ndarray  # (nw, nblocks)
    D_left: np.ndarray  # (nw, n, n)
    D_right: np.ndarray  # (nw, m, m)
    G: np.ndarray  # (nw, Σr, Σc), original coordinates
    iterations: np.ndarray
    converged: np.ndarray
    method: str = "dg_mixed"


class _GParam:
    """Hermitian G̃_i on each real block, in the (Σr, Σc) layout of Δ."""

    def __init__(self, bs: BlockStructure) -> None:
        self.bs = bs
        self.entries: list[tuple[int, str, int, int]] = []
        for i, b in enumerate(bs.blocks):
            if not b.is_real:
                continue
            for p in range(b.rows):
                self.entries.append((i, "d", p, p))
            for p in range(b.rows):
                for q in range(p):
                    self.entries.append((i, "re", p, q))
                    self.entries.append((i, "im", p, q))
        self.size = len(self.entries)

    def _gamma(self, gth: np.ndarray) -> list[np.ndarray | None]:
        """Hermitian parameter matrices Γ_i (nw, k, k) per block (None if complex)."""
        nw = gth.shape[0]
        out: list[np.ndarray | None] = [
            np.zeros((nw, b.rows, b.rows), dtype=complex) if b.is_real else None
            for b in self.bs.blocks
        ]
        for k, (i, kind, p, q) in enumerate(self.entries):
            Gm = out[i]
            if kind == "d":
                Gm[:, p, p] = gth[:, k]
            elif kind == "re":
                Gm[:, p, q] += gth[:, k]
                Gm[:, q, p] += gth[:, k]
            else:
                Gm[:, p, q] += 1j * gth[:, k]
                Gm[:, q, p] -= 1j * gth[:, k]
        return out

    def matrix(self, gth: np.ndarray) -> np.ndarray:
        """G̃_i = sinh(Γ_i) (matrix function): the infimum of the bound is often
        reached only as G̃ → ∞, which is then approached exponentially fast in Γ."""
        bs = self.bs
        G = np.zeros((gth.shape[0], *bs.delta_shape), dtype=complex)
        for i, Gm in enumerate(self._gamma(gth)):
            if Gm is None:
                continue
            lam, V = np.linalg.eigh(Gm)
            G[:, bs.in_slices[i], bs.out_slices[i]] = np.einsum(
                "wij,wj,wkj->wik", V, np.sinh(lam), V.conj()
            )
        return G

    def gradient(self, gth: np.ndarray, S: np.ndarray) -> np.ndarray:
        """∂φ/∂θ_G from S = Σ w_j y_j x_jᴴ (n, m).

        dφ = Re tr(dG̃ C), C = 2j·S_ii (block of S on the real block); through
        G̃ = sinh(Γ) by the Daleckii–Krein formula C_Γ = V (F ∘ Vᴴ C_h V) Vᴴ with
        F_ab = (sinh λ_a − sinh λ_b)/(λ_a − λ_b) (cosh λ_a on the diagonal).
        """
        bs = self.bs
        g = np.zeros((S.shape[0], self.size))
        cg: dict[int, np.ndarray] = {}
        for i, Gm in enumerate(self._gamma(gth)):
            if Gm is None:
                continue
            C = 2j * S[:, bs.out_slices[i], bs.in_slices[i]]
            Ch = 0.5 * (C + C.conj().transpose(0, 2, 1))
            lam, V = np.linalg.eigh(Gm)
            cg[i] = spectral_derivative(lam, V, Ch, np.sinh, np.cosh)
        for k, (i, kind, p, q) in enumerate(self.entries):
            Cg = cg[i]
            if kind == "d":
                tr = Cg[:, p, p]
            elif kind == "re":
                tr = Cg[:, q, p] + Cg[:, p, q]
            else:
                tr = 1j * (Cg[:, q, p] - Cg[:, p, q])
            g[:, k] = tr.real
        return g


def _evaluate(
    M: np.ndarray,
    dpar: _Param,
    gpar: _GParam,
    th: np.ndarray,
    temp: np.ndarray,
    need_grad: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    nd = dpar.size
    Dl, _, Dri, _ = dpar.matrices(th[:, :nd])
    Gt = gpar.matrix(th[:, nd:])
    A = Dl @ M @ Dri
    GA = Gt @ A
    H = A.conj().transpose(0, 2, 1) @ A + 1j * (GA - GA.conj().transpose(0, 2, 1))
    H = 0.5 * (H + H.conj().transpose(0, 2, 1))
    if need_grad:
        lam, X = np.linalg.eigh(H)
    else:
        lam = np.linalg.eigvalsh(H)
    lmax = lam[:, -1]
    with np.errstate(over="ignore", under="ignore", divide="ignore", invalid="ignore"):
        z = np.exp((lam - lmax[:, None]) / np.maximum(temp, 1e-300)[:, None])
    z = np.where(np.isfinite(z), z, 0.0)
    z[:, -1] = 1.0
    zs = z.sum(axis=1)
    phi = lmax + temp * np.log(zs)
    value = np.sqrt(np.maximum(lmax, 0.0))
    if not need_grad:
        return phi, value, None
    w = z / zs[:, None]
    Y = A @ X  # y_j = A x_j (columns)
    Q = Y - 1j * (Gt.conj().transpose(0, 2, 1) @ X)  # q_j = y_j − j G̃ᴴ x_j
    Pm = A.conj().transpose(0, 2, 1) @ Q  # p_j = Aᴴ q_j
    Pu = 2.0 * np.einsum("wij,wj,wkj->wik", Y, w, Q.conj())
    Pv = 2.0 * np.einsum("wij,wj,wkj->wik", X, w, Pm.conj())
    S = np.einsum("wij,wj,wkj->wik", Y, w, X.conj())
    grad = np.concatenate(
        [dpar.gradient(th[:, :nd], Pu, Pv), gpar.gradient(th[:, nd:], S)], axis=1
    )
    return phi, value, grad


#: smoothing schedule: temperature tau·β² from 1e-1 down by 10× per stage; each stage
#: stops when phi decreases by less than STAGE_FTOL·tau·β² (a stage's minimiser is only
#: within ~tau of the bound, the last one is finished by the polish in LMI coordinates)
STAGE_FTOL = 1e-5


def _smoothing_chain(M, dpar, gpar, s0, tol, max_iter, stage_ftol=None) -> BfgsState:
    """Batched BFGS on the smoothed D,G objective, sharpened in stages, from ``s0``."""
    nw = M.shape[0]
    th0 = np.concatenate([dpar.initial(s0), np.zeros((nw, gpar.size))], axis=1)
    state = BfgsState(
        th0.copy(),
        np.zeros_like(th0),
        np.linalg.svd(M, compute_uv=False)[:, 0],  # D = I, G = 0
        np.zeros(nw, dtype=int),
        np.zeros(nw, dtype=bool),
    )
    scale = np.maximum(state.best_value**2, 1e-300)
    tau_min = 1e-9 if stage_ftol is None else max(1e-9, 1e-2 * tol)
    tau = 1e-1
    while tau >= tau_min * (1 - 1e-9):
        temp = tau * scale

        def fun(idx, th, need_grad, temp=temp):
            return _evaluate(M[idx], dpar, gpar, th, temp[idx], need_grad)

        ftol = (1e-4 * tol if stage_ftol is None else stage_ftol) * tau * scale
        state = batched_bfgs(fun, state, max_iter, ftol=ftol, stop=lambda v: v <= 0.0)
        scale = np.maximum(state.best_value**2, 1e-300)
        tau *= 0.1
    return state


def _d_scales(bs: BlockStructure, Dl: np.ndarray) -> np.ndarray:
    """d_i = |det D_i|^(1/k_i) per block (k_i = 1 on full blocks), d_last = 1."""
    logd = np.zeros((Dl.shape[0], bs.nblocks))
    for i, (b, so) in enumerate(zip(bs.blocks, bs.out_slices, strict=True)):
        Di = (
            Dl[:, so, so]
            if b.is_scalar
            else Dl[:, so.start : so.start + 1, so.start : so.start + 1]
        )
        logd[:, i] = np.linalg.slogdet(Di)[1] / Di.shape[-1]
    return np.exp(logd - logd[:, -1:])


def mixed_upper_bound(
    M: np.ndarray,
    bs: BlockStructure,
    tol: float = 1e-6,
    max_iter: int = 200,
    polish: bool = True,
    stage_ftol: float | None = STAGE_FTOL,
) -> MixedUpperResult:
    """D,G upper bound of mixed μ for a stack M (nw, n, m).

    Parameters
    ----------
    M : (nw, n, m) complex stack, n = Σ c_i, m = Σ r_i, finite; each matrix is
        divided by its σ̄ internally (the result is scale invariant).
    bs : block structure with at least one real block (works without, then G = 0).
    tol : relative tolerance target of the bound.
    max_iter : BFGS iterations per smoothing stage.
    polish : finish with the Dinkelbach iteration of ``mu_mixed_polish`` in the
        LMI coordinates (X = DᴴD, G), which reaches optima with a singular X
        (False: the former method, with a second start from D = I for repeated
        scalar blocks; measured in ``benchmarks/bench_mussv_mixed_gap.py``).
    stage_ftol : stage stopping rule (see ``STAGE_FTOL``); None: the former
        schedule (stages to tau = 1e-9, each to a decrease of 1e-4·tol·tau·β²).

    Returns
    -------
    MixedUpperResult
        ``upper`` with its certificate ``(D_left, D_right, G)`` in the
        coordinates of M: Mᴴ X_l M + j(G M − Mᴴ Gᴴ) ≼ upper² X_r, X = Dᴴ D.


    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu_mixed import mixed_upper_bound
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> r = mixed_upper_bound(M, BlockStructure.from_matlab([[-1, 0], [1, 1]]))
    >>> r.upper.round(4).tolist()
    [2.0]
    """
    # μ(cM) = c μ(M): work on σ̄ = 1 matrices (the floors below are absolute), so the
    # bound of s·M is s times that of M for any s (issue #11 item 7); D is invariant,
    # G scales like M (the certificate is 2-homogeneous in (M, G, upper))
    scale, M = unit_scale(np.asarray(M, dtype=complex))
    if not np.all(np.isfinite(scale)):
        raise RobustInputError("M: entries too large, the largest singular value overflows")
    dpar, gpar = _Param(bs), _GParam(bs)
    s0 = osborne_log_scales(M, bs)
    state = _smoothing_chain(M, dpar, gpar, s0, tol, max_iter, stage_ftol)
    if not polish and bs.has_repeated_scalar:
        # without the polish: with repeated scalar blocks one start can end in a poor
        # point (seen: 0.4 % above the LMI optimum): restart from D = I, keep the better
        other = _smoothing_chain(M, dpar, gpar, np.zeros_like(s0), tol, max_iter, stage_ftol)
        better = other.best_value < state.best_value
        state = BfgsState(
            np.where(better[:, None], other.theta, state.theta),
            np.where(better[:, None], other.best_theta, state.best_theta),
            np.where(better, other.best_value, state.best_value),
            state.iterations + other.iterations,
            np.where(better, other.converged, state.converged),
        )
    th = state.best_theta
    nd = dpar.size
    Dl, Dr, _, d = dpar.matrices(th[:, :nd])
    Gt = gpar.matrix(th[:, nd:])
    G = Dr.conj().transpose(0, 2, 1) @ Gt @ Dl  # G = D_rᴴ G̃ D_l
    upper = state.best_value
    if polish:
        upper, Dl, Dr, G, changed = polish_dg(M, bs, Dl, Dr, G, upper, tol=tol)
        if changed.any():
            d = d.copy()
            d[changed] = _d_scales(bs, Dl[changed])
    upper, G = upper * scale, G * scale[:, None, None]
    return MixedUpperResult(upper, d, Dl, Dr, G, state.iterations, state.converged)
