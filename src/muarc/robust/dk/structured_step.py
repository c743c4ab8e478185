"""Fixed-order K-step for D-K iteration: :func:`muarc.robust.musyn` with a structured H∞ tuner.

D-K iteration (Zhou, Doyle & Glover 1996, §11.4) alternates an H∞ K-step on
the D-scaled plant with a μ/D-step.  The full-order K-step returns a controller
with as many states as the scaled plant; here the K-step is instead the
fixed-order nonsmooth H∞ tuner of :mod:`muarc.robust.tuning.hinfstruct` (Apkarian &
Noll 2006), so the controller keeps ``order`` states throughout and needs no
reduction afterwards.

The tuner is local, so each K-step is warm-started: the first from a given
controller ``K0`` (e.g. a reduced full-order design), the next ones from the
previous K-step's controller.  The D-scales act on ``w`` and ``z`` only, so a
controller of one iteration is a valid (stabilising) start for the next.

- :func:`structured_kstep` is one K-step ``(P_scaled, nmeas, ncont, order, K0,
  rng) -> (K, gamma)``;
- :func:`structured_synthesis` wraps it into the ``synthesis=`` callable of
  :func:`muarc.robust.musyn` (which hands it ``(P, nmeas, ncont)``) and carries
  the warm start from one K-step to the next.
"""

from __future__ import annotations

from collections.abc import Callable

import control as ct
import numpy as np

from muarc.robust.errors import RobustInputError, RobustTypeError
from muarc.robust.tuning.hinfstruct import (
    HinfObjective,
    HinfstructError,
    HinfstructResult,
    generalized_plants,
    tune,
    verified_result,
)
from muarc.robust.tuning.structures import FixedOrder

__all__ = ["fixed_order_theta", "structured_kstep", "structured_synthesis"]


def _check_k0(K0, order: int, nmeas: int, ncont: int) -> ct.StateSpace:
    try:
        k = ct.ss(K0)
    except (TypeError, ValueError):
        raise RobustTypeError(
            f"K0 must be a control StateSpace/TransferFunction, found {type(K0).__name__}"
        ) from None
    if k.isdtime(strict=True):
        raise RobustInputError("K0 must be continuous-time, found a discrete-time system")
    if (k.noutputs, k.ninputs) != (ncont, nmeas):
        raise RobustInputError(
            f"K0 must have {ncont} output(s) and {nmeas} input(s) (u = K y), found "
            f"{k.noutputs} and {k.ninputs}"
        )
    if k.nstates != order:
        raise RobustInputError(
            f"K0 must have order = {order} states (reduce or pad it first), found {k.nstates}"
        )
    return k


def fixed_order_theta(K0, structure: FixedOrder) -> np.ndarray:
    """Parameters of :class:`~muarc.robust.tuning.structures.FixedOrder` realising ``K0``.

    ``A`` is brought to real modal form (Moler & Van Loan: a complex pair
    ``σ ± jω`` with eigenvector ``v_r ± j v_i`` spans the block
    ``[[σ, ω], [-ω, σ]]``); real poles are paired into diagonal 2 × 2 blocks, the
    last one alone when the order is odd, as the structure's pattern needs.
    Each block is then scaled so that its rows of ``B`` and columns of ``C``
    have equal norms (a similarity: the transfer function is unchanged).

    Parameters
    ----------
    K0 : control.StateSpace
        Controller with ``structure.order`` states and distinct poles.
    structure : FixedOrder

    Returns
    -------
    numpy.ndarray
        ``theta`` with ``structure.controller(theta)`` equal to ``K0`` (to rounding).

    Raises
    ------
    RobustInputError
        ``K0`` of the wrong size, or with a defective (repeated) pole.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> s = FixedOrder(3, nmeas=1, ncont=1)
    >>> K0 = ct.ss(ct.tf([1.0, 2.0], [1.0, 3.0, 4.0]) * ct.tf([1.0], [1.0, 5.0]))
    >>> K = s.controller(fixed_order_theta(K0, s))
    >>> w = np.array([0.5, 7.0])  # rad/s
    >>> bool(np.allclose(K(1j * w), K0(1j * w), rtol=1e-12))
    True
    """
    k = _check_k0(K0, structure.order, structure.nmeas, structure.ncont)
    n = k.nstates
    lam, vec = np.linalg.eig(k.A)
    tol = 1e-12 * max(float(np.max(np.abs(lam), initial=0.0)), 1.0)
    cols = []
    for i in np.flatnonzero(lam.imag > tol):  # complex pairs first (upper members)
        cols += [vec[:, i].real, vec[:, i].imag]
    cols += [vec[:, i].real for i in np.flatnonzero(np.abs(lam.imag) <= tol)]
    T = np.column_stack(cols) if cols else np.eye(0)
    if n and np.linalg.cond(T) > 1e10:
        raise RobustInputError(
            f"K0 has a defective or nearly repeated pole (modal basis condition "
            f"{np.linalg.cond(T):.3g} > 1e10); perturb or reduce it first"
        )
    a = np.linalg.solve(T, k.A @ T) if n else k.A
    b = np.linalg.solve(T, k.B) if n else k.B
    c = k.C @ T if n else k.C
    for i in range(0, n, 2):  # per-block balance of B rows against C columns
        sl = slice(i, min(i + 2, n))
        nb, nc = np.linalg.norm(b[sl]), np.linalg.norm(c[:, sl])
        if nb > 0 and nc > 0:
            s = np.sqrt(nb / nc)
            b[sl] /= s
            c[:, sl] *= s
    kk = np.block([[a, b], [c, k.D]])
    return structure.from_matrix(kk)


def structured_kstep(
    P_scaled,
    nmeas: int,
    ncont: int,
    order: int,
    K0,
    rng: np.random.Generator,
    *,
    max_iter: int = 300,
    time_limit: float = np.inf,
) -> HinfstructResult:
    """One fixed-order H∞ K-step warm-started from ``K0``.

    Minimises ``||Fl(P_scaled, K)||_∞`` over controllers of ``order`` states
    (:class:`~muarc.robust.tuning.structures.FixedOrder`) with the nonsmooth tuner
    :func:`muarc.robust.tuning.hinfstruct.tune`, from the single start ``K0``.

    Parameters
    ----------
    P_scaled : control.StateSpace or GeneralizedPlant
        (D-scaled) generalised plant, inputs ``[w, u]``, outputs ``[z, y]``.
    nmeas, ncont : int
        Measurements y and controls u.
    order : int
        States of the controller (>= 1).
    K0 : control.StateSpace
        Start controller, ``u = K0 y``, with ``order`` states.
    rng : numpy.random.Generator
        Source of the gradient samples.
    max_iter : int
        Optimiser iterations per phase.
    time_limit : float
        Seconds for the K-step (default none: the result then does not depend on
        the machine's speed).

    Returns
    -------
    HinfstructResult
        ``.K`` and the verified ``.gamma`` (closed loop formed again and checked stable).

    Raises
    ------
    RobustInputError, RobustTypeError
        Bad ``order``, ``K0`` or ``rng``.
    HinfstructError
        ``K0`` could not be moved to a stabilising controller.

    Examples
    --------
    ``x' = -x + w + u``, ``z = [x; u]``, ``y = x``, from a first-order start:

    >>> import control as ct, numpy as np
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0], [0, 1.0], [0, 0]])
    >>> K0 = ct.ss([[-10.0]], [[1.0]], [[-1.0]], [[0.0]])
    >>> r = structured_kstep(P, 1, 1, 1, K0, np.random.default_rng(0))
    >>> r.K.nstates, bool(r.gamma < 0.72)  # optimum 1/sqrt(2) (static k = -1)
    (1, True)
    """
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
        raise RobustInputError(f"order must be an int >= 1, found {order!r}")
    if not isinstance(rng, np.random.Generator):
        raise RobustTypeError(f"rng must be a numpy.random.Generator, found {type(rng).__name__}")
    pds = generalized_plants(P_scaled, nmeas, ncont)
    structure = FixedOrder(int(order), pds[0].nmeas, pds[0].ncont)
    theta0 = fixed_order_theta(K0, structure)
    obj = HinfObjective(
        [((pd.a, pd.b, pd.c, pd.d), pd.nmeas, pd.ncont) for pd in pds],
        structure,
        0.0,
        0.0,
        False,
    )
    # a start on the stability boundary has a huge norm: stabilise with a small margin
    bw = float(np.median(np.abs(np.linalg.eigvals(pds[0].a)))) if pds[0].a.size else 1.0
    best, recs = tune(
        obj,
        obj.constraint,
        [theta0],
        rng,
        max_iter=max_iter,
        time_limit=time_limit,
        margin=1e-6 * max(bw, 1.0),
        subgradients=obj.subgradients,
    )
    if best is None:
        raise HinfstructError(
            f"the warm start K0 ({order} states) did not lead to a stabilising controller"
        )
    return verified_result(pds, structure, obj, best, recs, sum(r.time_s for r in recs))


def structured_synthesis(
    order: int,
    K0,
    rng: np.random.Generator,
    *,
    max_iter: int = 300,
    time_limit: float = np.inf,
    record: list | None = None,
) -> Callable:
    """``synthesis=`` callable for :func:`muarc.robust.musyn`: fixed-order warm-started K-steps.

    The first call starts from ``K0``, every later call from the controller the
    previous call returned (D-K's next K-step on the new D-scales).

    Parameters
    ----------
    order : int
        Controller states.
    K0 : control.StateSpace
        Start of the first K-step (``order`` states).
    rng : numpy.random.Generator
        Gradient-sampling source, shared by the K-steps.
    max_iter, time_limit
        Per K-step, see :func:`structured_kstep`.
    record : list, optional
        Each K-step's :class:`~muarc.robust.tuning.hinfstruct.HinfstructResult` is appended to it.

    Returns
    -------
    callable
        ``synthesis(P, nmeas, ncont) -> (K, gamma)``.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> from muarc.robust.dk.musyn import musyn
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> K0 = ct.ss([[-5.0]], [[1.0]], [[-20.0]], [[-2.0]])
    >>> syn = structured_synthesis(1, K0, np.random.default_rng(0))
    >>> r = musyn(P, 1, 1, [[1, 1], [1, 1]], omega=np.geomspace(0.1, 10.0, 10),
    ...           max_iter=1, synthesis=syn)
    >>> r.K.nstates, bool(r.mu_peak < 3.0)
    (1, True)
    """
    state = {"K": K0}

    def synthesis(P, nmeas, ncont):
        res = structured_kstep(
            P, nmeas, ncont, order, state["K"], rng, max_iter=max_iter, time_limit=time_limit
        )
        state["K"] = res.K
        if record is not None:
            record.append(res)
        return res.K, res.gamma

    # fail at once on a bad start, not inside the first D-K iteration
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 1:
        raise RobustInputError(f"order must be an int >= 1, found {order!r}")
    k0 = ct.ss(K0) if isinstance(K0, ct.LTI) else K0
    if not isinstance(k0, ct.StateSpace) or k0.nstates != order:
        raise RobustInputError(
            f"K0 must be a StateSpace with order = {order} states, found "
            f"{getattr(k0, 'nstates', type(K0).__name__)}"
        )
    state["K"] = k0
    return synthesis
