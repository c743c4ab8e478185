"""μ upper bound over frequency with few expensive solves, and refinement near the peak.

The supremum over ω of a pointwise μ upper bound is found by a
branch-and-bound over a frequency set:

1. tier 0 at every frequency: :func:`muarc.robust.mussv` on the complex
   relaxation of the structure (real → complex scalar; with repeated scalars
   present, repeated → full block), a valid and cheap upper bound;
2. tier 1 — a D,G certificate (:func:`~muarc.uncertain.mu_scalings.g_step_bound`:
   the best G and block-wise D rescaling from the complex D) — only where the
   current bound exceeds the best tier-1 bound by more than ``prune_rtol``,
   largest first, a few frequencies per round;
3. after each round the D,G scalings found are reused at all other
   frequencies (:func:`~muarc.uncertain.mu_scalings.fixed_scaling_bound`, one
   generalised eigenvalue problem each), again a valid bound;
4. sub-grids are inserted around the peak and the local maxima within 2 % of it,
   and the search repeats (``refine_levels`` times);
5. finally the peak frequency is re-evaluated with ``mussv``'s own mixed solver
   (on M balanced by the complex D) and the smaller bound kept.

The result bounds sup_ω μ on the final frequency set, within ``prune_rtol``
of the best pointwise bound there.  Why not ``mussv`` mixed everywhere: on
MATLAB's two-mass example it costs ~1 s per frequency (tier 1: ~0.1 s,
within 0.3 % of it on random 3×3 tests), and for repeated real scalars
(e.g. ``[[-2, 0], [-1, 0]]``) tens of seconds per frequency.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.uncertain.mu_scalings import (
    complex_relaxation,
    fast_relaxation,
    fixed_scaling_bound,
    g_step_bound,
    safe_upper,
)

__all__ = ["MuProblem", "Sweep", "SweepResult", "default_grid", "mu_upper_sweep"]


@dataclass(frozen=True)
class SweepResult:
    """Pointwise μ upper bounds on the final frequency set (rad/s; inf allowed)."""

    omega: np.ndarray
    upper: np.ndarray
    evaluated: np.ndarray  # full bound computed here
    peak: float
    peak_omega: float
    n_full: int  # D,G certificate evaluations (tier 1 and mussv mixed)
    history: tuple[tuple[str, float, float], ...] = field(default=())  # (stage, peak, ω)


def default_grid(a: np.ndarray, n: int = 60, zeta_max: float = 0.3) -> np.ndarray:
    """Log grid over the dynamics of ``a`` (a decade beyond), 0, and points at resonances.

    Every pole with damping ≤ ``zeta_max`` adds 9 points at ω_d + k·|Re p|,
    k = −4…4 (its half-power band is about 2|Re p| wide).


    Parameters
    ----------
    a : ndarray
        State matrix.
    n : int
        Number of log-spaced points.
    zeta_max : float
        Largest damping ratio counted as a resonance.

    Returns
    -------
    ndarray
        Frequencies (rad/s), sorted.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.uncertain.mu_sweep import default_grid
    >>> default_grid(np.array([[-1.0]]), n=5).round(3).tolist()
    [0.0, 0.1, 0.316, 1.0, 3.162, 10.0]
    """
    ev = np.linalg.eigvals(a) if a.size else np.zeros(0, complex)
    mags = np.abs(ev)
    mags = mags[mags > 1e-8 * max(1.0, float(np.max(mags, initial=1.0)))]
    if mags.size == 0:
        lo, hi = 1e-2, 1e2
    else:
        lo, hi = float(mags.min()) / 10.0, float(mags.max()) * 10.0
    if hi / lo < 1e2:
        c = np.sqrt(lo * hi)
        lo, hi = c / 10.0, c * 10.0
    grid = [np.geomspace(lo, hi, n), [0.0]]
    p = ev[(ev.imag > 0) & (np.abs(ev.real) <= zeta_max * np.abs(ev))]
    if p.size:
        k = np.arange(-4, 5)
        extra = (p.imag[:, None] + np.abs(p.real)[:, None] * k[None, :]).ravel()
        grid.append(extra[extra > 0])
    return np.unique(np.concatenate(grid))


def _balanced_mixed(M: np.ndarray, bs: BlockStructure, Dcl: np.ndarray, Dcr: np.ndarray):
    """``mussv`` mixed bound of M balanced by complex D-scales; scalings mapped back.

    ``mussv``'s mixed solver started on a badly scaled M can stop far from the
    optimum (seen: 0.434 instead of 0.260 on MATLAB's two-mass example, entries
    of M ~1e4); on D_c M D_c⁻¹ it does not.  With M_b = D_cl M D_cr⁻¹ and the
    certificate (D′, G′) of M_b: D = D′ D_c and G = D_crᴴ G′ D_cl certify M.
    """
    Mb = Dcl @ M @ np.linalg.inv(Dcr)
    r = safe_upper(Mb, bs)
    Dl, Dr = r.D_left @ Dcl, r.D_right @ Dcr
    G = None if r.G is None else Dcr.conj().transpose(0, 2, 1) @ r.G @ Dcl
    return np.atleast_1d(r.upper), Dl, Dr, G


class MuProblem:
    """μ upper bound of M (the robust-stability sweep); value = μ bound."""

    def __init__(self, bs: BlockStructure):
        self.bs = bs
        self.has_real = bs.has_real
        self.rep_real = any(b.is_real and b.rows > 1 for b in bs.blocks)
        any_rep = any(b.is_scalar and b.rows > 1 for b in bs.blocks)
        self.cplx = complex_relaxation(bs)
        if not self.has_real:
            self.bs0, self.max_tier = bs, 0
        else:
            self.bs0 = fast_relaxation(bs) if any_rep else self.cplx
            self.max_tier = 1

    def cheap(self, M: np.ndarray) -> tuple[np.ndarray, list]:
        # D of the relaxation (d·I on a full block standing for δI_k) commutes with
        # the true structure: a valid start for the polish
        r = safe_upper(M, self.bs0)
        sc = [(r.D_left[k], r.D_right[k], None) for k in range(len(M))]
        return np.atleast_1d(r.upper), sc

    def tier1(self, M: np.ndarray, value: float, sc, warm=None) -> tuple[float, tuple]:
        best = value
        b, Dl, Dr, G = g_step_bound(M, sc[0], sc[1], self.bs, G0=sc[2])
        if warm is not None:
            # a neighbour's D,G certificate as a second start (the D polish is local)
            b2, Dl2, Dr2, G2 = g_step_bound(M, warm[0], warm[1], self.bs, G0=warm[2])
            if b2 < b:
                b, Dl, Dr, G = b2, Dl2, Dr2, G2
        return min(best, b), (Dl, Dr, G)

    def tier2(self, M: np.ndarray, values: np.ndarray, scs: list) -> tuple[np.ndarray, list]:
        Dl = np.array([sc[0] for sc in scs])
        Dr = np.array([sc[1] for sc in scs])
        u, Dl2, Dr2, G = _balanced_mixed(M, self.bs, Dl, Dr)
        out = [(Dl2[j], Dr2[j], None if G is None else G[j]) for j in range(len(M))]
        return np.minimum(values, u), out

    def evaluate(self, M: np.ndarray, sc) -> float:
        return float(fixed_scaling_bound(M, sc[0], sc[1], sc[2])[0])


class Sweep:
    """Tiered branch-and-bound over frequency (see the module docstring).

    ``problem`` supplies ``cheap`` (tier 0 on a stack), ``tier1`` (one
    frequency), ``tier2`` (a stack, optional final check) and ``evaluate``
    (the bound of one matrix with given scalings), plus ``max_tier``.
    """

    def __init__(self, mfun, problem, m_shape: tuple[int, int], window: float = 0.0):
        self.mfun, self.pb = mfun, problem
        self.window = window  # decades: reuse certificates this close in frequency
        self.max_tier = problem.max_tier
        self.om = np.zeros(0)
        self.Ms = np.zeros((0, *m_shape), complex)
        self.own = np.zeros(0)
        self.up = np.zeros(0)
        self.tier = np.zeros(0, int)
        self.sc: list = []
        self.tr = np.zeros(0)  # best bound from transferred certificates
        self.tried: set[tuple[float, int]] = set()
        self.store: list[tuple[float, Any]] = []
        self.n_full = 0

    def add(self, w: np.ndarray) -> None:
        w = np.setdiff1d(np.unique(np.asarray(w, float)), self.om)
        if w.size == 0:
            return
        M = self.mfun(w)
        u, sc = self.pb.cheap(M)
        self.om = np.concatenate([self.om, w])
        self.Ms = np.concatenate([self.Ms, M])
        self.own = np.concatenate([self.own, u])
        self.up = np.concatenate([self.up, u])
        self.tr = np.concatenate([self.tr, np.full(w.size, np.inf)])
        self.tier = np.concatenate([self.tier, np.zeros(w.size, int)])
        self.sc.extend(sc)
        if self.max_tier == 0:
            self.n_full += w.size
        order = np.argsort(self.om)
        self.om, self.Ms = self.om[order], self.Ms[order]
        self.own, self.up, self.tier = self.own[order], self.up[order], self.tier[order]
        self.tr = self.tr[order]
        self.sc = [self.sc[i] for i in order]
        self.transfer()

    def upgrade(self, idx: np.ndarray) -> None:
        """Raise each frequency in ``idx`` by one tier."""
        start = self.tier[idx].copy()
        sel = idx[start == 0]
        for i in sel:
            self.n_full += 1
            v, sc = self.pb.tier1(self.Ms[i], float(self.own[i]), self.sc[i], self._nearest(i))
            self.own[i] = min(self.own[i], v)
            self.sc[i] = sc
            self.store.append((float(self.om[i]), sc))
        sel2 = idx[start == 1]
        if sel2.size:
            v, scs = self.pb.tier2(self.Ms[sel2], self.own[sel2], [self.sc[i] for i in sel2])
            self.n_full += sel2.size
            for j, i in enumerate(sel2):
                self.own[i] = min(self.own[i], float(v[j]))
                self.sc[i] = scs[j]
                self.store.append((float(self.om[i]), scs[j]))
        self.tier[sel] = 1
        self.tier[sel2] = 2
        self.transfer()

    def _nearest(self, i: int):
        """Certificate stored at the frequency closest to om[i] (None if none)."""
        if not self.store:
            return None
        so = np.array([s[0] for s in self.store])
        key = np.where(np.isfinite(so), np.log10(np.maximum(so, 1e-300)), 1e300)
        w = self.om[i]
        ki = np.log10(w) if 0 < w < np.inf else (-300.0 if w == 0 else 1e300)
        return self.store[int(np.argmin(np.abs(key - ki)))][1]

    def transfer(self) -> None:
        """up = min(own bound, bound with the scalings of the two nearest stored frequencies).

        Pairs (frequency, stored certificate) already evaluated are cached.
        """
        self.up = np.minimum(self.own, self.tr)
        if not self.store:
            return
        so = np.array([s[0] for s in self.store])
        key = np.where(np.isfinite(so), np.log10(np.maximum(so, 1e-300)), 1e300)
        for i in np.flatnonzero(self.tier < self.max_tier):
            w = self.om[i]
            ki = np.log10(w) if 0 < w < np.inf else (-300.0 if w == 0 else 1e300)
            dist = np.abs(key - ki)
            near = np.argsort(dist)
            # the two nearest, plus every certificate within the transfer window
            near = near[(np.arange(near.size) < 2) | (dist[near] <= self.window)]
            for c in near:
                pair = (float(w), int(c))
                if pair in self.tried:
                    continue
                self.tried.add(pair)
                self.tr[i] = min(self.tr[i], self.pb.evaluate(self.Ms[i], self.store[c][1]))
            self.up[i] = min(self.own[i], self.tr[i])

    def run(self, prune_rtol: float, batch: int) -> None:
        while True:
            done = self.tier >= self.max_tier
            best = float(np.max(self.up[done], initial=0.0))
            cand = np.flatnonzero(~done & (self.up > best * (1.0 + prune_rtol)))
            if cand.size == 0:
                return
            self.upgrade(cand[np.argsort(-self.up[cand])[:batch]])

    def _point(self, w: float) -> float:
        """Bound at one frequency: the problem's own bound (complex structures) or the
        best transferred certificate (structures with real blocks), no solve stored."""
        M = self.mfun(np.array([w]))
        u, _ = self.pb.cheap(M)
        val = float(u[0])
        if self.max_tier >= 1 and self.store:
            so = np.array([s_[0] for s_ in self.store])
            key = np.where(np.isfinite(so), np.log10(np.maximum(so, 1e-300)), 1e300)
            ki = np.log10(w) if 0 < w < np.inf else (-300.0 if w == 0 else 1e300)
            for c in np.argsort(np.abs(key - ki))[:2]:
                val = min(val, self.pb.evaluate(M[0], self.store[c][1]))
        return val

    def golden_peak(self, history: list, n_iter: int = 24) -> None:
        """Golden-section maximisation between the neighbours of the peak frequency.

        Narrow resonance peaks fall between grid points; the maximiser found is
        added to the frequency set and evaluated at the highest tier.
        """
        k = int(np.argmax(self.up))
        w = self.om[k]
        fin = self.om[np.isfinite(self.om)]
        if not np.isfinite(w) or fin.size < 3:
            return
        j = int(np.searchsorted(fin, w))
        lo = fin[j - 1] if j > 0 else 0.0
        hi = fin[j + 1] if j + 1 < fin.size else 2.0 * w
        if lo <= 0.0:
            lo = w / 2.0 if w > 0 else 0.0
        if w <= 0.0 or hi <= lo:
            return
        phi = (np.sqrt(5.0) - 1.0) / 2.0
        a, b = np.log(lo), np.log(hi)
        x1, x2 = b - phi * (b - a), a + phi * (b - a)
        f1, f2 = self._point(np.exp(x1)), self._point(np.exp(x2))
        for _ in range(n_iter):
            if f1 > f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - phi * (b - a)
                f1 = self._point(np.exp(x1))
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + phi * (b - a)
                f2 = self._point(np.exp(x2))
        wbest = float(np.exp(x1 if f1 > f2 else x2))
        self.add(np.array([wbest]))
        i = int(np.argmin(np.abs(self.om - wbest)))
        if self.tier[i] < self.max_tier:
            self.upgrade(np.array([i]))
        self.run(0.0, 1)  # nothing above the new best is left unevaluated
        k = int(np.argmax(self.up))
        history.append(("golden section at the peak", float(self.up[k]), float(self.om[k])))

    def search(
        self, omega, extra, prune_rtol, batch, refine_levels, refine_points, final_check: bool
    ) -> list[tuple[str, float, float]]:
        """Run the tiers and the refinement rounds; returns the history."""
        self.add(
            np.concatenate(
                [
                    np.asarray(omega, float).ravel(),
                    np.zeros(0) if extra is None else np.asarray(extra, float).ravel(),
                ]
            )
        )
        history: list[tuple[str, float, float]] = []
        for level in range(refine_levels + 1):
            self.run(prune_rtol, batch)
            k = int(np.argmax(self.up))
            history.append((f"level {level}", float(self.up[k]), float(self.om[k])))
            if level == refine_levels:
                break
            new = _subgrid(self.om, _local_peaks(self.up, 0.98 * self.up[k]), refine_points)
            if new.size == 0:
                break
            self.add(new)
        if refine_levels > 0:  # a fixed frequency set (refine_levels = 0) stays fixed
            self.golden_peak(history)
        if final_check and self.max_tier >= 1:
            k = int(np.argmax(self.up))
            if self.tier[k] == 1:
                self.upgrade(np.array([k]))
                k = int(np.argmax(self.up))
                history.append(("mussv mixed at the peak", float(self.up[k]), float(self.om[k])))
        return history


def mu_upper_sweep(
    mfun: Callable[[np.ndarray], np.ndarray],
    omega: np.ndarray,
    bs: BlockStructure,
    *,
    prune_rtol: float = 0.01,
    batch: int = 4,
    refine_levels: int = 2,
    refine_points: int = 6,
    extra: np.ndarray | None = None,
    final_mixed: bool = True,
) -> SweepResult:
    """sup_ω of a μ upper bound of ``mfun(ω)`` (stack (nω, n, m)) over a refined grid.

    Parameters
    ----------
    mfun : callable
        ω array (rad/s, may contain 0 and inf) → (nω, n, m) complex stack.
    omega : numpy.ndarray
        Initial frequency set.
    bs : BlockStructure
    prune_rtol : float
        A frequency whose bound is within this relative margin of the best bound
        at a fully evaluated frequency is not evaluated further (the result stays
        a valid upper bound at every frequency of the set).
    batch : int
        Frequencies upgraded per round.
    refine_levels, refine_points : int
        Rounds of sub-grid insertion around the peak and points per interval.
    extra : numpy.ndarray, optional
        Additional frequencies (e.g. where a destabilising pole crossed).
    final_mixed : bool
        Re-evaluate the peak frequency with ``mussv``'s mixed solver and keep the
        smaller bound (structures without repeated real scalars).

    Returns
    -------
    SweepResult


    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.uncertain.mu_sweep import mu_upper_sweep
    >>> def mfun(w):  # M(jw) = [[1/(jw + 1), 0.5], [0.5, 0]]
    ...     return np.array([[[1 / (1j * x + 1), 0.5], [0.5, 0.0]] for x in w])
    >>> bs = BlockStructure.from_matlab([[1, 1], [1, 1]])
    >>> sw = mu_upper_sweep(mfun, np.geomspace(0.1, 10, 8), bs)
    >>> round(sw.peak, 4)  # (1 + sqrt(2)) / 2 at w = 0
    1.2071
    """
    pb = MuProblem(bs)
    sw = Sweep(mfun, pb, bs.m_shape, window=0.5)
    history = sw.search(
        omega,
        extra,
        prune_rtol,
        batch,
        refine_levels,
        refine_points,
        final_mixed and pb.has_real and not pb.rep_real,
    )
    k = int(np.argmax(sw.up))
    return SweepResult(
        sw.om,
        sw.up.copy(),
        sw.tier >= sw.max_tier,
        float(sw.up[k]),
        float(sw.om[k]),
        sw.n_full,
        tuple(history),
    )


def _local_peaks(up: np.ndarray, level: float, max_peaks: int = 4) -> np.ndarray:
    """Indices of local maxima of ``up`` (in frequency order) at or above ``level``."""
    n = up.size
    left = np.r_[-np.inf, up[:-1]]
    right = np.r_[up[1:], -np.inf]
    idx = np.flatnonzero((up >= left) & (up >= right) & (up >= level))
    return idx[np.argsort(-up[idx])[:max_peaks]] if n else idx


def _subgrid(om: np.ndarray, near: np.ndarray, npts: int) -> np.ndarray:
    """Points between each frequency in ``near`` and its finite neighbours."""
    fin = om[np.isfinite(om)]
    out = []
    for i in near:
        w = om[i]
        if not np.isfinite(w):
            continue
        j = int(np.searchsorted(fin, w))
        left = fin[j - 1] if j > 0 else 0.0
        right = fin[j + 1] if j + 1 < fin.size else 2.0 * max(w, 1e-3)
        for a, b in ((left, w), (w, right)):
            if b > a:
                pts = np.geomspace(a, b, npts + 2) if a > 0 else np.linspace(a, b, npts + 2)
                out.append(pts[1:-1])
    return np.unique(np.concatenate(out)) if out else np.zeros(0)
