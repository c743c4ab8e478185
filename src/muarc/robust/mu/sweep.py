"""μ upper bound over frequency with few expensive solves, and refinement at the peaks.

The supremum over ω of a pointwise μ upper bound is found by a
branch-and-bound over a frequency set:

1. tier 0 at every frequency: :func:`muarc.robust.mussv` on the complex
   relaxation of the structure (real → complex scalar; with repeated scalars
   present, repeated → full block), a valid and cheap upper bound; with real
   blocks, followed by a batched D,G descent
   (:func:`~muarc.robust.mu.dg.dg_bound_stack`, two smoothing temperatures)
   started from the relaxation's D, where the relaxation is above ``floor``,
   each frequency's descent ending once its bound is below 0.98·``floor``
   (neither refined nor solved again: the peak is at least ``floor``);
2. tier 1 — the same descent at sharper temperatures, all candidates at once,
   with the same early end — only where the current bound exceeds max(best
   tier-1 bound, ``floor``) by more than ``prune_rtol``; each start is the better
   of the frequency's own and the nearest frequency's certificate (warm start
   across frequencies);
3. the D,G scalings found are reused at the other frequencies
   (:func:`~muarc.robust.mu.dg.fixed_scaling_bound`, one eigenvalue
   problem each), again a valid bound;
4. the current peak, unless within ``prune_rtol`` of ``floor`` already, gets one
   accurate single-frequency solve, each step only while its bound stays above
   ``floor``: a descent afresh (:func:`~muarc.robust.mu.dg.dg_upper_bound`, out of
   the poor basin a batched start can sit in), then the certificate finished in
   the LMI coordinates (:func:`~muarc.robust.mu.dg_polish.polish_dg`, the finish
   of ``mussv``); if the peak drops, 2–4 repeat;
5. sub-grids are inserted around the local maxima within 2 % of the peak
   (``refine_levels`` times), then each such local maximum is bracketed by
   golden section on log ω to a relative width of 1e-4 (lightly damped modes fall
   between grid points) and solved there;
6. optionally the peak is re-evaluated with ``mussv``'s mixed bound (the same
   engine from a fresh start, on M balanced by the complex D) and the smaller kept.

The result bounds sup_ω μ on the final frequency set, within ``prune_rtol``
of the best pointwise bound there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.dg import (
    complex_relaxation,
    dg_bound_stack,
    dg_upper_bound,
    fast_relaxation,
    fixed_scaling_bound,
)
from muarc.robust.mu.dg_polish import polish_dg
from muarc.robust.mu.grid import _local_peaks, _subgrid
from muarc.robust.mu.safe import safe_upper
from muarc.robust.mu.upper import unit_scale

__all__ = ["MuProblem", "Sweep", "SweepResult", "mu_upper_sweep"]

#: local maxima of the bound within this fraction of the peak are refined (sub-grids,
#: golden section); a frequency whose bound is below it times a known lower bound of
#: the peak (``floor``) is never refined nor solved again
_PEAK_LEVEL = 0.98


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

    #: the D,G certificates of :meth:`cheap` are worth sharing with other frequencies
    share_cheap = True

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

    def cheap(self, M: np.ndarray, dg: bool = True, level: float = 0.0) -> tuple[np.ndarray, list]:
        """Bound on a stack: complex relaxation, then (real blocks, ``dg``) a quick D,G.

        The D of the relaxation (d·I on a full block standing for δI_k) commutes with
        the true structure: a valid start for the batched D,G descent (two smoothing
        temperatures: a screening), which is what makes the pruning of real-parameter
        sweeps work (the relaxation alone can be 10–100× above the real μ).  Where the
        relaxation is already at most ``level`` (a value the sweep prunes anyway) the
        descent is skipped, and it ends where the bound falls below ``_PEAK_LEVEL``
        times it (such a frequency is neither refined nor solved again).
        """
        r = safe_upper(M, self.bs0)
        up = np.atleast_1d(r.upper)
        sc = [(r.D_left[k], r.D_right[k], None) for k in range(len(M))]
        need = np.flatnonzero(up > level)
        if not (dg and self.has_real) or need.size == 0:
            return up, sc
        b, Dl, Dr, G = dg_bound_stack(
            M[need],
            r.D_left[need],
            r.D_right[need],
            self.bs,
            taus=(1e-2, 1e-3),
            max_iter=20,
            target=_PEAK_LEVEL * level if level > 0 else None,
        )
        for j, k in enumerate(need):
            if b[j] <= up[k]:
                sc[k] = (Dl[j], Dr[j], G[j])
                up[k] = b[j]
        return up, sc

    def tier1_stack(
        self, M: np.ndarray, values: np.ndarray, scs: list, warms: list, level: float = 0.0
    ):
        """D,G bounds of a stack, batched, each from the better of its own and a
        neighbour's certificate (three sharper temperatures of the batched descent),
        ending where the bound falls below ``_PEAK_LEVEL`` times ``level``."""
        starts = []
        for k, (sc, warm) in enumerate(zip(scs, warms, strict=True)):
            st = sc
            if warm is not None and self.evaluate(M[k], warm) < self.evaluate(M[k], sc):
                st = warm
            starts.append(st)
        n, m = self.bs.m_shape
        Dl = np.array([st[0] for st in starts])
        Dr = np.array([st[1] for st in starts])
        G = np.array([np.zeros((m, n)) if st[2] is None else st[2] for st in starts])
        b, Dl2, Dr2, G2 = dg_bound_stack(
            M,
            Dl,
            Dr,
            self.bs,
            G0=G,
            taus=(1e-3, 1e-4, 1e-5),
            max_iter=40,
            target=_PEAK_LEVEL * level if level > 0 else None,
        )
        out = []
        for k in range(len(M)):
            out.append((Dl2[k], Dr2[k], G2[k]) if b[k] < values[k] else scs[k])
        return np.minimum(values, b), out

    def polish(self, M: np.ndarray, value: float, sc, target: float = 0.0) -> tuple[float, tuple]:
        """Accurate single-frequency bound, each step only while the bound misses
        ``target`` (a known lower bound of the peak, widened): the D,G descent afresh
        from the relaxation's D (a batched start can sit in a poor basin), then the
        better certificate finished in the LMI coordinates
        (:func:`~muarc.robust.mu.dg_polish.polish_dg`, as ``mussv``)."""
        best, best_sc = value, sc
        if best > target:
            r = safe_upper(M[None], self.bs0)
            b, Dl, Dr, G = dg_upper_bound(M, r.D_left[0], r.D_right[0], self.bs)
            if b < best:
                best, best_sc = b, (Dl, Dr, G)
        c, Mn = unit_scale(np.asarray(M, complex)[None])
        if best > target and c[0] > 0 and np.isfinite(best):
            sc = best_sc
            G0 = np.zeros(self.bs.delta_shape, complex) if sc[2] is None else sc[2] / c[0]
            with np.errstate(all="ignore"):
                up, Dl, Dr, G, _ = polish_dg(
                    Mn, self.bs, sc[0][None], sc[1][None], G0[None], np.array([best / c[0]])
                )
            if np.isfinite(up[0]) and up[0] * c[0] < best:
                best, best_sc = float(up[0] * c[0]), (Dl[0], Dr[0], G[0] * c[0])
        return best, best_sc

    def tier1(self, M: np.ndarray, value: float, sc, warm=None) -> tuple[float, tuple]:
        """Accurate D,G bound from the better of the own and a neighbour's certificate."""
        st = sc
        if warm is not None and self.evaluate(M, warm) < self.evaluate(M, sc):
            st = warm
        # the start is a D,G point already (the batched screening)
        taus = (1e-3, 1e-4, 1e-5, 1e-6) if st[2] is not None else (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
        b, Dl, Dr, G = dg_upper_bound(M, st[0], st[1], self.bs, G0=st[2], taus=taus)
        if b < value:
            return b, (Dl, Dr, G)
        return value, sc

    def tier2(self, M: np.ndarray, values: np.ndarray, scs: list) -> tuple[np.ndarray, list]:
        Dl = np.array([sc[0] for sc in scs])
        Dr = np.array([sc[1] for sc in scs])
        u, Dl2, Dr2, G = _balanced_mixed(M, self.bs, Dl, Dr)
        out = [(Dl2[j], Dr2[j], None if G is None else G[j]) for j in range(len(M))]
        return np.minimum(values, u), out

    def evaluate(self, M: np.ndarray, sc) -> float:
        return float(fixed_scaling_bound(M, sc[0], sc[1], sc[2])[0])

    def evaluate_stack(self, M: np.ndarray, sc) -> np.ndarray:
        """The bound of one certificate at a stack of matrices."""
        return fixed_scaling_bound(M, sc[0], sc[1], sc[2])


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
        self.polished = np.zeros(0, bool)  # accurate single-frequency solve done
        self.sc: list = []
        self.tr = np.zeros(0)  # best bound from transferred certificates
        self.tried: set[tuple[float, int]] = set()
        self.store: list[tuple[float, Any]] = []
        self.n_full = 0
        # a verified lower bound of the supremum (e.g. 1/size of a destabiliser):
        # frequencies already below it (within the pruning tolerance) need no solve
        self.floor = 0.0
        self.rtol = 0.0  # the pruning tolerance of the current run
        # relaxation bounds at most the floor need no D,G screening (the peak is at
        # least the floor wherever it is)

    def add(self, w: np.ndarray) -> None:
        w = np.setdiff1d(np.unique(np.asarray(w, float)), self.om)
        if w.size == 0:
            return
        M = self.mfun(w)
        u, sc = self.pb.cheap(M, level=self.floor)
        self.om = np.concatenate([self.om, w])
        self.Ms = np.concatenate([self.Ms, M])
        self.own = np.concatenate([self.own, u])
        self.up = np.concatenate([self.up, u])
        self.tr = np.concatenate([self.tr, np.full(w.size, np.inf)])
        self.tier = np.concatenate([self.tier, np.zeros(w.size, int)])
        self.polished = np.concatenate([self.polished, np.zeros(w.size, bool)])
        self.sc.extend(sc)
        if self.max_tier == 0:
            self.n_full += w.size
        elif getattr(self.pb, "share_cheap", False):
            # the screening's D,G certificates are shared too (cheap to evaluate)
            self.store.extend(
                (float(x), c) for x, c in zip(w, sc, strict=True) if c[2] is not None
            )
        order = np.argsort(self.om)
        self.om, self.Ms = self.om[order], self.Ms[order]
        self.own, self.up, self.tier = self.own[order], self.up[order], self.tier[order]
        self.tr = self.tr[order]
        self.polished = self.polished[order]
        self.sc = [self.sc[i] for i in order]
        self.transfer()

    def upgrade(self, idx: np.ndarray) -> None:
        """Raise each frequency in ``idx`` by one tier."""
        start = self.tier[idx].copy()
        sel = idx[start == 0]
        stack = getattr(self.pb, "tier1_stack", None)
        if stack is not None and sel.size:
            v, scs = stack(
                self.Ms[sel],
                self.own[sel],
                [self.sc[i] for i in sel],
                [self._nearest(i) for i in sel],
                level=self.floor,
            )
            for j, i in enumerate(sel):
                self.n_full += 1
                self.own[i] = min(self.own[i], float(v[j]))
                if scs[j] is not None:
                    self.sc[i] = scs[j]
                    self.store.append((float(self.om[i]), scs[j]))
            sel_loop = sel[:0]
        else:
            sel_loop = sel
        for i in sel_loop:
            self.n_full += 1
            v, sc = self.pb.tier1(self.Ms[i], float(self.own[i]), self.sc[i], self._nearest(i))
            self.own[i] = min(self.own[i], v)
            if sc is not None:  # no certificate is feasible here (bound inf): nothing to share
                self.sc[i] = sc
                self.store.append((float(self.om[i]), sc))
        sel2 = idx[start == 1]
        if sel2.size:
            v, scs = self.pb.tier2(self.Ms[sel2], self.own[sel2], [self.sc[i] for i in sel2])
            self.n_full += sel2.size
            for j, i in enumerate(sel2):
                self.own[i] = min(self.own[i], float(v[j]))
                if scs[j] is not None:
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

        Pairs (frequency, stored certificate) already evaluated are cached; a problem
        with ``evaluate_stack`` evaluates one certificate at all its targets at once.
        """
        self.up = np.minimum(self.own, self.tr)
        if not self.store:
            return
        so = np.array([s[0] for s in self.store])
        key = np.where(np.isfinite(so), np.log10(np.maximum(so, 1e-300)), 1e300)
        todo: dict[int, list[int]] = {}
        for i in np.flatnonzero(self.tier < self.max_tier):
            w = self.om[i]
            ki = np.log10(w) if 0 < w < np.inf else (-300.0 if w == 0 else 1e300)
            dist = np.abs(key - ki)
            near = np.argsort(dist)
            # the two nearest, plus every certificate within the transfer window
            near = near[(np.arange(near.size) < 2) | (dist[near] <= self.window)]
            for c in near:
                pair = (float(w), int(c))
                if pair not in self.tried:
                    self.tried.add(pair)
                    todo.setdefault(int(c), []).append(int(i))
        stack = getattr(self.pb, "evaluate_stack", None)
        for c, idx in todo.items():
            cert = self.store[c][1]
            if stack is not None:
                vals = stack(self.Ms[idx], cert)
            else:
                vals = np.array([self.pb.evaluate(self.Ms[i], cert) for i in idx])
            self.tr[idx] = np.minimum(self.tr[idx], vals)
        self.up = np.minimum(self.own, self.tr)

    def run(self, prune_rtol: float, batch: int) -> None:
        stacked = hasattr(self.pb, "tier1_stack")
        self.rtol = prune_rtol
        while True:
            done = self.tier >= self.max_tier
            best = max(float(np.max(self.up[done], initial=0.0)), self.floor)
            cand = np.flatnonzero(~done & (self.up > best * (1.0 + prune_rtol)))
            if cand.size == 0:
                if not self._polish_top():
                    return
                continue
            # a stacked tier 1 solves all candidates in one batched descent
            self.upgrade(cand[np.argsort(-self.up[cand])[: cand.size if stacked else batch]])

    def _polish_top(self) -> bool:
        """Accurate solve at the current peak (once per frequency); True if it was run."""
        polish = getattr(self.pb, "polish", None)
        if polish is None or not self.om.size:
            return False
        k = int(np.argmax(self.up))
        if self.polished[k] or self.tier[k] < 1:
            return False
        if self.up[k] <= self.floor * (1.0 + self.rtol):
            # the peak is within the pruning tolerance of a verified lower bound of the
            # supremum: an accurate solve cannot move the result by more than that
            return False
        self.polished[k] = True
        v, sc = polish(self.Ms[k], float(self.own[k]), self.sc[k], self.floor * 1.002)
        self.n_full += 1
        if v < self.own[k]:
            self.own[k] = v
            self.sc[k] = sc
            self.store.append((float(self.om[k]), sc))
            self.transfer()
        return True

    def _point(self, w: float) -> float:
        """Bound at one frequency: the problem's own bound (complex structures) or the
        best transferred certificate (structures with real blocks), no solve stored."""
        M = self.mfun(np.array([w]))
        if self.max_tier >= 1 and self.store:
            # real blocks: the complex relaxation is no match for a D,G certificate
            val = np.inf
        else:
            val = float(self.pb.cheap(M, dg=False)[0][0])
        if self.max_tier >= 1 and self.store:
            so = np.array([s_[0] for s_ in self.store])
            key = np.where(np.isfinite(so), np.log10(np.maximum(so, 1e-300)), 1e300)
            ki = np.log10(w) if 0 < w < np.inf else (-300.0 if w == 0 else 1e300)
            for c in np.argsort(np.abs(key - ki))[:2]:
                val = min(val, self.pb.evaluate(M[0], self.store[c][1]))
        return val

    def golden_peak(
        self, history: list, prune_rtol: float, rel_width: float = 1e-4, max_peaks: int = 3
    ) -> None:
        """Golden-section maximisation on log ω around each local maximum of the bound.

        Every local maximum within 2 % of the highest (at most ``max_peaks``) is
        bracketed by its grid neighbours and the bracket shrunk to ``rel_width``
        (relative, in ω): narrow resonance peaks fall between grid points.  The
        maximisers are added to the frequency set and solved at the highest tier.
        """
        fin = self.om[np.isfinite(self.om)]
        if fin.size < 3:
            return
        peaks = _local_peaks(self.up, _PEAK_LEVEL * float(np.max(self.up)), max_peaks)
        new = [w for w in (self._golden(float(self.om[k]), fin, rel_width) for k in peaks) if w]
        if not new:
            return
        self.add(np.array(new))
        idx = np.unique([int(np.argmin(np.abs(self.om - w))) for w in new])
        idx = idx[self.tier[idx] < self.max_tier]
        if idx.size:
            self.upgrade(idx)
        self.run(prune_rtol, 1)  # nothing above the new best is left unevaluated
        k = int(np.argmax(self.up))
        history.append(("golden section at the peaks", float(self.up[k]), float(self.om[k])))

    def _golden(self, w: float, fin: np.ndarray, rel_width: float) -> float | None:
        """Maximiser of the bound between the finite neighbours of ω = w (None: no bracket)."""
        if not np.isfinite(w) or w <= 0.0:
            return None
        j = int(np.searchsorted(fin, w))
        lo = fin[j - 1] if j > 0 else 0.0
        hi = fin[j + 1] if j + 1 < fin.size else 2.0 * w
        if lo <= 0.0:
            lo = w / 2.0
        if hi <= lo:
            return None
        phi = (np.sqrt(5.0) - 1.0) / 2.0
        a, b = np.log(lo), np.log(hi)
        x1, x2 = b - phi * (b - a), a + phi * (b - a)
        f1, f2 = self._point(np.exp(x1)), self._point(np.exp(x2))
        while b - a > rel_width:
            if f1 > f2:
                b, x2, f2 = x2, x1, f1
                x1 = b - phi * (b - a)
                f1 = self._point(np.exp(x1))
            else:
                a, x1, f1 = x1, x2, f2
                x2 = a + phi * (b - a)
                f2 = self._point(np.exp(x2))
        return float(np.exp(x1 if f1 > f2 else x2))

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
            new = _subgrid(self.om, _local_peaks(self.up, _PEAK_LEVEL * self.up[k]), refine_points)
            if new.size == 0:
                break
            self.add(new)
        if refine_levels > 0:  # a fixed frequency set (refine_levels = 0) stays fixed
            self.golden_peak(history, prune_rtol)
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
    floor: float = 0.0,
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
    floor : float
        A known lower bound of sup_ω μ (e.g. 1/size of a verified destabiliser):
        frequencies whose bound is within ``prune_rtol`` of it are not refined.

    Returns
    -------
    SweepResult

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.mu.sweep import mu_upper_sweep
    >>> def mfun(w):  # M(jw) = [[1/(jw + 1), 0.5], [0.5, 0]]
    ...     return np.array([[[1 / (1j * x + 1), 0.5], [0.5, 0.0]] for x in w])
    >>> bs = BlockStructure.from_matlab([[1, 1], [1, 1]])
    >>> sw = mu_upper_sweep(mfun, np.geomspace(0.1, 10, 8), bs)
    >>> round(sw.peak, 4)  # (1 + sqrt(2)) / 2 at w = 0
    1.2071
    """
    pb = MuProblem(bs)
    sw = Sweep(mfun, pb, bs.m_shape, window=0.5)
    sw.floor = float(floor) if np.isfinite(floor) else 0.0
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
