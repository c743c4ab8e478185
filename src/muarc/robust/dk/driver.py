"""The one D-K loop: K-step, analysis, scaling fit, with a pluggable scaling step.

:func:`dk_iterate` is shared by :func:`muarc.robust.dk.musyn.musyn` (complex D,
:class:`muarc.robust.dk.steps.ComplexDStep`) and :func:`muarc.uncertain.musyn`
(D,G for real parameters, :class:`muarc.robust.dk.steps.DGStep`).  Iteration k:

1. K-step: H∞ synthesis (:func:`muarc.robust.hinf.hinfsyn.hinfsyn`, or a user
   ``synthesis``) on the plant scaled by each candidate fit of iteration k−1
   (the unscaled plant first); stabilising controllers only;
2. analysis: the step's μ upper bound of the true closed loop Fl(P, K) on the
   grid for every candidate controller; the lowest peak is kept;
3. fits: the step's rational scalings of that analysis (the next candidates);
   with several candidates, a label whose candidate was more than
   ``step.dominance`` times worse than the winner is not fitted again (each
   candidate costs an H∞ synthesis; the loser of a clear contest rarely wins
   the next one).

If no K-step succeeds on a candidate, the step may offer lower-order refits
of the same analysis.  μ is not monotone in k, so the iterate with the lowest
peak is returned.  Stopping rule: the best peak has not improved by more than
``tol`` (relative) over the last ``patience`` iterations — D-K progress is
often slow and uneven (a few iterations of < 0.1 % between larger steps), so a
single small step is no evidence of convergence.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from muarc.errors import MuarcError
from muarc.robust.closed_loop import lft
from muarc.robust.dk.steps import DKAnalysis
from muarc.robust.errors import HinfInfeasibleError, RobustError, RobustInputError
from muarc.robust.freqresp import closed_loop_response, freqresp_arrays
from muarc.robust.genplant import ss_arrays
from muarc.robust.plant_check import as_controller

__all__ = ["DKIterate", "DKRun", "MusynInputError", "check_dk_options", "dk_iterate"]


class MusynInputError(RobustInputError):
    """Bad arguments to D-K iteration (grid, options, non-finite data)."""


@dataclass(frozen=True, eq=False)
class DKIterate:
    """One D-K iteration (the kept candidate).

    Attributes
    ----------
    iteration : int
        1-based.
    label : str
        Candidate fit the K-step used (``"none"``: unscaled plant,
        ``"previous"``: the previous controller was kept).
    gamma : float
        H∞ norm of the K-step on its scaled plant.
    K : control.StateSpace
    analysis : DKAnalysis
        The step's analysis of Fl(P, K) on the grid.
    M : numpy.ndarray
        Closed-loop response (nw, nz, nw_in).
    lower : float
        Lower bound of the peak from the step (NaN if not computed).
    fit_used : object
        Scaling of the K-step's plant (None: unscaled).
    fits : tuple of (str, object)
        Candidate fits made after this analysis (for the next K-step).
    candidates : tuple of (str, float)
        (label, μ peak) of every candidate analysed.
    time_k, time_mu, time_fit : float
        Wall time (s) of the K-step(s), the analyses and the fits.
    """

    iteration: int
    label: str
    gamma: float
    K: ct.StateSpace
    analysis: DKAnalysis
    M: np.ndarray
    lower: float
    fit_used: Any
    fits: tuple[tuple[str, Any], ...]
    candidates: tuple[tuple[str, float], ...]
    time_k: float
    time_mu: float
    time_fit: float

    @property
    def mu_peak(self) -> float:
        """Peak of the μ upper bound over the grid."""
        return self.analysis.peak


@dataclass(frozen=True, eq=False)
class DKRun:
    """Result of :func:`dk_iterate`: all iterates, the best one, why it stopped."""

    history: tuple[DKIterate, ...]
    best: DKIterate
    status: str
    message: str


def _number(v, name: str, lo: float, hi: float | None = None, open_lo: bool = False) -> float:
    rng = f"in ({lo}, {hi})" if hi is not None else (f"> {lo}" if open_lo else f">= {lo}")
    if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
        raise MusynInputError(f"{name} must be a finite number {rng}, found {v!r}")
    ok = np.isfinite(v) and (v > lo if open_lo else v >= lo) and (hi is None or v < hi)
    if not ok:
        raise MusynInputError(f"{name} must be finite and {rng}, found {v!r}")
    return float(v)


def check_int(value, name: str, lo: int, hi: int | None = None) -> int:
    """``value`` as an int in [lo, hi], else :class:`MusynInputError`.

    Examples
    --------
    >>> check_int(3, "max_iter", 1)
    3
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise MusynInputError(f"{name} must be an integer >= {lo}, found {value!r}")
    if value < lo or (hi is not None and value > hi):
        rng = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise MusynInputError(f"{name} must be an integer {rng}, found {value!r}")
    return int(value)


def check_dk_options(max_iter, tol, gamma_tol, patience) -> tuple[int, float, float, int]:
    """The options every D-K entry shares, checked once.

    Examples
    --------
    >>> check_dk_options(10, 5e-3, 1e-3, 3)
    (10, 0.005, 0.001, 3)
    >>> check_dk_options(10, -1.0, 1e-3, 3)
    Traceback (most recent call last):
    ...
    muarc.robust.dk.driver.MusynInputError: tol must be finite and >= 0.0, found -1.0
    """
    max_iter = check_int(max_iter, "max_iter", 1)
    patience = check_int(patience, "patience", 1)
    tol = _number(tol, "tol", 0.0)
    if isinstance(gamma_tol, bool) or not (
        isinstance(gamma_tol, int | float | np.floating) and np.isfinite(gamma_tol)
        and 0 < gamma_tol < 1
    ):  # fmt: skip
        raise MusynInputError(f"gamma_tol must be in (0, 1), found {gamma_tol!r}")
    return max_iter, tol, float(gamma_tol), patience


def _call_synthesis(synthesis, p_scaled, nmeas, ncont):
    out = synthesis(p_scaled, nmeas, ncont)
    if not (isinstance(out, tuple | list) and len(out) == 2):
        raise MusynInputError(
            "synthesis(P, nmeas, ncont) must return a pair (K, gamma), returned "
            f"{type(out).__name__}"
        )
    K, gamma = out
    try:
        K, _ = as_controller(K, nmeas, ncont, name="the K returned by synthesis")
        gamma = float(gamma)
    except (RobustError, TypeError, ValueError) as exc:
        raise MusynInputError(f"synthesis returned an unusable (K, gamma): {exc}") from None
    return K, gamma


def _hinf_candidates(
    sys: ct.StateSpace, nmeas: int, ncont: int, gamma_tol: float, bound: float | None = None
) -> list[tuple[ct.StateSpace, float]]:
    """K-step candidates from :func:`muarc.robust.hinf.hinfsyn.hinfsyn` (certified gammas).

    The default (own two-Riccati) solver first; SLICOT SB10FD too when it
    fails, or when its gamma exceeds ``1.02 x bound`` (``bound``: the
    D-scaled peak of the previous controller, a level known to be reachable
    up to off-grid peaks): on numerically hard scaled plants the two
    solvers' feasibility tests can disagree, and the better loop is picked.
    """
    from muarc.robust.hinf.hinfsyn import hinfsyn

    errors = (MuarcError, np.linalg.LinAlgError, ValueError, ArithmeticError)
    out = []
    for kw in ({}, {"method": "slycot"}):
        try:
            res = hinfsyn(sys, nmeas, ncont, gamma_tol=gamma_tol, **kw)
        except errors:
            continue
        if not np.all(np.isfinite(ss_arrays(res.K)[0])):
            continue  # a blown-up controller: the other solver
        out.append((res.K, float(res.gamma)))
        if bound is None or res.gamma <= 1.02 * bound:
            break
    return out


class _Loop:
    """The plant on the grid: K-steps, stability, closed-loop responses."""

    def __init__(self, sys, nmeas, ncont, step, omega, gamma_tol, synthesis):
        self.sys, self.nmeas, self.ncont, self.step = sys, nmeas, ncont, step
        self.omega, self.gamma_tol, self.synthesis = omega, gamma_tol, synthesis
        self.p_resp = freqresp_arrays(*ss_arrays(sys), omega)

    def stable(self, K) -> bool:
        if not np.all(np.isfinite(ss_arrays(K)[0])):
            return False
        a = ss_arrays(lft(self.sys, K, self.nmeas, self.ncont))[0]
        return a.size == 0 or float(np.max(np.linalg.eigvals(a).real)) < 0.0

    def kstep(self, fit, bound) -> list[tuple[ct.StateSpace, float]]:
        """Stabilising controllers for the plant scaled by ``fit`` (None: unscaled)."""
        ps = self.sys if fit is None else self.step.scale(self.sys, fit, self.nmeas, self.ncont)
        if self.synthesis is None:
            cands = _hinf_candidates(ps, self.nmeas, self.ncont, self.gamma_tol, bound)
        else:
            cands = [_call_synthesis(self.synthesis, ps, self.nmeas, self.ncont)]
        return [(K, g) for K, g in cands if self.stable(K)]

    def response(self, K) -> np.ndarray:
        k_resp = freqresp_arrays(*ss_arrays(K), self.omega)
        return closed_loop_response(self.p_resp, k_resp, self.nmeas, self.ncont)


def _design(loop: _Loop, fits, prev: DKIterate | None, it: int, notes: list[str]):
    """K-step on every candidate fit: ([(label, fit, K, gamma)], refitted); lower-order
    refits of the previous analysis if none succeeds."""
    step = loop.step
    out = []
    for label, fit in fits:
        out += [(label, fit, K, g) for K, g in loop.kstep(fit, step.bound(fit))]
    if out or prev is None or not fits or fits[0][1] is None:
        return out, False
    # numerically hard scaled plant (e.g. a fitted zero far above the grid next to a
    # slow pole): the step's lower-order refits of the same analysis
    label, fit = fits[0]
    for order, refit in step.refits(fit, prev.analysis, prev.M):
        got = loop.kstep(refit, None)
        if got:
            notes.append(f"iteration {it}: K-step failed with D order {max(fit.orders)}; "
                         f"D refitted with order {order}")  # fmt: skip
            return [(label, refit, K, g) for K, g in got], True
    return out, False


def _score(loop: _Loop, designed, prev: DKIterate | None, refitted: bool):
    """(analysis, M, label, fit, K, gamma) of the candidate with the lowest μ peak."""
    scored = []
    for label, fit, K, gamma in designed:
        M = loop.response(K)
        if np.all(np.isfinite(M)):
            scored.append((loop.step.analyse(M), M, label, fit, K, gamma))
    if prev is not None and loop.step.keep_previous and prev.fits and not refitted:
        # the previous controller reaches ~its fitted-D peak on the new D: a K-step
        # that does worse on the grid is not taken (a refitted D has no such bound)
        bound = loop.step.bound(prev.fits[0][1])
        gamma = prev.gamma if bound is None else float(bound)
        scored.append((prev.analysis, prev.M, "previous", prev.fits[0][1], prev.K, gamma))
    # stable sort: on a tie the new controller wins over the previous one
    scored.sort(key=lambda r: r[0].peak)
    return scored


def _contenders(scored: list, ratio: float | None, kept: frozenset | None):
    """Labels still fitted: those of ``kept`` (None: all) within ``ratio`` x the winner's
    peak when this iteration compared several candidates."""
    if ratio is None or len(scored) < 2:
        return kept
    top = scored[0][0].peak
    near = frozenset(r[2] for r in scored if r[0].peak <= ratio * top)
    return near if kept is None else near & kept


def _converged(bests: list[float], tol: float, patience: int) -> bool:
    """Best peak improved by <= tol (relative) over the last ``patience`` iterations."""
    if len(bests) <= patience:
        return False
    old = bests[-1 - patience]
    return old - bests[-1] <= tol * old


def dk_iterate(
    sys: ct.StateSpace,
    nmeas: int,
    ncont: int,
    step,
    omega: np.ndarray,
    *,
    max_iter: int,
    tol: float,
    patience: int,
    gamma_tol: float,
    synthesis: Callable | None = None,
    initial=None,
    on_iteration: Callable[[DKIterate], None] | None = None,
) -> DKRun:
    """D-K iteration on a checked plant (see the module docstring).

    Parameters
    ----------
    sys : control.StateSpace
        Generalised plant, inputs ``[w, u]``, outputs ``[z, y]`` (checked).
    nmeas, ncont : int
        Measurements and controls.
    step : ComplexDStep or DGStep
        The scaling step (:mod:`muarc.robust.dk.steps`).
    omega : numpy.ndarray
        Grid (rad/s), checked.
    max_iter, tol, patience, gamma_tol :
        Checked options (:func:`check_dk_options`).
    synthesis : callable, optional
        ``synthesis(P, nmeas, ncont) -> (K, gamma)`` instead of ``hinfsyn``.
    initial : object, optional
        Scaling of the first K-step (warm start; None: unscaled plant).
    on_iteration : callable, optional
        Called with each :class:`DKIterate`.

    Returns
    -------
    DKRun

    Raises
    ------
    HinfInfeasibleError
        No stabilising controller from the first K-step.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dk.steps import ComplexDStep
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> w = np.geomspace(0.1, 10.0, 10)
    >>> step = ComplexDStep(BlockStructure.from_matlab([[1, 1], [1, 1]]), w, 0, 0, 0.0)
    >>> run = dk_iterate(P, 1, 1, step, w, max_iter=3, tol=0.0, patience=3, gamma_tol=1e-3)
    >>> round(run.best.mu_peak, 4), run.status, [h.label for h in run.history]
    (2.7323, 'max_iter', ['none', 'd', 'd'])
    """
    loop = _Loop(sys, nmeas, ncont, step, omega, gamma_tol, synthesis)
    fits: tuple = (("none", None),) if initial is None else (("initial", initial),)
    history: list[DKIterate] = []
    bests: list[float] = []
    notes: list[str] = []
    status, prev, best, kept = "max_iter", None, None, None
    for it in range(1, max_iter + 1):
        t0 = time.perf_counter()
        designed, refitted = _design(loop, fits, prev, it, notes)
        t1 = time.perf_counter()
        scored = _score(loop, designed, prev, refitted)
        if not scored or (not designed and not step.keep_previous):
            if best is None:
                what = "unscaled plant" if initial is None else "warm-start scaled plant"
                raise HinfInfeasibleError(f"no stabilising H-inf controller found for the {what}")
            status = "kstep_failed"
            notes.append(f"iteration {it}: no stabilising controller from the K-step")
            break
        if not designed:
            notes.append(f"iteration {it}: no stabilising controller from the K-step; "
                         "the previous controller is kept")  # fmt: skip
        an, M, label, fit, K, gamma = scored[0]
        lower = step.lower(an, M)
        bests.append(an.peak if not bests else min(bests[-1], an.peak))
        done = it == max_iter
        if label == "previous" or _converged(bests, tol, patience):
            # "previous": nothing better from this D, and the next D would be the same
            status, done = "converged", True
        new_best = best is None or an.peak < best.mu_peak
        t2 = time.perf_counter()
        if not done or (step.fit_best and new_best):
            kept = _contenders(scored, getattr(step, "dominance", None), kept)
            # the contenders, the scaling this K was designed with and the winning
            # candidate: each step takes what its candidates need
            fits = tuple(step.fit(an, M, labels=kept, used=fit, label=label))
        elif label != "previous":
            fits = ()
        t3 = time.perf_counter()
        rec = DKIterate(it, label, float(gamma), K, an, M, lower, fit, fits,
                        tuple((r[2], r[0].peak) for r in scored), t1 - t0, t2 - t1,
                        t3 - t2)  # fmt: skip
        history.append(rec)
        if on_iteration is not None:
            on_iteration(rec)
        if new_best:
            best = rec
        prev = rec
        if done:
            break
    return DKRun(tuple(history), best, status, "; ".join(notes))
