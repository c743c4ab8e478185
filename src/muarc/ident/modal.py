"""Modal model of a SISO motion stage, fitted to a measured FRF with an exact input delay.

Model (force or actuator command ``u`` to position in m)::

    G(s) = e^{-s tau} L(s) [ (1 - m Q s) / (m s^2 + b s + k)
                             + sum_i (r_i + q_i s) / (s^2 + 2 zeta_i w_i s + w_i^2) ],
    Q = sum_i q_i

the modal (partial-fraction) form of a lightly damped structure (Preumont,
*Vibration Control of Active Structures*, 3rd ed., eq. 2.6 and section 4.4;
Gawronski, *Advanced Structural Dynamics and Active Control of Structures*,
2004, eq. 2.38).  ``k = 0`` is a free (rigid-body) stage, ``k > 0`` a suspended
one (flexure, spring to ground).  The sign of the residue ``r_i`` relative to the
rigid-body line ``1/m`` decides the mode's kind: ``r_i > 0`` puts its
anti-resonance below the resonance (collocated: poles and zeros alternate),
``-1/m < r_i < 0`` above it (non-collocated) and ``r_i < -1/m`` gives a pair of
real zeros, one in the right half plane.  ``q_i`` absorbs non-proportional
damping (complex modal residues); the rigid line's numerator term ``-m Q s``
cancels their ``1/s`` tail, so the model keeps the relative degree 2 of a
force-to-position response.  ``L(s) = p / (s + p)`` is an optional
actuator (current-loop) lag.

The fit (:func:`fit_modal`) minimises the complex logarithmic error
``log(G / H)`` (log-magnitude and phase, equal weight, the maximum-likelihood
criterion for multiplicative noise), each line weighted by the square root of
its share of ``log omega`` so that linear and logarithmic grids weigh a decade
alike.  The delay enters as the exact phase ``e^{-j omega tau}``.  Start: the
resonances found by :func:`detect_resonances`, and the residues, for a grid of
delays and lags, from the linear least-squares problem they form once the
poles are fixed; then bounded nonlinear least squares on all parameters (poles
stay inside the measured band, the lag within a decade above it).
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg

from muarc.ident._lsq import _levenberg_marquardt, _normal_solve
from muarc.ident.resonances import Resonances, detect_resonances

__all__ = [
    "ModalMode",
    "ModalModel",
    "ModalStructure",
    "fit_modal",
    "line_weights",
    "log_density",
    "log_error",
]

_ZETA_BOUNDS = (1e-4, 0.9)
_RHO_MAX = 50.0  # |r_i m|: a mode at most 50 times the rigid-body line


@dataclass(frozen=True)
class ModalStructure:
    """A candidate structure: flexible modes, spring to ground, lag, delay."""

    n_modes: int
    suspended: bool
    lag: bool
    delay: bool

    @property
    def n_params(self) -> int:
        """Number of real parameters of the fit."""
        return 2 + int(self.suspended) + 4 * self.n_modes + int(self.lag) + int(self.delay)

    @property
    def label(self) -> str:
        """Readable name, e.g. ``'suspended mass + 2 modes + delay'``."""
        parts = ["suspended mass" if self.suspended else "rigid body"]
        if self.n_modes:
            parts.append(f"{self.n_modes} mode{'s' if self.n_modes > 1 else ''}")
        if self.lag:
            parts.append("lag")
        if self.delay:
            parts.append("delay")
        return " + ".join(parts)


@dataclass(frozen=True)
class ModalMode:
    """One flexible mode (rad/s) with its residue and anti-resonance.

    ``collocated`` is ``r > 0`` (anti-resonance below resonance); ``omega_ar`` and
    ``zeta_ar`` are the zero pair nearest to the mode (NaN if none);
    ``rhp_zero`` says a zero of the modal sum near this mode lies in the right half
    plane.
    """

    omega: float
    zeta: float
    residue: float  # r_i, 1/kg
    residue_slope: float  # q_i, s/kg
    collocated: bool
    omega_ar: float
    zeta_ar: float
    rhp_zero: bool

    @property
    def f_hz(self) -> float:
        """Resonance frequency (Hz)."""
        return self.omega / (2.0 * np.pi)


@dataclass(frozen=True)
class ModalModel:
    """A fitted modal stage model (see the module docstring for the form).

    Attributes
    ----------
    structure : ModalStructure
    mass : float
        ``m`` (kg, or input units s^2/m).
    damping : float
        ``b`` (N s/m).
    stiffness : float
        ``k`` (N/m); 0 for a free stage.
    modes : tuple of ModalMode
        By increasing frequency.
    lag_pole : float
        ``p`` (rad/s); NaN without a lag.
    delay : float
        ``tau`` (s); 0 without a delay.
    """

    structure: ModalStructure
    mass: float
    damping: float
    stiffness: float
    modes: tuple[ModalMode, ...]
    lag_pole: float
    delay: float

    @property
    def rigid_slope(self) -> float:
        """``m sum_i q_i`` (s): the rigid line's numerator ``1 - m sum_i q_i s`` keeps the
        relative degree 2 (no ``1/s`` term at high frequency)."""
        return float(self.mass * sum(md.residue_slope for md in self.modes))

    @property
    def suspension_omega(self) -> float:
        """``sqrt(k/m)`` (rad/s); 0 for a free stage."""
        return float(np.sqrt(self.stiffness / self.mass))

    def response(self, omega: np.ndarray, *, delay: bool = True) -> np.ndarray:
        """``G(j omega)`` (omega in rad/s), with the exact delay unless ``delay=False``."""
        s = 1j * np.asarray(omega, float)
        g = (1.0 - self.rigid_slope * s) / (self.mass * s * s + self.damping * s + self.stiffness)
        for md in self.modes:
            den = s * s + 2.0 * md.zeta * md.omega * s + md.omega**2
            g = g + (md.residue + md.residue_slope * s) / den
        if np.isfinite(self.lag_pole):
            g = g * self.lag_pole / (s + self.lag_pole)
        return g * np.exp(-s * self.delay) if delay else g

    def system(self, pade: int = 0) -> ct.StateSpace:
        """State space of the model; the delay as a Pade approximant of order ``pade`` (0: none).

        Each 2x2 block is scaled by its own frequency (``x1' = w x2``) so the entries
        are O(w), not O(w^2).
        """
        w_ref = max([md.omega for md in self.modes] + [self.suspension_omega, 1.0])
        blocks, bs, cs = [], [], []
        w0 = self.suspension_omega if self.stiffness > 0 else w_ref
        blocks.append([[0.0, w0], [-self.stiffness / (self.mass * w0), -self.damping / self.mass]])
        bs.append([0.0, 1.0])
        cs.append([1.0 / (self.mass * w0), -self.rigid_slope / self.mass])
        for md in self.modes:
            w = md.omega
            blocks.append([[0.0, w], [-w, -2.0 * md.zeta * w]])
            bs.append([0.0, 1.0])
            cs.append([md.residue / w, md.residue_slope])
        A = scipy.linalg.block_diag(*[np.array(b) for b in blocks])
        sys = ct.ss(A, np.concatenate(bs)[:, None], np.concatenate(cs)[None, :], [[0.0]])
        if np.isfinite(self.lag_pole):
            p = self.lag_pole
            sys = ct.series(ct.ss([[-p]], [[p]], [[1.0]], [[0.0]]), sys)
        if pade and self.delay > 0:
            from muarc.controllers.realization import cascade_realization

            num, den = ct.pade(self.delay, int(pade))
            sys = ct.series(cascade_realization(ct.tf(num, den)), sys)
        return sys

    def summary(self) -> dict:
        """JSON-compatible physical reading (SI units, rad/s and Hz)."""
        return {
            "structure": self.structure.label,
            "suspended": self.structure.suspended,
            "mass_kg": self.mass,
            "damping_n_s_per_m": self.damping,
            "stiffness_n_per_m": self.stiffness,
            "suspension_hz": self.suspension_omega / (2.0 * np.pi),
            "lag_pole_rad_s": self.lag_pole,
            "delay_s": self.delay,
            "modes": [
                {
                    "f_hz": md.f_hz,
                    "omega_r_rad_s": md.omega,
                    "zeta_r": md.zeta,
                    "omega_ar_rad_s": md.omega_ar,
                    "zeta_ar": md.zeta_ar,
                    "residue_per_kg": md.residue,
                    "residue_slope_s_per_kg": md.residue_slope,
                    "collocated": md.collocated,
                    "rhp_zero": md.rhp_zero,
                }
                for md in self.modes
            ],
        }


def log_error(G: np.ndarray, H: np.ndarray) -> np.ndarray:
    """Complex logarithmic error ``log(G / H)`` (real: nepers of magnitude, imag: radians).

    Examples
    --------
    A model 10 % high in magnitude and 0.1 rad ahead in phase:

    >>> e = log_error(np.array([1.1 * np.exp(0.1j)]), np.array([1.0 + 0j]))
    >>> round(float(e.real[0]), 6), round(float(e.imag[0]), 6)
    (0.09531, 0.1)
    """
    mag, phase = _log_error_parts(G, H)
    return mag + 1j * phase


def _log_error_parts(G: np.ndarray, H: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts of :func:`log_error` (the fit's residuals are real)."""
    r = np.asarray(G, complex) / np.asarray(H, complex)
    return np.log(np.abs(r)), np.angle(r)


def log_density(omega: np.ndarray) -> np.ndarray:
    """Per-line weight: square root of its share of ``log omega`` (sums of squares ~ integrals).

    Examples
    --------
    Log-spaced lines weigh the same; a line in a dense cluster weighs less:

    >>> log_density(np.geomspace(1.0, 100.0, 5)).round(6).tolist()
    [1.0, 1.0, 1.0, 1.0, 1.0]
    >>> bool(log_density(np.array([1.0, 10.0, 10.5, 11.0, 100.0]))[2] < 0.5)
    True
    """
    lw = np.log(np.asarray(omega, float))
    d = np.gradient(lw) if lw.size > 1 else np.ones(1)
    return np.sqrt(np.maximum(d, 1e-12) / np.mean(np.maximum(d, 1e-12)))


def line_weights(omega: np.ndarray, sigma: np.ndarray | None = None) -> np.ndarray:
    """Per-line weights of the log-error fit: :func:`log_density` over the relative std.

    ``sigma`` (``std(H)/|H|`` per line) makes the fit a weighted (approximately
    maximum-likelihood) one, so lines drowned in noise count for little; it is
    floored at its 10th percentile (and 0.2 %) so that no few lines dominate.

    Examples
    --------
    >>> w = np.geomspace(1.0, 100.0, 5)
    >>> line_weights(w, np.array([0.01, 0.01, 0.01, 0.01, 1.0])).round(3).tolist()
    [1.118, 1.118, 1.118, 1.118, 0.011]
    """
    d = log_density(omega)
    if sigma is None:
        return d
    sg = np.asarray(sigma, float)
    u = d / np.maximum(sg, max(float(np.percentile(sg, 10.0)), 2e-3))
    return u / np.sqrt(np.mean(u**2))


# ---- the fit ------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Layout:
    st: ModalStructure
    w_lo: float
    w_hi: float

    def unpack(self, th: np.ndarray) -> tuple:
        """``m, b/m, k/m, modes, p, tau``; ``th`` of shape ``(..., n_params)`` gives arrays."""
        st = self.st
        m, bm = np.exp(th[..., 0]), np.exp(th[..., 1])
        i = 2
        km = 0.0
        if st.suspended:
            km = np.exp(2.0 * th[..., 2])
            i = 3
        modes = th[..., i : i + 4 * st.n_modes].reshape((*th.shape[:-1], st.n_modes, 4))
        i += 4 * st.n_modes
        p = np.exp(th[..., i]) if st.lag else np.inf
        i += int(st.lag)
        tau = th[..., i] / self.w_hi if st.delay else 0.0
        return m, bm, km, modes, p, tau

    def response(self, th: np.ndarray, s: np.ndarray) -> np.ndarray:
        """``G(s)``; for a stack of parameter vectors ``(k, n_params)``, one row per vector."""
        th = np.asarray(th, float)
        if th.ndim > 1:  # each vector's parameters as a column against the lines
            th = th[..., None, :]
        m, bm, km, modes, p, tau = self.unpack(th)
        # the s-term of the rigid line's numerator cancels the modes' q_i: relative degree 2
        S = np.sum(modes[..., 3] / np.exp(modes[..., 0]), axis=-1) if self.st.n_modes else 0.0
        s2 = s * s  # shared by every denominator
        g = (1.0 - S * s) / (s2 + bm * s + km)
        for j in range(self.st.n_modes):
            lw, lz, rho, sig = (modes[..., j, k] for k in range(4))
            w, z = np.exp(lw), np.exp(lz)
            g = g + (rho + sig * s / w) / (s2 + 2.0 * z * w * s + w * w)
        g = g / m
        if self.st.lag:
            g = g * p / (s + p)
        return g * np.exp(-s * tau) if self.st.delay else g

    def dlog(self, th: np.ndarray, s: np.ndarray) -> np.ndarray:
        """Jacobian of ``log G`` (lines x parameters, complex), analytically."""
        st = self.st
        _, bm, km, modes, p, _ = self.unpack(th)
        s2 = s * s
        iR = 1.0 / (s2 + bm * s + km)
        S = float(np.sum(modes[:, 3] / np.exp(modes[:, 0]))) if len(modes) else 0.0
        B = (1.0 - S * s) * iR  # the model without 1/m, lag and delay
        Jt = np.empty((st.n_params, s.size), complex)  # by rows: each one contiguous
        Jt[0] = -1.0
        Jt[1] = -bm * s * B * iR
        i = 2
        if st.suspended:
            Jt[2] = -2.0 * km * B * iR
            i = 3
        for lw, lz, rho, sig in modes:
            w, z = np.exp(lw), np.exp(lz)
            # each product formed once; the same operations in the same order as the
            # model's D_i = s^2 + 2 zeta_i w_i s + w_i^2 and N_i = rho_i + sig_i s / w_i
            zws = 2.0 * z * w * s
            iD = 1.0 / (s2 + zws + w * w)
            sw = s / w
            sig_sw = sig * sw
            N = rho + sig_sw
            NiD = N * iD
            B = B + NiD
            NiD2 = NiD * iD
            Jt[i] = sig_sw * (iR - iD) - NiD2 * (zws + 2.0 * w * w)
            # -(2 z w s) is exactly (-2 z w) s: IEEE rounding is symmetric in sign
            Jt[i + 1] = -zws * NiD2
            Jt[i + 2] = iD
            Jt[i + 3] = sw * (iD - iR)
            i += 4
        Jt[1:i] *= 1.0 / B
        if st.lag:
            Jt[i] = s / (s + p)
            i += 1
        if st.delay:
            Jt[i] = -s / self.w_hi
        return Jt.T

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        st = self.st
        lo, hi = np.log(self.w_lo), np.log(self.w_hi)
        lb = [-np.inf, np.log(self.w_lo * 1e-5)]
        ub = [np.inf, np.log(self.w_hi)]
        if st.suspended:
            lb.append(lo - np.log(3.0))
            ub.append(hi)
        for _ in range(st.n_modes):
            lb += [lo, np.log(_ZETA_BOUNDS[0]), -_RHO_MAX, -_RHO_MAX]
            ub += [hi, np.log(_ZETA_BOUNDS[1]), _RHO_MAX, _RHO_MAX]
        if st.lag:
            lb.append(lo)
            ub.append(hi + np.log(10.0))
        if st.delay:
            lb.append(0.0)
            ub.append(2.0 * np.pi)
        return np.array(lb), np.array(ub)


def _linear_starts(lay, w, H, dens, rigid, mode_poles, lag_p, taus):
    """Residues for fixed poles (linear LS in ``1/m, r_i m, q_i w_i m``), one start per delay
    of ``taus``; thetas (one row per delay) and costs."""
    s = 1j * w
    bm, km = rigid
    s2 = s * s
    cols = [1.0 / (s2 + bm * s + km)]
    for wn, z in mode_poles:
        d = s2 + 2.0 * z * wn * s + wn * wn
        cols += [1.0 / d, s / (wn * d)]
    f = np.exp(-s * taus[:, None]) * (lag_p / (s + lag_p) if np.isfinite(lag_p) else 1.0)
    A = f[:, :, None] * (np.array(cols).T * (dens / H)[:, None])
    Ar = np.concatenate([A.real, A.imag], axis=1)
    br = np.concatenate([dens, np.zeros_like(dens)])
    c = _normal_solve(Ar, br)
    inv_m = np.where(c[:, 0] != 0, np.abs(c[:, 0]), 1.0 / np.median(np.abs(H) * w**2))
    full = np.full_like(inv_m, 1.0)
    th = [np.log(1.0 / inv_m), full * np.log(bm)]
    if lay.st.suspended:
        th.append(full * 0.5 * np.log(km))
    for j, (wn, z) in enumerate(mode_poles):
        th += [
            full * np.log(wn),
            full * np.log(z),
            np.clip(c[:, 1 + 2 * j] / inv_m, -_RHO_MAX, _RHO_MAX),
            np.clip(c[:, 2 + 2 * j] / inv_m, -_RHO_MAX, _RHO_MAX),
        ]
    if lay.st.lag:
        th.append(full * np.log(lag_p))
    if lay.st.delay:
        th.append(taus * lay.w_hi)
    lb, ub = lay.bounds()
    pad = 1e-9 * (1.0 + np.abs(np.where(np.isfinite(lb), lb, 0.0)))
    th = np.clip(np.array(th, float).T, lb + pad, ub - pad)
    e = dens * log_error(lay.response(th, s), H)
    return th, np.sum(np.abs(e) ** 2, axis=1)


def _starts(st: ModalStructure, w: np.ndarray, res: Resonances):
    """Rigid-line (b/m, k/m) and mode-pole starts from the detected resonances."""
    peaks = list(zip(res.peaks, res.zeta, strict=True))
    rigid = (0.1 * w[0], 0.0)
    if st.suspended:
        if peaks:
            w0, z0 = peaks.pop(0)
        else:
            w0, z0 = w[0], 0.3
        rigid = (2.0 * z0 * w0, w0 * w0)
    extra = [(f, 0.02) for f in res.weak if all(abs(np.log(f / p)) > 0.05 for p, _ in peaks)]
    poles = (peaks + extra)[: st.n_modes]
    k = 0
    while len(poles) < st.n_modes:  # no resonance left to start from: spread up the band
        k += 1
        poles.append((w[-1] * 0.9**k, 0.05))
    return rigid, sorted(poles)


def fit_modal(
    omega: np.ndarray,
    H: np.ndarray,
    structure: ModalStructure,
    *,
    train: np.ndarray | None = None,
    resonances: Resonances | None = None,
    sigma: np.ndarray | None = None,
) -> ModalModel:
    """Fit the modal model of ``structure`` to an FRF (omega in rad/s, H in m per input unit).

    Parameters
    ----------
    omega, H : ndarray
        Measured lines (increasing omega).
    structure : ModalStructure
    train : ndarray of bool, optional
        Lines used (default all), e.g. to hold some out for validation.
    resonances : Resonances, optional
        From :func:`detect_resonances` on all lines (computed when omitted).
    sigma : ndarray, optional
        Relative standard deviation ``std(H)/|H|`` per line (weights, see
        :func:`line_weights`); without it every decade weighs alike.

    Returns
    -------
    ModalModel

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(10.0, 1e4, 400)
    >>> s = 1j * w
    >>> H = (1 / (2.0 * s**2 + 4.0 * s) + 0.2 / (s**2 + 2 * 0.01 * 1000 * s + 1000**2)) * np.exp(
    ...     -s * 1e-4)
    >>> m = fit_modal(w, H, ModalStructure(1, suspended=False, lag=False, delay=True))
    >>> md = m.modes[0]
    >>> round(m.mass, 3), round(md.omega, 1), round(m.delay * 1e6, 1), md.collocated
    (2.0, 1000.0, 100.0, True)
    """
    w = np.asarray(omega, float)
    H = np.asarray(H, complex)
    res = resonances if resonances is not None else detect_resonances(w, H, sigma=sigma)
    mask = np.ones(w.size, bool) if train is None else np.asarray(train, bool)
    wt, Ht = w[mask], H[mask]
    dens = line_weights(w, sigma)[mask]
    lay = _Layout(structure, float(w[0]), float(w[-1]))
    rigid, poles = _starts(structure, w, res)
    taus = np.linspace(0.0, 2.0 * np.pi / lay.w_hi, 25) if structure.delay else np.zeros(1)
    lags = lay.w_hi * np.array([0.5, 1.5, 5.0]) if structure.lag else [np.inf]
    starts = [_linear_starts(lay, wt, Ht, dens, rigid, poles, p, taus) for p in lags]
    best = None
    for i in range(len(taus)):  # the first of the cheapest starts, by delay, then lag
        for th, cost in starts:
            if best is None or cost[i] < best[1]:
                best = (th[i], cost[i])
    lb, ub = lay.bounds()
    st = 1j * wt

    def resid(th):
        mag, phase = _log_error_parts(lay.response(th, st), Ht)
        return np.concatenate([dens * mag, dens * phase])

    def jac(th):
        J = dens[:, None] * lay.dlog(th, st)
        return np.vstack([J.real, J.imag])

    return _model(lay, _levenberg_marquardt(resid, jac, best[0], lb, ub, structure.label))


def _model(lay: _Layout, th: np.ndarray) -> ModalModel:
    m, bm, km, modes, p, tau = lay.unpack(th)
    raw = sorted(
        ((np.exp(lw), np.exp(lz), rho / m, sig / (np.exp(lw) * m)) for lw, lz, rho, sig in modes),
        key=lambda t: t[0],
    )
    partial = ModalModel(
        lay.st,
        float(m),
        float(bm * m),
        float(km * m),
        tuple(
            ModalMode(float(wn), float(z), float(r), float(q), bool(r > 0), np.nan, np.nan, False)
            for wn, z, r, q in raw
        ),
        float(p) if np.isfinite(p) else float("nan"),
        float(tau),
    )
    zeros = np.asarray(ct.ss(partial.system()).zeros()) if partial.modes else np.zeros(0)
    zeros = zeros[np.isfinite(zeros) & (np.abs(zeros) > 0)]
    out, used = [], set()
    for md in partial.modes:
        cand = [
            (abs(np.log(abs(z) / md.omega)), i)
            for i, z in enumerate(zeros)
            if i not in used and z.imag >= 0
        ]
        war = zar = np.nan
        rhp = False
        if cand:
            _, i = min(cand)
            z = zeros[i]
            used.add(i)
            war = float(abs(z))
            zar = float(-z.real / war)
            rhp = bool(z.real > 0) or (
                z.imag == 0 and bool(np.any((zeros.real > 0) & (np.abs(zeros.imag) == 0)))
            )
        out.append(
            ModalMode(
                md.omega, md.zeta, md.residue, md.residue_slope, md.collocated, war, zar, rhp
            )
        )
    return ModalModel(
        partial.structure,
        partial.mass,
        partial.damping,
        partial.stiffness,
        tuple(out),
        partial.lag_pole,
        partial.delay,
    )
