"""gamma-optimal continuous-time H-infinity output-feedback synthesis.

Regular problems: bisection on log(gamma) (:mod:`muarc.robust.hinf.search`)
of the two-Riccati test of Glover & Doyle (1988) / Doyle, Glover, Khargonekar
& Francis (1989), general-D11 form of Zhou, Doyle & Glover (1996), Thm. 17.1
(:mod:`muarc.robust.hinf.riccati_solver`), or of SLICOT SB10FD (``method="slycot"``).
Singular problems (D12 / D21 rank deficient, jw zeros of P12 / P21) are
regularised and solved by continuation (:mod:`muarc.robust.hinf.regularize`);
``method="lmi"`` solves the Gahinet-Apkarian LMIs (:mod:`muarc.robust.hinf.lmi`,
optional cvxpy), also the fallback when the regularisation fails.

Whatever the route, the gamma returned is certified on the loop returned:
``Fl(P, K)`` on the original plant is internally stable and its H-inf norm
(SLICOT AB13DD, :mod:`muarc.robust.hinf.certify`), ``achieved``, is at most
``gamma``; where AB13DD with and without state equilibration disagree (the
ill-conditioned loops of near-optimal controllers), the peak is re-read with a
refined evaluation and ``gamma`` is at least that reading.  The fast path's
answer is cross-checked by one SB10FD test at the infeasible end of the
bracket; if SLICOT certifies a lower level there, the search continues with
both solvers and the better certified controller wins (``notes`` says so).

Unit independence: the state coordinates are balanced (SLICOT TB01ID) and the
D12/D21 normalisation fixes the scaling of u and y.  Imaginary-axis plant
poles (integrators, undamped pairs) need no special treatment when they are
stabilisable and detectable; by default (``shift=None``) the plant is solved
as it is, and only if that search fails or its bracket does not close is a
jw-shifted design tried: eigenvalues of A on the imaginary axis to rounding
accuracy (:func:`muarc.robust.hinf.prep.jw_axis_mask`) moved to ``Re = -eps``,
``eps = 1e-3 x`` the smallest nonzero |eigenvalue|, for the synthesis only,
its loop certified on the original plant; the better certified result is
kept.  (A shifted design's gamma is the shifted plant's: on the issue's
probes it exceeded the original's optimum by up to 0.4 %.)
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import control as ct
import numpy as np

from muarc.blas_threads import one_blas_thread
from muarc.robust.errors import (
    HinfAssumptionError,
    HinfInfeasibleError,
    HinfNumericalError,
    RobustInputError,
    RobustTypeError,
)
from muarc.robust.hinf.certify import certify_loop, refine_certificate
from muarc.robust.hinf.regularize import EPS_SCHEDULE, augment, plan_regularization
from muarc.robust.hinf.riccati_solver import prepare_problem, regularity_defects
from muarc.robust.hinf.search import CERT_RTOL
from muarc.robust.hinf.solve import (
    NUMERIC_ERRORS,
    lmi_solve,
    regular_solve,
    regularized_solve,
    solver,
)
from muarc.robust.plant_check import as_generalized_plant

__all__ = ["HinfResult", "hinf_fixed_gamma", "hinfsyn"]

_METHODS = ("riccati", "slycot", "lmi")


@dataclass(frozen=True)
class HinfResult:
    """Result of :func:`hinfsyn`.

    Attributes
    ----------
    K : control.StateSpace
        Controller, ``u = K y`` (ncont x nmeas).
    gamma : float
        Certified level: ``||Fl(P, K)||_inf = achieved <= gamma``; for a regular
        problem the feasible end of the final bracket (width ``gamma_tol``).
    closed_loop : control.StateSpace
        ``Fl(P, K)`` on the original (unshifted, unbalanced, unregularised) plant.
    shift : float
        eps by which imaginary-axis poles were moved left for the synthesis (0: none).
    history : tuple of (gamma, feasible)
        Every fixed-gamma test in order (feasible = verified: stabilising controller).
    diagnostics : Mapping
        ``lower_bound``, ``parrott_bound``, ``n_tests``, ``time_s``,
        ``cl_max_real_pole``, ``shifted_poles``, ``solver`` (the fixed-gamma solver
        that produced K), ``regularization`` (dict, singular problems), ``rho_xy``, ...
        ``lower_bound`` (<= ``gamma``) is a level below the optimal gamma of the
        original plant: the infeasible end of the final bracket when that end was
        a fixed-gamma rejection on the original (unshifted, unregularised) plant
        that the returned loop does not contradict; otherwise (resolution floor,
        rejections overruled by the loop, jw-shifted or regularised designs, LMI)
        only what is known without those tests: the Parrott bound, ``gamma_min``
        for singular problems, 0 for the LMI route.
    method : str
        The method asked for: ``"riccati"``, ``"slycot"`` or ``"lmi"``.
    achieved : float
        H-inf norm of ``closed_loop`` (SLICOT AB13DD).
    status : str
        ``"optimal"`` (bracket closed to ``gamma_tol``), ``"regularized"``
        (singular problem, gamma from an epsilon continuation that converged),
        ``"lmi"`` (LMI optimum) or ``"suboptimal"`` (certified, but the bracket
        could not be closed, or the continuation was cut by a limit while gamma
        was still falling: gamma may exceed the optimum by more than ``gamma_tol``).
    notes : tuple of str
        Decisions taken on the way (fallbacks, cross-check outcomes).
    """

    K: ct.StateSpace
    gamma: float
    closed_loop: ct.StateSpace
    shift: float
    history: tuple[tuple[float, bool], ...]
    diagnostics: MappingProxyType = field(repr=False)
    method: str
    achieved: float = float("nan")
    status: str = "optimal"
    notes: tuple[str, ...] = ()


def _check_options(method, gamma_tol, gamma_min, gamma_max):
    if not isinstance(method, str) or method not in _METHODS:
        raise RobustInputError(f"method must be 'riccati', 'slycot' or 'lmi', got {method!r}")
    if isinstance(gamma_tol, bool) or not isinstance(gamma_tol, int | float | np.floating):
        raise RobustTypeError(f"gamma_tol must be a float in (0, 1), got {gamma_tol!r}")
    if not (np.isfinite(gamma_tol) and 0 < gamma_tol < 1):
        raise RobustInputError(f"gamma_tol must be in (0, 1), got {gamma_tol}")
    out = []
    for name, v in (("gamma_min", gamma_min), ("gamma_max", gamma_max)):
        if v is None:
            out.append(None)
            continue
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise RobustTypeError(f"{name} must be a float > 0 or None, got {v!r}")
        v = float(v)
        if not (np.isfinite(v) and v > 0):
            raise RobustInputError(f"{name} must be finite and > 0, got {v}")
        out.append(v)
    if out[0] is not None and out[1] is not None and out[0] >= out[1]:
        raise RobustInputError(
            f"gamma_min = {out[0]:.6g} must be below gamma_max = {out[1]:.6g} "
            "(gamma_min: a known infeasible level, gamma_max: a known feasible one)"
        )
    return out


def _plant(P, nmeas, ncont):
    pd = as_generalized_plant(P, nmeas, ncont, stabilizable=True)
    if pd.a.shape[0] == 0:
        raise HinfAssumptionError(
            "P has no states (a static plant): hinfsyn needs a dynamic plant; for a static "
            "P the optimal K is a constant gain (a Parrott problem on D)",
            assumption="states",
        )
    return pd


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------
@one_blas_thread()  # many small Riccati, Schur and norm problems: a second BLAS thread only spins
def hinfsyn(
    P,
    nmeas: int | None = None,
    ncont: int | None = None,
    *,
    gamma_tol: float = 1e-3,
    gamma_min: float | None = None,
    gamma_max: float | None = None,
    shift: float | None = None,
    method: str = "riccati",
    balance: bool = True,
    regularize: bool = True,
    lmi_options: Mapping[str, Any] | None = None,
) -> HinfResult:
    """gamma-optimal H-infinity output-feedback controller (continuous time).

    Parameters
    ----------
    P : control.StateSpace, control.TransferFunction or GeneralizedPlant
        Inputs ``[w, u]``, outputs ``[z, y]`` (u, y last).
    nmeas, ncont : int
        Number of measurements y and controls u (a GeneralizedPlant's own if
        omitted; they must agree with it if given).
    gamma_tol : float
        Relative width of the final gamma bracket (bisection on log gamma).
    gamma_min, gamma_max : float, optional
        Known infeasible lower / feasible upper bound (otherwise searched);
        ``0 < gamma_min < gamma_max``.
    shift : float or None
        eps for imaginary-axis poles of A (None: unshifted first, the automatic
        shift as a fallback; 0: never shift; > 0: always this shift).
    method : {"riccati", "slycot", "lmi"}
        Fixed-gamma solver: own two-Riccati formulas, SLICOT SB10FD, or the LMI
        formulation (needs cvxpy, ``pip install 'muarc[lmi]'``).
    balance : bool
        Balance the state coordinates (SLICOT TB01ID) before solving.
    regularize : bool
        Solve singular problems by epsilon-regularisation (default); False
        raises :class:`HinfAssumptionError` for them.
    lmi_options : mapping, optional
        Keyword arguments of ``hinf_lmi_synthesis`` (``solver``, ``tol``).

    Returns
    -------
    HinfResult
        ``gamma`` certified on ``closed_loop`` (``achieved <= gamma``).

    Raises
    ------
    RobustTypeError, PartitionError, TimeBaseError, HinfAssumptionError
        Bad plant, partition or options (before any Riccati solve); singular
        problem with ``regularize=False``; unstabilisable / undetectable plant.
    HinfInfeasibleError
        ``gamma_max`` given and infeasible, or no feasible gamma below 1e12 x start.
    HinfNumericalError
        No certified controller could be found.

    Examples
    --------
    >>> import control as ct
    >>> G0 = ct.tf([1], [1, 11, 10])
    >>> P = ct.augw(ct.ss(G0), ct.tf([0.5, 1], [1, 0.01]), ct.tf([0.1], [1]),
    ...             ct.tf([1, 1], [0.01, 10]))
    >>> r = hinfsyn(P, 1, 1)
    >>> round(r.gamma, 2), r.achieved <= r.gamma, r.status
    (1.35, True, 'optimal')
    """
    t0 = time.perf_counter()
    gmin, gmax = _check_options(method, gamma_tol, gamma_min, gamma_max)
    pd = _plant(P, nmeas, ncont)
    orig, ny, nu = pd.arrays, pd.nmeas, pd.ncont
    history: list[tuple[float, bool]] = []
    notes: list[str] = []
    diag: dict[str, Any] = {}
    if method == "lmi":
        cand = lmi_solve(orig, ny, nu, gmax, lmi_options, notes, strict=True)
    else:
        defects = regularity_defects(*orig, ny, nu, balance)
        if defects and not regularize:
            raise defects[0]
        if defects:
            cand = _singular_solve(orig, ny, nu, defects, method, shift, balance, gamma_tol,
                                   gmin, gmax, lmi_options, history, notes, diag)  # fmt: skip
        else:
            cand = regular_solve(orig, orig, ny, nu, method, shift, balance, gamma_tol, gmin,
                                  gmax, history, notes)  # fmt: skip
    _certify(cand, gamma_tol, notes)
    cl = cand.cert.arrays
    diag.update(
        {
            "lower_bound": float(cand.bound),
            "parrott_bound": cand.parrott,
            "n_tests": len(history),
            "time_s": time.perf_counter() - t0,
            "cl_max_real_pole": cand.cert.max_real_pole,
            "peak_omega": cand.cert.peak_omega,
            "norm_spread": cand.cert.spread,
            "shifted_poles": cand.shifted,
            "balanced": bool(balance),
            "solver": cand.solver,
            **cand.info,
        }
    )
    return HinfResult(
        K=ct.ss(*cand.kk),
        gamma=float(cand.level),
        closed_loop=ct.ss(*cl),
        shift=cand.shift,
        history=tuple(history),
        diagnostics=MappingProxyType(diag),
        method=method,
        achieved=float(cand.cert.achieved),
        status=cand.status,
        notes=tuple(notes),
    )


def _singular_solve(orig, ny, nu, defects, method, shift, balance, gamma_tol, gmin, gmax,
                    lmi_options, history, notes, diag):  # fmt: skip
    """A problem failing a regularity test: direct attempt, epsilon-regularisation, LMI."""
    cand = attempt = None
    if all(e.assumption.startswith("jw_zero") for e in defects):
        # the imaginary-axis-zero tests are tolerance based: a nearly singular
        # problem (e.g. a D-scale with a zero near s = 0) may still be solved
        # directly; keep that answer if its bracket closes
        try:
            attempt = regular_solve(orig, orig, ny, nu, method, shift, balance, gamma_tol,
                                    gmin, gmax, history, notes, check_jw=False)  # fmt: skip
            if attempt.status == "optimal":
                cand = attempt
                notes.append(f"nearly singular ({defects[0]}): solved without regularising")
        except (*NUMERIC_ERRORS, HinfAssumptionError):
            pass
    if cand is None:
        cand = regularized_solve(orig, ny, nu, defects, method, shift, balance, gamma_tol,
                                 gmin, gmax, history, notes, diag)  # fmt: skip
        if (
            attempt is not None
            and attempt.cert.stable
            and (cand is None or attempt.level < cand.level)
        ):
            notes.append(
                f"kept the direct attempt (level {attempt.level:.6g}) over the regularised design"
            )
            cand = attempt
        if cand is None:
            cand = lmi_solve(orig, ny, nu, gmax, lmi_options, notes, strict=False)
        if cand is None:
            raise HinfNumericalError(
                f"singular problem ({defects[0]}): the epsilon-regularisation gave no "
                "certified controller and the LMI fallback is unavailable; "
                f"{' | '.join(notes[-2:])}"
            )
    return cand


def _certify(cand, gamma_tol: float, notes: list[str]) -> None:
    """Refuse an unstable loop; re-read the loop's peak and raise the level to it if above."""
    if not cand.cert.stable:
        raise HinfNumericalError(
            f"controller at gamma = {cand.level:.6g} leaves the closed loop unstable "
            f"(max Re pole {cand.cert.max_real_pole:.3g}); shift = {cand.shift:.3g}"
        )
    # the candidate's certificate is of its loop on the original plant: only the
    # refined re-reading of a disputed peak is left to do
    cert = refine_certificate(cand.cert)
    if cert.stable and cert.achieved > cand.level:
        # the refined reading of the loop's peak is above the level: the level is the
        # loop's norm (a gamma bounds the loop it is returned with)
        if cert.achieved > cand.level * (1 + CERT_RTOL):
            notes.append(
                f"the loop's peak re-read accurately ({cert.achieved:.8g}) is above the level "
                f"{cand.level:.8g} (AB13DD read {cand.cert.achieved:.8g}); gamma raised to it"
            )
        if cand.status == "optimal" and cert.achieved > cand.level * (1 + gamma_tol):
            cand.status = "suboptimal"
        cand.level = cert.achieved
    if cert.stable:
        cand.cert = cert
    if cand.cert.spread > 1e-6:
        notes.append(
            f"the returned loop is badly conditioned: its frequency response at the peak "
            f"differs from the norm by {cand.cert.spread:.1e} (relative), so achieved is "
            "only known to about that"
        )


def hinf_fixed_gamma(
    P,
    nmeas: int | None,
    ncont: int | None,
    gamma: float,
    *,
    method: str = "riccati",
    shift: float | None = None,
    balance: bool = True,
    regularize: bool = True,
) -> ct.StateSpace:
    """H-infinity controller with ``||Fl(P, K)||_inf < gamma``, certified.

    Parameters
    ----------
    P, nmeas, ncont, method, shift, balance, regularize
        As for :func:`hinfsyn` (``method`` ``"riccati"`` or ``"slycot"``).
    gamma : float
        The bound (> 0).

    Returns
    -------
    control.StateSpace
        ``u = K y``; its loop on the original plant is stable with norm below
        ``gamma (1 + 1e-6)``.

    Raises
    ------
    HinfInfeasibleError
        If no certified stabilising controller achieves ``gamma`` (``.reason``
        says which test failed).
    HinfAssumptionError
        If a standing assumption is violated.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> K = hinf_fixed_gamma(P, 1, 1, 3.0)
    >>> K.nstates
    1
    """
    if isinstance(gamma, bool) or not isinstance(gamma, int | float | np.integer | np.floating):
        raise RobustTypeError(f"gamma must be a float > 0, got {gamma!r}")
    gamma = float(gamma)
    if not np.isfinite(gamma) or gamma <= 0:
        raise RobustInputError(f"gamma must be finite and > 0, got {gamma}")
    if method not in ("riccati", "slycot"):
        raise RobustInputError(f"method must be 'riccati' or 'slycot', got {method!r}")
    pd = _plant(P, nmeas, ncont)
    orig, ny, nu = pd.arrays, pd.nmeas, pd.ncont
    defects = regularity_defects(*orig, ny, nu, balance)
    if defects and not regularize:
        raise defects[0]
    shifts = (0.0, None) if shift is None else (shift,)
    if defects:
        reg, bal = plan_regularization(orig, ny, nu, defects)
        problems = [(augment(bal, ny, nu, reg, rel), sh) for rel in EPS_SCHEDULE for sh in shifts]
    else:
        problems = [(orig, sh) for sh in shifts]
    reason = ""
    for syn, sh in problems:
        try:
            pr = prepare_problem(syn, ny, nu, sh, balance)
        except HinfAssumptionError as exc:
            reason = str(exc)
            continue
        if sh is None and pr.shift == 0.0:
            continue  # no imaginary-axis poles: the unshifted problem was tried already
        for m in (method, "slycot") if method == "riccati" else (method,):
            ok, why, kk, _ = solver(pr, m)(gamma)
            if not ok:
                reason = reason or why
                continue
            cert = certify_loop(orig, kk, ny, nu)
            if cert.within(gamma, CERT_RTOL):
                return ct.ss(*kk)
            reason = reason or (
                f"{m} controller's loop on the original plant: stable={cert.stable}, "
                f"norm {cert.achieved:.6g}"
            )
    raise HinfInfeasibleError(f"gamma = {gamma:.6g} infeasible: {reason}", gamma, reason)
