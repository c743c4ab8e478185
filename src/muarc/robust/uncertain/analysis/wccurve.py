"""Worst-case gain over frequency (MATLAB ``wcsigma``-like data).

At one frequency ω let M = M(jω) be the normalised LFT data of the system
(:func:`muarc.uncertain.lftdata`), inputs [w; u], outputs [z; y].  The worst-case
gain over the unit ball,

    g(ω) = max_{Δ ∈ B_Δ} σ̄(F_u(M, Δ)),

is a skewed μ problem by the main-loop theorem (Zhou, Doyle & Glover 1996,
Thm 11.7): with a full complex performance block Δ_p (n_in × n_out) appended,
μ_{diag(Δ, Δ_p)}(diag(I, I/γ)·M) < 1 iff μ_Δ(M11) < 1 and g(ω) < γ.  So

- **upper**: the smallest γ tried whose μ upper bound (``mussv``, certified by
  its D,G scalings) is ≤ 1; γ is found per frequency by a secant on
  log μ(γ) against log γ, each try nudged to the certified side;
  ``inf`` where μ_Δ(M11) ≥ 1 (a singular I − M11 Δ inside the ball);
- **lower**: σ̄(F_u(M, Δ)) of concrete perturbations in the unit ball — the
  nominal Δ = 0 and the uncertainty part of ``mussv``'s lower-bound Δ at the
  final γ (scaled into the ball when larger), improved by a coordinate search
  over the real parameters (a grid scan and golden section per parameter).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from muarc.robust.mu.mussv import mussv
from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.lft import freqresp
from muarc.robust.uncertain.models.sampling import lftdata
from muarc.robust.uncertain.models.system import as_uss

__all__ = ["WcgainCurve", "wcgain_curve"]


@dataclass(frozen=True)
class WcgainCurve:
    """Per-frequency bounds of the worst-case gain over the stated uncertainty.

    Attributes
    ----------
    omega : numpy.ndarray
        Frequencies (rad/s).
    lower, upper : numpy.ndarray
        lower[i] ≤ max_Δ σ̄(S(jω_i, Δ)) ≤ upper[i] (units of the system's gain).
    nominal : numpy.ndarray
        σ̄ of the nominal response.
    """

    omega: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    nominal: np.ndarray


def _check_omega(omega: Any) -> np.ndarray:
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise UncertainTypeError(
            f"omega: expected an array of frequencies (rad/s), found {omega!r:.200}"
        ) from None
    if w.ndim != 1 or w.size == 0 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise UncertainDimensionError(
            f"omega: expected a non-empty 1-D array of finite frequencies >= 0, found "
            f"{np.array2string(np.atleast_1d(w), threshold=8)[:200]}"
        )
    return w


def _fu(H: np.ndarray, delta: np.ndarray, nz: int, nw: int) -> np.ndarray:
    """σ̄(F_u(H, Δ)) per frequency; inf where I − H11 Δ is singular."""
    out = np.empty(H.shape[0])
    for k in range(H.shape[0]):
        h11, h12 = H[k, :nz, :nw], H[k, :nz, nw:]
        h21, h22 = H[k, nz:, :nw], H[k, nz:, nw:]
        try:
            x = np.linalg.solve(np.eye(nz) - h11 @ delta[k], h12)
        except np.linalg.LinAlgError:
            out[k] = np.inf
            continue
        out[k] = np.linalg.norm(h22 + h21 @ delta[k] @ x, 2)
    return out


def _into_ball(delta: np.ndarray, blocks, nw: int, nz: int) -> np.ndarray:
    """Δ (nf, nw, nz) with every block scaled into the unit ball."""
    out = np.array(delta[:, :nw, :nz], dtype=complex)
    w0 = z0 = 0
    for b in blocks:
        part = out[:, w0 : w0 + b.rows, z0 : z0 + b.cols]
        nrm = np.linalg.norm(part, 2, axis=(1, 2)) if part.size else np.zeros(out.shape[0])
        part /= np.maximum(nrm, 1.0)[:, None, None]
        w0, z0 = w0 + b.rows, z0 + b.cols
    return out


def _real_search(H, delta, blocks, nz, nw, rounds: int = 2, n_scan: int = 41) -> np.ndarray:
    """Best σ̄(F_u(H, Δ)) by coordinate search over the real parameters, per frequency.

    Starts from ``delta`` (in the ball) and from Δ = 0 for the real parameters; each
    real δ_i is scanned on a grid of [−1, 1] and refined by golden section around
    the best grid point (the others held).  Every value is that of a Δ in the ball.
    """
    nf = H.shape[0]
    offs, w0, z0 = [], 0, 0
    for b in blocks:
        if b.atom.kind == "real":
            offs.append((w0, b.rows))
        w0, z0 = w0 + b.rows, z0 + b.cols

    def value(d):
        v = _fu(H, d, nz, nw)
        return np.where(np.isfinite(v), v, -np.inf)

    best_d = np.array(delta)
    best = value(best_d)
    if not offs:
        return np.maximum(best, 0.0)
    grid = np.linspace(-1.0, 1.0, n_scan)
    h = grid[1] - grid[0]
    idx = np.arange(nf)

    def with_value(d, w0, k, x):
        e = np.array(d)
        e[idx, w0 : w0 + k, w0 : w0 + k] = 0.0
        for j in range(k):
            e[idx, w0 + j, w0 + j] = x
        return e

    for _ in range(rounds):
        for w0, k in offs:
            vals = np.stack([value(with_value(best_d, w0, k, x)) for x in grid])
            x0 = grid[np.argmax(vals, axis=0)]
            a, b = np.maximum(x0 - h, -1.0), np.minimum(x0 + h, 1.0)
            g = (np.sqrt(5.0) - 1.0) / 2.0
            for _ in range(30):  # golden section on a unimodal neighbourhood
                c1, c2 = b - g * (b - a), a + g * (b - a)
                up = value(with_value(best_d, w0, k, c1)) < value(with_value(best_d, w0, k, c2))
                a, b = np.where(up, c1, a), np.where(up, b, c2)
            for x in (x0, 0.5 * (a + b)):
                cand = with_value(best_d, w0, k, x)
                v = value(cand)
                better = v > best
                best = np.where(better, v, best)
                best_d[better] = cand[better]
    return np.maximum(best, 0.0)


def wcgain_curve(sys: Any, omega: Any, *, rtol: float = 1e-2, max_iter: int = 8) -> WcgainCurve:
    """Lower and upper bounds of the worst-case gain σ̄ at each frequency.

    Parameters
    ----------
    sys : USS
    omega : array of float
        Frequencies (rad/s, finite, ≥ 0).
    rtol : float
        Target relative accuracy of the upper bound's γ search.
    max_iter : int
        Maximum μ evaluations per frequency for the upper bound.

    Returns
    -------
    WcgainCurve

    Examples
    --------
    k/(s + 1) with k ∈ [0.8, 1.2]: the worst case is k = 1.2 at every frequency,
    gain 1.2/√(1 + ω²).

    >>> import control as ct
    >>> import numpy as np
    >>> from muarc.uncertain import ureal, uss, wcgain_curve
    >>> G = uss(ct.tf([1.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    >>> c = wcgain_curve(G, [0.0, 1.0])
    >>> [round(float(x), 4) for x in c.lower]
    [1.2, 0.8485]
    >>> bool(np.all(c.lower <= c.upper) and np.all(c.upper <= 1.01 * c.lower))
    True
    """
    sys = as_uss(sys)
    w = _check_omega(omega)
    _, blk, _ = lftdata(sys)
    r = sys.realization
    nw, nz = r.nw, r.nz
    H = freqresp(r.a, r.b, r.c, r.d, w)
    nominal = np.linalg.norm(H[:, nz:, nw:], 2, axis=(1, 2))
    if not sys.blocks:
        return WcgainCurve(w, nominal.copy(), nominal.copy(), nominal)
    lower = nominal.copy()
    upper = np.full(w.size, np.inf)
    mu11 = mussv(H[:, :nz, :nw], blk, lower=False).upper
    ok = np.flatnonzero(np.atleast_1d(mu11) < 1.0)
    if ok.size:
        up, delta = _gamma_search(H[ok], blk, nz, nw, nominal[ok], rtol, max_iter)
        upper[ok] = up
        lo = _real_search(H[ok], _into_ball(delta, sys.blocks, nw, nz), sys.blocks, nz, nw)
        lower[ok] = np.maximum(lower[ok], lo)
    return WcgainCurve(w, lower, upper, nominal)


def _gamma_search(H, blk, nz, nw, nominal, rtol, max_iter):
    """Smallest certified γ per frequency (secant on log μ vs log γ) and the last Δ."""
    ny, nu = H.shape[1] - nz, H.shape[2] - nw
    blk_aug = np.vstack([np.asarray(blk, int).reshape(-1, 2), [[nu, ny]]])
    nf = H.shape[0]
    best = np.full(nf, np.inf)
    gamma = np.maximum(nominal, 1e-300) * (1.0 + 4 * rtol)
    prev: tuple[np.ndarray, np.ndarray] | None = None
    delta = np.zeros((nf, nw + nu, nz + ny), complex)
    for _ in range(max_iter):
        Hs = H.copy()
        Hs[:, nz:, :] /= gamma[:, None, None]
        res = mussv(Hs, blk_aug, lower=True)
        mu = np.atleast_1d(res.upper)
        delta = np.asarray(res.delta).reshape(nf, nw + nu, nz + ny)
        best = np.where(mu <= 1.0, np.minimum(best, gamma), best)
        # μ(γ) → μ(M11) < 1 for γ → ∞ and grows like 1/γ for γ → 0: secant in log-log
        lg, lm = np.log(gamma), np.log(np.maximum(mu, 1e-300))
        if prev is None:
            step = lm  # slope −1 at first (the performance block dominating)
        else:
            slope = (lm - prev[1]) / np.where(lg != prev[0], lg - prev[0], 1.0)
            slope = np.where((slope < -1e-3) & np.isfinite(slope), slope, -1.0)
            step = -lm / slope
        prev = (lg, lm)
        target = np.exp(lg + step) * (1.0 + rtol / 2)
        if np.all(best <= target * (1.0 + rtol)) and np.all(np.isfinite(best)):
            break
        gamma = np.where(np.isfinite(target) & (target > 0), target, 2.0 * gamma)
    return best, delta
