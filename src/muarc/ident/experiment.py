"""Private sampled-data simulation of the digital twin for identification experiments.

The twin (:class:`muarc.plant.twin.DigitalTwin`) runs in continuous time,
``x' = A x + b_u sat(u) + E f(x)``.  Here the input is held by a zero-order
hold at the sampling rate ``fs`` and the linear part is integrated exactly
(matrix exponential of the augmented matrix ``[[A, B], [0, 0]] h``).  The
friction/disturbance forces ``f(x)`` are held over ``n_sub`` sub-steps of
each sample (evaluated at the start of each sub-step); their time constant
(``M / (Af beta) ~ 0.05 s``) is far longer than a sample, so one sub-step is
accurate for the small-signal multisine and a few sub-steps are used for
the large-motion tracking run.

The controller is discrete (sampled at ``fs``) and acts on the encoder
reading ``y_meas[k]`` (rounded to the encoder resolution, :meth:`measure`
semantics) with no computation delay: ``u[k]`` is applied over
``[k/fs, (k+1)/fs)``.  Everything needed for a step (plant, controller,
outputs) is folded into one matrix so the per-sample work is one small
matrix-vector product.

This module deliberately does not use :mod:`muarc.sim` (developed in
parallel); it is the minimal simulator the identification experiments need.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.linalg import expm

from muarc.ident.errors import IdentInputError, LengthMismatchError
from muarc.plant.twin import DigitalTwin

__all__ = [
    "ClosedLoopRecord",
    "discretise_controller",
    "pd_controller",
    "simulate_closed_loop",
    "smooth_back_and_forth",
    "zoh_matrices",
]


def pd_controller(
    kp: float = 1500.0, kd: float = 60.0, derivative_bandwidth: float = 3000.0
) -> ct.TransferFunction:
    """Low-gain PD ``C(s) = kp + kd s / (s / wd + 1)`` (input units per m).

    The defaults hold the twin (M = 0.61, small-signal damping 12.3) with
    closed-loop poles near -27 and -92 rad/s: a bandwidth well below the
    flexible mode (285 rad/s), and transients that die out (e^-13) within
    0.5 s, the transient time of the FRF runs.


    Parameters
    ----------
    kp : float
        Proportional gain (input units per m).
    kd : float
        Derivative gain (input units per m/s).
    derivative_bandwidth : float
        Derivative filter corner ``wd`` (rad/s).

    Returns
    -------
    control.TransferFunction
        ``C(s)`` (error in m -> input units).

    Examples
    --------
    >>> from muarc.ident.experiment import pd_controller
    >>> C = pd_controller(kp=100.0, kd=2.0, derivative_bandwidth=1000.0)
    >>> [round(float(v), 4) for v in C.num[0][0]], [round(float(v), 4) for v in C.den[0][0]]
    ([2.1, 100.0], [0.001, 1.0])
    """
    wd = float(derivative_bandwidth)
    return ct.tf([kp / wd + kd, kp], [1.0 / wd, 1.0])


def discretise_controller(
    controller: ct.LTI, fs: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Discrete state-space ``(Ac, Bc, Cc, Dc)`` of a SISO controller at ``fs`` (Hz).

    Continuous controllers are discretised with the Tustin rule; discrete ones
    must have ``dt == 1/fs``.


    Parameters
    ----------
    controller : control LTI
        SISO controller (error in m -> input units).
    fs : float
        Sampling rate (Hz).

    Returns
    -------
    Ac, Bc, Cc : ndarray
        State matrix ``(n, n)``, input and output vectors ``(n,)``.
    Dc : float
        Feedthrough (input units per m).

    Examples
    --------
    >>> import control as ct
    >>> from muarc.ident.experiment import discretise_controller
    >>> Ac, Bc, Cc, Dc = discretise_controller(ct.tf([1.0], [1.0, 1.0]), fs=2.0)
    >>> Ac.round(4).tolist(), round(Dc, 4)
    ([[0.6]], 0.2)
    """
    sys = ct.ss(controller)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise LengthMismatchError(
            f"controller must be SISO, got {sys.noutputs} outputs x {sys.ninputs} inputs"
        )
    if sys.isctime():
        sys = ct.c2d(sys, 1.0 / fs, "tustin")
    elif not math.isclose(float(sys.dt), 1.0 / fs, rel_tol=1e-9):
        raise IdentInputError(
            f"discrete controller must have dt = 1/fs = {1.0 / fs:g} s, got {sys.dt}"
        )
    return (
        np.asarray(sys.A, float),
        np.asarray(sys.B, float).ravel(),
        np.asarray(sys.C, float).ravel(),
        float(np.asarray(sys.D).squeeze()),
    )


def zoh_matrices(twin: DigitalTwin, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact ZOH discretisation over ``h`` seconds: ``x+ = Phi x + Gu u + Gf f``.

    Returns ``Phi (n, n)``, ``Gu (n,)`` and ``Gf (n, 2)`` (inputs ``u`` and the
    two nonlinear forces held constant over the step).


    Parameters
    ----------
    twin : DigitalTwin
        Twin whose linear part is discretised.
    h : float
        Step (s).

    Examples
    --------
    >>> from muarc.ident.experiment import zoh_matrices
    >>> from muarc.studies.chen2013 import default_twin
    >>> Phi, Gu, Gf = zoh_matrices(default_twin(), 1e-4)
    >>> Phi.shape, Gu.shape, Gf.shape
    ((13, 13), (13,), (13, 2))
    """
    lin = twin.linear
    n = lin.A.shape[0]
    big = np.zeros((n + 3, n + 3))
    big[:n, :n] = lin.A
    big[:n, n] = lin.b_u
    big[:n, n + 1 :] = lin.E
    ed = expm(big * h)
    return ed[:n, :n], ed[:n, n], ed[:n, n + 1 :]


@dataclass(frozen=True)
class ClosedLoopRecord:
    """Sampled signals of a closed-loop run (sample ``k`` at ``t = k / fs``).

    Attributes
    ----------
    fs : float
        Sampling rate (Hz).
    u : ndarray
        Applied (limited) input, held over ``[k, k+1)`` (input units).
    u_added : ndarray
        Signal added at the plant input (excitation + feedforward).
    y, y_meas : ndarray
        True position and encoder reading at the sample instants (m).
    y_ref : ndarray
        Position reference of the feedback loop (m).
    v1, v2 : ndarray
        True guideway velocities at the sample instants (m/s).
    n_limit : int
        Number of samples where the input limit was hit.
    n_sub : int
        Friction sub-steps per sample.
    """

    fs: float
    u: np.ndarray
    u_added: np.ndarray
    y: np.ndarray
    y_meas: np.ndarray
    y_ref: np.ndarray
    v1: np.ndarray
    v2: np.ndarray
    n_limit: int
    n_sub: int

    @property
    def t(self) -> np.ndarray:
        """Sample instants (s)."""
        return np.arange(len(self.u)) / self.fs


def _step_matrices(
    twin: DigitalTwin,
    fs: float,
    n_sub: int,
    ctrl: tuple[np.ndarray, np.ndarray, np.ndarray, float],
) -> tuple[np.ndarray, np.ndarray]:
    """Folded step matrices for the first and the remaining sub-steps.

    Vector layout ``z = [x (n), xc (nc), s0, s1, s2, s3]``.  On input the four
    slots hold ``(u, f1, f2, e)``; after the product they hold the outputs
    ``(y, v1, v2, Cc xc)`` of the new state.
    """
    lin = twin.linear
    Ac, Bc, Cc, _ = ctrl
    n, nc = lin.A.shape[0], Ac.shape[0]
    phi, gu, gf = zoh_matrices(twin, 1.0 / (fs * n_sub))
    m = n + nc + 4
    s0 = n + nc
    base = np.zeros((n + nc, m))
    base[:n, :n] = phi
    base[:n, s0] = gu
    base[:n, s0 + 1 : s0 + 3] = gf
    first, rest = base.copy(), base.copy()
    first[n : n + nc, n : n + nc] = Ac
    first[n : n + nc, s0 + 3] = Bc
    rest[n : n + nc, n : n + nc] = np.eye(nc)
    out = np.zeros((4, n + nc))
    out[0, :n], out[1, :n], out[2, :n] = lin.c_y, lin.c_v, lin.c_v2
    out[3, n:] = Cc
    return np.vstack([first, out @ first]), np.vstack([rest, out @ rest])


def simulate_closed_loop(
    twin: DigitalTwin,
    n_steps: int,
    fs: float,
    controller: ct.LTI,
    *,
    u_added: np.ndarray | None = None,
    y_ref: np.ndarray | None = None,
    n_sub: int = 1,
    y0: float = 0.0,
    rng: np.random.Generator | None = None,
) -> ClosedLoopRecord:
    """Run the twin under sampled feedback ``u = C[y_ref - y_meas] + u_added``.

    Parameters
    ----------
    twin : DigitalTwin
    n_steps : int
        Number of samples.
    fs : float
        Sampling rate (Hz).
    controller : control LTI
        SISO feedback controller (error in m -> input units), continuous
        (Tustin-discretised) or discrete with ``dt = 1/fs``.
    u_added : ndarray, optional
        Added at the plant input (excitation, feedforward), length ``n_steps``.
    y_ref : ndarray, optional
        Position reference (m), length ``n_steps``; zero if omitted.
    n_sub : int
        Friction sub-steps per sample (>= 1).
    y0 : float
        Initial position (m), stage at rest.
    rng : numpy Generator, optional
        Needed when the twin has measurement noise.

    Returns
    -------
    ClosedLoopRecord


    Examples
    --------
    >>> import numpy as np
    >>> from muarc.ident.experiment import pd_controller, simulate_closed_loop
    >>> from muarc.studies.chen2013 import default_twin
    >>> ref = np.full(500, 1e-4)  # a 0.1 mm step
    >>> rec = simulate_closed_loop(default_twin(), 500, 1e4, pd_controller(), y_ref=ref)
    >>> rec.y.shape, rec.n_limit, f"{rec.y[-1] * 1e6:.1f} um"
    ((500,), 0, '147.9 um')
    """
    n_steps = int(n_steps)
    if n_steps < 1 or n_sub < 1:
        raise IdentInputError(f"n_steps and n_sub must be >= 1, got {n_steps} and {n_sub}")
    r = np.zeros(n_steps) if u_added is None else np.asarray(u_added, float)
    yr = np.zeros(n_steps) if y_ref is None else np.asarray(y_ref, float)
    if len(r) != n_steps or len(yr) != n_steps:
        raise LengthMismatchError(
            f"u_added and y_ref must have n_steps = {n_steps} samples, got {len(r)} and {len(yr)}"
        )
    p = twin.params
    ctrl = discretise_controller(controller, fs)
    z1, zr = _step_matrices(twin, fs, n_sub, ctrl)
    n, nc = twin.n_states, ctrl[0].shape[0]
    dc = ctrl[3]
    x = twin.initial_state(y0)
    lin = twin.linear
    z = np.concatenate([x, np.zeros(nc), [x @ lin.c_y, x @ lin.c_v, x @ lin.c_v2, 0.0]])
    s0 = n + nc
    noise = None
    if p.noise_std > 0:
        if rng is None:
            raise IdentInputError("noise_std > 0 needs an rng (numpy.random.default_rng(seed))")
        noise = rng.normal(0.0, p.noise_std, size=n_steps)
    q = p.encoder_resolution
    a1, a2 = p.split * p.Af, (1.0 - p.split) * p.Af
    beta, fdis, umax = p.beta, p.Fdis, p.u_max
    rip_a, rip_k = p.ripple_amplitude, 2.0 * math.pi / p.ripple_period
    atan, sin = math.atan, math.sin
    u_out = np.empty(n_steps)
    y_out = np.empty(n_steps)
    ym_out = np.empty(n_steps)
    v1_out = np.empty(n_steps)
    v2_out = np.empty(n_steps)
    n_limit = 0
    r_l, yr_l = r.tolist(), yr.tolist()
    noise_l = noise.tolist() if noise is not None else None
    for k in range(n_steps):
        y, v1, v2, w = z[s0:].tolist()
        yn = y + noise_l[k] if noise_l is not None else y
        ym = q * round(yn / q) if q > 0 else yn
        e = yr_l[k] - ym
        u = w + dc * e + r_l[k]
        if u > umax:
            u, n_limit = umax, n_limit + 1
        elif u < -umax:
            u, n_limit = -umax, n_limit + 1
        f1 = fdis - a1 * atan(beta * v1)
        if rip_a:
            f1 += rip_a * sin(rip_k * y)
        z[s0:] = (u, f1, -a2 * atan(beta * v2), e)
        u_out[k], y_out[k], ym_out[k], v1_out[k], v2_out[k] = u, y, ym, v1, v2
        z = z1 @ z
        for _ in range(n_sub - 1):
            ys, v1s, v2s, _w = z[s0:].tolist()
            f1 = fdis - a1 * atan(beta * v1s)
            if rip_a:
                f1 += rip_a * sin(rip_k * ys)
            z[s0:] = (u, f1, -a2 * atan(beta * v2s), 0.0)
            z = zr @ z
    return ClosedLoopRecord(
        fs=float(fs), u=u_out, u_added=r, y=y_out, y_meas=ym_out, y_ref=yr,
        v1=v1_out, v2=v2_out, n_limit=n_limit, n_sub=int(n_sub),
    )  # fmt: skip


def smooth_back_and_forth(
    fs: float,
    speeds: tuple[float, ...] = (0.4, 1.0),
    travel: float = 0.4,
    dwell: float = 0.05,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Back-and-forth strokes with a 7th-order smoothstep (zero v, a, jerk at both ends).

    One stroke out and one back per entry of ``speeds`` (peak velocities,
    m/s); ``travel`` in m, ``dwell`` at each end in s.  Returns ``(yd, vd, ad)``
    sampled at ``fs``.


    Parameters
    ----------
    fs : float
        Sampling rate (Hz).
    speeds : tuple of float
        Peak velocity of each out-and-back pair (m/s).
    travel : float
        Stroke length (m).
    dwell : float
        Rest at each end (s).

    Returns
    -------
    yd, vd, ad : ndarray
        Position (m), velocity (m/s) and acceleration (m/s^2).

    Examples
    --------
    >>> from muarc.ident.experiment import smooth_back_and_forth
    >>> yd, vd, ad = smooth_back_and_forth(1000.0, speeds=(0.5,), travel=0.1, dwell=0.01)
    >>> yd.size, round(float(yd.max()), 3), round(float(vd.max()), 2), float(yd[-1])
    (896, 0.1, 0.5, 0.0)
    """
    ys, vs, as_ = [], [], []
    pos = 0.0
    for vmax in speeds:
        # s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7, max slope 35/16 at tau = 1/2
        T = travel * 35.0 / 16.0 / vmax
        tau = np.arange(round(T * fs)) / (T * fs)
        s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
        ds = 140 * tau**3 * (1 - tau) ** 3
        dds = 420 * tau**2 * (1 - tau) ** 2 * (1 - 2 * tau)
        for direction in (1.0, -1.0):
            ys.append(pos + direction * travel * s)
            vs.append(direction * travel * ds / T)
            as_.append(direction * travel * dds / T**2)
            pos += direction * travel
            nd = round(dwell * fs)
            ys.append(np.full(nd, pos))
            vs.append(np.zeros(nd))
            as_.append(np.zeros(nd))
    return np.concatenate(ys), np.concatenate(vs), np.concatenate(as_)
