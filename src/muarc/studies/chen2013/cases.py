"""The paper's experiment cases (section 5) on the digital twin.

Default motion: 0.4 m back and forth at 0.4 m/s (``"low"``) or 1 m/s
(``"high"``), ``amax = 10 m/s^2``, ``jmax = 1000 m/s^3`` (see
:mod:`muarc.sim.trajectory`), 0.5 s parked at the start, 1 s dwell after every
move, 20 s in total (4 to 6 back-and-forth cycles, so the last 10 s used for
eF hold at least two full cycles).  Noise-free twin by default (encoder
quantisation only); ``rng`` defaults to ``numpy.random.default_rng(0)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache

import control as ct
import numpy as np

from muarc.adaptive.estimator import EstimatorSettings
from muarc.controllers.discrete import DiscreteLTI, SamplingPeriodError
from muarc.controllers.loop import LoopController
from muarc.errors import MuarcInputError, MuarcTypeError
from muarc.plant.twin import DigitalTwin
from muarc.sim.loop import SimResult, simulate
from muarc.sim.trajectory import DEFAULT_AMAX, DEFAULT_JMAX, BackAndForth, back_and_forth
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.controllers import c1_controller, c2_controller
from muarc.studies.chen2013.twin import default_twin

__all__ = ["PAPER_DURATION", "paper_trajectory", "run_paper_case"]

PAPER_DURATION = 20.0  # s
_SPEEDS = {"low": paper.TRAJECTORY["vmax_low"], "high": paper.TRAJECTORY["vmax_high"]}
_TRAJ_KEYS = ("duration", "amax", "jmax", "dwell", "start_dwell")
_CASE_KEYS = ("K", "settings", "gains", "twin", "rng", "trajectory", "Ts", "method", "prewarp",
              "tau_d")  # fmt: skip
_SIM_KEYS = ("n_sub", "delay", "kernel", "e_max", "check_limits")


def paper_trajectory(
    speed: str = "low",
    duration: float = PAPER_DURATION,
    amax: float = DEFAULT_AMAX,
    jmax: float = DEFAULT_JMAX,
    dwell: float = 1.0,
    start_dwell: float = 0.5,
) -> BackAndForth:
    """Back-and-forth motion of the paper at ``speed`` in ``{"low", "high"}``.

    Examples
    --------
    >>> tr = paper_trajectory("high", duration=5.0)
    >>> tr.duration, tr.limits
    (5.0, (1.0, 10.0))
    """
    if speed not in _SPEEDS:
        raise MuarcInputError(f"speed must be 'low' or 'high', got {speed!r}")
    return _trajectory(speed, duration, amax, jmax, dwell, start_dwell)


@lru_cache(maxsize=32)
def _trajectory(speed, duration, amax, jmax, dwell, start_dwell) -> BackAndForth:
    return back_and_forth(paper.TRAJECTORY["travel_m"], _SPEEDS[speed], amax, jmax, dwell,
                          duration, start_dwell)  # fmt: skip


def _gains(gains: object) -> tuple[float, float, float] | None:
    if gains is None:
        return None
    if not isinstance(gains, Mapping):
        raise MuarcTypeError(f"gains must be a mapping with kp, ki, kd, got {gains!r}")
    missing = [k for k in ("kp", "ki", "kd") if k not in gains]
    if missing:
        raise MuarcInputError(
            f"gains is missing {', '.join(repr(k) for k in missing)}: expected kp, ki, kd "
            f"(PID gains of C2), got keys {sorted(map(str, gains))}"
        )
    extra = sorted(set(map(str, gains)) - {"kp", "ki", "kd"})
    if extra:
        raise MuarcInputError(f"gains has unknown keys {extra}: expected kp, ki, kd")
    out = []
    for k in ("kp", "ki", "kd"):
        v = gains[k]
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise MuarcTypeError(f"gains[{k!r}] must be a number, got {v!r}")
        if not (math.isfinite(v) and v >= 0):
            raise MuarcInputError(f"gains[{k!r}] must be finite and >= 0, got {v!r}")
        out.append(float(v))
    return tuple(out)  # type: ignore[return-value]


def _feedback_K(K: object, Ts: float) -> object:
    """``K`` as accepted by :func:`c1_controller`; a discrete model must run at ``Ts``."""
    if K is None or isinstance(K, DiscreteLTI):
        if isinstance(K, DiscreteLTI) and not math.isclose(K.Ts, Ts, rel_tol=1e-12):
            raise SamplingPeriodError(
                f"K is discrete with Ts = {K.Ts} s, the loop runs at Ts = {Ts} s"
            )
        return K
    if not isinstance(K, (ct.TransferFunction, ct.StateSpace)):
        raise MuarcTypeError(
            "K must be a python-control TransferFunction/StateSpace, a "
            f"muarc.controllers.DiscreteLTI or None, got {type(K).__name__}"
        )
    if K.ninputs != 1 or K.noutputs != 1:
        raise MuarcInputError(
            f"K must be SISO (one input e, one output u_fb), got {K.noutputs} outputs x "
            f"{K.ninputs} inputs"
        )
    if K.isdtime(strict=True):
        if K.dt is True or not math.isclose(float(K.dt), Ts, rel_tol=1e-12):
            raise SamplingPeriodError(
                f"K is discrete-time with dt = {K.dt!r}, the loop runs at Ts = {Ts} s: pass a "
                "continuous-time K (discretised here) or one sampled at Ts"
            )
        return DiscreteLTI.from_discrete(K, name="K")
    return K


@lru_cache(maxsize=32)
def _default_c1(Ts: float, settings: EstimatorSettings | None, method: str,
                prewarp: float | None, beta: float) -> LoopController:  # fmt: skip
    return c1_controller(Ts, K=None, settings=settings, method=method, prewarp=prewarp,
                         beta=beta)  # fmt: skip


def run_paper_case(controller: str, speed: str, **overrides: object) -> SimResult:
    """Run C1 or C2 of section 5 at low or high speed on the default twin.

    Parameters
    ----------
    controller : {"C1", "C2"}
    speed : {"low", "high"}
    **overrides
        ``K`` (C1 feedback, default eq. 20; continuous, or discrete at ``Ts``),
        ``settings`` (EstimatorSettings), ``gains`` (C2 PID gains ``kp, ki, kd``),
        ``twin``, ``rng``, ``duration``, ``amax``, ``jmax``, ``dwell``,
        ``start_dwell``, ``trajectory``, ``Ts``, ``method``, ``prewarp``,
        ``tau_d`` and the keywords of :func:`muarc.sim.simulate` (``n_sub``,
        ``delay``, ``kernel``, ``e_max``, ``check_limits``).  ``None`` means the
        default.

    The controller discretisation, the twin's discretisation and the sampled
    trajectory are cached on their (frozen) parameters, so a repeated case
    costs the simulation kernel only.  A module-level function: picklable.

    Examples
    --------
    >>> res = run_paper_case("C2", "low", duration=2.0)
    >>> res.t.size, res.controller
    (10001, 'C2')
    """
    if controller not in ("C1", "C2"):
        raise MuarcInputError(f"controller must be 'C1' or 'C2', got {controller!r}")
    if speed not in _SPEEDS:
        raise MuarcInputError(f"speed must be 'low' or 'high', got {speed!r}")
    unknown = sorted(set(overrides) - set(_CASE_KEYS + _TRAJ_KEYS + _SIM_KEYS))
    if unknown:
        raise MuarcTypeError(
            f"run_paper_case got unknown overrides {unknown}; known: "
            f"{', '.join(_CASE_KEYS + _TRAJ_KEYS + _SIM_KEYS)}"
        )
    ov = {k: v for k, v in overrides.items() if v is not None}
    Ts = ov.pop("Ts", 1.0 / paper.SAMPLE_RATE_HZ)
    if isinstance(Ts, bool) or not isinstance(Ts, (int, float, np.integer, np.floating)):
        raise MuarcTypeError(f"Ts must be a number (s), got {Ts!r}")
    Ts = float(Ts)
    twin = ov.pop("twin", None)
    if twin is None:
        twin = default_twin()
    elif not isinstance(twin, DigitalTwin):
        raise MuarcTypeError(f"twin must be a muarc.plant.DigitalTwin, got {type(twin).__name__}")
    rng = ov.pop("rng", None)
    if rng is None:
        rng = np.random.default_rng(0)
    tkw = {k: ov.pop(k) for k in _TRAJ_KEYS if k in ov}
    traj = ov.pop("trajectory", None)
    if traj is None:
        traj = paper_trajectory(speed, **tkw)  # type: ignore[arg-type]
    elif tkw:
        raise MuarcInputError(f"pass either trajectory or {sorted(tkw)}, not both")
    settings = ov.pop("settings", None)
    if settings is not None and not isinstance(settings, EstimatorSettings):
        raise MuarcTypeError(
            f"settings must be a muarc.adaptive.EstimatorSettings, got {type(settings).__name__}"
        )
    beta = twin.params.beta
    if controller == "C1":
        for k in ("gains", "tau_d"):
            if k in ov:
                raise MuarcInputError(f"{k} applies to C2 only (the PID of section 5)")
        method, prewarp = ov.pop("method", "tustin"), ov.pop("prewarp", None)
        K = _feedback_K(ov.pop("K", None), Ts)
        if K is None:
            try:
                ctrl = _default_c1(Ts, settings, method, prewarp, beta)
            except TypeError:  # unhashable settings: no cache
                ctrl = c1_controller(Ts, settings=settings, method=method, prewarp=prewarp,
                                     beta=beta)  # fmt: skip
        else:
            ctrl = c1_controller(Ts, K=K, settings=settings, method=method, prewarp=prewarp,
                                 beta=beta)  # fmt: skip
    else:
        for k in ("K", "method", "prewarp"):
            if k in ov:
                raise MuarcInputError(f"{k} applies to C1 only (C2 is the PID of section 5)")
        g = _gains(ov.pop("gains", None))
        gains = None if g is None else dict(zip(("kp", "ki", "kd"), g, strict=True))
        ctrl = c2_controller(Ts, gains=gains, settings=settings, tau_d=ov.pop("tau_d", None),
                             beta=beta)  # fmt: skip
    return simulate(ctrl, traj, twin=twin, rng=rng, **ov)  # type: ignore[arg-type]
