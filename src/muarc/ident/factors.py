"""Rational factors in root coordinates and the joint least squares of their product.

The parametrisation used by :func:`muarc.ident.ratfit.fit_rational` (one factor) and by
:func:`muarc.ident.ratfit_refine.refine_product` (a product of factors, e.g. G1·G2·G3).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np
from scipy.optimize import least_squares

from muarc.ident._lsq import _memo_last
from muarc.ident.errors import FitError

__all__ = ["FactorSpec", "fit_percent", "refine_factors"]


def fit_percent(H: np.ndarray, H_model: np.ndarray, weight: np.ndarray | None = None) -> float:
    """NRMSE fit in percent: ``100 (1 - ||w (H - H_model)|| / ||w H||)``.


    Parameters
    ----------
    H, H_model : ndarray
        Measured and model responses (same units).
    weight : ndarray, optional
        Non-negative weight per point; ones if omitted.

    Returns
    -------
    float
        Fit (%); 100 is a perfect fit.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.ident.ratfit import fit_percent
    >>> H = np.array([1.0, 1j, -1.0])
    >>> round(fit_percent(H, 1.01 * H), 6)
    99.0
    """
    w = np.ones(len(H)) if weight is None else np.asarray(weight, float)
    return float(100.0 * (1.0 - np.linalg.norm(w * (H - H_model)) / np.linalg.norm(w * H)))


def _sections(roots: np.ndarray) -> tuple[list[float], list[tuple[float, float]]]:
    """Group roots into first-order ``s + a`` (``a = -r``) and second-order ``s^2 + b s + c``."""
    roots = np.asarray(roots, complex)
    cplx = roots[roots.imag > 1e-12 * np.maximum(1.0, np.abs(roots))]
    real = np.sort(roots[np.abs(roots.imag) <= 1e-12 * np.maximum(1.0, np.abs(roots))].real)
    second = [(-2.0 * r.real, abs(r) ** 2) for r in cplx]
    while real.size >= 2:
        r1, r2 = real[0], real[1]
        second.append((-(r1 + r2), r1 * r2))
        real = real[2:]
    first = [-float(r) for r in real]
    return first, second


@dataclass(frozen=True)
class FactorSpec:
    """Structure of one factor: section counts, fixed poles, constraints.

    Attributes
    ----------
    n_zeros, n_poles : int
        Free zeros and poles.
    fixed_poles : tuple of float
        Poles fixed at these (real) values (rad/s), e.g. ``(0.0,)``.
    dc_gain : float or None
        Constrain ``F(0)`` to this value (the gain is then not free).
    minimum_phase : bool
        Keep the zeros in the left half plane.
    w0 : float
        Frequency scaling (rad/s).
    """

    n_zeros: int
    n_poles: int
    fixed_poles: tuple[float, ...] = ()
    dc_gain: float | None = None
    minimum_phase: bool = False
    w0: float = 1.0


def _zpk_tf(zeros: np.ndarray, poles: np.ndarray, gain: float) -> ct.TransferFunction:
    num = gain * np.real(np.poly(zeros)) if len(zeros) else np.array([gain])
    den = np.real(np.poly(poles)) if len(poles) else np.array([1.0])
    return ct.tf(num, den)


@dataclass
class _Factor:
    """Parameter layout of one factor (internal, mutable during the fit)."""

    spec: FactorSpec
    zf: int = 0  # first-order zero sections
    zs: int = 0  # second-order zero sections
    pf: int = 0
    ps: int = 0
    x0: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def from_roots(
        cls, spec: FactorSpec, zeros: np.ndarray, poles: np.ndarray, gain: float
    ) -> _Factor:
        w0 = spec.w0
        zf, zsec = _sections(np.asarray(zeros) / w0)
        pf, psec = _sections(np.asarray(poles) / w0)
        tiny = 1e-9
        x = []
        if spec.minimum_phase:
            x += [np.log(max(abs(a), tiny)) for a in zf]
            for b, c in zsec:
                x += [np.log(max(abs(b), tiny)), np.log(max(abs(c), tiny))]
        else:
            x += list(zf)
            for b, c in zsec:
                x += [b, c]
        x += [np.log(max(a, tiny)) for a in pf]
        for b, c in psec:
            x += [np.log(max(b, tiny)), np.log(max(c, tiny))]
        if spec.dc_gain is None:
            x.append(gain)
        return cls(spec, len(zf), len(zsec), len(pf), len(psec), np.asarray(x, float))

    @property
    def n_params(self) -> int:
        return self.x0.size

    def _unpack(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        i = 0
        zf = x[i : i + self.zf]
        i += self.zf
        zs = x[i : i + 2 * self.zs].reshape(-1, 2)
        i += 2 * self.zs
        if self.spec.minimum_phase:
            zf, zs = np.exp(zf), np.exp(zs)
        pf = np.exp(x[i : i + self.pf])
        i += self.pf
        ps = np.exp(x[i : i + 2 * self.ps]).reshape(-1, 2)
        return zf, zs, pf, ps

    def _gain(self, x: np.ndarray, zf, zs, pf, ps) -> float:
        if self.spec.dc_gain is None:
            return float(x[-1])
        num0 = np.prod(zf) * np.prod(zs[:, 1])
        den0 = np.prod(pf) * np.prod(ps[:, 1])
        if num0 == 0:
            raise FitError("dc_gain constraint needs a factor without zeros at s = 0")
        return float(self.spec.dc_gain * den0 / num0)

    def evaluate(self, x: np.ndarray, s: np.ndarray) -> np.ndarray:
        zf, zs, pf, ps = self._unpack(x)
        q = s / self.spec.w0
        val = np.full(s.shape, self._gain(x, zf, zs, pf, ps), complex)
        for a in zf:
            val = val * (q + a)
        for b, c in zs:
            val = val * (q * q + b * q + c)
        for a in pf:
            val = val / (q + a)
        for b, c in ps:
            val = val / (q * q + b * q + c)
        for p in self.spec.fixed_poles:
            val = val / (s - p)
        return val

    def log_jacobian(self, x: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``d log F / d x`` at ``s``, shape ``(len(s), n_params)``."""
        zf, zs, pf, ps = self._unpack(x)
        q = s / self.spec.w0
        mp = self.spec.minimum_phase
        dc = self.spec.dc_gain is not None
        cols = []
        for a in zf:  # (q + a); exp-parametrised if minimum phase
            g = 1.0 / (q + a)
            cols.append(a * g - (1.0 if dc else 0.0) if mp else g - (1.0 / a if dc else 0.0))
        for b, c in zs:
            d = 1.0 / (q * q + b * q + c)
            if mp:
                cols += [b * q * d, c * d - (1.0 if dc else 0.0)]
            else:
                cols += [q * d, d - (1.0 / c if dc else 0.0)]
        for a in pf:  # 1/(q + a), a = exp(x); the dc constraint adds d log a
            cols.append(-a / (q + a) + (1.0 if dc else 0.0))
        for b, c in ps:
            d = 1.0 / (q * q + b * q + c)
            cols += [-b * q * d, -c * d + (1.0 if dc else 0.0)]
        if not dc:
            cols.append(1.0 / x[-1])
        J = np.empty((s.size, len(cols)), complex)
        for k, c in enumerate(cols):
            J[:, k] = c
        return J

    def zpk(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros, poles (rad/s) and gain of ``K prod (s - z) / prod (s - p)``."""
        zf, zs, pf, ps = self._unpack(x)
        w0 = self.spec.w0
        k = self._gain(x, zf, zs, pf, ps)
        zeros = [-a for a in zf] + [r for b, c in zs for r in np.roots([1.0, b, c])]
        poles = [-a for a in pf] + [r for b, c in ps for r in np.roots([1.0, b, c])]
        nz, np_ = len(zeros), len(poles)
        zeros_s = np.asarray(zeros, complex) * w0
        poles_s = np.concatenate([np.asarray(poles, complex) * w0, self.spec.fixed_poles])
        return zeros_s, poles_s, k * w0 ** (np_ - nz)


def _factor_of(fit) -> _Factor:
    """The parameter layout of a fitted factor (a :class:`muarc.ident.ratfit.RationalFit`:
    its spec, zeros, poles and gain), the start of a joint refinement."""
    spec = fit.spec
    nfix = len(spec.fixed_poles)
    free_poles = fit.poles[: len(fit.poles) - nfix]
    k_scaled = fit.gain / spec.w0 ** (len(free_poles) - len(fit.zeros))
    return _Factor.from_roots(spec, fit.zeros, free_poles, k_scaled)


def refine_factors(
    omega: np.ndarray,
    H: np.ndarray,
    factors: Sequence[_Factor],
    *,
    weight: np.ndarray,
    known: np.ndarray | None = None,
    max_nfev: int = 400,
) -> tuple[list[np.ndarray], tuple[float, ...], str]:
    """Joint nonlinear least squares of a product of factors on ``weight (prod F - H)``.

    Returns the parameter vector of each factor, the cost history (start,
    end) and a status string.


    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s).
    H : ndarray
        Response to fit.
    factors : sequence of _Factor
        Internal factor layouts (built from fits by ``_factor_of``).
    weight : ndarray
        Weight per point.
    known : ndarray, optional
        Known factor of ``H`` (response), ones if omitted.
    max_nfev : int
        Function-evaluation budget of the least squares.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.ident.ratfit import fit_rational
    >>> from muarc.ident.factors import _factor_of, refine_factors
    >>> w = np.logspace(0, 2, 30); H = ct.tf([10.0], [1.0, 2.0, 10.0])(1j * w)
    >>> fit = fit_rational(w, H, n_zeros=0, n_poles=2)
    >>> xs, cost, status = refine_factors(w, H, [_factor_of(fit)], weight=np.ones(w.size))
    >>> len(xs), bool(cost[-1] < 1e-10), status
    (1, True, 'converged')
    """
    s = 1j * np.asarray(omega, float)
    kn = np.ones(len(H), complex) if known is None else np.asarray(known, complex)
    sizes = [f.n_params for f in factors]
    pairs = list(itertools.pairwise(np.cumsum([0, *sizes])))

    @_memo_last  # the residual's value, reused by the Jacobian at the same point
    def model(x: np.ndarray) -> np.ndarray:
        val = kn.copy()
        for f, (a, b) in zip(factors, pairs, strict=True):
            val = val * f.evaluate(x[a:b], s)
        return val

    def resid(x: np.ndarray) -> np.ndarray:
        r = weight * (model(x) - H)
        return np.concatenate([r.real, r.imag])

    def jac(x: np.ndarray) -> np.ndarray:
        blocks = [f.log_jacobian(x[a:b], s) for f, (a, b) in zip(factors, pairs, strict=True)]
        J = np.hstack(blocks)
        J = (weight * model(x))[:, None] * J
        return np.vstack([J.real, J.imag])

    x0 = np.concatenate([f.x0 for f in factors])
    c0 = float(np.linalg.norm(resid(x0)))
    if not np.isfinite(c0):
        raise FitError("initial model is not finite on the frequency grid")
    sol = least_squares(resid, x0, jac=jac, method="lm", max_nfev=max_nfev)
    xs = sol.x if np.linalg.norm(sol.fun) <= c0 else x0
    status = "converged" if sol.success else f"not converged: {sol.message}"
    return (
        [xs[a:b] for a, b in pairs],
        (c0, float(np.linalg.norm(resid(xs)))),
        status,
    )
