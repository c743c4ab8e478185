"""Closed-loop identification experiments on the simulator of :mod:`muarc.sim`.

:func:`simulate_closed_loop` holds the plant (a :class:`muarc.plant.DigitalTwin`
or a :class:`muarc.sim.StageModel`) under a low-gain sampled feedback
``u = C[y_ref - y_meas] + u_added`` while an excitation (or feedforward) is added
at the input: the loop of :func:`muarc.sim.simulate` (encoder quantisation and
noise at ``t_k``, the input limit, zero-order hold, the linear part integrated
exactly; :func:`muarc.sim.feedback_loop.run_feedback_loop`), with the controller
discretised by :class:`muarc.controllers.DiscreteLTI`.  The friction and
disturbance forces are held over each of the ``n_sub`` sub-steps of a sample
(exponential Euler): their time constant (``M / (Af beta) ~ 0.05 s``) is far
longer than a sample, so one sub-step is accurate for the small-signal multisine
and a few are used for the large-motion tracking run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.controllers.discrete import DiscreteLTI
from muarc.ident.errors import IdentInputError, LengthMismatchError
from muarc.plant.stage_model import as_stage_model
from muarc.sim.feedback_loop import run_feedback_loop

__all__ = [
    "ClosedLoopRecord",
    "pd_controller",
    "simulate_closed_loop",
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


def _discrete_feedback(controller: ct.LTI, fs: float) -> DiscreteLTI:
    """The SISO controller at ``fs`` (Hz): Tustin for a continuous one, else ``dt = 1/fs``."""
    ts = 1.0 / fs
    sys = ct.ss(controller)
    if sys.ninputs != 1 or sys.noutputs != 1:
        raise LengthMismatchError(
            f"controller must be SISO, got {sys.noutputs} outputs x {sys.ninputs} inputs"
        )
    if sys.isctime():
        return DiscreteLTI.from_continuous(controller, ts)
    if not math.isclose(float(sys.dt), ts, rel_tol=1e-9):
        raise IdentInputError(f"discrete controller must have dt = 1/fs = {ts:g} s, got {sys.dt}")
    return DiscreteLTI(sys.A, sys.B, sys.C, float(np.asarray(sys.D).squeeze()), ts)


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


def simulate_closed_loop(
    twin: object,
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
    twin : DigitalTwin or StageModel
        The plant (:func:`muarc.sim.as_stage_model`).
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
    >>> from muarc.plant import DigitalTwin, TwinParameters
    >>> twin = DigitalTwin(TwinParameters(M=0.6, B=0.2, Af=0.1, beta=80.0, J=3.6e-3,
    ...                                   K_rot=800.0, c_alpha=0.02, l1=0.1, l2=0.1, Fdis=0.1))
    >>> ref = np.full(500, 1e-4)  # a 0.1 mm step (Fdis = 0.1 pushes it on)
    >>> rec = simulate_closed_loop(twin, 500, 1e4, pd_controller(), y_ref=ref)
    >>> rec.y.shape, rec.n_limit, f"{rec.y[-1] * 1e6:.1f} um"
    ((500,), 0, '150.2 um')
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
    model = as_stage_model(twin)
    noise = None
    if model.noise_std > 0:
        if rng is None:
            raise IdentInputError("noise_std > 0 needs an rng (numpy.random.default_rng(seed))")
        noise = rng.normal(0.0, model.noise_std, size=n_steps)
    out = run_feedback_loop(model, _discrete_feedback(controller, fs), yr, r, n_sub=n_sub,
                            y0=y0, noise=noise, heun=False)  # fmt: skip
    return ClosedLoopRecord(
        fs=float(fs), u=out.u, u_added=r, y=out.y, y_meas=out.y_meas, y_ref=yr,
        v1=out.v1, v2=out.v2, n_limit=int(out.flags.sum()), n_sub=int(n_sub),
    )  # fmt: skip
