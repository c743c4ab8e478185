"""A sampled loop on measured FRF lines: its margins and a Nyquist stability certificate.

Kernels of :func:`muarc.design.frf_tune_opt.tune_on_frfs` (arrays in, frozen
dataclasses out, no I/O).  A controller ``K_d`` running at ``fs = 1/T`` closes
the loop on a plant measured at lines ``omega`` (rad/s, below the Nyquist
frequency ``pi/T``) as

    L(j w) = P_meas(j w) ZOH(j w) e^{-j w T} K_d(e^{j w T}),
    ZOH(j w) = (1 - e^{-j w T}) / (j w T),

the hold and one sample of computation delay (Astrom & Wittenmark,
*Computer-Controlled Systems*, 3rd ed., sec. 7.3: the sampled response is the
hold times the continuous one, plus aliases that are negligible where the plant
rolls off).  ``K_d`` is the Tustin image of a continuous (w-plane) prototype
``K``, so ``K_d(e^{j w T}) = K(j nu)`` with ``nu = (2/T) tan(w T / 2)``.

Margins (balanced disk margin of Seiler, Packard & Gahinet, IEEE CSM 2020,
eq. 14 with sigma = 0: ``alpha = 1 / max |S - 1/2|``, the definition of
:mod:`muarc.robust.margins.disks`) are taken on the lines; crossover, gain and phase
margins are those of :func:`muarc.design.margins.extra_margins`.

Stability is certified from the data by the argument principle (Nyquist): with
``n`` open-loop poles on the unit circle at ``z = 1`` (integrators: free masses
and the controller's integral action), indented around, and ``P`` poles outside,
the closed loop is stable iff ``1 + L`` encircles the origin ``P`` times
counter-clockwise as ``w`` runs over ``(-pi/T, pi/T]``.  By conjugate symmetry
that is ``N = (2 (phi_top - phi_0) - n pi) / (2 pi)`` with ``phi`` the unwrapped
phase of ``1 + L`` on the lines, ``phi_0`` its low-frequency asymptote
``arg(c) - n pi/2`` (``L ~ c / (j w)^n``) and ``phi_top`` the multiple of
``2 pi`` the phase returns to once ``|L| < 1/2`` above the top line (Skogestad &
Postlethwaite, *Multivariable Feedback Control*, 2nd ed., sec. 4.9.3).  The
certificate refuses when the lines are too sparse to unwrap the phase, when the
lowest line is not yet on the integrator asymptote, or when ``|L|`` is not small
at the top line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from muarc.design.errors import DesignError
from muarc.design.margins import extra_margins
from muarc.robust.tuning.response import series_response

__all__ = [
    "FRFCertificateError",
    "FRFLoopMetrics",
    "NyquistCertificate",
    "count_axis_poles",
    "frf_loop",
    "hold_and_delay",
    "loop_metrics",
    "nyquist_certificate",
    "refine_frf",
    "s_bandwidth",
]

TWO_PI = 2.0 * math.pi


class FRFCertificateError(DesignError, ValueError):
    """The measured lines cannot certify the loop (too sparse, too narrow a band)."""


def _band(w: np.ndarray, i: int, j: int) -> str:
    return f"{w[i] / TWO_PI:.4g} ... {w[j] / TWO_PI:.4g} Hz"


def hold_and_delay(omega: np.ndarray, fs_hz: float) -> np.ndarray:
    """``ZOH(j w) e^{-j w T}``: the zero-order hold and one sample of computation delay.

    Examples
    --------
    >>> h = hold_and_delay(np.array([1e-3, 2 * np.pi * 250.0]), 1000.0)
    >>> round(float(abs(h[0])), 6), round(float(np.degrees(np.angle(h[1]))), 3)  # -1.5 w T
    (1.0, -135.0)
    """
    from muarc.ident.frf import zoh_factor  # the hold of the identification, one definition

    w = np.asarray(omega, float)
    return zoh_factor(w, float(fs_hz)) * np.exp(-1j * w / float(fs_hz))


def frf_loop(omega, H, K_resp, fs_hz: float) -> np.ndarray:
    """``L = H ZOH e^{-j w T} K_d`` on the lines ``omega`` (rad/s) given ``K_d(e^{j w T})``.

    Examples
    --------
    >>> w = np.array([1.0, 10.0])
    >>> L = frf_loop(w, 1 / (1j * w), np.ones(2), 1e6)
    >>> np.round(np.abs(L), 6).tolist()
    [1.0, 0.1]
    """
    return np.asarray(H, complex) * hold_and_delay(omega, fs_hz) * np.asarray(K_resp, complex)


def count_axis_poles(omega, H, span: float = 1.5) -> tuple[int, float]:
    """Poles at ``s = 0`` of a measured plant from the slope of ``|H|`` on its lowest lines.

    The lines within ``span`` times the lowest one are fitted by
    ``log |H| = a - slope log w``; ``n = round(slope)``.

    Returns
    -------
    (int, float)
        ``n`` and the fitted slope (decades per decade).

    Raises
    ------
    FRFCertificateError
        Fewer than 3 lines in the band, or a slope farther than 0.3 from an integer in 0 ... 3.

    Examples
    --------
    >>> w = np.geomspace(10.0, 1000.0, 50)
    >>> count_axis_poles(w, 1 / (2.0 * (1j * w) ** 2 + 5.0 * 1j * w))[0]  # friction pole 2.5
    2
    """
    w = np.asarray(omega, float)
    sel = w <= span * w[0]
    if np.count_nonzero(sel) < 3:
        sel = np.arange(w.size) < min(3, w.size)
    if np.count_nonzero(sel) < 3:
        raise FRFCertificateError(f"counting the poles at s = 0 needs >= 3 lines, found {w.size}")
    x, y = np.log10(w[sel]), np.log10(np.abs(np.asarray(H)[sel]))
    slope = -float(np.polyfit(x - x.mean(), y, 1)[0])
    n = round(slope)
    if abs(slope - n) > 0.3 or not 0 <= n <= 3:
        raise FRFCertificateError(
            f"the lowest lines ({_band(w, 0, int(np.flatnonzero(sel)[-1]))}) fall at "
            f"{slope:.2f} decades per decade, not an integer 0 ... 3: give the number of poles "
            "at s = 0 (integrators) explicitly, or measure lower"
        )
    return n, slope


@dataclass(frozen=True)
class NyquistCertificate:
    """Closed-loop stability from the measured lines (see the module docstring).

    Attributes
    ----------
    stable : bool
        ``encirclements == unstable_poles``.
    encirclements : int
        Counter-clockwise encirclements of -1 by ``L`` over the whole contour.
    unstable_poles : int
        Open-loop poles outside the unit circle (given).
    axis_poles : int
        Open-loop poles at ``z = 1`` (plant and controller), indented around.
    lines_checked : int
        Lines on which the phase of ``1 + L`` was unwrapped.
    max_phase_step_deg : float
        Largest change of the phase of ``1 + L`` between adjacent lines (deg).
    worst_band_hz : (float, float)
        The adjacent lines where that step is (Hz).
    """

    stable: bool
    encirclements: int
    unstable_poles: int
    axis_poles: int
    lines_checked: int
    max_phase_step_deg: float
    worst_band_hz: tuple[float, float]

    def line(self) -> str:
        """One line for a report."""
        return (
            f"Nyquist: {self.encirclements} encirclement(s) of -1 (needed "
            f"{self.unstable_poles}), {self.axis_poles} pole(s) at z = 1 indented, "
            f"{self.lines_checked} lines, largest phase step of 1+L "
            f"{self.max_phase_step_deg:.3g} deg -> {'stable' if self.stable else 'UNSTABLE'}"
        )


def nyquist_certificate(
    omega,
    L,
    *,
    axis_poles: int,
    unstable_poles: int = 0,
    max_step_deg: float = 45.0,
    gain_sign: float | None = None,
) -> NyquistCertificate:
    """Count the encirclements of -1 by the sampled loop ``L`` measured on ``omega`` (rad/s).

    Parameters
    ----------
    omega : array_like
        Increasing lines (rad/s) below the Nyquist frequency.
    L : array_like of complex
        Loop response on the lines.
    axis_poles : int
        Open-loop poles at ``z = 1`` (``s = 0``): plant integrators plus controller ones.
    unstable_poles : int
        Open-loop poles outside the unit circle.
    max_step_deg : float
        Largest accepted change of the phase of ``1 + L`` between adjacent lines (deg).
    gain_sign : {1, -1}, optional
        Sign of ``c`` in ``L ~ c / (j w)^n`` at low frequency; default: the one nearest
        the phase at the lowest line (then that phase must be within 90 deg of an asymptote).

    Returns
    -------
    NyquistCertificate

    Raises
    ------
    FRFCertificateError
        A phase step above ``max_step_deg`` (names the band to measure more densely),
        ``|L| < 1.5`` at the lowest line with ``axis_poles > 0`` or its phase more than
        150 deg off the integrator asymptote (measure lower), ``|L| > 0.5`` at the top
        line (measure higher).

    Examples
    --------
    >>> w = np.geomspace(0.01, 1e3, 600)
    >>> s = 1j * w
    >>> nyquist_certificate(w, 2.0 / (s * (s + 1)), axis_poles=1).stable
    True
    >>> L = 4.0 * (s + 1) / (s * (s - 1) * (1 + s / 100))  # one pole in Re s > 0
    >>> c = nyquist_certificate(np.geomspace(0.01, 1e3, 600), L, axis_poles=1, unstable_poles=1)
    >>> c.encirclements, c.stable
    (1, True)
    """
    w = np.asarray(omega, float)
    L = np.asarray(L, complex)
    R = 1.0 + L
    steps = np.abs(np.angle(R[1:] / R[:-1]))
    k = int(np.argmax(steps)) if steps.size else 0
    step = float(np.degrees(steps[k])) if steps.size else 0.0
    if step > max_step_deg:
        raise FRFCertificateError(
            f"the phase of 1+L changes by {step:.3g} deg between the lines at "
            f"{_band(w, k, k + 1)} (at most {max_step_deg:g} deg certifies the count): "
            "measure that band more densely"
        )
    phi = np.angle(R[0]) + np.concatenate([[0.0], np.cumsum(np.angle(R[1:] / R[:-1]))])
    n = int(axis_poles)
    if n > 0:
        if abs(L[0]) < 1.5:
            raise FRFCertificateError(
                f"|L| is {abs(L[0]):.3g} at the lowest line ({w[0] / TWO_PI:.4g} Hz), expected "
                ">= 1.5 with integrators in the loop: measure lower"
            )
        # arg(c) = 0 (c > 0) or pi; unknown sign: the asymptote nearest the data
        base = -n * math.pi / 2.0 + (0.0 if (gain_sign or 1) > 0 else math.pi)
        period = math.pi if gain_sign is None else TWO_PI
        phi0 = float(base + period * round((phi[0] - base) / period))
        dev = float(np.degrees(abs(phi[0] - phi0)))
        if dev > 150.0:  # the phase travelled from w = 0 to the lowest line is ambiguous
            raise FRFCertificateError(
                f"the phase of 1+L at the lowest line ({w[0] / TWO_PI:.4g} Hz) is {dev:.3g} deg "
                "off the integrators' asymptote (at most 150 deg certifies the count): "
                "measure lower"
            )
    else:  # L(0) real: 1 + L(0) on the positive or negative real axis
        phi0 = math.pi * round(phi[0] / math.pi)
    if abs(L[-1]) > 0.5:
        raise FRFCertificateError(
            f"|L| is {abs(L[-1]):.3g} at the top line ({w[-1] / TWO_PI:.4g} Hz), expected <= 0.5 "
            "(nothing measured above it may encircle -1): measure up to the Nyquist frequency"
        )
    phi_top = TWO_PI * round(phi[-1] / TWO_PI)
    N = round((2.0 * (phi_top - phi0) - n * math.pi) / TWO_PI)
    return NyquistCertificate(
        stable=N == int(unstable_poles), encirclements=N, unstable_poles=int(unstable_poles),
        axis_poles=n, lines_checked=int(w.size), max_phase_step_deg=step,
        worst_band_hz=(float(w[k] / TWO_PI), float(w[min(k + 1, w.size - 1)] / TWO_PI)),
    )  # fmt: skip


@dataclass(frozen=True)
class FRFLoopMetrics:
    """Margins of one measured loop on its lines (frequencies in Hz).

    Attributes
    ----------
    disk_margin : float
        ``1 / max |S - 1/2|`` on the lines.
    peak_sensitivity_db : float
        ``max |S|`` (dB).
    s_bandwidth_hz : float
        First frequency where ``|S|`` reaches -3 dB (log-interpolated between lines; the
        lowest line when it is already there, NaN when never).
    crossover_hz, gain_margin_lower, gain_margin_upper, phase_margin_deg, delay_margin_s
        As :class:`muarc.design.margins.ExtraMargins`.
    """

    disk_margin: float
    peak_sensitivity_db: float
    s_bandwidth_hz: float
    crossover_hz: float
    gain_margin_lower: float
    gain_margin_upper: float
    phase_margin_deg: float
    delay_margin_s: float

    def to_dict(self) -> dict:
        """JSON-compatible form."""
        return {k: float(v) for k, v in self.__dict__.items()}


def s_bandwidth(omega: np.ndarray, magS: np.ndarray) -> float:
    """First ``w`` (rad/s) where ``|S| >= 1/sqrt 2``, log-interpolated (NaN when never).

    Examples
    --------
    >>> w = np.geomspace(0.1, 10.0, 201)
    >>> round(s_bandwidth(w, np.abs(1j * w / (1j * w + 1))), 3)  # S = s/(s+1): 1 rad/s
    1.0
    """
    lvl = math.log(1.0 / math.sqrt(2.0))
    g = np.log(np.maximum(magS, 1e-300))
    above = np.flatnonzero(g >= lvl)
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(omega[0])
    t = (lvl - g[i - 1]) / (g[i] - g[i - 1])
    return float(math.exp(math.log(omega[i - 1]) + t * math.log(omega[i] / omega[i - 1])))


def loop_metrics(omega, L) -> FRFLoopMetrics:
    """Disk margin, |S| peak and bandwidth, crossover, gain and phase margins of ``L``.

    Examples
    --------
    >>> w = np.geomspace(0.01, 100.0, 4000)
    >>> m = loop_metrics(w, 1.0 / (1j * w))
    >>> round(m.disk_margin, 3), round(m.s_bandwidth_hz * 2 * np.pi, 3)  # S = s/(s+1)
    (2.0, 1.0)
    """
    w = np.asarray(omega, float)
    L = np.asarray(L, complex)
    S = 1.0 / (1.0 + L)
    em = extra_margins(w, L)
    return FRFLoopMetrics(
        disk_margin=float(1.0 / np.max(np.abs(S - 0.5))),
        peak_sensitivity_db=float(20.0 * np.log10(np.max(np.abs(S)))),
        s_bandwidth_hz=s_bandwidth(w, np.abs(S)) / TWO_PI,
        crossover_hz=em.crossover_hz, gain_margin_lower=em.gain_margin_lower,
        gain_margin_upper=em.gain_margin_upper, phase_margin_deg=em.phase_margin_deg,
        delay_margin_s=em.delay_margin_s,
    )  # fmt: skip


def refine_frf(omega, H, n_between: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The FRF with ``n_between`` points inserted between adjacent lines, by local rational fits.

    A lightly damped mode peaks between lines that are a few per cent apart; on each
    interval a first-order rational model ``H(s) = (a + b s) / (s - p)`` (one complex
    pole, fitted by least squares to the four nearest lines: ``a + b s_i + p H_i = s_i
    H_i``, the linearised Levy form) interpolates it when its pole lies in the interval
    with a damping below 0.1 and the interval holds the window's largest line;
    elsewhere (and for a fit beyond ten times its lines' magnitude) the points are
    log-linear interpolations.

    Examples
    --------
    >>> w = np.geomspace(50.0, 200.0, 40)
    >>> H = 1.0 / ((1j * w) ** 2 + 2 * 0.005 * 100.0 * 1j * w + 100.0**2)
    >>> wr, Hr = refine_frf(w, H)
    >>> wr.size, round(float(np.max(np.abs(Hr)) / np.max(np.abs(H))), 1)  # true peak: 3.6
    (157, 3.6)
    """
    w = np.asarray(omega, float)
    H = np.asarray(H, complex)
    t = np.arange(1, n_between + 1) / (n_between + 1.0)
    ws, Hs = [w[:1]], [H[:1]]
    for i in range(w.size - 1):
        wi = w[i] * (w[i + 1] / w[i]) ** t
        j = int(np.clip(i - 1, 0, max(w.size - 4, 0)))
        sel = slice(j, min(j + 4, w.size))
        s = 1j * w[sel]
        A = np.column_stack([np.ones_like(s), s, H[sel]])
        coef = np.linalg.lstsq(A, s * H[sel], rcond=None)[0]
        h = (coef[0] + coef[1] * 1j * wi) / (1j * wi - coef[2])
        p = coef[2]
        # only a resonance inside the interval (lightly damped pole) is worth the fit; on a
        # smooth stretch the noise would place a spurious pole
        mag = np.abs(H[sel])
        mode = (w[i] <= abs(p.imag) <= w[i + 1] and 0 < -p.real < 0.1 * abs(p)
                and max(abs(H[i]), abs(H[i + 1])) >= mag.max()
                and np.all(np.abs(h) <= 10.0 * max(abs(H[i]), abs(H[i + 1]))))  # fmt: skip
        if not (np.all(np.isfinite(h)) and mode):
            mag = np.exp((1 - t) * np.log(abs(H[i])) + t * np.log(abs(H[i + 1])))
            ph = np.angle(H[i]) + t * np.angle(H[i + 1] / H[i])
            h = mag * np.exp(1j * ph)
        ws += [wi, w[i + 1 : i + 2]]
        Hs += [h, H[i + 1 : i + 2]]
    return np.concatenate(ws), np.concatenate(Hs)


class _Constraints:
    """The constraints of the local search of :func:`muarc.design.frf_tune_opt.tune_on_frfs`.

    At ``x = (theta, t)``, with their exact Jacobian (``prob`` holds the FRFs ``G`` =
    sign * H * hold, their w-plane points ``nu`` and the points ``nu_hi`` above the top
    lines; ``tun`` the block chain; ``refine`` points lie between adjacent lines).

    Every row ``i`` depends on ``K`` at one or two points: ``dc_i / dtheta = Re(dK[:, p_i]
    w_i + dK[:, q_i] v_i)``, so that the Jacobian of any subset of rows costs one
    evaluation of ``dK`` and a gather.  With ``R = 1 + L`` and ``L = G K``:
    ``d log|z| = Re(dz / z)``, ``d arg z = Im(dz / z)``, ``S - 1/2 = (1 - L) / (2 R)``;
    ``dK`` from :func:`muarc.robust.tuning.response.series_response`.  Non-finite values
    become -1e3 (a violated constraint) with a zero gradient.
    """

    def __init__(self, prob, tun, ctx, lim: float, step: float, s_max, refine: int) -> None:
        self.prob, self.tun, self.ctx, self.refine = prob, tun, ctx, refine
        self.lim, self.step, self.s_max = lim, step, s_max
        self.s = 1j * np.concatenate(prob.nu + prob.nu_hi)
        self.x = None
        self.best = None  # the point of highest t seen that meets every row

    def _at(self, x) -> None:
        if self.x is not None and np.array_equal(x, self.x):
            return
        self.x = np.array(x, float)
        with np.errstate(all="ignore"):  # SLSQP asks the Jacobian at nearly every point
            K, self.dK = series_response(self.tun.parts, x[:-1], self.s)
            self._rows(K, math.exp(x[-1]))
        if np.min(self.c) >= -1e-6 and (self.best is None or x[-1] > self.best[-1]):
            self.best = self.x

    def _rows(self, K, wb: float) -> None:
        rows: list = []  # (c, p, w, q, v, dc/dt)

        def add(c, p, w, q=0, v=0.0, dt=0.0):
            c = np.atleast_1d(np.asarray(c, float))
            rows.append(tuple(np.broadcast_to(z, c.shape) for z in (c, p, w, q, v, dt)))

        o, pr, j = 0, self.prob, -1j
        for G, w, n in zip(pr.G, pr.w, self.ctx["axis"], strict=True):
            N = w.size
            L = G * K[o : o + N]
            R = 1.0 + L
            # the certificate's conditions as smooth constraints: |L| <= 1/2 at the top line,
            # >= 1.5 at the lowest (with integrators), phase steps of 1 + L below the bound
            # and the phase at the lowest line within 140 deg of the integrators' asymptote
            add(math.log(0.5) - math.log(abs(L[-1])), o + N - 1, -G[-1] / L[-1])
            if n > 0:
                ang = float(np.angle(R[0] * np.exp(1j * n * math.pi / 2.0)))
                add(math.log(abs(L[0]) / 1.5), o, G[0] / L[0])
                add(math.radians(140.0) - abs(ang), o, -np.sign(ang) * j * G[0] / R[0])
            else:
                add(np.ones(2), o, 0.0)
            # the travel of the phase between measured lines (every refine-th point)
            g = np.angle(R[1:] / R[:-1]).reshape(-1, self.refine + 1).sum(axis=1)
            i0 = np.arange(g.size) * (self.refine + 1)
            i1 = i0 + self.refine + 1
            sg = np.sign(g)
            add(self.step - np.abs(g), o + i1, -sg * j * G[i1] / R[i1], o + i0,
                sg * j * G[i0] / R[i0])  # fmt: skip
            idx, GR = o + np.arange(N), G / R
            add(self.lim - np.log(np.abs(1.0 / R - 0.5)), idx, G / (1.0 - L) + GR)
            # |W_t S| <= 1 with W_t = (s/10 + e^t) / (s + 1e-6 e^t)
            num, den = 1j * w / 10.0 + wb, 1j * w + 1e-6 * wb
            dlogW = (wb / num).real - (1e-6 * wb / den).real
            add(-np.log(np.abs(num / den) / np.abs(R)), idx, GR, dt=-dlogW)
            if self.s_max is not None:
                add(math.log(self.s_max) + np.log(np.abs(R)), idx, GR)
            o += N
        for nu, g in zip(pr.nu_hi, pr.top, strict=True):
            k = K[o : o + nu.size]
            add(math.log(0.5) - np.log(g * np.abs(k)), o + np.arange(nu.size), -1.0 / k)
            o += nu.size
        c, p, w, q, v, dt = (np.concatenate(z) for z in zip(*rows, strict=True))
        bad = ~(np.isfinite(c) & np.isfinite(w) & np.isfinite(v) & np.isfinite(dt))
        c[bad], w[bad], v[bad], dt[bad] = -1e3, 0.0, 0.0, 0.0
        self.c, self.p, self.w, self.q, self.v, self.dt = c, p, w, q, v, dt

    def values(self, x) -> np.ndarray:
        """Every constraint (>= 0 required)."""
        self._at(x)
        return self.c

    def jacobian(self, x, sel) -> np.ndarray:
        """``d c[sel] / dx``, shape ``(len(sel), len(x))``."""
        self._at(x)
        J = np.empty((sel.size, self.x.size))
        with np.errstate(all="ignore"):
            dth = self.dK[:, self.p[sel]] * self.w[sel] + self.dK[:, self.q[sel]] * self.v[sel]
        J[:, :-1] = dth.real.T
        J[:, -1] = self.dt[sel]
        J[~np.all(np.isfinite(J), axis=1)] = 0.0
        return J
