"""Fixed-structure H-infinity synthesis: static, fixed order and tunable-block controllers.

Minimises ``max_m ||Fl(P_m, K(theta))||_inf`` over the parameters ``theta`` of a
structured controller (:mod:`muarc.robust.tuning.structures`) by nonsmooth local
optimisation (:mod:`muarc.robust.tuning.nonsmooth`) from several starts, as in
Apkarian & Noll (2006), "Nonsmooth H-infinity synthesis", IEEE TAC 51(1), and
HIFOO (Burke, Henrion, Lewis & Overton 2006):

- the value: the H-inf norm of each closed loop by SLICOT AB13DD with the
  Hamiltonian confirmation of :func:`muarc.robust.norms.hinfnorm_arrays` (no
  missed peak), its peak frequency refined by a bounded scalar search so that
  the value is accurate to rounding;
- the (sub)gradient at the peak ``w0``: with ``T = Fl(P, KK)`` written on the
  plant augmented by the controller states and ``KK = [[Ak, Bk], [Ck, Dk]]``,
  ``dT = T_zv dKK T_yw`` (``v`` injected at the controller output, ``y`` the
  measurement, both in closed loop), so
  ``d sigma_max / d KK = Re(conj(T_zv^H u1) (T_yw v1)^T)`` with ``u1, v1`` the top
  singular vectors of ``T(j w0)`` (Apkarian & Noll 2006, eq. 8); the chain rule
  through ``d KK / d theta`` gives the gradient in ``theta``;
- a stabilising start: the spectral abscissa of the closed loop (and of the
  constraint functions below) is minimised first with the same optimiser, its
  gradient from the eigenvalue derivative ``d lambda = u^H dA v / (u^H v)``;
- when BFGS stalls on a kink, gradient sampling (:mod:`muarc.robust.tuning.nonsmooth`) with
  the bundle of every peak within 0.1 % of the max (all models): the Hamiltonian at
  that level gives the frequency intervals of the near-active peaks
  (:meth:`~muarc.robust.tuning.objective.HinfObjective.subgradients`);
- constraints by max: every closed-loop pole in ``Re <= -alpha`` with damping
  ``>= min_damping``, and (``stable_controller``) every pole of K in ``Re < 0``;
  points violating them have value ``inf`` (the line searches never accept one).

The ``gamma`` returned is verified on the returned K: each closed loop is formed
again on the original plant, checked stable and its norm computed by AB13DD
(:func:`muarc.robust.hinf.certify.certify_loop`).

The objective is pluggable: :func:`tune` minimises any callable
``theta -> (value, gradient)`` that is ``inf`` outside its domain, with the
stabilisation phase given by a second callable ``theta -> (abscissa, gradient)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import control as ct
import numpy as np

from muarc.blas_threads import one_blas_thread
from muarc.robust.errors import HinfNumericalError, RobustInputError, RobustTypeError
from muarc.robust.genplant import ss_arrays
from muarc.robust.hinf.certify import certify_loop
from muarc.robust.plant_check import as_generalized_plant
from muarc.robust.tuning.nonsmooth import bfgs_wolfe, minimize
from muarc.robust.tuning.objective import HinfObjective
from muarc.robust.tuning.structures import (
    FixedOrder,
    StaticGain,
    Structure,
    Tunable,
    check_structure,
)

__all__ = [
    "HinfObjective",
    "HinfstructError",
    "HinfstructResult",
    "StartRecord",
    "generalized_plants",
    "hinfstruct",
    "tune",
    "verified_result",
]


class HinfstructError(HinfNumericalError):
    """No start led to a controller satisfying the stability / pole-region constraints."""


@dataclass(frozen=True)
class StartRecord:
    """One start of the multi-start search.

    Attributes
    ----------
    value : float
        Final objective (inf: the stabilisation phase failed).
    iterations, evaluations : int
        Optimiser iterations / objective calls (both phases).
    time_s : float
        Wall time (s).
    stationarity : float
        Min-norm sampled gradient at the final point (nan if not stabilised).
    stabilized : bool
        The start reached the feasible region.
    reason : str
        Why the BFGS stage stopped.
    """

    value: float
    iterations: int
    evaluations: int
    time_s: float
    stationarity: float
    stabilized: bool
    reason: str


@dataclass(frozen=True)
class HinfstructResult:
    """Result of :func:`hinfstruct`.

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y`` (``order`` states).
    gamma : float
        Verified ``max_m ||Fl(P_m, K)||_inf`` (AB13DD on the returned K, every loop stable).
    gammas : tuple of float
        Verified norm per model.
    closed_loops : tuple of control.StateSpace
        ``Fl(P_m, K)`` per model.
    theta : numpy.ndarray
        Optimal parameters.
    params : Mapping
        Named physical parameter values (tunable blocks), or ``theta[i]``.
    structure : Structure
        The parametrisation.
    starts : tuple of StartRecord
        Every start, in order.
    iterations : int
        Total optimiser iterations.
    time_s : float
        Wall time (s).
    stationarity : float
        Relative stationarity measure of the final point:
        ``||min-norm sampled gradient|| (1 + ||theta||_inf) / gamma``.
    local_optimum : bool
        ``stationarity <= 1e-3`` (Clarke stationary to that accuracy).
    max_real_pole : float
        Largest real part of the closed-loop poles over the models.
    notes : tuple of str
    """

    K: ct.StateSpace
    gamma: float
    gammas: tuple[float, ...]
    closed_loops: tuple[ct.StateSpace, ...] = field(repr=False)
    theta: np.ndarray = field(repr=False)
    params: MappingProxyType = field(repr=False)
    structure: Structure = field(repr=False)
    starts: tuple[StartRecord, ...] = field(repr=False)
    iterations: int = 0
    time_s: float = 0.0
    stationarity: float = float("nan")
    local_optimum: bool = False
    max_real_pole: float = float("nan")
    notes: tuple[str, ...] = ()


def tune(
    objective: Callable,
    constraint: Callable,
    starts: Sequence[np.ndarray],
    rng: np.random.Generator,
    *,
    max_iter: int = 300,
    time_limit: float = np.inf,
    margin: float = 1e-6,
    subgradients: Callable | None = None,
):
    """Minimise ``objective`` from each start after a stabilisation phase on ``constraint``.

    Parameters
    ----------
    objective : callable
        ``theta -> (value, gradient)``, ``inf`` where ``constraint(theta) >= 0``.
    constraint : callable
        ``theta -> (h, gradient)``, feasible iff ``h < 0``.
    starts : sequence of numpy.ndarray
        Start points.
    rng : numpy.random.Generator
        Gradient-sampling source.
    max_iter : int
        BFGS iterations per start and phase.
    time_limit : float
        Seconds for all starts.
    margin : float
        The stabilisation phase stops at ``h <= -margin``.
    subgradients : callable, optional
        ``theta -> (k, nparam)`` gradients of the near-active pieces (a bundle used
        by the gradient-sampling stage and the stationarity measure).

    Returns
    -------
    (best NonsmoothResult or None, tuple of StartRecord)

    Examples
    --------
    >>> import numpy as np
    >>> obj = lambda t: ((abs(t[0] - 2.0), np.sign(t - 2.0)) if t[0] > 1 else (np.inf, None))
    >>> con = lambda t: (1.0 - t[0], -np.ones(1))
    >>> best, recs = tune(obj, con, [np.zeros(1)], np.random.default_rng(0))
    >>> round(float(best.x[0]), 6), recs[0].stabilized
    (2.0, True)
    """
    t_all = time.perf_counter()
    best, recs = None, []
    for x0 in starts:
        t0 = time.perf_counter()
        left = time_limit - (t0 - t_all)
        if left <= 0:
            break
        x = np.asarray(x0, float).copy()
        h, gh = constraint(x)
        it1, n1 = 0, [1]
        if not h < -margin and np.isfinite(h):

            def capped(t, n1=n1):
                n1[0] += 1
                hv, gv = constraint(t)
                return (hv, gv) if hv > -margin else (-margin, np.zeros_like(t))

            x, h, _, it1, _ = bfgs_wolfe(capped, x, h, gh, max_iter, 1e-12, t0 + left)
            h, _ = constraint(x)
        if not h < 0:
            recs.append(
                StartRecord(
                    np.inf, it1, n1[0], time.perf_counter() - t0, np.nan, False, "stabilization"
                )
            )
            continue
        r = minimize(
            objective,
            x,
            rng,
            max_iter=max_iter,
            subgradients=subgradients,
            time_limit=left - (time.perf_counter() - t0),
        )
        recs.append(
            StartRecord(
                r.f,
                it1 + r.iterations,
                n1[0] + r.evaluations,
                time.perf_counter() - t0,
                r.stationarity,
                True,
                r.reason,
            )
        )
        if best is None or r.f < best.f:
            best = r
    return best, tuple(recs)


def _check_number(v, name, lo, hi, lo_open=False):
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
        raise RobustTypeError(f"{name} must be a real number, got {type(v).__name__}")
    if not (np.isfinite(v) and (v > lo if lo_open else v >= lo) and v < hi):
        br = "(" if lo_open else "["
        raise RobustInputError(f"{name} must be in {br}{lo}, {hi}), got {v!r}")
    return float(v)


def _check_int(v, name, lo):
    if isinstance(v, bool) or not isinstance(v, int | np.integer):
        raise RobustTypeError(f"{name} must be an int, got {type(v).__name__}")
    if v < lo:
        raise RobustInputError(f"{name} must be >= {lo}, got {v}")
    return int(v)


def generalized_plants(P, nmeas, ncont) -> list:
    """The plant(s) ``P`` checked as generalized plants with the same ``nmeas / ncont``.

    Parameters
    ----------
    P : control.StateSpace, GeneralizedPlant, or a non-empty list of them
    nmeas, ncont : int or None
        Measurements and controls (needed for StateSpace plants).

    Returns
    -------
    list of GeneralizedPlant

    Raises
    ------
    RobustInputError
        An empty list, or plants of different ``nmeas / ncont``.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [0, 0]])
    >>> [(p.nmeas, p.ncont) for p in generalized_plants([P, P], 1, 1)]
    [(1, 1), (1, 1)]
    """
    many = isinstance(P, list | tuple)
    plants = list(P) if many else [P]
    if not plants:
        raise RobustInputError(
            "P must be a plant or a non-empty list of plants, got an empty list"
        )
    out = []
    for i, p in enumerate(plants):
        pd = as_generalized_plant(
            p, nmeas, ncont, name=f"P[{i}]" if many else "P", stabilizable=True
        )
        out.append(pd)
    first = out[0]
    for i, pd in enumerate(out[1:], 1):
        if (pd.nmeas, pd.ncont) != (first.nmeas, first.ncont):
            raise RobustInputError(
                f"every plant needs the same nmeas/ncont: P[0] has {first.nmeas}/{first.ncont}, "
                f"P[{i}] has {pd.nmeas}/{pd.ncont}"
            )
    return out


def _structure_for(structure, order, ny: int, nu: int) -> Structure:
    """The default structure of ``order``, or ``structure`` checked against the plant."""
    if structure is None:
        k = 0 if order is None else _check_int(order, "order", 0)
        return StaticGain(ny, nu) if k == 0 else FixedOrder(k, ny, nu)
    structure = check_structure(structure, ny, nu)
    if order is not None and _check_int(order, "order", 0) != structure.order:
        raise RobustInputError(
            f"order = {order} differs from the structure's {structure.order} states; "
            "omit order when giving a structure"
        )
    return structure


def _scales(pds):
    """Typical gain and bandwidth of the plants: sizes of the random starts."""
    gains, bws = [], []
    for pd in pds:
        nw, nz = pd.b.shape[1] - pd.ncont, pd.c.shape[0] - pd.nmeas
        na = np.linalg.norm(pd.a, 2) if pd.a.size else 1.0
        nb = np.linalg.norm(pd.b[:, nw:], 2) if pd.a.size else 1.0
        nc = np.linalg.norm(pd.c[nz:], 2) if pd.a.size else 1.0
        gains.append(max(na, 1e-12) / max(nb * nc, 1e-300))
        ev = np.abs(np.linalg.eigvals(pd.a)) if pd.a.size else np.ones(1)
        bws.append(float(np.median(ev[ev > 0])) if np.any(ev > 0) else 1.0)
    return float(np.median(gains)), float(np.median(bws))


def _starts(structure, rng, nstarts, gain, bw):
    out = []
    for i in range(nstarts):
        if i == 0 and isinstance(structure, Tunable):  # the blocks' initial values
            out.append(structure.theta0())
        elif i == 0 and not isinstance(structure, FixedOrder):  # the zero gain
            out.append(structure.initial(rng, 0.0))
        elif isinstance(structure, FixedOrder):
            out.append(structure.initial(rng, 0.1 * gain * 10.0 ** rng.uniform(-1, 0), bw))
        else:
            out.append(structure.initial(rng, 0.1 * gain * 10.0 ** rng.uniform(-1, 0)))
    return out


@one_blas_thread()  # many small eigen / QP problems: idle OpenBLAS threads would only spin
def hinfstruct(
    P,
    nmeas: int | None = None,
    ncont: int | None = None,
    order: int | None = None,
    *,
    structure=None,
    rng: np.random.Generator | None = None,
    starts: int = 4,
    alpha: float = 0.0,
    min_damping: float = 0.0,
    stable_controller: bool | None = None,
    max_iter: int = 4000,
    time_limit: float = np.inf,
) -> HinfstructResult:
    """Fixed-structure H-inf synthesis: minimise ``max_m ||Fl(P_m, K)||_inf`` over structured K.

    Parameters
    ----------
    P : control.StateSpace, GeneralizedPlant, or a list of them
        Continuous-time plant(s), inputs ``[w, u]``, outputs ``[z, y]``; a list
        is a multi-model problem (the worst closed loop is minimised).
    nmeas, ncont : int
        Measurements y and controls u (needed for StateSpace plants).
    order : int, optional
        Controller order (states) for the default structures: 0 -> static
        gain (:class:`~muarc.robust.tuning.structures.StaticGain`), k > 0 ->
        :class:`~muarc.robust.tuning.structures.FixedOrder`.  Default 0, or the order
        of ``structure``.
    structure : Structure or Block, optional
        Any parametrisation of :mod:`muarc.robust.tuning.structures` (tunable blocks:
        SISO plants only).
    rng : numpy.random.Generator, optional
        Source of the random starts and gradient samples (default seed 0).
    starts : int
        Number of starts (the first one is the zero gain / the blocks' initial values).
    alpha : float
        Closed-loop poles in ``Re <= -alpha`` (rad/s).
    min_damping : float
        Closed-loop poles with damping ratio ``>= min_damping`` (0 <= . < 1).
    stable_controller : bool, optional
        ``True``: the controller's own poles are constrained to ``Re < 0`` throughout.
        ``False``: K may be unstable.  Default (None): unconstrained search, then the
        poles of a :class:`~muarc.robust.tuning.structures.FixedOrder` K that ended in
        ``Re >= 0`` are mirrored into ``Re < 0`` when that leaves the loop stable and
        the norm within 1e-6 (an optimum that wants integral action parks a pole on
        the axis, on either side at no cost; a hard constraint there stalls the search);
        a K left unstable is named in ``notes``.  Tunable blocks keep their integrators.
    max_iter : int
        BFGS iterations per start and phase.
    time_limit : float
        Seconds for all starts.

    Returns
    -------
    HinfstructResult
        ``.K`` (``u = K y``) and the verified ``.gamma``.

    Raises
    ------
    RobustTypeError, RobustInputError, PartitionError, HinfAssumptionError
        Bad arguments or plants (:mod:`muarc.robust.plant_check`).
    HinfstructError
        No start reached a controller meeting the constraints.

    Examples
    --------
    ``x' = -x + w + u``, ``z = [x; u]``, ``y = x``: ``||T|| = sqrt(1 + k^2) / (1 - k)``
    is smallest at ``k = -1``, ``gamma = 1 / sqrt(2)`` (one start finds it):

    >>> import control as ct, numpy as np
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [0, 0]])
    >>> res = hinfstruct(P, 1, 1, order=0, starts=1, rng=np.random.default_rng(0))
    >>> round(res.gamma, 6), round(float(res.K.D[0, 0]), 4)
    (0.707107, -1.0)
    """
    t0 = time.perf_counter()
    pds = generalized_plants(P, nmeas, ncont)
    ny, nu = pds[0].nmeas, pds[0].ncont
    if rng is None:
        rng = np.random.default_rng(0)
    if not isinstance(rng, np.random.Generator):
        raise RobustTypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    structure = _structure_for(structure, order, ny, nu)
    nstarts = _check_int(starts, "starts", 1)
    alpha = _check_number(alpha, "alpha", 0.0, np.inf)
    zeta = _check_number(min_damping, "min_damping", 0.0, 1.0)
    max_iter = _check_int(max_iter, "max_iter", 1)
    if time_limit != np.inf:
        time_limit = _check_number(time_limit, "time_limit", 0.0, np.inf, lo_open=True)
    mirror = stable_controller is None and isinstance(structure, FixedOrder)
    stable_controller = bool(stable_controller) if stable_controller is None else stable_controller
    if not isinstance(stable_controller, bool):
        raise RobustTypeError(
            f"stable_controller must be a bool or None, got {stable_controller!r}"
        )
    obj = HinfObjective(
        [((pd.a, pd.b, pd.c, pd.d), ny, nu) for pd in pds],
        structure,
        alpha,
        zeta,
        stable_controller,
    )
    gain, bw = _scales(pds)
    x0s = _starts(structure, rng, nstarts, gain, bw)
    # stabilise with some margin: a start on the stability boundary has a huge norm
    margin = 1e-2 * bw
    best, recs = tune(
        obj,
        obj.constraint,
        x0s,
        rng,
        max_iter=max_iter,
        time_limit=time_limit,
        margin=margin,
        subgradients=obj.subgradients,
    )
    if best is None:
        raise HinfstructError(
            f"no start of {len(recs)} reached a stabilising controller meeting the constraints "
            f"(alpha={alpha}, min_damping={zeta}, stable_controller={stable_controller}); "
            "try more starts, a higher order or weaker constraints"
        )
    if mirror:
        best = _mirrored(structure, obj, best)
    res = verified_result(pds, structure, obj, best, recs, time.perf_counter() - t0)
    re_k = float(np.max(np.linalg.eigvals(res.K.A).real)) if mirror and res.K.nstates else -np.inf
    if re_k >= 0.0:
        note = f"K has a pole at Re = {re_k:.3g} (mirroring it raised the norm or destabilised)"
        res = replace(res, notes=(*res.notes, note))
    return res


def _mirrored(structure: FixedOrder, obj: HinfObjective, best):
    """``best`` with its controller poles in ``Re >= 0`` mirrored into ``Re < 0``, if no worse.

    An optimum that wants integral action drives a pole of K onto the axis, where the
    side it ends on costs nothing in the norm (a pole at +1e-6 rad/s is as good as one at
    -1e-6 to rounding); a hard ``Re < 0`` constraint there stalls the line searches at the
    wall.  Each 2 x 2 (1 x 1) block of ``Ak`` with an eigenvalue in ``Re >= 0`` is shifted
    by ``-(2 Re + eps)`` (its eigenvalues mirrored about the axis); kept when the loop
    stays stable and its norm rises by at most 1e-6 relative, else ``best`` is returned.
    """
    kk = np.array(structure.matrix(best.x), float)
    k = structure.order
    moved = False
    for i in range(0, k, 2):
        j = min(i + 2, k)
        blk = kk[i:j, i:j]
        lam = np.linalg.eigvals(blk)
        re = float(np.max(lam.real))
        if re >= 0.0:
            shift = 2.0 * re + 1e-9 * (1.0 + float(np.max(np.abs(lam))))
            kk[i:j, i:j] = blk - shift * np.eye(j - i)
            moved = True
    if not moved:
        return best
    theta = structure.from_matrix(kk)
    f, _ = obj(theta)
    if not (np.isfinite(f) and f <= best.f * (1.0 + 1e-6)):
        return best
    return replace(best, x=theta, f=float(f))


def verified_result(pds, structure, obj, best, recs, elapsed) -> HinfstructResult:
    """The :class:`HinfstructResult` of the optimiser's ``best`` point, verified loop by loop.

    Each closed loop of ``K = structure.controller(best.x)`` is formed again on the
    plants ``pds`` (:func:`generalized_plants`), checked stable and its norm computed by
    AB13DD (:func:`muarc.robust.hinf.certify.certify_loop`); ``gamma`` is their max.

    Parameters
    ----------
    pds : list of GeneralizedPlant
    structure : Structure
    obj : HinfObjective
        Unused (kept for the callers' signature).
    best : NonsmoothResult
        The point :func:`tune` returned.
    recs : tuple of StartRecord
    elapsed : float
        Wall time to record (s).

    Raises
    ------
    HinfstructError
        A closed loop of the returned K is unstable.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from muarc.robust.tuning.structures import StaticGain
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [0, 0]])
    >>> pds, st = generalized_plants(P, 1, 1), StaticGain(1, 1)
    >>> obj = HinfObjective([((pds[0].a, pds[0].b, pds[0].c, pds[0].d), 1, 1)], st)
    >>> best, recs = tune(obj, obj.constraint, [np.array([-0.5])], np.random.default_rng(0))
    >>> round(verified_result(pds, st, obj, best, recs, 0.0).gamma, 6)  # 1 / sqrt(2)
    0.707107
    """
    K = structure.controller(best.x)
    karr = ss_arrays(K)
    gams, cls, mre = [], [], -np.inf
    for pd in pds:
        cert = certify_loop((pd.a, pd.b, pd.c, pd.d), karr, pd.nmeas, pd.ncont)
        if not cert.stable:
            raise HinfstructError(
                f"verification failed: the closed loop of the returned K is unstable "
                f"(max Re pole {cert.max_real_pole:.3e})"
            )
        gams.append(cert.achieved)
        cls.append(ct.ss(*cert.arrays))
        mre = max(mre, cert.max_real_pole)
    gamma = max(gams)
    notes = []
    if abs(gamma - best.f) > 1e-6 * gamma:
        notes.append(f"verified gamma {gamma:.9g} differs from the optimiser's {best.f:.9g}")
    st = (
        best.stationarity * (1.0 + float(np.max(np.abs(best.x), initial=0.0))) / max(gamma, 1e-300)
    )
    return HinfstructResult(
        K=K,
        gamma=float(gamma),
        gammas=tuple(float(g) for g in gams),
        closed_loops=tuple(cls),
        theta=best.x.copy(),
        params=MappingProxyType(structure.values(best.x)),
        structure=structure,
        starts=recs,
        iterations=sum(r.iterations for r in recs),
        time_s=elapsed,
        stationarity=float(st),
        local_optimum=bool(st <= 1e-3),
        max_real_pole=float(mre),
        notes=tuple(notes),
    )
