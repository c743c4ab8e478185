"""Worst-case peak gain of an uncertain system (MATLAB ``wcgain``).

sup over the normalised uncertainty (|δ_i| ≤ 1, ‖Δ_j‖∞ ≤ 1) of ‖F_u(M, Δ)‖∞.

Upper bound — main loop theorem (Zhou, Doyle & Glover 1996, Thm. 11.7;
Skogestad & Postlethwaite 2005, §8.10): with a fictitious full block
Δ_p (nu×ny) closing y → u and M_γ = diag(I, I/γ)·M, μ_{diag(Δ,Δ_p)}(M_γ(jω)) ≤ 1
implies σ̄(F_u(M(jω), Δ)) ≤ γ for all admissible Δ.  For fixed D,G scalings
(normalised to weight 1 on Δ_p, and an overall factor c on the uncertainty
part) the smallest such γ is a generalised eigenvalue:

    Mᴴ diag(c X_ul, I/γ²) M + j c(G M − Mᴴ Gᴴ) ≼ diag(c X_ur, I)
    ⇔ γ² ≥ λ_max(M_yᴴ M_y, diag(0, I) − c K),
    K = M_zᴴ X_ul M_z + j(G M − Mᴴ Gᴴ) − diag(X_ur, 0),

minimised over c by a grid and golden section.  The sweep over frequency is
the tiered branch-and-bound of :mod:`muarc.robust.mu.sweep` with this value.

Lower bound — concrete perturbations within the ranges, their peak gain
computed by :func:`muarc.robust.norms.hinfnorm`: the nominal, the vertices and
random points of the real-parameter box, and the uncertainty part of a μ
lower-bound perturbation of M_γ at the peak frequency (full blocks realised as
stable all-pass interpolants).  ``lower`` is the peak gain of the returned
``worst_sample``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure, ComplexFullBlock
from muarc.robust.freqresp import default_omega
from muarc.robust.mu.dg import (
    complex_relaxation,
    dg_upper_bound,
    fast_relaxation,
)
from muarc.robust.mu.safe import safe_upper
from muarc.robust.mu.sweep import Sweep
from muarc.robust.norms import hinfnorm
from muarc.robust.uncertain.analysis.destabilize import LoopModel
from muarc.robust.uncertain.analysis.robstab import RobstabResult, mu_lower_bounds, robstab
from muarc.robust.uncertain.models.levels import at_level
from muarc.robust.uncertain.models.lft import freqresp
from muarc.robust.uncertain.models.system import as_uss

__all__ = ["WcgainResult", "wcgain"]


@dataclass(frozen=True)
class WcgainResult:
    """Worst-case peak gain bounds and the perturbation that reaches ``lower``.

    Attributes
    ----------
    lower, upper : float
        lower ≤ worst-case peak gain ≤ upper (inf if the uncertain system is not
        robustly stable for the ranges, or upper = inf if that is undecided).
    critical_frequency : float
        rad/s of the peak gain of ``worst_sample``.
    worst_perturbation, worst_perturbation_normalized : dict
        atom name → value (atom units / normalised) of the worst sample found.
    worst_sample : control.StateSpace or None
        The system at that perturbation; its peak gain is ``lower``.
    nominal_gain : float
    robust_stability : RobstabResult
    omega, gain_upper : numpy.ndarray
        Frequencies of the sweep and the worst-case gain bound there.
    status : str
    history : tuple
    seconds : float
    """

    lower: float
    upper: float
    critical_frequency: float
    worst_perturbation: dict[str, Any]
    worst_perturbation_normalized: dict[str, Any]
    worst_sample: ct.StateSpace | None
    nominal_gain: float
    robust_stability: RobstabResult = field(repr=False)
    omega: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    gain_upper: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    status: str = ""
    history: tuple = field(default=(), repr=False)
    seconds: float = 0.0


class _Open(tuple):
    """A tier-1 certificate (X_ul, X_ur, G) of a γ′ found from below: not a fixed point."""


class GainProblem:
    """Per-frequency worst-case gain bound (value = γ) for :class:`Sweep`."""

    def __init__(self, bs_unc: BlockStructure, nz: int, nw: int, ny: int, nu: int):
        self.bs_u = bs_unc
        self.bs = BlockStructure((*bs_unc.blocks, ComplexFullBlock(nu, ny)))
        self.nz, self.nw, self.ny, self.nu = nz, nw, ny, nu
        any_rep = any(b.is_scalar and b.rows > 1 for b in bs_unc.blocks)
        self.cplx = complex_relaxation(self.bs)
        self.bs0 = fast_relaxation(self.bs) if any_rep else self.cplx
        self.max_tier = 1 if bs_unc.has_real else 0
        self._cgrid = np.geomspace(1e-4, 1e4, 25)

    def _scaled(self, M: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        Mg = np.array(M, copy=True)
        Mg[..., self.nz :, :] /= np.asarray(gamma)[..., None, None]
        return Mg

    def cert(self, Dl, Dr, G):
        """(X_ul, X_ur, G) of a D,G certificate, normalised to weight 1 on Δ_p.

        The uncertainty part keeps X_ul and X_ur from one D (they must commute
        with Δ); the relative weight c against Δ_p is optimised in :meth:`evaluate`.
        """
        Xl = Dl.conj().T @ Dl
        Xr = Dr.conj().T @ Dr
        p = float(np.real(Xr[-1, -1]))
        nz, nw = self.nz, self.nw
        Gn = None if G is None else np.asarray(G)[:nw, :nz] / p
        return (Xl[:nz, :nz] / p, Xr[:nw, :nw] / p, Gn)

    def evaluate(self, M: np.ndarray, sc) -> float:
        if sc is None:  # no feasible certificate (e.g. every γ tried was too small)
            return np.inf
        Xul, Xur, G = sc
        nz, nw, nu = self.nz, self.nw, self.nu
        Mz, My = M[:nz], M[nz:]
        K = Mz.conj().T @ Xul @ Mz
        if G is not None and G.size:
            GM = np.zeros((nw + nu, nw + nu), complex)
            GM[:nw] = G @ M[:nz]
            K = K + 1j * (GM - GM.conj().T)
        K[:nw, :nw] -= Xur
        K = 0.5 * (K + K.conj().T)
        P = My.conj().T @ My
        P = 0.5 * (P + P.conj().T)
        E = np.zeros_like(K)
        E[nw:, nw:] = np.eye(nu)
        xs = max(
            float(np.linalg.norm(Xul, 2)) if Xul.size else 0.0,
            float(np.linalg.norm(Xur, 2)) if Xur.size else 0.0,
            1e-300,
        )
        c0 = np.log10(1.0 / xs)  # c·X of order one
        lo, hi = c0 - 4.0, c0 + 4.0  # log10 c
        best = np.inf
        for it in range(7):  # nested grids in log10 c (γ²(c) is unimodal in practice)
            lc = np.linspace(lo, hi, 9)
            vals = _gev_max(P, E, K, 10.0**lc)
            k = int(np.argmin(vals))
            best = min(best, float(vals[k]))
            step = lc[1] - lc[0]
            if not np.isfinite(vals[k]) or (k in (0, 8) and it < 3):
                # nothing feasible or optimum at the edge: look further out
                shift = -8.0 if (k == 0 or not np.isfinite(vals[k])) else 8.0
                lo, hi = lo + shift, hi + shift
                continue
            lo, hi = lc[k] - step, lc[k] + step
        return float(np.sqrt(max(best, 0.0)))

    def cheap(self, M: np.ndarray, dg: bool = True, level: float = 0.0) -> tuple[np.ndarray, list]:
        nom = np.linalg.norm(M[:, self.nz :, self.nw :], 2, axis=(1, 2))
        gamma = np.maximum(nom * 1.05, 1e-12)
        best = np.full(len(M), np.inf)
        scs: list = [None] * len(M)
        for _ in range(3):
            r = safe_upper(self._scaled(M, gamma), self.bs0)
            for k in range(len(M)):
                sc = self.cert(r.D_left[k], r.D_right[k], None)
                v = self.evaluate(M[k], sc)
                if r.upper[k] < 1.0:  # main loop theorem: μ(M_γ) < 1 ⇒ gain < γ
                    v = min(v, float(gamma[k]))
                if v < best[k]:
                    best[k], scs[k] = v, sc
            gamma = np.maximum(np.where(np.isfinite(best), best, 2.0 * gamma), 1e-12)
        return best, scs

    def tier1(self, M: np.ndarray, value: float, sc, warm=None) -> tuple[float, Any]:
        """D,G certificate at γ, then the γ it certifies, iterated to a fixed point.

        The certificate of M_γ is polished (:func:`dg_upper_bound`) at the current γ.
        Its β = μ bound of M_γ certifies γ itself when β < 1 (main loop theorem),
        and :meth:`evaluate` gives the smallest γ′ its scalings certify; the next γ
        is γ′ (typically 3–5 rounds to 1e-3), or, when the scalings certify no
        finite γ′, γ is moved towards the μ = 1 boundary (β < 1) or raised (β ≥ 1).
        A start below the worst-case gain (β ≥ 1, γ′ > γ) ends after one solve with
        γ′; its certificate is returned marked :class:`_Open` (see :meth:`polish`).
        The returned certificate may be None (nothing certified: value inf).
        """
        nom = float(np.linalg.norm(M[self.nz :, self.nw :], 2))
        gamma = max(value if np.isfinite(value) else 1.5 * max(nom, 1e-12), 1e-12)
        best, best_sc, open_ = self._fixed_point(M, gamma, value, sc)
        return best, (_Open(best_sc) if open_ and best_sc is not None else best_sc)

    def polish(self, M: np.ndarray, value: float, sc, target: float = 0.0) -> tuple[float, Any]:
        """The fixed point of :meth:`tier1` from above, at a peak whose tier-1 solve
        started below the worst-case gain and stopped at its first γ′ (an
        :class:`_Open` certificate); any other peak is kept as it is.  Elsewhere such
        a γ′ stays: a valid, if loose, bound that the pruning only compares with the peak."""
        if not isinstance(sc, _Open) or not value > target or not np.isfinite(value):
            return value, sc
        best, best_sc, _ = self._fixed_point(M, value, value, tuple(sc))
        return best, best_sc

    def _fixed_point(self, M: np.ndarray, gamma: float, value: float, sc):
        """(best γ, its certificate, stopped below the worst-case gain) from γ."""
        best, best_sc = value, sc
        for it in range(10):
            Mg = self._scaled(M[None], np.array([gamma]))
            # a fresh start from the complex D at every γ: warm starts from the
            # previous γ were seen to stall ~5 % above the fixed point
            rc = safe_upper(Mg, self.cplx)
            beta, Dl, Dr, G = dg_upper_bound(Mg[0], rc.D_left[0], rc.D_right[0], self.bs)
            sc1 = self.cert(Dl, Dr, G)
            v = self.evaluate(M, sc1)
            if beta < 1.0:
                v = min(v, gamma)
            gained = v < best * (1.0 - 1e-3)
            if v < best:
                best, best_sc = v, sc1
            if not np.isfinite(v):
                gamma *= 1.5
                continue
            if not gained and it >= 4:  # the fixed point iteration has stalled
                break
            if v >= gamma * (1.0 - 1e-3):
                if beta >= 1.0 or v > gamma:
                    return best, best_sc, v > gamma
                # γ certified by β < 1 only: step towards the boundary μ(M_γ) = 1
                gamma *= 0.5 * (1.0 + beta)
                continue
            gamma = max(v, 1e-12)
        return best, best_sc, False

    def tier2(self, M, values, scs):  # pragma: no cover - not used (no final check)
        return values, scs


def _gev_max(P: np.ndarray, E: np.ndarray, K: np.ndarray, cs: np.ndarray) -> np.ndarray:
    """λ_max(P, E − cK) for each c (inf where E − cK is not positive definite)."""
    Q = E[None] - cs[:, None, None] * K[None]
    ev = np.linalg.eigvalsh(Q)
    out = np.full(cs.size, np.inf)
    pd = ev[:, 0] > 1e-12 * np.maximum(1.0, np.abs(ev[:, -1]))
    if np.any(pd):
        L = np.linalg.cholesky(Q[pd])
        Li = np.linalg.inv(L)
        A = Li @ P[None] @ Li.conj().transpose(0, 2, 1)
        out[pd] = np.linalg.eigvalsh(0.5 * (A + A.conj().transpose(0, 2, 1)))[:, -1]
    return out


def _local_search(model: LoopModel, offer, current, max_rounds: int = 3) -> None:
    """Coordinate-wise golden-section ascent of the peak gain over the real parameters.

    Starts from the current best sample (its real values, clipped to [−1, 1]);
    every evaluated point is offered to the lower bound, so the result stays a
    verified sample; ``offer`` returns the sample's peak gain (None outside the
    ranges).  Interior worst cases (not at a vertex) occur e.g. when the
    stiffness moves a resonance along a filter's roll-off.
    """
    idx = model.real_idx
    if not idx:
        return
    phi = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(max_rounds):
        start = list(current())
        for i in idx:
            base = list(current())

            def gain(x: float, base=base, i=i) -> float:
                v = list(base)
                v[i] = float(np.clip(x, -1.0, 1.0))
                g = offer(v)  # the sample's peak gain, computed once
                return _peak_gain(model.sample_system(v))[0] if g is None else g

            a, b = -1.0, 1.0
            x1, x2 = b - phi * (b - a), a + phi * (b - a)
            f1, f2 = gain(x1), gain(x2)
            for _ in range(14):
                if f1 > f2:
                    b, x2, f2 = x2, x1, f1
                    x1 = b - phi * (b - a)
                    f1 = gain(x1)
                else:
                    a, x1, f1 = x1, x2, f2
                    x2 = a + phi * (b - a)
                    f2 = gain(x2)
        if all(
            np.array_equal(np.asarray(u), np.asarray(v))
            for u, v in zip(start, current(), strict=True)
        ):
            return  # a full round moved nothing: another one would not either


def _peak_gain(sample: ct.StateSpace | None) -> tuple[float, float]:
    if sample is None:
        return -np.inf, np.nan
    try:
        g, w = hinfnorm(sample)
    except (ValueError, np.linalg.LinAlgError):
        return -np.inf, np.nan
    return float(g), float(w)


def wcgain(
    sys: Any,
    omega: Any = None,
    *,
    rng: np.random.Generator | None = None,
    n_grid: int = 60,
    prune_rtol: float = 0.01,
    refine_levels: int = 2,
    level: float = 1.0,
) -> WcgainResult:
    """Worst-case peak gain (H∞ norm) of an uncertain system over its ranges.

    Parameters
    ----------
    sys : USS
    omega : array of float, optional
        Frequencies (rad/s) of the upper-bound analysis (default automatic, refined).
    rng : numpy.random.Generator, optional
        Default ``numpy.random.default_rng(0)``.
    n_grid, prune_rtol, refine_levels
        As in :func:`muarc.uncertain.robstab`.
    level : float
        Uncertainty level (MATLAB's ``ULevel``): the worst case over every normalised
        range scaled by ``level`` (2 = twice the stated ranges).

    Returns
    -------
    WcgainResult

    Examples
    --------
    A first-order lag k/(s + 1) with k ∈ [0.8, 1.2]: the worst case is k = 1.2
    at ω = 0 (a coarse automatic grid suffices for a response this smooth).

    >>> import control as ct
    >>> from muarc.uncertain import ureal, uss, wcgain
    >>> k = ureal("k", 1.0, percentage=20)
    >>> G = uss(ct.tf([1.0], [1.0, 1.0])) * k
    >>> r = wcgain(G, n_grid=10)
    >>> round(r.lower, 6), round(r.upper, 3), r.worst_perturbation["k"]
    (1.2, 1.2, 1.2)
    """
    t0 = time.perf_counter()
    sys = as_uss(sys)
    if level != 1.0:
        sys = at_level(sys, level)
    rng = np.random.default_rng(0) if rng is None else rng
    model = LoopModel(sys)
    nominal = model.zero()
    g_nom, w_nom = _peak_gain(model.sample_system(nominal))
    rs = robstab(
        sys, omega, rng=rng, n_grid=n_grid, prune_rtol=prune_rtol, refine_levels=refine_levels
    )
    history: list = [("robust stability", rs.lower, rs.upper, rs.critical_frequency)]
    early = _trivial_cases(model, sys, rs, g_nom, w_nom, history, t0)
    if early is not None:
        return early
    # lower bound: concrete samples within the ranges
    worst = _Worst(model, g_nom, w_nom, nominal)
    for v in model.real_directions(rng):
        worst.offer(v)
    _local_search(model, worst.offer, lambda: worst.vals)
    history.append(("parameter samples", worst.gain, np.inf, worst.omega))
    # upper bound: worst-case gain sweep (needs robust stability for the ranges)
    r = sys.realization
    pb = GainProblem(BlockStructure.from_matlab(sys.blk), r.nz, r.nw, r.ny, r.nu)

    def mfun(w: np.ndarray) -> np.ndarray:
        return freqresp(r.a, r.b, r.c, r.d, np.asarray(w, float))

    if omega is not None:
        om, levels, extra = np.asarray(omega, float).ravel(), 0, None
    else:
        om = np.append(default_omega(r.a, n_grid, zero=True, zeta_max=0.3), np.inf)
        levels = refine_levels
        extra = [w for w in (worst.omega, w_nom) if np.isfinite(w)]
    sw = Sweep(mfun, pb, (r.nz + r.ny, r.nw + r.nu))
    hist = sw.search(om, extra, prune_rtol, 4, levels, 6, False)
    k = int(np.argmax(sw.up))
    upper = float(sw.up[k]) if rs.lower >= 1.0 else np.inf
    history.append(("gain upper bound sweep", worst.gain, upper, float(sw.om[k])))
    # μ lower-bound perturbation of M_γ at the peak frequencies
    _mu_lower_samples(model, pb, mfun, sw, r.nw, r.nz, rng, worst)
    history.append(("μ lower-bound samples", worst.gain, upper, worst.omega))
    lower = worst.gain
    status = _status(lower, upper, rs.lower, omega is not None, prune_rtol)
    history.extend(("sweep " + h[0], np.nan, h[1], h[2]) for h in hist)
    return _result(
        model,
        lower,
        upper,
        worst.omega,
        worst.vals,
        model.sample_system(worst.vals),
        g_nom,
        rs,
        sw.om,
        sw.up,
        status,
        history,
        t0,
    )


class _Worst:
    """Largest peak gain over the samples offered so far (each within the ranges)."""

    def __init__(self, model: LoopModel, gain: float, omega: float, vals) -> None:
        self.model, self.gain, self.omega, self.vals = model, gain, omega, vals

    def offer(self, vals) -> float | None:
        """Peak gain of the sample ``vals`` (kept if the largest); None outside the ranges."""
        if self.model.size(vals) > 1.0 + 1e-9:
            return None
        g, w = _peak_gain(self.model.sample_system(vals))
        if g > self.gain:
            self.gain, self.omega, self.vals = g, w, vals
        return g


def _trivial_cases(model, sys, rs, g_nom, w_nom, history, t0) -> WcgainResult | None:
    """The result when the ranges are not robustly stable (gain ∞) or without uncertainty."""
    empty = np.zeros(0)
    nominal = model.zero()
    if not rs.nominal_stable or rs.upper < 1.0:
        vals = [
            rs.destabilizing_normalized.get(b.name, v)
            for b, v in zip(model.blocks, nominal, strict=True)
        ]
        return _result(
            model, np.inf, np.inf, rs.critical_frequency, vals, rs.destabilizing_sample,
            g_nom, rs, empty, empty,
            "not robustly stable within the ranges: the worst-case gain is infinite",
            history, t0,
        )  # fmt: skip
    if not sys.blocks:
        return _result(
            model, g_nom, g_nom, w_nom, nominal, model.sample_system(nominal), g_nom, rs,
            empty, empty, "no uncertainty: the nominal peak gain", history, t0,
        )  # fmt: skip
    return None


def _mu_lower_samples(model, pb, mfun, sw, nw: int, nz: int, rng, worst: _Worst) -> None:
    """Samples from the μ lower-bound perturbations of M_γ at the sweep's top frequencies."""
    top = sw.om[np.argsort(-sw.up)[:3]]
    top = top[np.isfinite(top)]
    if not top.size:
        return
    gam = np.interp(top, sw.om[np.isfinite(sw.om)], sw.up[np.isfinite(sw.om)])
    Mg = pb._scaled(mfun(top), np.maximum(gam, 1e-12))
    _, deltas = mu_lower_bounds(Mg, pb.bs, np.ones(top.size), rng)
    for j, w in enumerate(top):
        vals, size = model.from_delta(deltas[j][:nw, :nz], float(w))
        if size > 0:
            worst.offer(model.scaled(vals, 1.0 / max(size, 1.0)) if size > 1 else vals)


def _status(lower: float, upper: float, rs_lower: float, given_omega: bool, rtol: float) -> str:
    status = "worst-case gain bounds"
    if rs_lower < 1.0:
        status = "robust stability for the ranges not certified: upper bound infinite"
    elif np.isfinite(upper) and upper > lower * (1.0 + rtol):
        # wider than the sweep's pruning tolerance: the worst case is not pinned down
        gap = upper / lower - 1.0 if lower > 0.0 else np.inf
        status += f" (loose: the upper bound is {gap:.3g} relative above the lower)"
    if lower > upper:
        # never hidden by setting one bound to the other: the sample's peak can lie
        # between the analysed frequencies (given ones, or the refined grid's, whose
        # golden section stops at a relative width of 1e-4)
        status += (
            f" (the sampled peak gain {lower:.9g} exceeds the bound {upper:.9g} of the analysed "
            "frequencies" + (": its frequency is not among them)" if given_omega else ")")
        )
    return status


def _result(model, lower, upper, crit, vals, sample, g_nom, rs, om, up, status, history, t0):
    norm: dict[str, Any] = {}
    for b, v in zip(model.blocks, vals, strict=True):
        norm.setdefault(b.name, v)
    return WcgainResult(
        lower=float(lower),
        upper=float(upper),
        critical_frequency=float(crit),
        worst_perturbation=model.actual_values(vals),
        worst_perturbation_normalized=norm,
        worst_sample=sample,
        nominal_gain=float(g_nom),
        robust_stability=rs,
        omega=om,
        gain_upper=up,
        status=status,
        history=tuple(history),
        seconds=time.perf_counter() - t0,
    )
