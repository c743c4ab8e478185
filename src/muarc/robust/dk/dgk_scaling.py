"""D,G-scalings for D-G-K iteration: per-frequency analysis, rational fits, scaled plant.

Mixed-μ upper bound (Fan, Tits & Doyle 1991, IEEE TAC 36(1), Thm. 3.3): μ(M) ≤ β
if commuting D ≻ 0 and Hermitian G (nonzero on real blocks) satisfy
Mᴴ X_l M + j(G M − Mᴴ Gᴴ) ≼ β² X_r, X = Dᴴ D.  With A = D_l M D_r⁻¹,
G̃ = D_r⁻ᴴ G D_l⁻¹ and H = G̃ᴴ/β (Σc × Σr, nonzero on the real blocks only),
completing the square gives the form used for synthesis (Young 1996, "Controller
design for mixed uncertainties", Automatica 32(8); MATLAB ``musyn`` doc)

    σ̄((A/β − jH)(I + Hᴴ H)^(−1/2)) ≤ 1.                                    (1)

Rational realisation used by the K-step (own construction).  On a real 1×1 (or
repeated, with a scalar G_i) block, h_i(ω) is real and odd in ω (G(−ω) = −Ḡ(ω)),
so j·h_i(ω) is the response of the para-skew system Γ_i = Ĝ_i(s) − Ĝ_i(−s) with

    Ĝ_i(s) = Σ_k c_k p_k / (s + p_k),   2 Im Ĝ_i(jω) ≈ h_i(ω)    (linear LSQ in c),

which has anti-stable poles.  Left multiplication of row i by the stable all-pass
B_i(s) = Π_k (p_k − s)/(p_k + s) leaves σ̄ on jω unchanged and makes B_i Γ_i
stable (B_i Ĝ_i(−s) has poles only at −p_k).  The spectral factor
W_i(s) (stable, minimum phase, |W_i(jω)|² ≈ 1 + h_i(ω)²) is a magnitude fit
(:func:`muarc.robust.dk.dfit.fit_magnitude`).  The scaled plant of the K-step is

    P_s = diag(B D_l/β, I) P diag(D_r⁻¹ W⁻¹, I) − [[B Γ W⁻¹, 0], [0, 0]],

and ‖F_l(P_s, K)‖∞ < 1 implies (1) up to the fit errors.  The certificate of an
iterate is always the analysis of the true closed loop, never this norm.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.dk.dfit import MagnitudeFit, fit_magnitude
from muarc.robust.mu.dg import complex_relaxation
from muarc.robust.mu.dg_coords import sigma_max_stack
from muarc.robust.mu.dg_gstep import g_step_bound
from muarc.robust.mu.safe import safe_upper

__all__ = [
    "DGAnalysis",
    "DGFit",
    "OddFit",
    "dg_analysis",
    "fit_dg",
    "fit_odd",
]


@dataclass(frozen=True)
class DGAnalysis:
    """Per-frequency mixed-μ upper bound with block-scalar D and G summaries.

    upper : (nw,) D,G upper bound of mixed μ (valid bound at each ω).
    upper_complex : (nw,) bound with the real blocks relaxed to complex (D only).
    d : (nw, nblocks) D magnitude per block, last block 1 (mixed certificate).
    d_complex : (nw, nblocks) D magnitudes of the complex relaxation.
    g : (nw, nblocks) real scalar G̃_i (D-normalised, mean of its diagonal),
        0 on complex blocks, in the coordinates of D_l M D_r⁻¹.
    """

    upper: np.ndarray
    upper_complex: np.ndarray
    d: np.ndarray
    d_complex: np.ndarray
    g: np.ndarray


def _block_d(D: np.ndarray, slices, sizes) -> np.ndarray:
    """|det D_i|^(1/k) per block (nw, nblocks), normalised to the last block."""
    nw = D.shape[0]
    out = np.empty((nw, len(slices)))
    for i, (sl, k) in enumerate(zip(slices, sizes, strict=True)):
        blk = D[:, sl, sl]
        _, logdet = np.linalg.slogdet(blk)
        out[:, i] = np.exp(logdet / k)
    return out / out[:, -1:]


def dg_analysis(
    M: np.ndarray, bs: BlockStructure, *, use_g: bool = True, g_level: float = 0.5
) -> DGAnalysis:
    """D,G upper bound of mixed μ on a stack M (nw, n, m), with scalar per-block scalings.

    Complex D from :func:`muarc.robust.mu.dg.safe_upper` on the complex
    relaxation, then G and a D polish by
    :func:`muarc.robust.mu.dg_gstep.g_step_bound` at every frequency (warm
    started from the neighbour's G).  With ``use_g=False`` or no real block, only
    the complex step is made; the G step is only taken where the complex bound
    is at least ``g_level`` times its peak (elsewhere G = 0, still a valid bound).


    Parameters
    ----------
    M : ndarray
        Frequency response stack (nw, n, m).
    bs : BlockStructure
        Block structure (real blocks get a G scaling).
    use_g : bool
        Use G scalings on the real blocks (else the complex bound with D only).
    g_level : float
        Relative level for the G summary.

    Returns
    -------
    DGAnalysis

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dk.dgk_scaling import dg_analysis
    >>> M = np.array([[[1.0, 2.0], [0.5, 1.0]]])
    >>> an = dg_analysis(M, BlockStructure.from_matlab([[-1, 0], [1, 1]]))
    >>> an.upper.round(4).tolist(), an.d.round(4).tolist()
    ([2.0], [[0.5, 1.0]])
    """
    M = np.asarray(M, dtype=complex)
    nw = M.shape[0]
    rel = complex_relaxation(bs)
    cu = safe_upper(M, rel)
    dc = _block_d(cu.D_left, bs.out_slices, bs.out_sizes)
    if not (use_g and bs.has_real):
        z = np.zeros((nw, bs.nblocks))
        return DGAnalysis(cu.upper.copy(), cu.upper.copy(), dc, dc, z)
    up = np.empty(nw)
    d = np.empty((nw, bs.nblocks))
    g = np.zeros((nw, bs.nblocks))
    G0 = None
    level = g_level * float(np.max(cu.upper))
    for k in range(nw):
        if cu.upper[k] < level:
            up[k], d[k] = cu.upper[k], dc[k]
            continue
        beta, Dl, Dr, G = g_step_bound(M[k], cu.D_left[k], cu.D_right[k], bs, G0=G0)
        if not np.isfinite(beta) or beta > cu.upper[k]:
            beta, Dl, Dr = float(cu.upper[k]), cu.D_left[k], cu.D_right[k]
            G = np.zeros(bs.delta_shape, complex)
        G0 = G
        up[k] = beta
        dk = _block_d(Dl[None], bs.out_slices, bs.out_sizes)[0]
        d[k] = dk
        # G̃ = D_r⁻ᴴ G D_l⁻¹ with the block-scalar D normalised to the last block
        scale = np.abs(np.linalg.slogdet(Dl[bs.out_slices[-1], bs.out_slices[-1]])[1])
        alpha = np.exp(scale / bs.out_sizes[-1])
        Gt = np.linalg.inv(Dr / alpha).conj().T @ (G / alpha**2) @ np.linalg.inv(Dl / alpha)
        for i, b in enumerate(bs.blocks):
            if b.is_real:
                gi = Gt[bs.in_slices[i], bs.out_slices[i]]
                g[k, i] = float(np.mean(np.real(np.diag(gi))))
    return DGAnalysis(up, cu.upper.copy(), d, dc, g)


# ----------------------------------------------------------------------------
# fits
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class OddFit:
    """Ĝ(s) = Σ c_k p_k/(s + p_k) with 2 Im Ĝ(jω) ≈ h(ω)."""

    poles: np.ndarray  # p_k > 0 (rad/s)
    coef: np.ndarray  # c_k
    rms_error: float

    def h(self, omega: np.ndarray) -> np.ndarray:
        w = np.asarray(omega, float)[:, None]
        return np.sum(-2.0 * self.coef * self.poles * w / (w * w + self.poles**2), axis=1)


def _odd_basis(omega: np.ndarray, poles: np.ndarray) -> np.ndarray:
    w = omega[:, None]
    return -2.0 * poles * w / (w * w + poles**2)


def _odd_coef(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    reg = 1e-6 * max(float(np.linalg.norm(A)), 1e-12)
    Aa = np.vstack([A, reg * np.eye(A.shape[1])])
    return np.linalg.lstsq(Aa, np.concatenate([y, np.zeros(A.shape[1])]), rcond=None)[0]


def fit_odd(
    omega: np.ndarray,
    h: np.ndarray,
    weights: np.ndarray,
    n_poles: int,
    *,
    optimise_poles: bool = True,
) -> OddFit:
    """Weighted least squares h(ω) ≈ 2 Im Ĝ(jω) = Σ c_k (−2 p_k ω/(ω² + p_k²)).

    Variable projection: the residues c_k are the linear least-squares solution
    for given poles; the log-poles (started log-spaced over the band where
    weights·|h| is significant, kept within a decade of the grid) are refined by
    :func:`scipy.optimize.least_squares` (if ``optimise_poles``).

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(0.1, 100.0, 60)
    >>> h = -2 * 3.0 * 2.0 * w / (w**2 + 4.0)        # 2 Im of 3·2/(s + 2)
    >>> f = fit_odd(w, h, np.ones_like(w), 1)
    >>> round(float(f.poles[0]), 3), round(float(f.coef[0]), 3)
    (2.0, 3.0)
    """
    from scipy.optimize import least_squares

    omega = np.asarray(omega, float)
    sig = np.abs(h) * weights
    keep = sig >= 1e-3 * max(float(sig.max()), 1e-300)
    lo, hi = float(omega[keep].min()) / 2.0, float(omega[keep].max()) * 2.0
    p0 = np.geomspace(lo, hi, n_poles) if n_poles > 1 else np.array([np.sqrt(lo * hi)])
    y = weights * h

    def resid(lp: np.ndarray) -> np.ndarray:
        A = weights[:, None] * _odd_basis(omega, np.exp(lp))
        return A @ _odd_coef(A, y) - y

    lb = np.full(n_poles, np.log(omega.min() / 10.0))
    ub = np.full(n_poles, np.log(omega.max() * 10.0))
    x0 = np.clip(np.log(p0), lb + 1e-9, ub - 1e-9)
    lp = x0
    if optimise_poles:
        sol = least_squares(resid, x0, bounds=(lb, ub), max_nfev=100 * n_poles)
        lp = sol.x if np.sum(resid(sol.x) ** 2) <= np.sum(resid(x0) ** 2) else x0
    poles = np.sort(np.exp(lp))
    # distinct poles keep the all-pass/residue formulas well conditioned
    for k in range(1, poles.size):
        poles[k] = max(poles[k], poles[k - 1] * 1.05)
    A = weights[:, None] * _odd_basis(omega, poles)
    coef = _odd_coef(A, y)
    err = A @ coef - y
    rms = float(np.sqrt(np.sum(err**2) / max(np.sum(weights**2), 1e-300)))
    return OddFit(poles, coef, rms)


def _order_fit(omega, mag, weights, max_order, tol) -> MagnitudeFit:
    """Lowest order <= ``max_order`` with fit error <= ``tol`` (else the best one)."""
    return fit_magnitude(omega, mag, max_order, weights=weights, tol=tol)


@dataclass(frozen=True)
class DGFit:
    """Rational scalings of all blocks (the last, performance block: D = 1, G = 0).

    d_fits : one MagnitudeFit per block (D_i(s)).
    w_fits : per block the spectral factor W_i(s) of 1 + h_i² (None: no G).
    g_fits : per block the OddFit of h_i = g_i/β (None: no G).
    beta : the level β that h = g/β refers to.
    """

    d_fits: tuple[MagnitudeFit, ...]
    w_fits: tuple[MagnitudeFit | None, ...]
    g_fits: tuple[OddFit | None, ...]
    beta: float

    @property
    def d_orders(self) -> tuple[int, ...]:
        return tuple(f.order for f in self.d_fits)

    @property
    def uses_g(self) -> bool:
        return any(f is not None for f in self.g_fits)


def _unit() -> MagnitudeFit:
    one = ct.ss([], [], [], [[1.0]])
    return MagnitudeFit(one, one, 0, 0.0, 0.0, 1.0, np.zeros(0), np.zeros(0), ())


def fit_dg(
    omega: np.ndarray,
    d: np.ndarray,
    g: np.ndarray | None,
    bs: BlockStructure,
    weights: np.ndarray,
    beta: float,
    *,
    max_d_order: int = 4,
    g_poles: int = 3,
    tol: float = 0.05,
    h_max: float = 5.0,
    M: np.ndarray | None = None,
    d_fits: tuple[MagnitudeFit, ...] | None = None,
) -> DGFit:
    """Fit D_i(s) to d[:, i] and (where ``g`` is nonzero on a real block) Ĝ_i, W_i.

    h_i = g_i/β is clipped to ±``h_max`` before the fit: the optimal G of the
    bound is often unbounded (reached only as G → ∞, see ``mu_mixed``), where
    (1) saturates and a low-order rational fit would be dominated by it.  If the
    stack ``M`` is given, h is then re-optimised at every frequency within
    ±``h_max`` for the *fitted* D (minimising the left side of (1)), the poles
    of Ĝ_i are optimised too, and the Ĝ_i are polished on the peak of (1);
    without ``M`` the Ĝ_i are linear least-squares fits with log-spaced poles.


    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s), shape (nw,).
    d : ndarray
        D magnitudes per block (nw, nblocks).
    g : ndarray or None
        Scalar G per block (nw, nblocks), or None (D only).
    bs : BlockStructure
        Block structure, performance block last.
    weights : ndarray
        Fit weight per frequency.
    beta : float
        Level β that ``h = g / β`` refers to.
    max_d_order, g_poles : int
        Largest D order and number of poles of the odd G fit.
    tol, h_max : float
        Relative fit tolerance and clip of ``|h|``.
    M : ndarray, optional
        Stack (nw, n, m) to re-optimise h for the fitted D.
    d_fits : tuple of MagnitudeFit, optional
        D fits already made from the same ``d``, ``weights``, ``max_d_order``
        and ``tol`` (another fit's ``d_fits``), reused instead of refitted.

    Returns
    -------
    DGFit

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dk.dgk_scaling import dg_analysis, fit_dg
    >>> from muarc.robust.freqresp import freqresp_arrays
    >>> w = np.logspace(-1, 1, 20)
    >>> a, b, c = -np.eye(1), np.array([[1.0, 0.0]]), np.array([[1.0], [0.0]])
    >>> M = freqresp_arrays(a, b, c, np.array([[0, 2.0], [0.5, 0]]), w)
    >>> bs = BlockStructure.from_matlab([[-1, 0], [1, 1]])
    >>> an = dg_analysis(M, bs)
    >>> fit = fit_dg(w, an.d, an.g, bs, np.ones(w.size), float(an.upper.max()))
    >>> fit.d_orders, fit.uses_g
    ((0, 0), True)
    """
    w_fits, g_fits = [], []
    if d_fits is None:
        d_fits = [_order_fit(omega, d[:, i], weights, max_d_order, tol)
                  for i in range(bs.nblocks - 1)] + [_unit()]  # fmt: skip
    d_fits = list(d_fits)
    hdat = None
    if g is not None:
        hdat = np.clip(g / beta, -h_max, h_max)
        if M is not None:
            hdat = _reoptimise_h(omega, np.asarray(M), bs, d_fits, beta, hdat, h_max)
    odd: list[OddFit | None] = []
    for i, b in enumerate(bs.blocks):
        gi = None if hdat is None or not b.is_real else hdat[:, i]
        if gi is None or float(np.max(np.abs(gi) * weights)) < 1e-3:
            odd.append(None)
            continue
        odd.append(fit_odd(omega, gi, weights, g_poles, optimise_poles=M is not None))
    if M is not None and any(o is not None for o in odd):
        odd = _polish_odd(omega, np.asarray(M), bs, d_fits, beta, odd)
    for o in odd:
        if o is None:
            w_fits.append(None)
            g_fits.append(None)
            continue
        hfit = o.h(omega)
        w_fits.append(_order_fit(omega, np.sqrt(1.0 + hfit**2), weights, 4, 0.02))
        g_fits.append(o)
    return DGFit(tuple(d_fits), tuple(w_fits), tuple(g_fits), float(beta))


def _polish_odd(omega, M, bs, d_fits, beta, odd) -> list:
    """Refine the Ĝ_i (log-poles and residues) to minimise the peak over ω of (1).

    Smoothed maximum (log-sum-exp, temperature 1 % of the start value) of the left
    side of (1) with the fitted D and the exact |W| = sqrt(1 + h²); the start
    (least-squares fits of the per-frequency h) is kept if it is not improved.
    """
    from scipy.optimize import minimize

    dv = np.stack([np.abs(f(omega)) for f in d_fits], axis=1)
    A = dv[:, bs.out_index][:, :, None] * M / dv[:, bs.in_index][:, None, :] / beta
    idx = [i for i, o in enumerate(odd) if o is not None]
    sizes = [odd[i].poles.size for i in idx]

    def unpack(x):
        out, j = [], 0
        for n in sizes:
            out.append((np.exp(x[j : j + n]), x[j + n : j + 2 * n]))
            j += 2 * n
        return out

    def lhs_all(x):
        X = A.astype(complex)
        for (p, c), i in zip(unpack(x), idx, strict=True):
            h = np.sum(_odd_basis(omega, p) * c, axis=1)
            for r in range(bs.blocks[i].rows):
                so = bs.out_slices[i].start + r
                si = bs.in_slices[i].start + r
                X[:, so, si] -= 1j * h
                X[:, :, si] /= np.sqrt(1.0 + h * h)[:, None]
        return sigma_max_stack(X)

    x0 = np.concatenate([np.concatenate([np.log(odd[i].poles), odd[i].coef]) for i in idx])
    v0 = lhs_all(x0)
    t = 0.01 * float(np.max(v0))

    def smooth(x):
        v = lhs_all(x)
        m = float(np.max(v))
        if not np.isfinite(m):
            return 1e300
        return m + t * float(np.log(np.sum(np.exp((v - m) / t))))

    lo, hi = np.log(omega.min() / 10.0), np.log(omega.max() * 10.0)
    bounds = []
    for n in sizes:
        bounds += [(lo, hi)] * n + [(None, None)] * n
    res = minimize(smooth, x0, method="L-BFGS-B", bounds=bounds, options={"maxiter": 200})
    x = res.x if np.max(lhs_all(res.x)) < np.max(v0) else x0
    out = list(odd)
    for (p, c), i in zip(unpack(x), idx, strict=True):
        order = np.argsort(p)
        p, c = p[order], c[order]
        for k in range(1, p.size):  # distinct poles (all-pass / residue formulas)
            p[k] = max(p[k], p[k - 1] * 1.05)
        out[i] = OddFit(p, c, odd[i].rms_error)
    return out


def _lhs(A: np.ndarray, bs: BlockStructure, real: list[int], hv: np.ndarray) -> float:
    """σ̄((A − jH) W⁻¹) at one frequency for block-scalar h on the real blocks."""
    X = A.astype(complex)
    for h, i in zip(hv, real, strict=True):
        so, si = bs.out_slices[i], bs.in_slices[i]
        X[so, si] -= 1j * h * np.eye(bs.blocks[i].rows)
        X[:, si] /= np.sqrt(1.0 + h * h)
    return float(sigma_max_stack(X))


def _reoptimise_h(omega, M, bs, d_fits, beta, h0, h_max) -> np.ndarray:
    from scipy.optimize import minimize

    real = [i for i, b in enumerate(bs.blocks) if b.is_real]
    dv = np.stack([np.abs(f(omega)) for f in d_fits], axis=1)
    dl, dr = dv[:, bs.out_index], dv[:, bs.in_index]
    A = dl[:, :, None] * M / dr[:, None, :] / beta
    out = h0.copy()
    bounds = [(-h_max, h_max)] * len(real)
    for k in range(omega.size):
        x0 = h0[k, real]
        f0 = _lhs(A[k], bs, real, x0)
        zero = _lhs(A[k], bs, real, np.zeros(len(real)))
        start = x0 if f0 <= zero else np.zeros(len(real))
        res = minimize(
            lambda x, k=k: _lhs(A[k], bs, real, x), start, method="L-BFGS-B", bounds=bounds
        )
        best = res.x if res.fun <= min(f0, zero) else start
        out[k, real] = best
    return out


# ----------------------------------------------------------------------------
# realisations
# ----------------------------------------------------------------------------
