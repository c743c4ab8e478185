"""Discrete PID with a filtered derivative and back-calculation anti-windup.

``u = kp w + ki I + D``, ``w = yd - y = -e``, with (per sample ``k``)::

    I_k = I_{k-1} + Ts w_k + Ts (u_app - u_cmd)/(ki T_t)      (backward Euler, anti-windup)
    D_k = (tau_d D_{k-1} + kd (w_k - w_{k-1})) / (tau_d + Ts)  (backward Euler, kd s/(tau_d s+1))

The derivative filter defaults to ``tau_d = 0.2 ms`` (an 800 Hz corner, far
above the crossover of a precision stage's PID, tens of Hz, so that the filter
adds little phase lag there); the tracking time constant defaults to
``T_t = sqrt(Ti Td)`` with ``Ti = kp/ki``, ``Td = kd/kp``.
"""

from __future__ import annotations

import math

import numpy as np

from muarc.controllers.discrete import DiscreteLTI, _check_ts
from muarc.errors import MuarcInputError

__all__ = ["pid_controller"]


def pid_controller(
    kp: float,
    ki: float,
    kd: float,
    Ts: float,
    tau_d: float | None = None,
    t_track: float | None = None,
) -> DiscreteLTI:
    """PID as a 3-state :class:`DiscreteLTI` (states ``[I_{k-1}, D_{k-1}, w_{k-1}]``).

    Parameters
    ----------
    kp, ki, kd : float
        Gains (input units per m, per m s, per m/s).
    Ts : float
        Sampling period (s).
    tau_d : float, optional
        Derivative filter time constant (s); default ``Ts``.
    t_track : float, optional
        Anti-windup tracking time constant (s); default ``sqrt(kd/ki)``;
        ``inf`` disables anti-windup.

    Returns
    -------
    DiscreteLTI
        The controller (error in m -> input units), sampled at ``Ts``.

    Examples
    --------
    >>> from muarc.controllers.pid import pid_controller
    >>> c = pid_controller(kp=2.0, ki=1.0, kd=0.1, Ts=1e-3)
    >>> c.n_states, c.Ts
    (3, 0.001)
    """
    Ts = _check_ts(Ts)
    for name, v in (("kp", kp), ("ki", ki), ("kd", kd)):
        if not (math.isfinite(v) and v >= 0):
            raise MuarcInputError(f"PID gain {name} must be finite and >= 0, got {v!r}")
    tau_d = Ts if tau_d is None else float(tau_d)
    if not (math.isfinite(tau_d) and tau_d >= 0):
        raise MuarcInputError(f"tau_d must be finite and >= 0, got {tau_d!r}")
    if t_track is None:
        t_track = math.sqrt(kd / ki) if ki > 0 and kd > 0 else 0.02
    if not t_track > 0:
        raise MuarcInputError(f"t_track must be > 0, got {t_track!r}")
    a = tau_d / (tau_d + Ts)
    b = kd / (tau_d + Ts)
    A = np.array([[1.0, 0.0, 0.0], [0.0, a, -b], [0.0, 0.0, 0.0]])
    B = np.array([Ts, b, 1.0])
    C = np.array([ki, a, -b])
    D = kp + ki * Ts + b
    baw = Ts / (ki * t_track) if (ki > 0 and math.isfinite(t_track)) else 0.0
    return DiscreteLTI(A, B, C, D, Ts, Baw=np.array([baw, 0.0, 0.0]), name="PID")
