"""The paper's controllers C1 and C2 (section 5) as sampled-data loop descriptions.

* C1: mu-synthesis feedback ``K`` (eq. 20 by default) + adaptive feedforward
  ``u_ff = -phi_d' theta_hat`` with the projection LS estimator (eqs. 11-17).
* C2: PID (kp = 15000, kd = 120, ki = 300000) + static feedforward
  ``u_ff = -phi_d' theta_hat(0)``.
"""

from __future__ import annotations

import control as ct

from muarc.adaptive.estimator import EstimatorSettings
from muarc.controllers.discrete import DiscreteLTI
from muarc.controllers.loop import LoopController
from muarc.controllers.pid import pid_controller
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.twin import TWIN_PARAMETERS

__all__ = ["C1_ESTIMATOR", "c1_controller", "c2_controller"]

_TS = 1.0 / paper.SAMPLE_RATE_HZ
_BETA = TWIN_PARAMETERS.beta

#: the estimator settings of C1 (section 5, eqs. 11-17); C2 uses theta0 only
C1_ESTIMATOR = EstimatorSettings(
    theta_min=paper.C1_SETTINGS.theta_min,
    theta_max=paper.C1_SETTINGS.theta_max,
    alpha=paper.C1_SETTINGS.alpha,
    nu=paper.C1_SETTINGS.nu,
    rho_M=paper.C1_SETTINGS.rho_M,
    gamma0=paper.C1_SETTINGS.gamma0,
    theta0=paper.C1_SETTINGS.theta0,
    tau_f=paper.C1_SETTINGS.tau_f,
)


def c1_controller(
    Ts: float = _TS,
    K: ct.TransferFunction | ct.StateSpace | DiscreteLTI | None = None,
    settings: EstimatorSettings | None = None,
    method: str = "tustin",
    prewarp: float | None = None,
    beta: float = _BETA,
) -> LoopController:
    """C1: ``K`` (default :func:`.paper.K_paper`, eq. 20) + ARC feedforward.

    Parameters
    ----------
    Ts : float
        Sampling period (s); default 1/5 kHz (section 5).
    K : control LTI or DiscreteLTI, optional
        Feedback ``u_fb = K (yd - y)``, error in m; a continuous ``K`` is discretised
        with ``method`` (and ``prewarp``, rad/s).  Default: eq. 20.
    settings : EstimatorSettings, optional
        Estimator settings; default :data:`C1_ESTIMATOR` (section 5).
    method : str
        Discretisation method of a continuous ``K`` (``"tustin"``, ...).
    prewarp : float, optional
        Prewarping frequency of the Tustin method (rad/s).
    beta : float
        Arctan sharpness of the friction model (s/m).

    Returns
    -------
    LoopController
        Feedback, adaptive feedforward (``adaptive=True``) and the name ``"C1"``.

    Examples
    --------
    >>> c1 = c1_controller()
    >>> c1.name, c1.adaptive, c1.feedback.n_states, c1.feedback.Ts  # Ts in s
    ('C1', True, 9, 0.0002)
    """
    if isinstance(K, DiscreteLTI):
        fb = K
    else:
        fb = DiscreteLTI.from_continuous(
            paper.K_paper() if K is None else K, Ts, method=method, prewarp=prewarp, name="K"
        )
    return LoopController(fb, settings or C1_ESTIMATOR, True, beta, "C1")


def c2_controller(
    Ts: float = _TS,
    gains: dict[str, float] | None = None,
    settings: EstimatorSettings | None = None,
    tau_d: float | None = None,
    beta: float = _BETA,
) -> LoopController:
    """C2: PID (paper gains unless ``gains``) + static feedforward with ``theta0``.

    Parameters
    ----------
    Ts : float
        Sampling period (s); default 1/5 kHz (section 5).
    gains : dict, optional
        ``kp`` (input units per m), ``ki`` (per m s), ``kd`` (per m/s); default
        ``paper.PID_GAINS`` (section 5: 15000, 300000, 120).
    settings : EstimatorSettings, optional
        Only ``theta0`` is used (static feedforward); default :data:`C1_ESTIMATOR`.
    tau_d : float, optional
        Time constant of the derivative filter (s).
    beta : float
        Arctan sharpness of the friction model (s/m).

    Returns
    -------
    LoopController
        PID feedback, static feedforward (``adaptive=False``) and the name ``"C2"``.

    Examples
    --------
    >>> c2 = c2_controller()
    >>> c2.name, c2.adaptive, c2.feedback.n_states
    ('C2', False, 3)
    """
    g = dict(paper.PID_GAINS) if gains is None else dict(gains)
    fb = pid_controller(g["kp"], g["ki"], g["kd"], Ts, tau_d=tau_d)
    return LoopController(fb, settings or C1_ESTIMATOR, False, beta, "C2")
