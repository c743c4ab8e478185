"""A :class:`~muarc.sim.StageModel` from a linear stage model (an identified plant).

The identified model of a stage is a continuous SISO system ``P`` from the input
(force, in the plant's input units) to the position (m), without its input delay.
:func:`stage_model_from_lti` puts it in the form :func:`muarc.sim.simulate`
integrates::

    u --> [Pade(tau)] --> + --> P --> y
                          ^
                          f1 = -Af arctan(beta v) + F_dis       (friction at the input)

- the input delay ``tau`` (amplifier, bus) is a Pade approximant in the state space,
  upstream of ``P``, of the smallest order whose phase is within 1 deg of
  ``-omega tau`` up to ``delay_omega_max`` (its gain is exactly 1: an all-pass);
- the friction force adds to the delayed input: it acts on the moving mass, which
  the input of a force-to-position model drives (Chen, Yao & Wang 2013, eq. 1);
- the velocity is ``v = C A x``: exact when ``C B = 0`` (relative degree >= 2, every
  force-to-position model);
- a free stage (``A`` has the rigid-body eigenvalue 0 seen at ``y``) rests at any
  ``y``; a suspended stage (a spring to ground) rests only at ``y = 0`` without
  input: its ``rest_state`` is zero, so a run starts at rest at ``y = 0`` whatever
  ``yd(0)`` is (start its trajectory at 0).

Examples
--------
>>> import control as ct
>>> s = ct.tf("s")
>>> m = stage_model_from_lti(ct.ss(1 / (2.0 * s**2 + 4.0 * s)), delay_s=1e-4,
...                          delay_omega_max=2e4)
>>> m.n_states, round(m.mass, 6), round(m.viscous, 6), bool(m.rest_state.any())
(5, 2.0, 4.0, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from muarc.plant.stage_model import StageModel
from muarc.sim.loop import SimulationInputError, SimulationTypeError

if TYPE_CHECKING:
    # imported where a model is converted: muarc.sim imports this module, so an import
    # here would load python-control (seconds) with any import of the simulator
    import control as ct

__all__ = ["LowFrequencyDynamics", "low_frequency_dynamics", "stage_model_from_lti"]

#: relative size of C B (to |C| |B|) below which it is rounding: the velocity is C A x
_CB_TOL = 1e-9
#: Pade phase error allowed up to delay_omega_max (deg)
_PADE_TOL_DEG = 1.0


@dataclass(frozen=True)
class LowFrequencyDynamics:
    """``1/P(s) ~ k + c s + m s^2`` below the first pole of ``P``.

    Attributes
    ----------
    mass : float
        ``m`` (input units per m/s^2; kg for a force input).
    damping : float
        ``c`` (input units per m/s).
    stiffness : float
        ``k`` (input units per m); 0 for a free stage.
    free : bool
        ``P`` has a rigid-body integrator (rests at any position without input).
    """

    mass: float
    damping: float
    stiffness: float
    free: bool


def _siso_plant(P: object) -> tuple[np.ndarray, ...]:
    import control as ct

    if not isinstance(P, ct.LTI) or isinstance(P, ct.FrequencyResponseData):
        raise SimulationTypeError(
            "P must be a python-control StateSpace or TransferFunction (force -> position in m), "
            f"got {type(P).__name__}"
        )
    if P.isdtime(strict=True):
        raise SimulationInputError(f"P must be continuous (dt = 0), got dt = {P.dt!r}")
    if (P.ninputs, P.noutputs) != (1, 1):
        raise SimulationInputError(f"P must be SISO, got {P.noutputs}x{P.ninputs}")
    g = ct.ss(P)
    A, B, C, D = (np.asarray(m, dtype=float) for m in (g.A, g.B, g.C, g.D))
    if A.shape[0] == 0:
        raise SimulationInputError("P must have states (a stage is dynamic), got a static gain")
    if not all(np.all(np.isfinite(m)) for m in (A, B, C, D)):
        raise SimulationInputError("P has non-finite entries in its state-space matrices")
    if D[0, 0] != 0.0:
        raise SimulationInputError(
            "P must be strictly proper (a force cannot move a mass instantly), got D = "
            f"{D[0, 0]!r}"
        )
    return A, B[:, 0], C[0], D


def _rest_state(A: np.ndarray, c: np.ndarray) -> np.ndarray | None:
    """``x`` with ``A x = 0`` and ``c x = 1`` (at rest at y = 1 without input), or None."""
    M = np.vstack([A, c[None, :]])
    rhs = np.zeros(A.shape[0] + 1)
    rhs[-1] = 1.0
    x = np.linalg.lstsq(M, rhs, rcond=None)[0]
    scale = np.linalg.norm(A, 2) * np.linalg.norm(x) + 1.0
    if np.linalg.norm(A @ x) <= 1e-9 * scale and abs(c @ x - 1.0) <= 1e-9:
        return x
    return None


def low_frequency_dynamics(P: ct.LTI) -> LowFrequencyDynamics:
    """Mass, damping and stiffness of a stage model from its low-frequency response.

    ``1/P(j w) = k - m w^2 + j c w + O(w^3)`` is evaluated at ``w`` and ``2 w`` with
    ``w`` a hundredth of the smallest nonzero pole magnitude (relative error of the
    coefficients about ``(w / |p|)^2 = 1e-4``).

    Parameters
    ----------
    P : control.StateSpace or control.TransferFunction
        Continuous SISO model, input (force) to position (m).

    Returns
    -------
    LowFrequencyDynamics

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> d = low_frequency_dynamics(1 / (0.15 * s**2 + 0.94 * s + 3701.0))
    >>> round(d.mass, 4), round(d.damping, 4), round(d.stiffness, 1), d.free
    (0.15, 0.94, 3701.0, False)
    """
    A, b, c, _ = _siso_plant(P)
    lam = np.abs(np.linalg.eigvals(A))
    nonzero = lam[lam > 1e-9 * max(float(lam.max()), 1e-300)]
    w1 = 0.01 * float(nonzero.min()) if nonzero.size else 1.0
    w = np.array([w1, 2.0 * w1])
    n = A.shape[0]
    g = np.array([c @ np.linalg.solve(1j * wi * np.eye(n) - A, b) for wi in w])
    r = 1.0 / g
    m = float((r[0].real - r[1].real) / (w[1] ** 2 - w[0] ** 2))
    free = _rest_state(A, c) is not None
    k = 0.0 if free else float(r[0].real + m * w[0] ** 2)
    return LowFrequencyDynamics(mass=m, damping=float(r[0].imag / w[0]), stiffness=k, free=free)


def _pade_block(delay_s: float, omega_max: float) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of the Pade approximant of ``exp(-s delay_s)``; 0 states for no delay."""
    if delay_s == 0.0:
        return np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0
    # imported here: muarc.ident and muarc.controllers import muarc.sim at module level
    import control as ct

    from muarc.controllers.realization import cascade_realization
    from muarc.robust.delay import pade_order

    order = pade_order(delay_s, omega_max, tol_deg=_PADE_TOL_DEG)
    g = cascade_realization(ct.tf(*ct.pade(delay_s, order)))
    return (np.asarray(g.A, float), np.asarray(g.B, float)[:, 0], np.asarray(g.C, float)[0],
            float(np.asarray(g.D)[0, 0]))  # fmt: skip


def _number(name: str, v: object, *, positive: bool = False, allow_inf: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
        raise SimulationTypeError(f"{name} must be a number, got {v!r}")
    v = float(v)
    ok = (v > 0 if positive else v >= 0) and (math.isfinite(v) or (allow_inf and v > 0))
    if not ok:
        raise SimulationInputError(
            f"{name} must be {'> 0' if positive else '>= 0'}"
            f"{'' if allow_inf else ' and finite'}, got {v!r}"
        )
    return v


def stage_model_from_lti(
    P: ct.LTI,
    *,
    delay_s: float = 0.0,
    delay_omega_max: float | None = None,
    coulomb: float = 0.0,
    beta: float = 1.0,
    disturbance: float = 0.0,
    encoder_resolution: float = 0.0,
    noise_std: float = 0.0,
    u_max: float = math.inf,
) -> StageModel:
    """The stage model of a linear plant with input delay, friction, encoder and noise.

    Parameters
    ----------
    P : control.StateSpace or control.TransferFunction
        Continuous SISO model, input (plant input units, e.g. N) to position (m),
        strictly proper, without the input delay.
    delay_s : float
        Input delay (s), realised as a Pade approximant (see the module docstring).
    delay_omega_max : float, optional
        Band (rad/s) in which the Pade phase is within 1 deg of the delay's (give the
        Nyquist frequency of the loop); default ``pi / delay_s``.
    coulomb : float
        ``Af`` of the friction ``-Af arctan(beta v)`` (input units).
    beta : float
        Arctan sharpness (s/m).
    disturbance : float
        Constant force ``F_dis`` at the input (input units).
    encoder_resolution : float
        Encoder quantum (m); 0: none.
    noise_std : float
        Measurement noise before quantisation (m).
    u_max : float
        The plant's input limit (``inf``: none).

    Returns
    -------
    StageModel
        States ``[Pade states, states of P]``; ``mass``, ``viscous`` from
        :func:`low_frequency_dynamics` (for the input-limit check of a trajectory).

    Raises
    ------
    SimulationTypeError
        ``P`` is not a python-control system; an option is not a number.
    SimulationInputError
        ``P`` is discrete, not SISO, static, not strictly proper or not finite; an
        option is out of range; ``coulomb > 0`` while ``C B != 0`` (no velocity).

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> m = stage_model_from_lti(ct.ss(1 / (0.15 * s**2 + 0.94 * s + 3701.0)), coulomb=0.02,
    ...                          beta=500.0, encoder_resolution=1e-8)
    >>> m.n_states, m.a1, m.rest_state.tolist()  # suspended: rests at y = 0 only
    (2, 0.02, [0.0, 0.0])
    """
    A, b, c, _ = _siso_plant(P)
    delay_s = _number("delay_s", delay_s)
    coulomb = _number("coulomb", coulomb)
    beta = _number("beta", beta, positive=True)
    disturbance = math.copysign(_number("disturbance", abs(disturbance)), disturbance)
    encoder_resolution = _number("encoder_resolution", encoder_resolution)
    noise_std = _number("noise_std", noise_std)
    u_max = _number("u_max", u_max, positive=True, allow_inf=True)
    if delay_omega_max is None:
        delay_omega_max = math.pi / delay_s if delay_s > 0 else 1.0
    delay_omega_max = _number("delay_omega_max", delay_omega_max, positive=True)
    cb = float(c @ b)
    if coulomb > 0 and abs(cb) > _CB_TOL * np.linalg.norm(c) * np.linalg.norm(b):
        raise SimulationInputError(
            f"friction needs the velocity C A x, exact only when C B = 0 (relative degree >= 2); "
            f"P has C B = {cb:.3g}"
        )
    Ad, bd, cd, dd = _pade_block(delay_s, delay_omega_max)
    nd, n = Ad.shape[0], A.shape[0]
    # [x_d; x_p]' = [[Ad, 0], [b cd, A]] [x_d; x_p] + [bd; b dd] u + [0; b] f1
    Af = np.zeros((nd + n, nd + n))
    Af[:nd, :nd] = Ad
    Af[nd:, :nd] = np.outer(b, cd)
    Af[nd:, nd:] = A
    E = np.zeros((nd + n, 2))
    E[nd:, 0] = b
    cy = np.concatenate([np.zeros(nd), c])
    cv = np.concatenate([np.zeros(nd), c @ A])
    rest = _rest_state(A, c)
    lf = low_frequency_dynamics(P)
    return StageModel(
        A=Af, b_u=np.concatenate([bd, b * dd]), E=E, c_y=cy, c_v=cv, c_v2=cv,
        rest_state=np.concatenate([np.zeros(nd), np.zeros(n) if rest is None else rest]),
        mass=max(lf.mass, 0.0), viscous=max(lf.damping, 0.0), a1=coulomb, beta=beta,
        fdis=disturbance, encoder_resolution=encoder_resolution, noise_std=noise_std,
        u_max=u_max,
    )  # fmt: skip
