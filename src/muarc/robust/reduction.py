"""Controller order reduction: balanced truncation, plain or closed-loop weighted.

The controller is split (ordered Schur form + Sylvester equation) into a stable
part and a part with ``Re p >= -slow_tol * max|p|`` (unstable and
near-integrator poles), which is kept exactly.  The stable part is reduced by
square-root balanced truncation (Moore 1981; Laub et al. 1987) of

- ``"balanced"``: the plain Gramians (SLICOT AB09AD), or
- ``"weighted"``: Enns' (1984) frequency-weighted Gramians with the
  stability-preserving input weight ``W = P22 (I - K P22)^{-1}``: by the
  small-gain theorem the reduced loop stays stable when
  ``||(K - K_r) W||_inf < 1`` (``u = K y`` positive-feedback convention),
  so the error is made small where the loop is sensitive to it.

After reduction the closed loop on the full plant (if given) is re-checked and
an optional user ``check(K_red) -> bool`` (e.g. a mu test) is called.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla

from muarc.robust.errors import ReductionError
from muarc.robust.genplant import lft_lower_arrays, ss_arrays
from muarc.robust.plant_check import as_controller, as_generalized_plant

__all__ = ["ReductionResult", "reduce_controller"]


@dataclass(frozen=True)
class ReductionResult:
    """Result of :func:`reduce_controller`.

    Attributes
    ----------
    K : control.StateSpace
        Reduced controller.
    order : int
        Its number of states.
    hankel_singular_values : ndarray
        (Weighted) Hankel singular values of the stable part, descending.
    n_kept_exact : int
        States of the unstable / near-integrator part, kept unchanged.
    stable : bool or None
        Closed loop ``Fl(P, K_red)`` asymptotically stable (None without ``P``).
    check_passed : bool or None
        Result of the user ``check`` (None without one).
    method : str
    """

    K: ct.StateSpace
    order: int
    hankel_singular_values: np.ndarray
    n_kept_exact: int
    stable: bool | None
    check_passed: bool | None
    method: str


def _split(a, b, c, slow_tol):
    """Block-diagonalise a = diag(As, Au); As has Re p < -slow_tol*max|p|."""
    n = a.shape[0]
    if n == 0:
        return (a, b, c), (a, b[:0], c[:, :0])
    ev = np.linalg.eigvals(a)
    thr = -slow_tol * max(float(np.max(np.abs(ev))), 1e-300)
    t, z, ns = sla.schur(a, output="real", sort=lambda re, im: re < thr)
    t11, t12, t22 = t[:ns, :ns], t[:ns, ns:], t[ns:, ns:]
    # [I X; 0 I]^{-1} T [I X; 0 I] block-diagonal when T11 X - X T22 = -T12
    x = sla.solve_sylvester(t11, -t22, -t12) if ns and n - ns else np.zeros((ns, n - ns))
    bt, ct_ = z.T @ b, c @ z
    bs = bt[:ns] - x @ bt[ns:]
    cu = ct_[:, ns:] + ct_[:, :ns] @ x
    return (t11, bs, ct_[:, :ns]), (t22, bt[ns:], cu)


def _psd_factor(w):
    w = 0.5 * (w + w.T)
    ev, v = np.linalg.eigh(w)
    ev = np.clip(ev, 0.0, None)
    return v * np.sqrt(ev)[None, :]


def _btruncate(a, b, c, p, q, r):
    """Square-root balanced truncation to order r from Gramians p, q."""
    lp, lq = _psd_factor(p), _psd_factor(q)
    u, s, vt = np.linalg.svd(lq.T @ lp)
    if r == 0:
        return np.zeros((0, 0)), np.zeros((0, b.shape[1])), np.zeros((c.shape[0], 0)), s
    sr = s[:r]
    if sr[-1] <= 1e-14 * max(s[0], 1e-300):
        raise ReductionError(
            f"order {r} exceeds the numerically minimal order (HSV {sr[-1]:.3g} ~ 0)"
        )
    tl = (u[:, :r] / np.sqrt(sr)[None, :]).T @ lq.T
    tr = lp @ (vt[:r].T / np.sqrt(sr)[None, :])
    return tl @ a @ tr, tl @ b, c @ tr, s


def _ab09ad(a, b, c, r):
    """Plain square-root balanced truncation of a stable (a, b, c) by SLICOT AB09AD.

    Delegated because it is as accurate as the square-root code of :func:`_btruncate`
    (the same H-infinity errors to 5 digits on 12 random systems, n = 8 ... 60, poles over
    four decades) and 2.5-6x faster: ``python benchmarks/bench_reduction.py``.
    """
    from slycot import ab09ad

    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    nr, ar, br, cr, hsv = ab09ad("C", "B", "N", n, m, p, a.copy(), b.copy(), c.copy(), nr=r)
    if nr < r:  # AB09AD stops at the numerically minimal order
        raise ReductionError(
            f"order {r} exceeds the numerically minimal order {nr} of the stable part (HSV "
            f"{hsv[min(r, n) - 1]:.3g} ~ 0)"
        )
    return ar[:nr, :nr].copy(), br[:nr].copy(), cr[:, :nr].copy(), np.asarray(hsv, float)


def reduce_controller(
    K,
    order: int,
    *,
    P=None,
    nmeas: int | None = None,
    ncont: int | None = None,
    method: str = "balanced",
    slow_tol: float = 1e-6,
    check: Callable[[ct.StateSpace], bool] | None = None,
) -> ReductionResult:
    """Reduce a controller to ``order`` states.

    Parameters
    ----------
    K : control.StateSpace or TransferFunction
        Continuous-time controller ``u = K y`` (discrete time is refused).
    order : int
        Target number of states (>= number of unstable/near-integrator poles).
    P : GeneralizedPlant or control.StateSpace, optional
        Full generalised plant for the closed-loop re-check (and the weight of
        ``"weighted"``); for a StateSpace give ``nmeas`` and ``ncont``.
    method : {"balanced", "weighted"}
        Plain or closed-loop weighted (Enns) balanced truncation.
    slow_tol : float
        Poles with ``Re p >= -slow_tol * max|p|`` are kept exactly.
    check : callable, optional
        Extra acceptance test on the reduced controller (e.g. mu <= 1).

    Returns
    -------
    ReductionResult

    Raises
    ------
    ReductionError
        Impossible order / method / options.
    RobustTypeError, TimeBaseError, PartitionError, RobustInputError
        Bad K or P (:mod:`muarc.robust.plant_check`), e.g. a discrete-time K.

    Examples
    --------
    >>> import control as ct
    >>> K = ct.ss(ct.tf([1.0, 3.0], [1.0, 11.0, 10.0]))
    >>> r = reduce_controller(K, 1)
    >>> r.order, r.K.nstates
    (1, 1)
    """
    if method not in ("balanced", "weighted"):
        raise ReductionError(f"method must be 'balanced' or 'weighted', got {method!r}")
    if P is not None:
        pd = as_generalized_plant(P, nmeas, ncont)
        nmeas, ncont, pa = pd.nmeas, pd.ncont, pd.arrays
    elif method == "weighted":
        raise ReductionError("method='weighted' needs the plant P")
    # continuous-time K only: the Gramians below are continuous-time Lyapunov solutions
    _, (a, b, c, d) = as_controller(K, nmeas, ncont)
    n = a.shape[0]
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 0 <= order <= n:
        raise ReductionError(f"order must be an int in [0, {n}], got {order!r}")
    if not (isinstance(slow_tol, float | int) and np.isfinite(slow_tol) and 0 <= slow_tol < 1):
        raise ReductionError(f"slow_tol must be a float in [0, 1), got {slow_tol!r}")
    (as_, bs, cs), (au, bu, cu) = _split(a, b, c, slow_tol)
    nu_ = au.shape[0]
    if order < nu_:
        raise ReductionError(
            f"order {order} < {nu_} unstable/near-integrator poles that must be kept"
        )
    r = order - nu_
    ns = as_.shape[0]
    if ns and method == "balanced":
        ar, br, cr, hsv = _ab09ad(as_, bs, cs, r)
    elif ns:
        q = sla.solve_continuous_lyapunov(as_.T, -cs.T @ cs)
        # Enns' weighted Gramians (no SLICOT routine takes this closed-loop weight):
        # input weight W = P22 (I - K P22)^{-1}: closed loop from an additive
        # signal at u to y, realised as Fl of the loop (poles = closed-loop poles)
        a0, b0, c0, d0 = pa
        nw0 = b0.shape[1] - ncont
        nz0 = c0.shape[0] - nmeas
        p22 = (a0, b0[:, nw0:], c0[nz0:], d0[nz0:, nw0:])
        wa, wb, wc, wd = _loop_weight(p22, (a, b, c, d))
        if np.max(np.linalg.eigvals(wa).real) >= 0:
            raise ReductionError("weighted reduction needs K to stabilise P (weight unstable)")
        # Enns: controllability Gramian of Ks driven through W, take the Ks block
        aa = np.block([[as_, bs @ wc], [np.zeros((wa.shape[0], ns)), wa]])
        ba = np.vstack([bs @ wd, wb])
        pa_ = sla.solve_continuous_lyapunov(aa, -ba @ ba.T)
        p = pa_[:ns, :ns]
        ar, br, cr, hsv = _btruncate(as_, bs, cs, p, q, r)
    else:
        ar, br, cr, hsv = as_, bs, cs, np.zeros(0)
    kr = ct.ss(sla.block_diag(ar, au), np.vstack([br, bu]), np.hstack([cr, cu]), d)
    stable = None
    if P is not None:
        acl = lft_lower_arrays(pa, ss_arrays(kr), nmeas, ncont)[0]
        stable = bool(acl.size == 0 or np.max(np.linalg.eigvals(acl).real) < 0)
    passed = None if check is None else bool(check(kr))
    return ReductionResult(kr, int(order), np.asarray(hsv), nu_, stable, passed, method)


def _loop_weight(p22, k):
    """State space of W = P22 (I - K P22)^{-1} (u-side additive input -> y)."""
    a, b, c, d = p22
    ny, nu = d.shape
    # generalised plant [[0, I],[I... ]]: input v added to u, output y, controller u = K y
    bb = np.hstack([b, b])
    cc = np.vstack([c, c])
    dd = np.block([[d, d], [d, d]])
    return lft_lower_arrays((a, bb, cc, dd), k, ny, nu)
