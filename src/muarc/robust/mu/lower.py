"""μ lower bound by power iteration, batched over frequencies and restarts.

Complex blocks: the Packard–Doyle power iteration (Packard & Doyle 1993,
Automatica 29(1), §8.1; Young & Doyle 1997 for real blocks).  With
M ∈ C^{n×m}, vectors a, z ∈ C^n (output side of M) and b, w ∈ C^m (input side):

    β a = M b,                     z_i = Δ_iᴴ w_i,
    β w = Mᴴ z,                    b_i = Δ_i a_i,

where Δ_i is the unit-norm block aligning the current vectors (full block:
Δ_i = w_i a_iᴴ / (‖w_i‖‖a_i‖); complex scalar: Δ_i = q_i I with
q_i = conj(w_iᴴ a_i)/|w_iᴴ a_i|; real scalar: q_i = ±1, the sign of Re).

The bound is always certified: from each iterate the structured Δ (‖Δ‖ ≤ 1)
is built and λ = the largest-modulus eigenvalue of M Δ computed; for purely
complex structures Δ* = Δ/λ has ‖Δ*‖ = 1/|λ| (up to ‖Δ‖) and det(I − MΔ*) = 0.
With real blocks only real eigenvalues count (Δ* = Δ/λ must stay real), and
the complex blocks are rotated by a common phase scan to move an eigenvalue
onto the real axis (a cheap stand-in for the Young–Doyle mixed iteration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.robust.blocks import BlockStructure

__all__ = [
    "LowerResult",
    "lower_bound",
    "mixed_lower_bound",
    "power_lower_bound",
    "verify_lower",
]


@dataclass(frozen=True)
class LowerResult:
    lower: np.ndarray  # (nw,)
    delta: np.ndarray  # (nw, Σr, Σc), det(I − M Δ) ≈ 0, ‖Δ‖ = 1/lower (zeros if lower = 0)
    iterations: np.ndarray  # (nw,) iterations of the best restart
    converged: np.ndarray  # (nw,) power iteration fixed point reached (|Δβ| ≤ tol β)


def _row_norms(x: np.ndarray, keepdims: bool = False) -> np.ndarray:
    """Row norms by the arithmetic of np.linalg.norm(x, axis=1), without its overhead."""
    return np.sqrt(np.add.reduce((x.conj() * x).real, axis=1, keepdims=keepdims))


def _unit_blocks(bs: BlockStructure, a: np.ndarray, w: np.ndarray) -> list[np.ndarray]:
    """Unit-norm aligning blocks; full: (N, r, c), scalar: (N,) complex (real for real)."""
    parts = []
    for b, so, si in zip(bs.blocks, bs.out_slices, bs.in_slices, strict=True):
        ai = a[:, so]
        wi = w[:, si]
        if b.is_scalar:
            ip = np.einsum("ni,ni->n", wi.conj(), ai)
            if b.is_real:
                q = np.where(ip.real >= 0, 1.0, -1.0).astype(complex)
            else:
                q = np.where(np.abs(ip) > 0, np.conj(ip) / np.maximum(np.abs(ip), 1e-300), 1.0)
            parts.append(q)
        else:
            na = _row_norms(ai)
            nwv = _row_norms(wi)
            den = np.maximum(na * nwv, 1e-300)
            D = np.einsum("ni,nj->nij", wi, ai.conj()) / den[:, None, None]
            parts.append(D)
    return parts


def _certify(
    M: np.ndarray,
    bs: BlockStructure,
    Delta: np.ndarray,
    real_only: bool,
    nrm: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return (value, Δ*) with value = |λ|/‖Δ‖ and Δ* = Δ/λ (λ real if real_only).

    ``nrm`` is ‖Δ‖₂ when the caller knows it (computed by an SVD otherwise).
    """
    lam = np.linalg.eigvals(M @ Delta)  # (N, n)
    if nrm is None:
        nrm = np.linalg.norm(Delta, 2, axis=(1, 2))
    if real_only:
        tol = 1e-9 * np.maximum(np.abs(lam), 1e-300)
        ok = np.abs(lam.imag) <= tol
        mod = np.where(ok, np.abs(lam.real), 0.0)
        k = np.argmax(mod, axis=1)
        lam_k = lam[np.arange(lam.shape[0]), k].real.astype(complex)
    else:
        mod = np.abs(lam)
        k = np.argmax(mod, axis=1)
        lam_k = lam[np.arange(lam.shape[0]), k]
    val = mod[np.arange(lam.shape[0]), k]
    good = (val > 0) & (nrm > 0)
    value = np.where(good, val / np.where(nrm > 0, nrm, 1.0), 0.0)
    safe = np.where(good, lam_k, 1.0)
    dstar = np.where(good[:, None, None], Delta / safe[:, None, None], 0.0)
    return value, dstar


def _parts_norm(bs: BlockStructure, parts: list[np.ndarray]) -> np.ndarray:
    """‖blockdiag(parts)‖₂ for the aligning blocks of :func:`_unit_blocks`.

    The norm of a block-diagonal matrix is the largest block norm; a scalar block
    has norm |q| and a full block w aᴴ/(‖w‖‖a‖) is rank one, so its 2-norm equals
    its Frobenius norm (no SVD needed).
    """
    norms = [
        np.abs(p) if b.is_scalar else np.sqrt(np.sum(np.abs(p) ** 2, axis=(1, 2)))
        for b, p in zip(bs.blocks, parts, strict=True)
    ]
    return np.max(np.stack(norms), axis=0)


def _phase_rotated(bs: BlockStructure, parts: list[np.ndarray], phase: np.ndarray) -> np.ndarray:
    rot = []
    for b, p in zip(bs.blocks, parts, strict=True):
        if b.is_real:
            rot.append(p)
        elif b.is_scalar:
            rot.append(p * phase)
        else:
            rot.append(p * phase[:, None, None])
    return bs.assemble_delta(rot)


def _power_rows(
    Mr: np.ndarray,
    bs: BlockStructure,
    b: np.ndarray,
    w: np.ndarray,
    best: np.ndarray,
    best_delta: np.ndarray,
    rng: np.random.Generator,
    max_iter: int,
    tol: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Power iteration on the rows of Mr from (b, w), certified every 5 iterations.

    Returns the best certified value and Δ* per row (starting from ``best``),
    the iteration of the best and whether β reached its fixed point.
    """
    N, _, m = Mr.shape
    mixed = bs.has_real
    best, best_delta = best.copy(), best_delta.copy()
    best_it = np.zeros(N, dtype=int)
    beta_old = np.zeros(N)
    conv = np.zeros(N, dtype=bool)
    MH = Mr.conj().transpose(0, 2, 1)
    phases = np.exp(1j * np.linspace(0, 2 * np.pi, 13)[:-1]) if mixed else np.ones(1)
    nph = phases.size
    Mr_ph = np.concatenate([Mr] * nph) if mixed else Mr
    for it in range(max_iter):
        a = np.einsum("nij,nj->ni", Mr, b)
        beta = _row_norms(a)
        a /= np.maximum(beta, 1e-300)[:, None]
        parts = _unit_blocks(bs, a, w)
        z = np.einsum("nji,nj->ni", bs.assemble_delta(parts).conj(), w)  # z = Δᴴ w
        w = np.einsum("nij,nj->ni", MH, z)
        w /= np.maximum(_row_norms(w), 1e-300)[:, None]
        parts = _unit_blocks(bs, a, w)
        Delta = bs.assemble_delta(parts)
        b = np.einsum("nij,nj->ni", Delta, a)  # b = Δ a
        nb_ = _row_norms(b)
        dead = nb_ < 1e-300
        b[dead] = rng.standard_normal((int(dead.sum()), m))
        b /= _row_norms(b, keepdims=True)
        if it % 5 == 4 or it == max_iter - 1:
            nrm = _parts_norm(bs, parts)  # a unit phase keeps the norm
            # all phases in one stack: the certificate of each row is computed on its own
            rot = [_phase_rotated(bs, parts, np.full(N, p)) for p in phases] if mixed else [Delta]
            vals, dstars = _certify(Mr_ph, bs, np.concatenate(rot), mixed, np.tile(nrm, nph))
            for k in range(nph):
                val, dstar = vals[k * N : (k + 1) * N], dstars[k * N : (k + 1) * N]
                imp = val > best
                best[imp] = val[imp]
                best_delta[imp] = dstar[imp]
                best_it[imp] = it + 1
        conv = np.abs(beta - beta_old) <= tol * np.maximum(beta, 1e-300)
        beta_old = beta
        if conv.all() and it % 5 == 4:
            break
    return best, best_delta, best_it, conv


def power_lower_bound(
    M: np.ndarray,
    bs: BlockStructure,
    rng: np.random.Generator,
    restarts: int = 4,
    max_iter: int = 100,
    tol: float = 1e-9,
    init_b: np.ndarray | None = None,
    stop_at: np.ndarray | None = None,
) -> LowerResult:
    """Batched power-iteration lower bound for a stack M (nw, n, m).

    Parameters
    ----------
    M : (nw, n, m) complex stack.
    bs : block structure.
    rng : random generator for the restarts.
    restarts : number of random starting vectors (in addition to ``init_b``).
    max_iter : iterations per restart.
    tol : relative change of β at which an iteration is considered converged.
    init_b : optional (nw, m) starting input vector (e.g. from the upper bound).
    stop_at : optional (nw,) upper bounds of μ.  With ``init_b`` and a complex
        structure, the iteration from ``init_b`` runs first, and the random
        restarts only run where its certified bound is below
        ``(1 - 1e-12)·stop_at`` (elsewhere μ is known to the rounding of the
        bounds and no restart can raise the bound further).

    Returns
    -------
    LowerResult
        ``lower`` (nw,) and the destabilising ``delta`` per frequency.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.lower import power_lower_bound
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> r = power_lower_bound(M, BlockStructure.from_matlab([[1, 1], [1, 1]]),
    ...                       np.random.default_rng(0))
    >>> r.lower.round(6).tolist(), r.converged.tolist()
    ([2.0], [True])
    """
    M = np.asarray(M, dtype=complex)
    nw, n, m = M.shape
    R = restarts + (1 if init_b is not None else 0)
    N = nw * R  # rows of the repeated stack; restart index fastest
    b = rng.standard_normal((N, m)) + 1j * rng.standard_normal((N, m))
    w = rng.standard_normal((N, m)) + 1j * rng.standard_normal((N, m))
    if init_b is not None:
        b[::R] = init_b
        w[::R] = init_b
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    best = np.zeros(N)
    best_delta = np.zeros((N, *bs.delta_shape), dtype=complex)
    best_it = np.zeros(N, dtype=int)
    conv = np.zeros(N, dtype=bool)
    freq = np.repeat(np.arange(nw), R)
    rows = np.arange(N)
    if init_b is not None and stop_at is not None and R > 1 and not bs.has_real:
        first = np.arange(nw) * R
        out = _power_rows(M, bs, b[first], w[first], best[first], best_delta[first], rng,
                          max_iter, tol)  # fmt: skip
        best[first], best_delta[first], best_it[first], conv[first] = out
        gap = best[first] < (1.0 - 1e-12) * np.asarray(stop_at, dtype=float)
        rows = np.flatnonzero(gap[freq])
    if all(b.rows == b.cols for b in bs.blocks) and rows.size:
        # Δ = I (scaled): certifies ρ(M) ≤ μ (complex) and ρ_R(M) ≤ μ (real blocks)
        fr = np.unique(freq[rows])
        eye = np.broadcast_to(np.eye(n, dtype=complex), (fr.size, n, n))
        v0, d0 = _certify(M[fr], bs, eye, real_only=bs.has_real, nrm=np.ones(fr.size))
        pos = np.searchsorted(fr, freq[rows])
        imp = v0[pos] > best[rows]
        best[rows[imp]], best_delta[rows[imp]] = v0[pos][imp], d0[pos][imp]
    if rows.size < N:  # the first stage ran: the random restarts where it left a gap
        rows = rows[rows % R != 0]
    if rows.size:
        out = _power_rows(
            M[freq[rows]], bs, b[rows], w[rows], best[rows], best_delta[rows], rng, max_iter, tol
        )
        best[rows], best_delta[rows], best_it[rows], conv[rows] = out
    best = best.reshape(nw, R)
    k = np.argmax(best, axis=1)
    sel = np.arange(nw) * R + k
    return LowerResult(best[np.arange(nw), k], best_delta[sel], best_it[sel], conv[sel])


def _indices(slices: tuple[slice, ...], which: list[int]) -> np.ndarray:
    return np.concatenate([np.arange(slices[i].start, slices[i].stop) for i in which])


def _real_directions(nr: int, rng: np.random.Generator, n_random: int) -> np.ndarray:
    """Sign vertices of [−1, 1]^nr (up to 16) plus random interior/face points."""
    if nr <= 4:
        grid = np.array(np.meshgrid(*[[-1.0, 1.0]] * nr, indexing="ij")).reshape(nr, -1).T
    else:
        grid = rng.choice([-1.0, 1.0], size=(16, nr))
    rand = rng.uniform(-1.0, 1.0, size=(n_random, nr))
    rand /= np.max(np.abs(rand), axis=1, keepdims=True)
    return np.concatenate([grid, rand])


def mixed_lower_bound(
    M: np.ndarray,
    bs: BlockStructure,
    rng: np.random.Generator,
    upper: np.ndarray,
    n_random: int = 8,
    n_levels: int = 16,
    max_iter: int = 40,
) -> LowerResult:
    """Certified lower bound for structures with real blocks, by closing the real loop.

    For real blocks fixed at Δ_r = ρ·diag(s_i I) (s ∈ [−1, 1]^{n_r}),
    det(I − MΔ) = det(I − M_rr Δ_r)·det(I − M′ Δ_c) with the LFT
    M′ = M_cc + M_cr Δ_r (I − M_rr Δ_r)⁻¹ M_rc; a complex lower bound μ_c of M′
    (power iteration, with its Δ_c) then gives ‖Δ‖ = max(ρ, 1/μ_c) and
    det(I − MΔ) = 0.  ρ is scanned on a grid around 1/upper for a set of
    directions s.  Without complex blocks the real eigenvalues of M diag(s) are
    used directly.  The result is the best over all candidates (the power
    iteration is combined with it by :func:`lower_bound`).

    Parameters
    ----------
    M : ndarray
        Stack (nw, n, m).
    bs : BlockStructure
        With at least one real block.
    rng : numpy.random.Generator
        For the random directions.
    upper : ndarray
        Upper bounds (nw,) that centre the scan of ρ.
    n_random, n_levels, max_iter : int
        Random directions, levels of ρ, power iterations on the closed loop.

    Returns
    -------
    LowerResult

    Examples
    --------
    Two real scalars, M = [[0, 2], [2, 0]]: δ_1 = δ_2 = 1/2 makes I − MΔ singular.

    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.lower import mixed_lower_bound
    >>> M = np.array([[[0.0, 2.0], [2.0, 0.0]]])
    >>> bs = BlockStructure.from_matlab([[-1, 0], [-1, 0]])
    >>> r = mixed_lower_bound(M, bs, np.random.default_rng(0), np.array([2.0]))
    >>> r.lower.round(6).tolist()
    [2.0]
    """
    M = np.asarray(M, dtype=complex)
    nw = M.shape[0]
    real_idx = [i for i, b in enumerate(bs.blocks) if b.is_real]
    cplx_idx = [i for i, b in enumerate(bs.blocks) if not b.is_real]
    out_r, in_r = _indices(bs.out_slices, real_idx), _indices(bs.in_slices, real_idx)
    S = _real_directions(len(real_idx), rng, n_random)  # (K, nr)
    K = S.shape[0]
    rep = np.concatenate([np.full(bs.blocks[i].rows, j) for j, i in enumerate(real_idx)])
    sdiag = S[:, rep]  # (K, len(in_r)) diagonal of Δ_r direction
    best = np.zeros(nw)
    best_delta = np.zeros((nw, *bs.delta_shape), dtype=complex)
    if not cplx_idx:
        for k in range(K):
            Dk = np.zeros(bs.delta_shape, dtype=complex)
            Dk[in_r, out_r] = sdiag[k]
            val, dstar = _certify(M, bs, np.broadcast_to(Dk, (nw, *Dk.shape)), real_only=True)
            imp = val > best
            best[imp], best_delta[imp] = val[imp], dstar[imp]
        scalar = [i for i in real_idx if bs.blocks[i].rows == 1]
        if len(real_idx) >= 2 and scalar:
            val, dstar = _real_root_scan(M, bs, real_idx, scalar[-1], upper, S)
            imp = val > best
            best[imp], best_delta[imp] = val[imp], dstar[imp]
        return LowerResult(best, best_delta, np.ones(nw, dtype=int), np.ones(nw, dtype=bool))
    sub = BlockStructure(tuple(bs.blocks[i] for i in cplx_idx))
    out_c, in_c = _indices(bs.out_slices, cplx_idx), _indices(bs.in_slices, cplx_idx)
    Mrr = M[:, out_r][:, :, in_r]
    Mrc = M[:, out_r][:, :, in_c]
    Mcr = M[:, out_c][:, :, in_r]
    Mcc = M[:, out_c][:, :, in_c]
    levels = np.geomspace(0.2, 5.0, n_levels)
    up = np.maximum(np.asarray(upper, dtype=float), 1e-300)
    nr_ = len(in_r)
    for k in range(K):
        # all frequencies × levels at once; ρ = level / upper
        rho = levels[None, :] / up[:, None]  # (nw, L)
        Dr = rho[..., None] * sdiag[k][None, None, :]  # diag of Δ_r, (nw, L, nr)
        Mrr_l = np.repeat(Mrr, n_levels, axis=0)
        Dr_f = Dr.reshape(-1, nr_)
        I_minus = np.eye(len(out_r))[None] - Mrr_l * Dr_f[:, None, :]
        ok = np.abs(np.linalg.det(I_minus)) > 1e-12
        I_minus[~ok] = np.eye(len(out_r))
        X = np.linalg.solve(I_minus, np.repeat(Mrc, n_levels, axis=0))
        Mp = (
            np.repeat(Mcc, n_levels, axis=0)
            + np.repeat(Mcr, n_levels, axis=0) * Dr_f[:, None, :] @ X
        )
        lo = power_lower_bound(Mp, sub, rng, restarts=1, max_iter=max_iter)
        inv_c = np.where(lo.lower > 0, 1.0 / np.maximum(lo.lower, 1e-300), np.inf)
        norm = np.maximum(rho.reshape(-1) * np.max(np.abs(sdiag[k])), inv_c)
        val = np.where(ok & np.isfinite(norm), 1.0 / norm, 0.0).reshape(nw, n_levels)
        j = np.argmax(val, axis=1)
        v = val[np.arange(nw), j]
        imp = v > best
        if imp.any():
            flat = np.arange(nw) * n_levels + j
            D = np.zeros((nw, *bs.delta_shape), dtype=complex)
            D[:, in_r[:, None], out_r[None, :]] = 0.0
            D[:, in_r, out_r] = Dr_f[flat]
            D[:, in_c[:, None], out_c[None, :]] = lo.delta[flat]
            best[imp], best_delta[imp] = v[imp], D[imp]
    return LowerResult(best, best_delta, np.full(nw, max_iter), np.ones(nw, dtype=bool))


def _real_root_scan(
    M: np.ndarray,
    bs: BlockStructure,
    real_idx: list[int],
    j: int,
    upper: np.ndarray,
    S: np.ndarray,
    n_grid: int = 60,
    n_bisect: int = 60,
) -> tuple[np.ndarray, np.ndarray]:
    """Purely real structures, complex M: close all real blocks but the 1×1 block j
    at Δ_o = t·diag(s); the remaining scalar loop f(t) = M_jj + M_jo Δ_o (I − M_oo Δ_o)⁻¹ M_oj
    is destabilised by the real δ_j = 1/f(t) exactly where Im f(t) = 0, found by a
    grid scan in t ∈ (0, 5/upper] and bisection; certified by ``_certify``."""
    nw = M.shape[0]
    others = [i for i in real_idx if i != j]
    oj, ij = bs.out_slices[j].start, bs.in_slices[j].start
    out_o, in_o = _indices(bs.out_slices, others), _indices(bs.in_slices, others)
    col = [real_idx.index(i) for i in others]
    rep = np.concatenate([np.full(bs.blocks[i].rows, c) for i, c in zip(others, col, strict=True)])
    sd = S[:, rep]  # (K, n_o) directions of the closed blocks
    K = sd.shape[0]
    Moo = M[:, out_o][:, :, in_o]
    Mjo = M[:, oj, in_o]
    Moj = M[:, out_o, ij]
    Mjj = M[:, oj, ij]
    no = len(out_o)

    def f(t: np.ndarray) -> np.ndarray:  # t (nw, K, ...) -> f (same)
        shp = t.shape
        tt = t.reshape(nw, K, -1)
        dg = tt[..., None] * sd[None, :, None, :]  # (nw, K, G, n_o)
        A = np.eye(no) - Moo[:, None, None] * dg[..., None, :]
        with np.errstate(all="ignore"):
            ok = np.abs(np.linalg.det(A)) > 1e-12
        A = np.where(ok[..., None, None], A, np.eye(no))
        x = np.linalg.solve(A, np.broadcast_to(Moj[:, None, None, :, None], (*A.shape[:-1], 1)))
        val = Mjj[:, None, None] + np.einsum("wo,wkgo,wkgo->wkg", Mjo, dg, x[..., 0])
        return np.where(ok, val, np.nan).reshape(shp)

    up = np.maximum(np.asarray(upper, dtype=float), 1e-300)
    grid = (np.arange(1, n_grid + 1) / n_grid)[None, None, :] * (5.0 / up)[:, None, None]
    grid = np.broadcast_to(grid, (nw, K, n_grid))
    im = f(grid).imag
    change = (np.sign(im[..., :-1]) * np.sign(im[..., 1:])) < 0
    has = change.any(axis=2)
    first = np.argmax(change, axis=2)
    lo = np.take_along_axis(grid, first[..., None], axis=2)[..., 0]
    hi = np.take_along_axis(grid, first[..., None] + 1, axis=2)[..., 0]
    s_lo = np.sign(np.take_along_axis(im, first[..., None], axis=2)[..., 0])
    for _ in range(n_bisect):
        mid = 0.5 * (lo + hi)
        sm = np.sign(f(mid).imag)
        same = sm == s_lo
        lo = np.where(same, mid, lo)
        hi = np.where(same, hi, mid)
    t = 0.5 * (lo + hi)
    fr = f(t).real
    best = np.zeros(nw)
    best_d = np.zeros((nw, *bs.delta_shape), dtype=complex)
    for k in range(K):
        good = has[:, k] & np.isfinite(fr[:, k]) & (np.abs(fr[:, k]) > 0)
        D = np.zeros((nw, *bs.delta_shape), dtype=complex)
        D[:, in_o, out_o] = t[:, k, None] * sd[k][None, :]
        D[:, ij, oj] = np.where(good, 1.0 / np.where(good, fr[:, k], 1.0), 0.0)
        val, dstar = _certify(M, bs, D, real_only=True)
        val = np.where(good, val, 0.0)
        imp = val > best
        best[imp], best_d[imp] = val[imp], dstar[imp]
    return best, best_d


def verify_lower(
    M: np.ndarray, bs: BlockStructure, delta: np.ndarray, lower: np.ndarray, rtol: float = 1e-7
) -> np.ndarray:
    """Which lower bounds their own Δ certifies (the cheap certificate check).

    ``lower[k]`` is certified by ``delta[k]`` when Δ has the structure of ``bs``
    (real blocks real, scalar blocks δI, zero off the blocks), ‖Δ‖ = 1/lower to
    ``rtol`` and I − MΔ is singular: σ_min(I − MΔ) ≤ rtol·(1 + ‖MΔ‖) (a backward
    error: a perturbation of M of relative size rtol makes it exactly singular).
    ``lower = 0`` is always valid.

    Parameters
    ----------
    M : ndarray
        Stack (nw, n, m).
    bs : BlockStructure
    delta : ndarray
        Perturbations (nw, Σr, Σc).
    lower : ndarray
        Claimed lower bounds (nw,).
    rtol : float
        Relative tolerance of the norm and singularity checks.

    Returns
    -------
    ndarray of bool, (nw,)

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.lower import verify_lower
    >>> bs = BlockStructure.from_matlab([[-1, 0], [1, 1]])
    >>> M = np.array([[[2.0, 0.0], [0.0, 0.5]]])
    >>> D = np.array([[[0.5, 0.0], [0.0, 0.0]]])
    >>> verify_lower(M, bs, D, np.array([2.0])).tolist()  # det(I − MΔ) = 0, ‖Δ‖ = 1/2
    [True]
    >>> verify_lower(M, bs, D, np.array([3.0])).tolist()  # a claim above what Δ shows
    [False]
    """
    M, delta = np.asarray(M, complex), np.asarray(delta, complex)
    lower = np.asarray(lower, float)
    n = M.shape[1]
    MD = M @ delta
    smin = np.linalg.svd(np.eye(n) - MD, compute_uv=False)[:, -1]
    nrm = np.linalg.norm(delta, 2, axis=(1, 2))
    scale = 1.0 + np.linalg.norm(MD, 2, axis=(1, 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        norm_ok = np.abs(nrm * lower - 1.0) <= rtol
    member = bs.are_members(delta, atol=rtol * np.maximum(nrm, 1e-300))
    ok = norm_ok & member & (smin <= rtol * scale) & np.isfinite(lower)
    return ok | (lower == 0.0)


def lower_bound(
    M: np.ndarray,
    bs: BlockStructure,
    rng: np.random.Generator,
    upper: np.ndarray | None = None,
    *,
    restarts: int = 4,
    max_iter: int = 100,
    init_b: np.ndarray | None = None,
) -> LowerResult:
    """The μ lower bound of ``mussv``, ``robstab`` and ``wcgain``, each Δ verified.

    The power iteration (:func:`power_lower_bound`), and with real blocks the
    search that closes the real loops (:func:`mixed_lower_bound`, levels around
    1/``upper``); the larger bound per frequency is kept, and a bound whose Δ
    fails :func:`verify_lower` is dropped to 0.  The result depends on the upper
    bound's value only through where the real search looks and, with ``init_b``
    and complex blocks only, through skipping the random restarts where the bound
    from ``init_b`` already equals ``upper`` to 1e-12 relative.

    Parameters
    ----------
    M : ndarray
        Stack (nw, n, m).
    bs : BlockStructure
    rng : numpy.random.Generator
        For the random restarts and directions.
    upper : ndarray, optional
        Upper bounds (nw,) that centre the real-parameter scan (default σ̄(M)) and
        stop the power iteration early (see :func:`power_lower_bound`).
    restarts, max_iter : int
        Random restarts and iterations of the power iteration.
    init_b : ndarray, optional
        Starting input vector (nw, m) of the power iteration.

    Returns
    -------
    LowerResult

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.lower import lower_bound
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> r = lower_bound(M, BlockStructure.from_matlab([[-1, 0], [1, 1]]), np.random.default_rng(0))
    >>> r.lower.round(6).tolist()
    [2.0]
    """
    M = np.asarray(M, complex)
    lo = power_lower_bound(
        M, bs, rng, restarts=restarts, max_iter=max_iter, init_b=init_b, stop_at=upper
    )
    val, delta = lo.lower, lo.delta
    if bs.has_real:
        up = np.linalg.norm(M, 2, axis=(1, 2)) if upper is None else np.asarray(upper, float)
        lo2 = mixed_lower_bound(M, bs, rng, np.maximum(up, 1e-12))
        take = lo2.lower > val
        val = np.where(take, lo2.lower, val)
        delta = np.where(take[:, None, None], lo2.delta, delta)
    ok = verify_lower(M, bs, delta, val)
    val = np.where(ok, val, 0.0)
    delta = np.where(ok[:, None, None], delta, 0.0)
    return LowerResult(val, delta, lo.iterations, lo.converged)
