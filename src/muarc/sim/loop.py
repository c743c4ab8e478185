"""Sampled-data closed loop: stage model + controller + estimator at Ts.

Per sample ``k`` (``t_k = k Ts``), as on a real-time controller board:

1. encoder: ``y_m = q round((y(t_k) + noise)/q)``, velocity ``v_m = (y_m,k - y_m,k-1)/Ts``;
2. ``e = y_m - yd``; feedback ``u_fb = K[-e]``; feedforward ``u_ff = -phi_d' theta_hat``;
3. ``u = limit(u_ff + u_fb)`` (flag bit 0 when the limit is hit; the excess drives the
   controller's anti-windup input);
4. estimator update from ``Hf``-filtered ``y_m``, ``Sf(v_m)`` and the applied ``u``;
5. ``u`` (or, with ``delay=True``, the previous sample's ``u``) is held over
   ``[t_k, t_k+1)`` (zero-order hold).

Plant integration between samples: ``n_sub`` sub-steps of length ``h = Ts/n_sub``;
the linear part is propagated exactly, ``x+ = e^{Ah} x + G_u u + G_E f``, with
``[e^{Ah}, G_u, G_E]`` from one matrix exponential of the augmented matrix; the
friction/disturbance force ``f(x)`` enters by an exponential Heun step
(ETD2RK, second order; Cox & Matthews 2002): predictor with ``f(x_j)`` held,
corrector with ``f`` linear between ``f(x_j)`` and ``f(x_pred)``, using the
exact integral ``G_1``.  Its error against a 10x finer run is measured in the
tests (< 0.1 um).  The kernel works in block-diagonal (modal) coordinates of
the plant and of the controller, whose zeros it skips (``_modal_coordinates``).

One kernel, :func:`muarc.sim.loop_kernel.closed_loop`, compiled by numba
(``kernel="numba"``, the default when numba is available) or run as plain
Python from the same source (``kernel="python"``).  The discretisation, the
controller's Schur form and the sampled trajectory are cached on the content
of the (frozen) model, controller and trajectory, so repeated runs pay only
for the kernel.
"""

from __future__ import annotations

import math
import os
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm, schur

from muarc import _jit
from muarc.adaptive.estimator import filter_matrices, projection_ls_step, regressor
from muarc.blas_threads import one_blas_thread
from muarc.errors import MuarcError, MuarcInputError, MuarcTypeError
from muarc.plant.stage_model import StageModel, as_stage_model
from muarc.sim.chunks import run_in_chunks
from muarc.sim.kernel_args import (
    Estimator,
    Feedback,
    LoopArgs,
    LoopState,
    Outputs,
    Plant,
    Signals,
    frozen,
    numba_signature,
    settings_record,
)
from muarc.sim.limits import check_n_sub, check_sample_count
from muarc.sim.loop_kernel import closed_loop, closed_loop_ls
from muarc.sim.protocols import checked_controller
from muarc.sim.trajectory import TrajectoryLimitError, check_profile

__all__ = [
    "FLAG_LIMIT",
    "KernelUnavailableError",
    "SimResult",
    "SimulationDivergedError",
    "SimulationInputError",
    "SimulationTypeError",
    "plant_discretization",
    "simulate",
]

FLAG_LIMIT = 1  # input limit hit at this sample


class SimulationDivergedError(MuarcError, RuntimeError):
    """The closed loop diverged (non-finite state or tracking error above the limit)."""


class SimulationInputError(MuarcInputError):
    """An argument of :func:`simulate` has an impossible value."""


class SimulationTypeError(MuarcTypeError):
    """An argument of :func:`simulate` has the wrong type."""


class KernelUnavailableError(MuarcError, RuntimeError):
    """``kernel="numba"`` was asked for but numba is not usable here."""


@dataclass(frozen=True)
class SimResult:
    """Arrays of a closed-loop run, one entry per sample ``t_k``.

    Attributes
    ----------
    t : (N,) s.  y : true position (m).  y_meas : encoder reading (m).
    yd, vd, ad : desired trajectory.  e : measured error ``y_meas - yd`` (m).
    e_true : ``y - yd`` (m).  u : applied (limited) input.  u_cmd : before the limit.
    u_ff, u_fb : feedforward and feedback parts of ``u_cmd``.
    theta_hat : (N, p) estimate used at sample k.  eps : prediction error of the
    estimator.  flags : int array, bit 0 = input limit hit.  parked : bool array.
    Ts : float.  controller : str.  kernel : "numba" or "python".
    """

    t: np.ndarray
    y: np.ndarray
    y_meas: np.ndarray
    yd: np.ndarray
    vd: np.ndarray
    ad: np.ndarray
    e: np.ndarray
    e_true: np.ndarray
    u: np.ndarray
    u_cmd: np.ndarray
    u_ff: np.ndarray
    u_fb: np.ndarray
    theta_hat: np.ndarray
    eps: np.ndarray
    flags: np.ndarray
    parked: np.ndarray
    Ts: float
    controller: str
    kernel: str

    @property
    def limit_hit(self) -> bool:
        """True if the input limit was hit at any sample."""
        return bool(np.any(self.flags & FLAG_LIMIT))


# --- caches keyed on content (frozen models, controllers, trajectories) -------------------
_CACHES: dict[str, OrderedDict] = {}
_LOCK = threading.Lock()  # simulate may run in threads (the kernel releases the GIL)


def _memo(name: str, key: Hashable, build: Callable[[], object], size: int = 32) -> object:
    """LRU memo of ``build()`` under ``key``; unhashable keys are not cached."""
    try:
        hash(key)
    except TypeError:  # e.g. a user trajectory holding a list
        return build()
    with _LOCK:
        cache = _CACHES.setdefault(name, OrderedDict())
        hit = cache.get(key)
        if hit is not None:
            cache.move_to_end(key)
            return hit
    value = build()  # outside the lock: two threads may build the same value once each
    with _LOCK:
        cache[key] = value
        if len(cache) > size:
            cache.popitem(last=False)
    return value


def clear_caches() -> None:
    """Forget the cached discretisations, controller forms and sampled trajectories."""
    for c in _CACHES.values():
        c.clear()


def _readonly(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


def _modal_coordinates(A: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T, X, mask)`` with ``T = X^-1 A X`` sparse and ``mask`` its pattern (also of e^{Th}).

    Block-diagonal real Schur form (SLICOT MB03RD via ``control.bdschur``) when
    the transformation's condition number stays below 1e4 (rounding grows by at
    most that factor: < 1e-12 relative); otherwise, or where blocks do not
    separate, quasi-triangular real Schur form (orthogonal).  A loop over a row
    then skips the zeros: for a 13-state twin (8th-order force path) 2 entries per row
    instead of 7 on average.
    """
    n = A.shape[0]
    if n == 0:
        return A.copy(), np.eye(0), np.zeros((0, 0), dtype=bool)
    # imported here: python-control (with scipy.signal and matplotlib) takes seconds to
    # import, which a process importing the simulator without running it need not pay
    import control as ct

    try:
        T, X, blocks = ct.bdschur(A, condmax=1e4)
        T, X = np.asarray(T, float), np.asarray(X, float)
        ok = np.all(np.isfinite(X)) and np.linalg.cond(X) < 1e6
    except Exception:
        ok = False
    if ok:
        mask = np.zeros((n, n), dtype=bool)
        i = 0
        for k in np.asarray(blocks, dtype=int):
            mask[i : i + k, i : i + k] = True
            i += k
        return np.where(mask, T, 0.0), X, mask
    T, Q = schur(A, output="real")
    mask = np.triu(np.ones((n, n), dtype=bool))
    for i in range(n - 1):  # keep only the 2x2 blocks on the subdiagonal
        if abs(T[i + 1, i]) > 1e-14 * (abs(T[i, i]) + abs(T[i + 1, i + 1])):
            mask[i + 1, i] = True
    return np.where(mask, T, 0.0), Q, mask


def _augmented_expm(A: np.ndarray, b: np.ndarray, E: np.ndarray, h: float) -> np.ndarray:
    # [x; u; f; f_slope]: u held, f = f0 + (f1 - f0) s/h (first order in s, van Loan 1978)
    n = A.shape[0]
    big = np.zeros((n + 5, n + 5))
    big[:n, :n] = A * h
    big[:n, n] = b * h
    big[:n, n + 1 : n + 3] = E * h
    big[n + 1 : n + 3, n + 3 :] = np.eye(2)
    return expm(big)


def plant_discretization(
    twin: object, Ts: float, n_sub: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact ZOH/FOH integrals of the linear part over one sub-step ``h = Ts/n_sub``.

    Returns ``(Phi, G_u, G_E, G_1)``: ``x(h) = Phi x0 + G_u u + G_E f0 + G_1 (f1 - f0)``
    holds exactly for ``u`` constant and ``f`` linear in time from ``f0`` to ``f1``.

    Examples
    --------
    >>> from muarc.plant.stage_model import StageModel
    >>> m = StageModel(A=[[0.0]], b_u=[1.0], E=[[0.0, 0.0]], c_y=[1.0], c_v=[0.0], c_v2=[0.0],
    ...                rest_state=[1.0], mass=1.0, viscous=0.0)
    >>> Phi, Gu, GE, G1 = plant_discretization(m, 0.5, 1)     # integrator: Gu = h
    >>> float(Phi[0, 0]), float(Gu[0])
    (1.0, 0.5)
    """
    m = as_stage_model(twin)
    h = float(Ts) / int(n_sub)

    def build() -> tuple[np.ndarray, ...]:
        ex = _augmented_expm(m.A, m.b_u, m.E, h)
        n = m.n_states
        out = (ex[:n, :n].copy(), ex[:n, n].copy(), ex[:n, n + 1 : n + 3].copy(),
               ex[:n, n + 3 :].copy())  # fmt: skip
        _readonly(*out)
        return out

    return _memo("disc", (m.key, h), build)  # type: ignore[return-value]


def _plant_schur(m: StageModel, Ts: float, n_sub: int, heun: bool = True) -> dict[str, np.ndarray]:
    """Sub-step matrices in modal coordinates ``x = X z`` (the kernel skips the zeros).

    ``heun=False``: ``G_1 = 0``, the forces held over each sub-step (exponential Euler,
    first order) instead of the ETD2RK corrector.
    """

    def build() -> dict[str, np.ndarray]:
        T, X, mask = _modal_coordinates(m.A)
        n = T.shape[0]
        Xinv = np.linalg.inv(X)
        ex = _augmented_expm(T, Xinv @ m.b_u, Xinv @ m.E, Ts / n_sub)
        Phi = np.where(mask, ex[:n, :n], 0.0)
        Gu, GE, G1 = ex[:n, n], ex[:n, n + 1 : n + 3].copy(), ex[:n, n + 3 :].copy()
        # modes the forces cannot reach (e.g. of a force path ahead of the mechanics) have
        # zero rows in exact arithmetic; entries at rounding level are set to 0 exactly
        for G in (GE, G1):
            G[np.abs(G) <= 1e-13 * np.max(np.abs(G), axis=0, initial=0.0)] = 0.0
        if not heun:
            G1[:] = 0.0
        Cout = np.stack([m.c_y @ X, m.c_v @ X, m.c_v2 @ X])
        # Cout G1: the kernel carries the outputs Cout x across sub-steps with it
        out = {"Xinv": Xinv, "Phi": Phi, "Gu": Gu, "GE": GE, "G1": G1, "Cout": Cout,
               "CG1": Cout @ G1}  # fmt: skip
        out = {k: np.ascontiguousarray(v) for k, v in out.items()}
        _readonly(*out.values())
        return out

    return _memo("schur", (m.key, Ts, n_sub, heun), build)  # type: ignore[return-value]


def _controller_schur(c: dict) -> dict[str, np.ndarray]:
    key = (*(c[k].tobytes() for k in ("A", "B", "C", "Baw")), c["A"].shape[0])

    def build() -> dict[str, np.ndarray]:
        Tk, Xk, _ = _modal_coordinates(c["A"])
        Xki = np.linalg.inv(Xk) if Xk.size else Xk
        out = {"Ak": Tk, "Bk": Xki @ c["B"], "Ck": c["C"] @ Xk, "Bawk": Xki @ c["Baw"]}
        out = {k: np.ascontiguousarray(v, dtype=float) for k, v in out.items()}
        _readonly(*out.values())
        return out

    return _memo("ctrl", key, build)  # type: ignore[return-value]


def _sampled(trajectory: object, Ts: float, N: int, beta: float, regmap: np.ndarray) -> tuple:
    """Sampled trajectory and its regressor ``phi_d`` (cached: Monte Carlo runs reuse them)."""

    def build() -> tuple[np.ndarray, ...]:
        t = Ts * np.arange(N)
        yd, vd, ad = (np.ascontiguousarray(a, dtype=float) for a in trajectory.evaluate(t))
        phid = regressor(ad, vd, beta)  # eq. 9: phi_d = [-yd'', -yd', -Sf(yd'), 1]
        if not np.array_equal(regmap, np.eye(4)):
            phid = phid @ regmap.T
        phid = np.ascontiguousarray(phid)
        parked = np.asarray(trajectory.parked(t), dtype=bool)
        for name, a in (("yd", yd), ("vd", vd), ("ad", ad)):
            if a.shape != (N,) or not np.all(np.isfinite(a)):
                raise SimulationInputError(
                    f"trajectory.evaluate(t) must give {N} finite values of {name}, got "
                    f"shape {a.shape}"
                )
        _readonly(t, yd, vd, ad, phid, parked)
        return t, yd, vd, ad, phid, parked

    key = (trajectory, Ts, N, beta, regmap.tobytes())
    return _memo("traj", key, build, size=16)  # type: ignore[return-value]


def _filters(tau_f: float, Ts: float) -> dict[str, float]:
    """The ``Hf`` filter over one period as the ``hf_*`` fields of the kernel's settings."""

    def build() -> dict[str, float]:
        f = filter_matrices(tau_f, Ts)
        (p00, p01), (p10, p11) = f["Phi"]
        out = {"hf_p00": p00, "hf_p01": p01, "hf_p10": p10, "hf_p11": p11,
               "hf_g0": f["G"][0], "hf_g1": f["G"][1], "hf_ga0": f["Ga"][0],
               "hf_ga1": f["Ga"][1], "hf_gb0": f["Gb"][0], "hf_gb1": f["Gb"][1]}  # fmt: skip
        for r in (1, 2):  # rows of C giving s Hf y and s^2 Hf y (row 0, Hf y, is unused)
            for j in range(3):
                out[f"hf_c{r}{j}"] = f["C"][r, j]
        return {k: float(v) for k, v in out.items()}

    return _memo("filt", (tau_f, Ts), build)  # type: ignore[return-value]


def _numba_loop(static_ls: bool = False) -> Callable:
    """The compiled loop (explicit signature; compiled or loaded from the disk cache once).

    ``static_ls``: the loop with the built-in projection LS step bound statically
    (:func:`~muarc.sim.loop_kernel.closed_loop_ls`: no indirect call per sample, the
    compiler may inline the step), else the generic loop taking the step.
    """

    def build() -> Callable:
        nb = _jit.numba_module()
        sig = numba_signature(nb, with_step=not static_ls)
        opts = {"cache": True, "error_model": "numpy", "nogil": True, "fastmath": _jit.FAST_FP}
        return nb.njit(sig, **opts)(closed_loop_ls if static_ls else closed_loop)

    return _memo("kernel", ("numba", static_ls), build)  # type: ignore[return-value]


def _bool(name: str, v: object) -> bool:
    if not isinstance(v, (bool, np.bool_)):
        raise SimulationTypeError(f"{name} must be True or False, got {v!r}")
    return bool(v)


def _available_memory() -> float:
    """Bytes of memory available (MemAvailable on Linux, else physical memory)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8.0 * 2**30


def _check_args(trajectory, duration, n_sub, delay, rng, e_max, kernel, check_limits):
    for name in ("evaluate", "parked", "limits", "duration"):
        if not hasattr(trajectory, name):
            raise SimulationTypeError(
                "trajectory must be a trajectory object with evaluate(t), parked(t), limits "
                f"and duration (e.g. muarc.sim.BackAndForth), got {type(trajectory).__name__}"
            )
    n_sub = check_n_sub(n_sub, SimulationInputError, SimulationTypeError)
    delay = _bool("delay", delay)
    check_limits = _bool("check_limits", check_limits)
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise SimulationTypeError(
            f"rng must be a numpy.random.Generator (numpy.random.default_rng(seed)) or None, "
            f"got {type(rng).__name__}"
        )
    if isinstance(e_max, bool) or not isinstance(e_max, (int, float, np.integer, np.floating)):
        raise SimulationTypeError(f"e_max must be a number (m), got {e_max!r}")
    if not e_max > 0:  # also refuses NaN
        raise SimulationInputError(f"e_max must be > 0 (m; inf: no limit), got {e_max!r}")
    if kernel not in ("auto", "numba", "python"):
        raise SimulationInputError(f"kernel must be 'auto', 'numba' or 'python', got {kernel!r}")
    T = trajectory.duration if duration is None else duration
    if isinstance(T, bool) or not isinstance(T, (int, float, np.integer, np.floating)):
        raise SimulationTypeError(f"duration must be a number of seconds, got {T!r}")
    if not (math.isfinite(T) and T > 0):
        raise SimulationInputError(f"duration must be finite and > 0, got {T!r}")
    return float(T), n_sub, delay, check_limits, float(e_max)


def _pick_kernel(kernel: str, est: object) -> tuple[str, Callable]:
    """``(kernel used, loop)``; the loop is called as ``loop(args, i0, i1)`` (LoopArgs)."""
    step = est.kernel_step
    static = step is projection_ls_step
    if kernel == "python" or (kernel == "auto" and not _jit.numba_available()):
        if kernel == "auto":
            _jit.warn_if_slow()
        return "python", _bind(_jit.pure(closed_loop), _jit.pure(step))
    if not _jit.numba_available():
        raise KernelUnavailableError(
            f"kernel='numba' needs numba: {_jit.kernel_status()}; use kernel='auto' or 'python'"
        )
    if not hasattr(step, "py_func"):
        raise SimulationTypeError(
            "controller.estimator.kernel_step must be compiled with muarc._jit.njit for the "
            f"numba kernel, got the plain function {step!r}; pass kernel='python'"
        )
    if static:
        return "numba", _numba_loop(static_ls=True)
    return "numba", _bind(_numba_loop(), step)


def _bind(loop: Callable, step: Callable) -> Callable:
    """The generic loop with its estimator step filled in (called as closed_loop_ls is)."""

    def run(args: LoopArgs, i0: int, i1: int) -> int:
        return loop(args, i0, i1, step)

    return run


@one_blas_thread()  # the setup's BLAS calls too: threads they wake spin through the run
def simulate(
    controller: object,
    trajectory: object,
    *,
    twin: object,
    duration: float | None = None,
    n_sub: int = 1,
    delay: bool = False,
    rng: np.random.Generator | None = None,
    e_max: float = 0.01,
    kernel: str = "auto",
    check_limits: bool = True,
) -> SimResult:
    """Run the sampled-data loop of ``controller`` on a stage model along ``trajectory``.

    Parameters
    ----------
    controller : LoopController
        Any object of the controller protocol of :mod:`muarc.sim.protocols`
        (e.g. :class:`muarc.controllers.LoopController`); its ``Ts`` is the
        sampling period.
    trajectory : BackAndForth or SumOfCosines
        Desired motion (any frozen object with ``evaluate``, ``parked``,
        ``limits`` and ``duration``); the run lasts ``trajectory.duration`` unless ``duration``.
    twin : StageModel or DigitalTwin
        The plant: a :class:`muarc.sim.StageModel`, or any object with a
        ``stage_model()`` method (e.g. :class:`muarc.plant.DigitalTwin`).
    duration : float, optional
        Simulated time (s).
    n_sub : int
        Plant sub-steps per sample for the friction force (1 ... 1000).
    delay : bool
        One-sample computation delay (u computed at k applied at k+1).
    rng : numpy.random.Generator, optional
        Needed when the model has measurement noise.
    e_max : float
        Divergence threshold on ``|e|`` (m); ``inf`` disables it.
    kernel : {"auto", "numba", "python"}
        ``"auto"``: numba if available (else plain Python, with one warning).
    check_limits : bool
        Check the sampled trajectory against its limits and the input limit.

    Raises
    ------
    SimulationDivergedError
        Non-finite state or ``|e| > e_max``.
    SimulationInputError, SimulationTypeError
        A bad argument (the message names it), ``n_sub`` outside 1 ... 1000, a run of
        more than 10**8 samples (:mod:`muarc.sim.limits`) or too long for the memory.
    muarc.signals.Interrupted
        SIGINT/SIGTERM/SIGHUP inside :func:`muarc.signals.catch_signals`: the loop runs
        in chunks of about 0.2 s (:mod:`muarc.sim.chunks`) and stops at the next one.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.adaptive import EstimatorSettings
    >>> from muarc.controllers import LoopController, pid_controller
    >>> from muarc.sim import StageModel, SumOfCosines, simulate
    >>> stage = StageModel(A=[[0.0, 1.0], [0.0, -0.5]], b_u=[0.0, 1.0],
    ...                    E=[[0.0, 0.0], [1.0, 0.0]], c_y=[1.0, 0.0], c_v=[0.0, 1.0],
    ...                    c_v2=[0.0, 1.0], rest_state=[1.0, 0.0], mass=1.0, viscous=0.5)
    >>> est = EstimatorSettings(theta_min=(0.5, 0.0, 0.0, -1.0), theta_max=(2.0, 1.0, 1.0, 1.0),
    ...                         alpha=0.0, nu=0.1, rho_M=1e3, gamma0=(1.0, 1.0, 1.0, 1.0),
    ...                         theta0=(1.0, 0.5, 0.0, 0.0), tau_f=0.004)
    >>> loop = LoopController(pid_controller(2e3, 1e4, 60.0, 1e-3), est, adaptive=False,
    ...                       beta=50.0)
    >>> res = simulate(loop, SumOfCosines((0.01,), (1.0,), duration=2.0), twin=stage)
    >>> res.t.size, bool(np.max(np.abs(res.e)) < 1e-6)
    (2001, True)
    """
    c = checked_controller(controller)
    model = as_stage_model(twin)
    T, n_sub, delay, check_limits, e_max = _check_args(
        trajectory, duration, n_sub, delay, rng, e_max, kernel, check_limits
    )
    Ts = c["Ts"]
    est = c["estimator"]
    p = c["theta0"].size
    N = check_sample_count(T, Ts, SimulationInputError)
    need = N * (8 * (17 + 2 * p) + 1)  # t yd vd ad noise, 9 outputs, flags, e e_true, phid
    # /proc/meminfo is read only for runs that could come near it (1 GiB of arrays or more)
    avail = _available_memory() if need > 2**30 else np.inf
    if need > avail:
        raise SimulationInputError(
            f"duration = {T:g} s at Ts = {Ts:g} s is {N} samples, about {need / 2**30:.3g} GiB "
            f"of result arrays, more than the {avail / 2**30:.3g} GiB of available memory: "
            "simulate shorter pieces"
        )
    used, loop = _pick_kernel(kernel, est)
    t, yd, vd, ad, phid, parked = _sampled(trajectory, Ts, N, c["beta"], c["regmap"])
    if check_limits:
        vmax, amax = trajectory.limits
        # once per sampled trajectory (cached with it): a failed check raises and is not cached
        _memo("profile", (trajectory, Ts, N), lambda: check_profile(vd, ad, vmax, amax) or True)
        force = model.mass * amax + model.viscous * vmax + model.coulomb_force
        if force > model.u_max:
            raise TrajectoryLimitError(
                f"trajectory needs about {force:.3g} input units (M amax + B vmax + Af pi/2), "
                f"more than the input limit u_max = {model.u_max:g}"
            )
    if model.noise_std > 0:
        if rng is None:
            raise SimulationInputError(
                "the model has noise_std > 0: pass rng=numpy.random.default_rng(seed)"
            )
        noise = rng.normal(0.0, model.noise_std, N)
    else:
        noise = np.zeros(N)
    pl = _plant_schur(model, Ts, n_sub)
    ck = _controller_schur(c)
    y0 = float(yd[0])
    # the applied limit: the controller's own (as its runtime and exported C clamp) within
    # the plant's physical one
    settings = settings_record(
        n_samples=N, n_sub=n_sub, adapt=int(c["adaptive"]), delay=int(delay), a1=model.a1,
        a2=model.a2, beta=model.beta, fdis=model.fdis, ripple_a=model.ripple_amplitude,
        ripple_w=2 * math.pi / model.ripple_period, u_max=min(model.u_max, c["u_max"]),
        e_max=e_max, beta_c=c["beta"], y0=y0, Ts=Ts, q=model.encoder_resolution, D_k=c["D"],
        **_filters(float(est.tau_f), Ts),
    )  # fmt: skip
    state0 = frozen(np.array(est.initial_state(), dtype=float, ndmin=2))
    out = Outputs.empty(N, p)
    x0 = frozen(pl["Xinv"] @ model.initial_state(y0))
    args = LoopArgs(
        settings,
        Plant(x0, pl["Phi"], pl["Gu"], pl["GE"], pl["G1"], pl["Cout"], pl["CG1"]),
        Feedback(ck["Ak"], ck["Bk"], ck["Ck"], ck["Bawk"]),
        Estimator(
            frozen(c["regmap"]),
            frozen(c["theta0"]),
            state0,
            frozen(np.array(est.kernel_params, dtype=float, ndmin=1)),
        ),
        Signals(frozen(noise), yd, phid),
        out,
        LoopState.empty(x0.size, ck["Ak"].shape[0], p, state0.shape),
    )
    n_done = run_in_chunks(loop, args, N, per_sample=n_sub, compiled=used == "numba")
    if n_done < N:
        raise SimulationDivergedError(
            f"closed loop diverged at t = {n_done * Ts:.6g} s: |e| exceeded e_max = {e_max} m "
            f"or the state became non-finite ({c['name']} on the plant model)"
        )
    return SimResult(
        t=t, y=out.y, y_meas=out.y_meas, yd=yd, vd=vd, ad=ad, e=out.y_meas - yd,
        e_true=out.y - yd, u=out.u, u_cmd=out.u_cmd, u_ff=out.u_ff, u_fb=out.u_fb,
        theta_hat=out.theta, eps=out.eps, flags=out.flags, parked=parked, Ts=Ts,
        controller=c["name"], kernel=used,
    )  # fmt: skip
