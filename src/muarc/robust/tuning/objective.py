"""The H-infinity objective of :func:`muarc.robust.tuning.hinfstruct.hinfstruct` and its gradient.

``theta -> max_m ||Fl(P_m, K(theta))||_inf`` for a structure of
:mod:`muarc.robust.tuning.structures`, with its gradient at the peak frequency
(Apkarian & Noll 2006, "Nonsmooth H-infinity synthesis", IEEE TAC 51(1), eq. 8)
and the pole-region constraint function minimised by the stabilisation phase.
See :mod:`muarc.robust.tuning.hinfstruct` for the method.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize_scalar

from muarc.robust.freqresp import freqresp_arrays
from muarc.robust.norms import hinfnorm_arrays
from muarc.robust.tuning.structures import Structure

__all__ = ["HinfObjective"]


@dataclass(frozen=True)
class _Model:
    """A plant augmented by ``order`` controller states: ``KK`` closes it statically."""

    a: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    d11: np.ndarray
    d12: np.ndarray
    d21: np.ndarray
    d22: np.ndarray
    arrays: tuple
    nmeas: int
    ncont: int


def _augment(arrays, nmeas: int, ncont: int, k: int) -> _Model:
    a, b, c, d = arrays
    n = a.shape[0]
    nw, nz = b.shape[1] - ncont, c.shape[0] - nmeas
    z = np.zeros
    # x_aug = [x; xk], u_aug = [xk'; u], y_aug = [xk; y] (Apkarian & Noll 2006, sec. III)
    aa = sla.block_diag(a, z((k, k)))
    b1 = np.vstack([b[:, :nw], z((k, nw))])
    b2 = np.block([[z((n, k)), b[:, nw:]], [np.eye(k), z((k, ncont))]])
    c1 = np.hstack([c[:nz], z((nz, k))])
    c2 = np.block([[z((k, n)), np.eye(k)], [c[nz:], z((nmeas, k))]])
    d12 = np.hstack([z((nz, k)), d[:nz, nw:]])
    d21 = np.vstack([z((k, nw)), d[nz:, :nw]])
    d22 = sla.block_diag(z((k, k)), d[nz:, nw:])
    return _Model(aa, b1, b2, c1, c2, d[:nz, :nw], d12, d21, d22, arrays, nmeas, ncont)


def _closed_loop(m: _Model, kk: np.ndarray):
    """Closed loop with the extra input v (at u) and output y: ``(A, [Bw Bv], [Cz; Cy], D)``."""
    e = np.linalg.inv(np.eye(kk.shape[0]) - kk @ m.d22)  # u = E (KK y_static + v)
    ek = e @ kk
    # each product shared by two blocks is formed once (the same floating-point values)
    b2ek, d12ek, d22e = m.b2 @ ek, m.d12 @ ek, m.d22 @ e
    f = np.eye(kk.shape[1]) + d22e @ kk
    a = m.a + b2ek @ m.c2
    bw, bv = m.b1 + b2ek @ m.d21, m.b2 @ e
    cz, cy = m.c1 + d12ek @ m.c2, f @ m.c2
    dzw, dzv, dyw = m.d11 + d12ek @ m.d21, m.d12 @ e, f @ m.d21
    # the blocks assembled by slice assignment (np.block costs more than the products)
    nw, nz = bw.shape[1], cz.shape[0]
    b = np.empty((a.shape[0], nw + bv.shape[1]), np.result_type(bw, bv))
    b[:, :nw], b[:, nw:] = bw, bv
    c = np.empty((nz + cy.shape[0], a.shape[0]), np.result_type(cz, cy))
    c[:nz], c[nz:] = cz, cy
    d = np.empty((nz + cy.shape[0], nw + bv.shape[1]), np.result_type(dzw, dzv, dyw, d22e))
    d[:nz, :nw], d[:nz, nw:], d[nz:, :nw], d[nz:, nw:] = dzw, dzv, dyw, d22e
    return a, b, c, d


def _freq(a, b, c, d, w):
    if not np.isfinite(w):
        return d.astype(complex)
    return c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b) + d


def _smax(a, b, c, d, w) -> float:
    t = _freq(a, b, c, d, w)
    return float(np.sqrt(np.max(np.linalg.eigvalsh(t.conj().T @ t)))) if t.size else 0.0


def _smax_many(a, b, c, d, ws) -> list[float]:
    """:func:`_smax` at finite frequencies ``ws`` by one stacked solve (the same values)."""
    if not d.size or a.shape[0] == 0:
        return [_smax(a, b, c, d, w) for w in ws]
    t = freqresp_arrays(a, b, c, d, np.array(ws))
    s = np.sqrt(np.max(np.linalg.eigvalsh(np.swapaxes(t.conj(), 1, 2) @ t), axis=1))
    return [float(v) for v in s]


def _refine_peak(a, b, c, d, w0, steps=8):
    """Refine the AB13DD peak ``w0`` by Newton steps on ``sigma_max(log w)``.

    AB13DD stops at a relative tolerance; a few Newton steps (second differences
    of spacing ``rel``) on the smooth local maximum make the value accurate to
    rounding, which the line searches and the finite-difference checks of the
    gradient rely on.  Steps are clipped to 1 % in ``log w`` and only accepted
    when they increase ``sigma_max``.
    """
    if not np.isfinite(w0) or w0 == 0.0:
        return _smax(a, b, c, d, w0), w0
    # sigma_max at a point and at the two points of its second difference: one solve
    lw, rel = np.log(w0), 1e-4
    s0, sm, sp = _smax_many(a, b, c, d, [w0, np.exp(lw - rel), np.exp(lw + rel)])
    for i in range(steps):
        curv = sp - 2.0 * s0 + sm
        if not curv < 0:
            break
        step = float(np.clip(0.5 * rel * (sm - sp) / curv, -1e-2, 1e-2))
        lw1, rel1 = lw + step, float(np.clip(abs(step), 1e-7, 1e-4))
        if abs(step) < 1e-10 or i == steps - 1:  # the last step: no further differences
            s1 = _smax(a, b, c, d, np.exp(lw1))
        else:
            s1, sm, sp = _smax_many(
                a, b, c, d, [np.exp(lw1), np.exp(lw1 - rel1), np.exp(lw1 + rel1)]
            )
        if not s1 > s0:
            break
        lw, s0 = lw1, s1
        if abs(step) < 1e-10:
            break
        rel = rel1
    return s0, float(np.exp(lw))


def _peak_gradient(a, b, c, d, w, nw, nz):
    """``d sigma_max(T_zw(jw)) / d KK`` from the closed loop with the v / y channels."""
    t = _freq(a, b, c, d, w)
    uu, _, vh = np.linalg.svd(t[:nz, :nw])
    left = uu[:, 0].conj() @ t[:nz, nw:]  # u1^H T_zv
    right = t[nz:, :nw] @ vh[0].conj()  # T_yw v1
    return np.outer(left, right).real


def _level_peaks(a, b, c, d, level) -> list[float]:
    """Local maxima of sigma_max on the intervals where it exceeds ``level`` (rad/s)."""
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    if n == 0:
        return []
    r = level**2 * np.eye(m) - d.T @ d
    if np.min(np.linalg.eigvalsh(r)) <= 0:
        return []
    ah = a + b @ np.linalg.solve(r, d.T @ c)
    h = np.block(
        [
            [ah, b @ np.linalg.solve(r, b.T)],
            [-c.T @ (np.eye(p) + d @ np.linalg.solve(r, d.T)) @ c, -ah.T],
        ]
    )
    ev = np.linalg.eigvals(h)
    scale = np.linalg.norm(h, 1)
    on = np.sort(ev[(np.abs(ev.real) <= 1e-8 * (np.abs(ev) + 1e-6 * scale)) & (ev.imag >= 0)].imag)
    edges = np.r_[0.0, on, 10.0 * (on[-1] if on.size else 1.0) + 1.0]
    peaks = []
    for lo, hi in pairwise(edges):
        mid = 0.5 * (lo + hi)
        if hi > lo and _smax(a, b, c, d, mid) > level:
            r = minimize_scalar(
                lambda w: -_smax(a, b, c, d, w),
                bounds=(lo, hi),
                method="bounded",
                options={"xatol": 1e-9 * max(hi, 1e-12)},
            )
            peaks.append(float(r.x))
    return peaks


class HinfObjective:
    """``theta -> max_m ||Fl(P_m, K(theta))||_inf`` with its gradient, and the constraints.

    Parameters
    ----------
    models : sequence of (arrays, nmeas, ncont)
        Plants ``(A, B, C, D)`` (inputs ``[w, u]``, outputs ``[z, y]``).
    structure : Structure
    alpha : float
        Closed-loop poles must satisfy ``Re <= -alpha`` (rad/s).
    min_damping : float
        ... and damping ``-Re / |lambda| >= min_damping``.
    stable_controller : bool
        K's own poles must satisfy ``Re < 0``.

    Examples
    --------
    ``x' = -x + w + u``, ``z = [x; u]``, ``y = x``, ``u = k y``: the norm is
    ``sqrt(1 + k^2) / (1 - k)``:

    >>> import numpy as np
    >>> P = (np.array([[-1.0]]), np.array([[1.0, 1.0]]), np.array([[1.0], [0.0], [1.0]]),
    ...      np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0]]))
    >>> from muarc.robust.tuning.structures import StaticGain
    >>> obj = HinfObjective([(P, 1, 1)], StaticGain(1, 1))
    >>> f, g = obj(np.array([-0.5]))
    >>> bool(abs(f - np.sqrt(1.25) / 1.5) < 1e-12)
    True
    """

    def __init__(
        self, models, structure: Structure, alpha=0.0, min_damping=0.0, stable_controller=False
    ):
        self.structure = structure
        self.models = [_augment(arr, ny, nu, structure.order) for arr, ny, nu in models]
        self.alpha, self.zeta, self.stable_k = float(alpha), float(min_damping), stable_controller

    def _region(self, lam, zeta_on=True):
        """Constraint function of eigenvalues and ``d c / d lambda`` pieces (max form)."""
        c = lam.real + self.alpha
        if zeta_on and self.zeta > 0:
            c = np.maximum(c, lam.real + self.zeta * np.abs(lam))
        return c

    def constraint(self, theta):
        """``(h, dh/dtheta)``: ``h < 0`` iff every constraint holds (max over models)."""
        kk = self.structure.matrix(theta)
        best, grad_kk = -np.inf, None
        for m in self.models:
            a, b, c, _ = _closed_loop(m, kk)
            if not np.all(np.isfinite(a)):
                return np.inf, None
            nw, nz = m.b1.shape[1], m.c1.shape[0]
            h, g = self._abscissa(a, b[:, nw:], c[nz:], self._region)
            if h > best:
                best, grad_kk = h, g
        k = self.structure.order
        if self.stable_k and k:
            e = np.zeros((k, kk.shape[0])), np.zeros((kk.shape[1], k))
            e[0][:, :k], e[1][:k, :] = np.eye(k), np.eye(k)
            h, g = self._abscissa(kk[:k, :k], e[0], e[1], lambda lam: lam.real)
            if h > best:
                best, grad_kk = h, g
        return float(best), np.einsum("pij,ij->p", self.structure.jacobian(theta), grad_kk)

    def _abscissa(self, a, bv, cy, region):
        """Max of ``region(lambda)`` over eig(a) and its gradient in KK (``dA = bv dKK cy``)."""
        lam, vl, vr = sla.eig(a, left=True, right=True)
        vals = region(lam)
        i = int(np.argmax(vals))
        u, v = vl[:, i], vr[:, i]
        dl = np.outer(u.conj() @ bv, cy @ v) / (u.conj() @ v)  # d lambda / d KK
        base = lam[i].real + self.alpha
        if region is self._region and self.zeta > 0 and vals[i] > base + 1e-15 * abs(lam[i]):
            g = dl.real + self.zeta * (np.conj(lam[i]) * dl).real / abs(lam[i])
        else:
            g = dl.real
        return float(vals[i]), g

    def feasible(self, kk, a) -> bool:
        """All constraints hold for the augmented gain ``kk`` with closed-loop matrix ``a``."""
        if not np.all(np.isfinite(a)):
            return False
        if a.size and not np.max(self._region(np.linalg.eigvals(a))) < 0:
            return False
        k = self.structure.order
        return not (self.stable_k and k and np.max(np.linalg.eigvals(kk[:k, :k]).real) >= 0)

    def __call__(self, theta):
        kk = self.structure.matrix(theta)
        best, grad_kk = -np.inf, None
        for m in self.models:
            a, b, c, d = _closed_loop(m, kk)
            if not self.feasible(kk, a):
                return np.inf, None
            nw, nz = m.b1.shape[1], m.c1.shape[0]
            try:
                _, w0 = hinfnorm_arrays(a, b[:, :nw], c[:nz], d[:nz, :nw], stable=True)
                val, w = _refine_peak(a, b[:, :nw], c[:nz], d[:nz, :nw], w0)
            except (np.linalg.LinAlgError, ValueError):
                return np.inf, None
            if not np.isfinite(val):
                return np.inf, None
            if val > best:
                best, grad_kk = val, _peak_gradient(a, b, c, d, w, nw, nz)
        return float(best), np.einsum("pij,ij->p", self.structure.jacobian(theta), grad_kk)

    def subgradients(self, theta, rel: float = 1e-3) -> np.ndarray:
        """Gradients of every peak within ``rel`` of the max, over all models (a bundle).

        The frequencies where ``sigma_max > (1 - rel) gamma`` are the intervals
        between imaginary-axis eigenvalues of the Hamiltonian at that level
        (Boyd, Balakrishnan & Kabamba 1989); each interval's maximum is one
        piece of the max function.
        """
        f, g = self(theta)
        if not np.isfinite(f):
            return np.zeros((0, self.structure.nparam))
        kk = self.structure.matrix(theta)
        jac = self.structure.jacobian(theta)
        out = [g]
        for m in self.models:
            a, b, c, d = _closed_loop(m, kk)
            nw, nz = m.b1.shape[1], m.c1.shape[0]
            sub = (a, b[:, :nw], c[:nz], d[:nz, :nw])
            for w in _level_peaks(*sub, (1.0 - rel) * f):
                out.append(np.einsum("pij,ij->p", jac, _peak_gradient(a, b, c, d, w, nw, nz)))
        return np.array(out)
