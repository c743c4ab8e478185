"""Closed-loop evaluation of an uncertain system at given Δ, and the search for
destabilising (or gain-maximising) perturbations of the smallest size.

Values are *normalised*, one entry per Δ block: a float (real parameter), a
complex (complex parameter), a matrix or a :class:`~muarc.robust.uncertain.models.lft.Realization`
(ultidyn).  The size of a perturbation is max over blocks of |δ_i| or ‖Δ_i‖∞,
the norm in which a stability margin is measured.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import control as ct
import numpy as np
import scipy.linalg as sla

from muarc.robust.uncertain.models.atoms import LTIDynamics
from muarc.robust.uncertain.models.lft import Realization, _singular_loop, close_inputs, lower_lft
from muarc.robust.uncertain.models.realize import interpolating_delta
from muarc.robust.uncertain.models.uss import USS

__all__ = ["LoopModel"]

Value = Any  # float | complex | ndarray | Realization


class LoopModel:
    """Δ-channel view of an uncertain system for repeated closed-loop evaluations."""

    def __init__(self, sys: USS):
        r = sys.realization
        self.sys = sys
        self.r = r
        self.blocks = sys.blocks
        nw, nz = r.nw, r.nz
        self.A = r.a
        self.Bw, self.Cz, self.Dzw = r.b[:, :nw], r.c[:nz], r.d[:nz, :nw]
        self.offsets = []
        w = z = 0
        for b in self.blocks:
            self.offsets.append((w, b.rows, z, b.cols))
            w += b.rows
            z += b.cols
        self.real_idx = [i for i, b in enumerate(self.blocks) if b.atom.kind == "real"]
        self.scale = max(1.0, float(np.linalg.norm(self.A, 1))) if self.A.size else 1.0
        self.n_eval = 0
        self._growth0: float | None = None  # growth of the nominal system (cached)
        # boundary() results by (direction, t_hi, n_scan, n_bisect): the box search
        # repeats directions (with one real parameter every box point is a vertex)
        self._boundaries: dict[tuple, tuple[float, complex] | None] = {}

    # ------------------------------------------------------------- values
    def zero(self) -> list[Value]:
        out: list[Value] = []
        for b in self.blocks:
            if isinstance(b.atom, LTIDynamics):
                out.append(np.zeros((b.rows, b.cols)))
            else:
                out.append(0.0 if b.atom.kind == "real" else 0.0j)
        return out

    @staticmethod
    def size(vals: Sequence[Value]) -> float:
        s = 0.0
        for v in vals:
            if isinstance(v, Realization):
                s = max(s, _hinf_static_or_dyn(v))
            elif np.ndim(v) == 0:
                s = max(s, abs(v))
            else:
                s = max(s, float(np.linalg.norm(np.asarray(v), 2)))
        return s

    @staticmethod
    def scaled(vals: Sequence[Value], t: float) -> list[Value]:
        out: list[Value] = []
        for v in vals:
            if isinstance(v, Realization):
                out.append(Realization(v.a, v.b, t * v.c, t * v.d, 0, 0))
            else:
                out.append(t * v if np.ndim(v) == 0 else t * np.asarray(v))
        return out

    def from_delta(self, delta: np.ndarray, omega: float) -> tuple[list[Value], float]:
        """Per-block values of a structured Δ (Σr × Σc) found at frequency ω (rad/s).

        Full blocks become stable all-pass interpolants (Δ(jω) = Δ_i, same norm);
        an ultidyn occurring in several blocks takes its first block's value in all
        of them (one atom, one value).  Returns (values, size).
        """
        out: list[Value] = []
        first: dict[str, Value] = {}
        size = 0.0
        for b, (w0, nr, z0, nc) in zip(self.blocks, self.offsets, strict=True):
            part = np.asarray(delta)[w0 : w0 + nr, z0 : z0 + nc]
            if isinstance(b.atom, LTIDynamics):
                if b.name in first:
                    out.append(first[b.name])
                    continue
                size = max(size, float(np.linalg.norm(part, 2)))
                if np.isfinite(omega) and omega > 0 and np.any(np.abs(part.imag) > 1e-14):
                    v: Value = interpolating_delta(part, omega)
                else:
                    v = np.real(part)
                first[b.name] = v
                out.append(v)
            elif b.atom.kind == "real":
                out.append(float(np.real(part[0, 0])))
                size = max(size, abs(out[-1]))
            else:
                out.append(complex(part[0, 0]))
                size = max(size, abs(out[-1]))
        return out, size

    # ------------------------------------------------------------- closed loop
    def closed(self, vals: Sequence[Value]) -> Realization | None:
        """u → y realisation with Δ closed (None if ill-posed)."""
        dyn = any(isinstance(v, Realization) for v in vals)
        try:
            if not dyn:
                return close_inputs(
                    self.r, np.arange(self.r.nw), np.arange(self.r.nz), self.delta_matrix(vals)
                )
            r = self.r
            stat_w, stat_z, parts = [], [], []
            dyn_list = []
            for (w0, nr, z0, nc), v in zip(self.offsets, vals, strict=True):
                wi, zi = np.arange(w0, w0 + nr), np.arange(z0, z0 + nc)
                if isinstance(v, Realization):
                    dyn_list.append((wi, zi, v))
                else:
                    stat_w.append(wi)
                    stat_z.append(zi)
                    parts.append(v * np.eye(nr) if np.ndim(v) == 0 else np.asarray(v))
            cw = np.concatenate(stat_w) if stat_w else np.zeros(0, int)
            cz = np.concatenate(stat_z) if stat_z else np.zeros(0, int)
            if parts:
                r = close_inputs(r, cw, cz, sla.block_diag(*parts))
            for wi, zi, k in sorted(dyn_list, key=lambda t: -t[0][0]):
                r = lower_lft(r, wi - np.sum(cw < wi[0]), zi - np.sum(cz < zi[0]), k)
            return r
        except ValueError:
            return None

    def delta_matrix(self, vals: Sequence[Value]) -> np.ndarray:
        if all(np.ndim(v) == 0 for v in vals):  # parameters only: a diagonal Δ
            if not vals:
                return np.zeros((0, 0))
            rows = [nr for (_w0, nr, _z0, _nc) in self.offsets]
            return np.diag(np.repeat(np.asarray(vals), rows))
        parts = []
        for (_w0, nr, _z0, _nc), v in zip(self.offsets, vals, strict=True):
            parts.append(v * np.eye(nr) if np.ndim(v) == 0 else np.asarray(v))
        return sla.block_diag(*parts) if parts else np.zeros((0, 0))

    def poles(self, vals: Sequence[Value]) -> np.ndarray | None:
        """Closed-loop poles (None if the loop is ill-posed: a pole at infinity)."""
        if not any(isinstance(v, Realization) for v in vals):
            return self._static_poles(self.delta_matrix(vals)[None])[0]
        self.n_eval += 1
        r = self.closed(vals)
        if r is None:
            return None
        return np.linalg.eigvals(r.a) if r.a.size else np.zeros(0, complex)

    def _static_poles(self, D: np.ndarray) -> list[np.ndarray | None]:
        """Poles of A + B_w Δ (I − D_zw Δ)⁻¹ C_z for a stack of static Δ (k, Σr, Σc).

        One batched solve and eigenvalue call for the stack (the same LAPACK routine
        per matrix as one at a time); None where the loop is ill-posed.
        """
        k = D.shape[0]
        self.n_eval += k
        L = self.Dzw @ D
        # ‖L‖∞ < 1 − 2e-9 bounds every eigenvalue of L away from 1: no eigenvalue test
        small = np.max(np.abs(L).sum(axis=-1), axis=-1, initial=0.0) < 1.0 - 2e-9
        bad = np.array([not small[j] and _singular_loop(L[j]) for j in range(k)], bool)
        out: list[np.ndarray | None] = [None] * k
        ok = np.flatnonzero(~bad)
        if ok.size == 0:
            return out
        if not self.A.size:
            for j in ok:
                out[j] = np.zeros(0, complex)
            return out
        eye = np.eye(L.shape[-1])
        Acl = self.A + self.Bw @ D[ok] @ np.linalg.solve(eye - L[ok], self.Cz)
        lam = np.linalg.eigvals(Acl)
        for j, i in enumerate(ok):
            out[i] = lam[j]
        return out

    def rightmost(self, vals: Sequence[Value]) -> complex:
        return _rightmost(self.poles(vals))

    def unstable(self, vals: Sequence[Value]) -> bool:
        return self.growth(vals)[0] > 0

    def growth(self, vals: Sequence[Value]) -> tuple[float, complex]:
        """(g, p): p the rightmost pole, g > 0 exactly when the system counts as unstable.

        g = Re p − 1e-10·max(|p|, 1e-6), relative to |p| only: ‖A‖ can be huge
        (high-gain controllers) and would hide real crossings; ±inf if ill-posed
        (+inf) or without poles (−inf).  Continuous along a ray t·direction as long
        as the loop stays well posed (the root finder of :meth:`boundary` uses that).
        """
        return _growth(self.rightmost(vals))

    def _scan(self, direction: Sequence[Value], ts: np.ndarray):
        """growth at t·direction for each t of ``ts`` (parameters only: one batched call).

        Where the batched call fails (a non-finite closed loop somewhere on the ray)
        the points are evaluated one at a time, lazily, as the caller reaches them.
        """
        if not any(isinstance(v, Realization) for v in direction):
            D = self.delta_matrix(direction)
            try:
                poles = self._static_poles(ts[:, None, None] * D)
            except np.linalg.LinAlgError:
                pass
            else:
                return [_growth(_rightmost(p)) for p in poles]
        return (self.growth(self.scaled(direction, t)) for t in ts)

    # ------------------------------------------------------------- searches
    def boundary(
        self, direction: Sequence[Value], t_hi: float, n_scan: int = 12, n_bisect: int = 44
    ) -> tuple[float, complex] | None:
        """Smallest scale t ∈ (0, t_hi] found with the system unstable at t·direction.

        ``direction`` has size 1.  The ray is scanned at ``n_scan`` points (first
        unstable one kept), then the bracket [stable, unstable] is shrunk to 1e-9
        relative; returns (t, rightmost pole at t) with the system verified unstable
        at t, or None if stable on the whole scan.  A repeated call (the same
        static direction and arguments) returns the stored result of the first.
        """
        key = _direction_key(direction)
        if key is not None:
            key = (key, float(t_hi), n_scan, n_bisect)
            if key not in self._boundaries:
                self._boundaries[key] = self._boundary(direction, t_hi, n_scan, n_bisect)
            return self._boundaries[key]
        return self._boundary(direction, t_hi, n_scan, n_bisect)

    def _boundary(self, direction, t_hi, n_scan, n_bisect):
        """:meth:`boundary` without the stored results."""
        ts = t_hi * np.arange(1, n_scan + 1) / n_scan
        lo, hi, g_lo, g_hi, p_hi = 0.0, None, None, np.nan, complex(np.nan)
        for t, (g, p) in zip(ts, self._scan(direction, ts), strict=True):
            if g > 0:
                hi, g_hi, p_hi = t, g, p
                break
            lo, g_lo = t, g
        if hi is None:
            return None
        if g_lo is None:  # lo = 0: the nominal system, the same on every ray
            if self._growth0 is None:
                self._growth0 = self.growth(self.zero())[0]
            g_lo = self._growth0
        return self._shrink(direction, lo, hi, g_lo, g_hi, p_hi, n_bisect)

    def _shrink(self, direction, lo, hi, g_lo, g_hi, p_hi, n_iter: int):
        """Bracket lo (stable) < hi (unstable) of the growth g shrunk to 1e-9·hi.

        Regula falsi with the Illinois modification (Dowell & Jarratt 1971, BIT 11:
        the retained end's value halved when one end moves twice in a row, which
        makes the convergence superlinear), a bisection step where g is not finite
        (ill-posed loop) or after three moves of the same end; every iterate is a
        stability check, so hi stays verified unstable.
        """
        side, run = 0, 0
        for _ in range(n_iter):
            if hi - lo <= 1e-9 * hi:
                break
            if np.isfinite(g_lo) and np.isfinite(g_hi) and g_hi > g_lo and run < 3:
                t = hi - g_hi * (hi - lo) / (g_hi - g_lo)
                # the secant point kept off the ends so that the bracket can close
                pad = 0.25e-9 * hi
                t = min(max(t, lo + pad), hi - pad)
            else:
                t, run = 0.5 * (lo + hi), 0
            g, p = self.growth(self.scaled(direction, t))
            if g > 0:
                hi, g_hi, p_hi = t, g, p
                run = run + 1 if side == 1 else 1
                if side == 1:
                    g_lo *= 0.5
                side = 1
            else:
                lo, g_lo = t, g
                run = run + 1 if side == -1 else 1
                if side == -1:
                    g_hi *= 0.5
                side = -1
        return float(hi), p_hi

    def real_directions(self, rng: np.random.Generator, n_random: int = 24) -> list[list[Value]]:
        """Sign vertices (up to 2^8) and random box-surface points of the real parameters.

        The other atoms are held at their nominal (0).
        """
        nr = len(self.real_idx)
        if nr == 0:
            return []
        if nr <= 8:
            verts = np.array(np.meshgrid(*[[-1.0, 1.0]] * nr, indexing="ij")).reshape(nr, -1).T
        else:
            verts = rng.choice([-1.0, 1.0], size=(256, nr))
        rand = rng.uniform(-1.0, 1.0, size=(n_random, nr))
        rand /= np.max(np.abs(rand), axis=1, keepdims=True)
        # single-parameter directions (the others nominal)
        axes = np.vstack([np.eye(nr), -np.eye(nr)])
        dirs = []
        for s in np.vstack([verts, rand, axes]):
            v = self.zero()
            for j, i in enumerate(self.real_idx):
                v[i] = float(s[j])
            dirs.append(v)
        return dirs

    def zero_frequency_directions(self, rng: np.random.Generator) -> list[tuple[float, list]]:
        """Real-parameter directions with det(I − t M11(0) S) = 0 (a real pole at s = 0).

        For S = diag(s) (s a box direction), t = 1/λ for every real λ > 0 of
        M11(0)·S: the smallest such t per direction (Zhou, Doyle & Glover 1996,
        §11.3: a real parameter destabilises through a pole crossing at ω = 0).
        """
        if not self.real_idx or (self.A.size and abs(np.linalg.det(self.A)) == 0.0):
            return []
        try:
            M0 = (
                self.Cz @ np.linalg.solve(-self.A, self.Bw) + self.Dzw if self.A.size else self.Dzw
            )
        except np.linalg.LinAlgError:
            return []
        out = []
        seen: dict[bytes, np.ndarray] = {}  # repeated box directions: one eigenvalue call
        for v in self.real_directions(rng):
            S = self.delta_matrix(v).real
            lam = seen.get(S.tobytes())
            if lam is None:
                lam = seen[S.tobytes()] = np.linalg.eigvals(np.real(M0) @ S)
            lam = lam[(np.abs(lam.imag) <= 1e-10 * np.maximum(1.0, np.abs(lam))) & (lam.real > 0)]
            if lam.size:
                out.append((float(1.0 / lam.real.max()), v))
        return out

    def sample_system(self, vals: Sequence[Value]) -> ct.StateSpace | None:
        """The closed system as control.StateSpace (None if complex-valued or ill-posed)."""
        r = self.closed(vals)
        if r is None or np.iscomplexobj(r.a) or np.iscomplexobj(r.d):
            return None
        return ct.ss(
            r.a,
            r.b,
            r.c,
            r.d,
            inputs=list(self.sys.input_labels),
            outputs=list(self.sys.output_labels),
        )

    def actual_values(self, vals: Sequence[Value]) -> dict[str, Any]:
        """Normalised block values → atom name → value in the atom's units."""
        out: dict[str, Any] = {}
        for b, v in zip(self.blocks, vals, strict=True):
            atom = b.atom
            if isinstance(atom, LTIDynamics):
                if isinstance(v, Realization):
                    val: Any = ct.ss(v.a, v.b, atom.bound * v.c, atom.bound * v.d)
                else:
                    val = atom.bound * np.asarray(v)
                out.setdefault(atom.name, val)
            elif atom.kind == "real":
                out[atom.name] = float(atom.from_normalized(float(np.real(v))))
            else:
                out[atom.name] = complex(atom.from_normalized(complex(v)))
        return out


def _direction_key(vals: Sequence[Value]) -> tuple | None:
    """Exact identity of static block values (dtype, shape and bits); None if dynamic."""
    key = []
    for v in vals:
        if isinstance(v, Realization):
            return None
        a = np.asarray(v)
        key.append((a.dtype.str, a.shape, a.tobytes()))
    return tuple(key)


def _rightmost(p: np.ndarray | None) -> complex:
    """Rightmost of the poles p (inf: ill-posed, p None; −inf: no poles)."""
    if p is None:
        return complex(np.inf)
    if p.size == 0:
        return complex(-np.inf)
    return complex(p[int(np.argmax(p.real))])


def _growth(p: complex) -> tuple[float, complex]:
    """(g, p) of :meth:`LoopModel.growth` for the rightmost pole p."""
    if not np.isfinite(p.real):
        return (float(np.sign(p.real) * np.inf) if p.real != 0 else -np.inf), p
    return float(p.real - 1e-10 * max(abs(p), 1e-6)), p


def _hinf_static_or_dyn(r: Realization) -> float:
    """‖Δ‖∞ of a realisation built by :mod:`.models.realize` (all-pass based)."""
    if r.a.size == 0:
        return float(np.linalg.norm(r.d, 2))
    w = np.r_[0.0, np.geomspace(1e-3, 1e3, 61) * max(1.0, float(np.max(np.abs(r.a)))), np.inf]
    from muarc.robust.uncertain.models.lft import freqresp

    return float(np.max(np.linalg.norm(freqresp(r.a, r.b, r.c, r.d, w), 2, axis=(1, 2))))
