"""Real-rational stable realisations of Δ values: interpolation and random samples.

A complex matrix Δ₀ of rank one found by μ analysis at a frequency ω₀ is
realised as a stable real-rational Δ(s) with Δ(jω₀) = Δ₀ and
‖Δ‖∞ = σ̄(Δ₀), by first-order all-pass factors
±(α − s)/(α + s) per entry of the singular vectors (Zhou, Doyle & Glover 1996,
proof of Thm. 11.9; Skogestad & Postlethwaite 2005, §8.8.3).
"""

from __future__ import annotations

import numpy as np

from muarc.robust.uncertain.models.lft import Realization

__all__ = ["allpass_vector", "interpolating_delta", "random_ltidyn"]


def _allpass_factor(phase: float, w0: float) -> tuple[float, float]:
    """(sign, α) with sign·(α − jω₀)/(α + jω₀) = e^{j·phase}; α = inf means constant."""
    ph = float(np.angle(np.exp(1j * phase)))  # (−π, π]
    if abs(ph) < 1e-14:
        return 1.0, np.inf
    if abs(abs(ph) - np.pi) < 1e-14:
        return -1.0, np.inf
    sign = 1.0
    if ph > 0:  # (α − s)/(α + s) has phase in (−π, 0): flip the sign
        sign, ph = -1.0, ph - np.pi
    # phase of (α − jω)/(α + jω) is −2 atan(ω/α)
    alpha = w0 / np.tan(-ph / 2.0)
    return sign, float(alpha)


def allpass_vector(v: np.ndarray, w0: float) -> Realization:
    """Column n×1 stable system F(s) with F(jω₀) = v and |F_i(jω)| = |v_i| for all ω.

    Parameters
    ----------
    v : ndarray
        Complex vector (n,).
    w0 : float
        Interpolation frequency (rad/s).

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import freqresp
    >>> from muarc.robust.uncertain.models.realize import allpass_vector
    >>> r = allpass_vector(np.array([1.0, 1j]), 2.0)
    >>> bool(np.abs(freqresp(r.a, r.b, r.c, r.d, np.array([2.0])) - [[[1.0], [1j]]]).max() < 1e-12)
    True
    """
    v = np.asarray(v, dtype=complex).ravel()
    n = v.size
    poles, rows_c, d = [], [], np.zeros((n, 1))
    for i, vi in enumerate(v):
        mag = abs(vi)
        sign, alpha = _allpass_factor(float(np.angle(vi)), w0)
        if not np.isfinite(alpha) or mag == 0.0:
            d[i, 0] = sign * mag
            continue
        # sign·mag·(α − s)/(α + s) = sign·mag·(−1 + 2α/(s + α))
        poles.append(alpha)
        rows_c.append((i, 2.0 * alpha * sign * mag))
        d[i, 0] = -sign * mag
    k = len(poles)
    a = -np.diag(poles) if k else np.zeros((0, 0))
    b = np.ones((k, 1))
    c = np.zeros((n, k))
    for j, (i, val) in enumerate(rows_c):
        c[i, j] = val
    return Realization(a, b, c, d, 0, 0)


def interpolating_delta(delta0: np.ndarray, w0: float) -> Realization:
    """Stable real Δ(s) (ny×nu) with Δ(jω₀) = Δ₀ and ‖Δ‖∞ = σ̄(Δ₀) for rank-one Δ₀.

    ω₀ = 0 or inf (or a real Δ₀) gives the constant real Δ₀.  A Δ₀ of higher rank
    is realised from its leading singular triple (σ̄ unchanged, Δ(jω₀) equal to
    that rank-one part).

    Parameters
    ----------
    delta0 : ndarray
        Complex matrix (ny x nu).
    w0 : float
        Interpolation frequency (rad/s).

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import freqresp
    >>> from muarc.robust.uncertain.models.realize import interpolating_delta
    >>> d = interpolating_delta(np.array([[0.5j]]), 1.0)
    >>> h = freqresp(d.a, d.b, d.c, d.d, np.array([1.0, 10.0])).ravel()
    >>> round(float(h[0].imag), 6), round(float(abs(h[1])), 6)  # 0.5j at w0, |.| = 0.5 everywhere
    (0.5, 0.5)
    """
    delta0 = np.atleast_2d(np.asarray(delta0, dtype=complex))
    ny, nu = delta0.shape
    if not np.isfinite(w0) or w0 == 0.0 or not np.any(delta0.imag):
        d = delta0.real.copy()
        return Realization(np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0)), d, 0, 0)
    U, s, Vh = np.linalg.svd(delta0)
    u = U[:, 0] * s[0]
    v = Vh[0].conj()  # Δ₀ ≈ u vᴴ; row factor interpolates vᴴ = conj(v)ᵀ
    fu = allpass_vector(u, w0)  # ny×1
    fv = allpass_vector(v.conj(), w0)  # nu×1, its transpose is the row factor
    # Δ(s) = fu(s) · fv(s)ᵀ : first the row (nu -> 1), then the column (1 -> ny)
    a2, b2, c2, d2 = fv.a.T, fv.c.T, fv.b.T, fv.d.T  # transpose of fv: 1×nu
    a1, b1, c1, d1 = fu.a, fu.b, fu.c, fu.d
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a2, np.zeros((n2, n1))], [b1 @ c2, a1]])
    b = np.vstack([b2, b1 @ d2])
    c = np.hstack([d1 @ c2, c1])
    d = d1 @ d2
    return Realization(a, b, c, d, 0, 0)


def random_ltidyn(
    rng: np.random.Generator, ny: int, nu: int, bound: float, order: int, wmin: float, wmax: float
) -> Realization:
    """Random stable real Δ(s), ‖Δ‖∞ ≤ bound: a real matrix times an all-pass.

    The gain is ``bound·u`` with u uniform on [0, 1]; the direction is a random
    real matrix of unit spectral norm; ``order`` = 1 multiplies it by
    ±(α − s)/(α + s) with α log-uniform on [wmin, wmax] (order 0: static).

    Parameters
    ----------
    rng : numpy.random.Generator
    ny, nu : int
        Size of Δ.
    bound : float
        Bound on the H-inf norm.
    order : int
        Order of the all-pass part.
    wmin, wmax : float
        Range of its pole frequencies (rad/s).

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import freqresp
    >>> from muarc.robust.uncertain.models.realize import random_ltidyn
    >>> d = random_ltidyn(np.random.default_rng(0), 1, 1, 0.5, 2, 0.1, 10.0)
    >>> bool(abs(freqresp(d.a, d.b, d.c, d.d, np.logspace(-2, 3, 200))).max() <= 0.5)
    True
    """
    D0 = rng.standard_normal((ny, nu))
    nrm = float(np.linalg.norm(D0, 2))
    D0 = D0 / (nrm if nrm > 0 else 1.0) * bound * rng.uniform(0.0, 1.0)
    if order == 0:
        return Realization(np.zeros((0, 0)), np.zeros((0, nu)), np.zeros((ny, 0)), D0, 0, 0)
    alpha = float(np.exp(rng.uniform(np.log(wmin), np.log(wmax))))
    sign = 1.0 if rng.uniform() < 0.5 else -1.0
    # D0 · sign·(α − s)/(α + s), the all-pass on the smaller side
    n = min(ny, nu)
    a = -alpha * np.eye(n)
    if nu <= ny:
        b = np.eye(nu)
        c = D0 * (2.0 * alpha * sign)
        d = -sign * D0
    else:
        b = D0 * (2.0 * alpha * sign)
        c = np.eye(ny)
        d = -sign * D0
    return Realization(a, b, c, d, 0, 0)
