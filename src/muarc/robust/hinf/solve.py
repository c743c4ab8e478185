"""Candidate answers of :func:`muarc.robust.hinf.hinfsyn.hinfsyn`: each route, certified.

- regular problems: gamma search with the own two-Riccati test (fast path) or
  SLICOT SB10FD, a jw-shift fallback and one SLICOT cross-check at the
  infeasible end of the bracket (:func:`regular_solve`);
- singular problems: epsilon-regularisation with continuation
  (:func:`regularized_solve`);
- the LMI route (:func:`lmi_solve`, optional :mod:`muarc.robust.hinf.lmi`).

Every candidate carries the certificate of its loop on the original plant
(:class:`muarc.robust.hinf.certify.LoopCertificate`); numpy in, numpy out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from muarc.robust.errors import HinfAssumptionError, HinfInfeasibleError, HinfNumericalError
from muarc.robust.hinf.certify import LoopCertificate, certify_loop
from muarc.robust.hinf.regularize import EPS_SCHEDULE, augment, freq_scale, plan_regularization
from muarc.robust.hinf.riccati_solver import (
    HinfProblem,
    prepare_problem,
    riccati_controller,
    riccati_test,
    slycot_solve,
)
from muarc.robust.hinf.search import SearchOutcome, gamma_search
from muarc.robust.norms import _ab13dd

__all__ = [
    "NUMERIC_ERRORS",
    "Candidate",
    "lmi_solve",
    "regular_solve",
    "regularized_solve",
    "solver",
]

NUMERIC_ERRORS = (HinfInfeasibleError, HinfNumericalError, np.linalg.LinAlgError, ArithmeticError)
_NUMERIC = NUMERIC_ERRORS
#: relative norm-evaluation spread above which a regularised step's loop is not kept
_SPREAD_LIMIT = 1e-4
#: relative epsilons above the schedule, tried when its first step is the best
_EPS_UP = (1e-1, 1.0)


@dataclass
class Candidate:
    """One certified candidate answer."""

    level: float
    kk: tuple
    cert: LoopCertificate
    lo: float
    solver: str
    status: str
    shift: float = 0.0
    shifted: tuple = ()
    parrott: float = 0.0
    info: dict = field(default_factory=dict)
    floor: float = 0.0
    #: reported lower bound of the original plant's optimal gamma (<= level)
    bound: float = 0.0


# ---------------------------------------------------------------------------
# fixed-gamma solvers
# ---------------------------------------------------------------------------
def solver(pr: HinfProblem, method: str):
    """``solve(gamma) -> (ok, reason, kk, info)`` for one method on a prepared problem.

    Parameters
    ----------
    pr : HinfProblem
        Prepared problem.
    method : str
        ``"riccati"``, ``"slycot"`` or ``"both"``.

    Returns
    -------
    callable

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import prepare_problem
    >>> from muarc.robust.hinf.solve import solver
    >>> P = ss_arrays(ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                     [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]))
    >>> solve = solver(prepare_problem(P, 1, 1, 0.0, True), "riccati")
    >>> solve(3.0)[0], solve(2.0)[0]
    (True, False)
    """

    def ric(g):
        ok, why, dat = riccati_test(pr, g)
        if not ok:
            return False, why, None, None
        try:
            kk = riccati_controller(pr, g, dat)
        except np.linalg.LinAlgError as exc:
            return False, f"controller formula: {exc}", None, None
        return True, "", kk, {"rho_xy": dat["rho"]}

    def sly(g):
        ok, why, kk = slycot_solve(pr, g)
        return ok, why, kk, {}

    def both(g):
        out = ric(g)
        return out if out[0] else sly(g)

    return {"riccati": ric, "slycot": sly, "both": both}[method]


# ---------------------------------------------------------------------------
# regular problems
# ---------------------------------------------------------------------------
def _tests_were_wrong(out: SearchOutcome, gamma_tol: float, floor: float) -> bool:
    """The loop reaches less than a level the fixed-gamma tests rejected (``lo`` at the
    resolution floor is no rejection: the floor is a limit, not a test)."""
    return (
        out.cert.stable
        and out.lo > floor * (1 + 1e-9)
        and out.cert.achieved < out.lo * (1 - gamma_tol)
    )


def _cand_from(out: SearchOutcome, pr: HinfProblem, gamma_tol: float, notes,
               floor: float = 0.0) -> Candidate:  # fmt: skip
    status = "optimal" if out.good(gamma_tol) else "suboptimal"
    level, bound = out.level, out.lo
    if pr.shift > 0 or bound <= floor * (1 + 1e-9) or _tests_were_wrong(out, gamma_tol, floor):
        # the bracket's lower end is no infeasibility certificate for the original plant:
        # a jw-shifted plant's (another plant), a resolution floor (a limit, not a test),
        # or a level the returned loop itself beats (the tests' verdicts there were
        # false); what is left is the Parrott bound (no loop's gain at infinite frequency
        # is below it, Zhou, Doyle & Glover 1996, Thm. 17.1)
        bound = pr.parrott
    if _tests_were_wrong(out, gamma_tol, floor):
        # the returned loop itself reaches a level the fixed-gamma tests rejected: those
        # verdicts were false; the loop's own norm is the certified level
        notes.append(
            f"{out.solver}: the tests rejected gamma = {out.lo:.6g} but the loop at "
            f"{out.hi:.6g} reaches {out.cert.achieved:.6g}; gamma set to that norm"
        )
        level, status = out.cert.achieved, "suboptimal"
    return Candidate(level, out.kk, out.cert, out.lo, out.solver, status, pr.shift, pr.shifted,
                     pr.parrott, dict(out.info), bound=min(bound, level))  # fmt: skip


_S11_CACHE: dict[tuple, float] = {}


def _p11_scale(orig, ny: int, nu: int) -> float:
    """:func:`freq_scale` of P11 of ``orig``, kept per plant: every search of one
    synthesis (each epsilon, shift and solver) asks for that of the same plant."""
    key = (ny, nu, *((m.shape, m.dtype.str, m.tobytes()) for m in orig))
    if key not in _S11_CACHE:
        if len(_S11_CACHE) >= 16:
            _S11_CACHE.clear()
        nw, nz = orig[1].shape[1] - nu, orig[2].shape[0] - ny
        _S11_CACHE[key] = freq_scale(orig[0], orig[1][:, :nw], orig[2][:nz], orig[3][:nz, :nw])
    return _S11_CACHE[key]


def _search(pr, method, orig, ny, nu, gamma_tol, gmin, gmax, history, notes, walk=10.0,
            max_up=1e12):  # fmt: skip
    lo = max(pr.parrott, gmin or 0.0)
    s11 = _p11_scale(orig, ny, nu)
    out = gamma_search(
        solver(pr, method), orig, ny, nu, name=method, lo=lo, gamma_max=gmax,
        gamma_tol=gamma_tol, verify_norm=method != "riccati", history=history,
        floor=1e-9 * s11, walk=walk, max_up=max_up,
    )  # fmt: skip
    notes.extend(out.notes)
    if method != "both" and _tests_were_wrong(out, gamma_tol, 1e-9 * s11):
        # the returned loop reaches a level the fixed-gamma tests rejected: those verdicts
        # were false, so the bracket is not one; search again below that loop's norm with
        # both solvers (own test, then SLICOT SB10FD)
        g0 = out.cert.achieved * (1 + 10 * gamma_tol)
        notes.append(
            f"{method}: the tests rejected gamma = {out.lo:.6g} but the loop at {out.hi:.6g} "
            f"reaches {out.cert.achieved:.6g}; searched again below {g0:.6g} with both solvers"
        )
        try:
            out2 = gamma_search(
                solver(pr, "both"), orig, ny, nu, name="both", lo=max(pr.parrott, gmin or 0.0),
                gamma_max=g0, gamma_tol=gamma_tol, verify_norm=True, history=history,
                floor=1e-9 * s11, walk=1.0 + max(50 * gamma_tol, 0.05), max_up=max_up,
            )  # fmt: skip
            notes.extend(out2.notes)
            if out2.level < out.level:
                out = out2
        except _NUMERIC:
            pass
    c = _cand_from(out, pr, gamma_tol, notes, 1e-9 * s11)
    c.floor = 1e-9 * s11
    return c


def _attempt(pr, method, orig, ny, nu, gamma_tol, gmin, gmax, history, notes, walk, max_up):
    """Search with ``method``; a failed riccati search is retried with SLICOT SB10FD."""
    try:
        return _search(pr, method, orig, ny, nu, gamma_tol, gmin, gmax, history, notes, walk,
                       max_up)  # fmt: skip
    except _NUMERIC as exc:
        if method != "riccati":
            raise
        notes.append(f"riccati search failed ({exc}); SLICOT SB10FD search instead")
        try:
            return _search(pr, "slycot", orig, ny, nu, gamma_tol, gmin, gmax, history, notes,
                           walk, max_up)  # fmt: skip
        except _NUMERIC:
            raise exc from None


def regular_solve(syn, orig, ny, nu, method, shift, balance, gamma_tol, gmin, gmax, history,
                  notes, walk=10.0, check_jw=True) -> Candidate:  # fmt: skip
    """Best certified candidate for a regular problem (synthesis on ``syn``).

    ``shift=None``: the unshifted plant first; the jw-shifted design (if A has
    imaginary-axis poles) only when that search fails or its bracket does not
    close, and the better certified of the two is kept.  A shifted design's
    gamma is that of the shifted plant, which can be more than ``gamma_tol``
    above the original's optimum.  ``check_jw=False``: the imaginary-axis-zero
    tests are skipped (an attempt on a nearly singular problem; the search then
    gives up at 1e8 x its start).

    Parameters
    ----------
    syn, orig : tuple of ndarray
        ``(A, B, C, D)`` of the plant synthesised on and of the original plant.
    ny, nu : int
        Number of measurements and controls.
    method : str
        ``"riccati"`` or ``"slycot"``.
    shift : float or None
        Imaginary-axis pole shift.
    balance : bool
        Balance the states.
    gamma_tol : float
        Relative bracket width.
    gmin, gmax : float or None
        Bounds of the search.
    history, notes : list
        Appended with the search history and notes.
    walk : float
        Upward step factor of the search.
    check_jw : bool
        Test for imaginary-axis zeros.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.solve import regular_solve
    >>> P = ss_arrays(ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                     [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]))
    >>> c = regular_solve(P, P, 1, 1, "riccati", None, True, 1e-3, None, None, [], [])
    >>> round(c.level, 3), c.status
    (2.732, 'optimal')
    """
    max_up = 1e12 if check_jw else 1e8
    args = (orig, ny, nu, gamma_tol, gmin, gmax, history, notes, walk, max_up)
    first = 0.0 if shift is None else shift
    pr = prepare_problem(syn, ny, nu, first, balance, check_jw)
    cands: list[Candidate] = []
    first_error = None
    try:
        cands.append(_attempt(pr, method, *args))
    except _NUMERIC as exc:
        first_error = exc
    if shift is None and not (cands and cands[0].status == "optimal"):
        pr1 = prepare_problem(syn, ny, nu, None, balance, check_jw)
        if pr1.shift > 0:
            c0 = cands[0] if cands else None
            notes.append(
                "unshifted search "
                + (f"did not close its bracket (level {c0.level:.6g})" if c0 else "failed")
                + f"; jw-shifted design (eps = {pr1.shift:.3g}) tried"
            )
            try:
                cands.append(_attempt(pr1, method, *args))
            except _NUMERIC:
                pass
    if not cands:
        raise first_error
    best = min(cands, key=lambda c: c.level)
    # a problem prepared with shift 0 is the unshifted one the cross-check tests on (the
    # jw-zero tests only decide whether it is returned at all)
    pr0 = pr if first == 0.0 else None
    return _cross_check(best, method, syn, orig, ny, nu, balance, gamma_tol, gmin, history,
                        notes, pr0)  # fmt: skip


def _cross_check(best, method, syn, orig, ny, nu, balance, gamma_tol, gmin, history, notes,
                 pr=None) -> Candidate:  # fmt: skip
    """One more test at the infeasible end ``lo`` of the bracket, on the unshifted plant.

    The other solver there (SLICOT SB10FD for the own test and vice versa;
    both after a jw shift, which can cost more than ``gamma_tol``); if it
    certifies a lower level, the search continues below with both solvers.
    ``pr``: that plant already prepared (shift 0), if it is.
    """
    g = best.lo
    if not (g > best.floor and g > best.parrott * (1 + 1e-9) and np.isfinite(best.level)):
        return best
    if pr is None:
        try:
            pr = prepare_problem(syn, ny, nu, 0.0, balance, check_jw=False)
        except HinfAssumptionError:
            return best
    other = "both" if best.shift > 0 else ("slycot" if method == "riccati" else "riccati")
    ok, _, kk, _ = solver(pr, other)(g)
    if not ok:
        return best
    cert = certify_loop(orig, kk, ny, nu)
    if not (cert.stable and max(g, cert.achieved) < best.level * (1 - 0.5 * gamma_tol)):
        return best
    what = "the jw-shifted design" if best.shift > 0 else method
    notes.append(
        f"{what} rejected gamma = {g:.6g} but the unshifted plant's test certifies it (loop "
        f"{cert.achieved:.6g}); searched below with both solvers"
    )
    try:
        c2 = _search(pr, "both", orig, ny, nu, gamma_tol, gmin, g, history, notes)
    except _NUMERIC:
        c2 = Candidate(max(g, cert.achieved), kk, cert, 0.0, "slycot", "suboptimal", 0.0, (),
                   pr.parrott)  # fmt: skip
    if c2.level < best.level:
        notes.append(f"kept that controller: level {c2.level:.6g} < {best.level:.6g}")
        return c2
    return best


# ---------------------------------------------------------------------------
# singular problems
# ---------------------------------------------------------------------------
def _eps_step(aug, orig, ny, nu, method, shift, balance, gamma_tol, gmin, hi, history, notes,
              walk) -> tuple[Candidate | None, str]:  # fmt: skip
    """Certified candidate of one regularised plant, or ``(None, why it failed)``.

    ``hi`` (the previous step's level) is only a start: if it is infeasible for
    this epsilon the search starts afresh.  The imaginary-axis-zero tests are
    tolerance based; at small epsilon the regularising state channels fall
    below their tolerance although the plant is regular by construction, so
    the step is then retried without them (its loop is certified on the
    original plant whatever the tests say).
    """
    why, fallback = "", None
    starts = ((hi, walk), (None, 10.0)) if hi is not None else ((None, 10.0),)
    for check_jw in (True, False):
        for gmax, wk in starts:
            try:
                c = regular_solve(aug, orig, ny, nu, method, shift, balance, gamma_tol, gmin,
                                  gmax, history, notes, wk, check_jw)  # fmt: skip
            except HinfAssumptionError as exc:
                why = str(exc)
                if not exc.assumption.startswith("jw_zero"):
                    return None, why[:200]
                break  # retry without the tolerance-based jw-zero tests
            except _NUMERIC as exc:
                why = str(exc)
                continue
            if c.cert.stable and c.cert.spread <= _SPREAD_LIMIT:
                return c, ""
            if not c.cert.stable:
                why = f"loop unstable (max Re pole {c.cert.max_real_pole:.3g})"
            elif fallback is None or c.cert.spread < fallback.cert.spread:
                fallback = c  # badly conditioned: a fresh start may give a better loop
        else:
            break
    if fallback is not None:
        return fallback, ""
    return None, why[:200]


def _recheck_conditioning(c: Candidate, rel: float, notes) -> bool:
    """Raise ``c.level`` to the equilibrated AB13DD norm of a badly conditioned loop;
    True if the loop is well enough conditioned to continue from."""
    if c.cert.spread <= _SPREAD_LIMIT:
        return True
    # smaller eps, larger gains: this loop's norm evaluations disagree (AC7 of COMPleib at
    # eps = 1e-6: AB13DD 0.03787, with state equilibration as in control.linfnorm 0.04348);
    # its level is the larger of the two
    g2 = _ab13dd(*c.cert.arrays, equil="S", tol=1e-10)[0]
    if np.isfinite(g2) and g2 > c.level:
        notes.append(
            f"eps {rel:.0e}: loop badly conditioned (norm evaluations differ by "
            f"{c.cert.spread:.1e}); level {c.level:.6g} raised to {g2:.6g}"
        )
        c.level = g2
    return False


def _continuation(rels, ctx, trail, best, gamma_tol, notes, prev=None):
    """Walk the relative epsilons ``rels`` while the certified level falls (``prev``:
    the level to beat at the first of them, None: no comparison there).

    Returns ``(best, limit)``: ``limit`` is why the walk was cut while gamma was
    still falling ("" if gamma stopped falling, i.e. the continuation converged).
    """
    hi, first, bad = ctx["gmax"], prev is None, 0
    for rel in rels:
        walk = 10.0 if prev is None else 1.0 + max(50 * gamma_tol, 0.05)
        c, why = _eps_step(ctx["aug"](rel), *ctx["args"], hi, ctx["history"], notes, walk)
        if c is None:
            return best, f"eps {rel:.0e}: no certified controller ({why})"
        good = _recheck_conditioning(c, rel, notes)
        trail.append((rel, c.level, c.cert.achieved))
        # a loop whose norm is not known to working accuracy is kept only if nothing
        # better known is there; the walk goes on (a smaller eps may give a better
        # conditioned loop) but stops after two such steps in a row
        bad = 0 if good else bad + 1
        if (best is None or c.level < best.level) and (
            good or best is None or best.cert.spread > _SPREAD_LIMIT
        ):
            best = c  # fmt: skip
        if bad >= 2:
            return best, f"eps {rel:.0e}: loops badly conditioned (spread {c.cert.spread:.1e})"
        if not first and prev - c.level <= gamma_tol * c.level:
            return best, ""
        if c.level <= ctx["floor"]:
            notes.append(
                f"eps {rel:.0e}: gamma {c.level:.3g} at the resolution floor "
                f"{ctx['floor']:.3g} (1e-9 x |P11|): the infimum is 0 to working accuracy"
            )
            return best, ""
        prev, hi, first = c.level, c.level * (1 + 2 * gamma_tol), False
    return best, f"end of the epsilon schedule ({rels[-1]:.0e})" if rels else ""


def regularized_solve(orig, ny, nu, defects, method, shift, balance, gamma_tol, gmin, gmax,
                       history, notes, diag) -> Candidate | None:  # fmt: skip
    """Best certified candidate over the epsilon continuation of a singular problem.

    The continuation runs down the epsilon schedule while the certified level
    (the loop's norm on the original plant) keeps falling by more than
    ``gamma_tol``, and, if the first epsilon is the best one, up (larger
    epsilons: the loop on the original plant can be better although the
    regularised plant's gamma is larger).  The best certified loop is kept.
    Status ``"regularized"`` if gamma stopped falling (or reached the resolution
    floor ``1e-9 |P11|``: infimum 0), ``"suboptimal"`` if the
    walk down was cut by a limit (no certified controller, a badly conditioned
    loop, the end of the schedule) while gamma was still falling: the gamma is
    then a certified bound, not the infimum.

    Parameters
    ----------
    orig : tuple of ndarray
        ``(A, B, C, D)`` of the singular plant.
    ny, nu : int
        Number of measurements and controls.
    defects : sequence of HinfAssumptionError
        Its violated assumptions.
    method, shift, balance, gamma_tol, gmin, gmax, history, notes
        As in :func:`regular_solve`.
    diag : dict
        Filled with diagnostics of the schedule.

    Returns
    -------
    Candidate or None

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import regularity_defects
    >>> from muarc.robust.hinf.solve import regularized_solve
    >>> P = ss_arrays(ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 0], [0, 0]]))
    >>> c = regularized_solve(P, 1, 1, regularity_defects(*P, 1, 1), "riccati", None, True,
    ...                       1e-2, None, None, [], [], {})
    >>> c.status, c.cert.stable
    ('regularized', True)
    """
    reg, bal = plan_regularization(orig, ny, nu, defects)
    trail: list[tuple[float, float, float]] = []
    ctx = {
        "aug": lambda rel: augment(bal, ny, nu, reg, rel),
        "args": (orig, ny, nu, method, shift, balance, gamma_tol, gmin),
        "history": history,
        "gmax": gmax,
        "floor": 1e-9 * _p11_scale(orig, ny, nu),
    }
    best, limit = _continuation(EPS_SCHEDULE, ctx, trail, None, gamma_tol, notes)
    if best is not None and trail and best.level >= trail[0][1] and gmax is None:
        # the largest epsilon was the best: larger ones may be better still
        ctx["gmax"] = None
        best, _ = _continuation(_EPS_UP, ctx, trail, best, gamma_tol, notes, best.level)
    diag["regularization"] = {
        "defects": reg.defects,
        "channels": reg.describe(),
        "scales": {"s12": reg.s12, "s21": reg.s21, "sc": reg.sc, "sb": reg.sb},
        "steps": tuple(sorted(trail, reverse=True)),
        "limit": limit,
    }
    if best is not None:
        best.status = "suboptimal" if limit else "regularized"
        # the brackets were the regularised plants' (whose optima exceed the original's)
        best.bound = min(float(gmin or 0.0), best.level)
        notes.append(
            f"singular problem ({', '.join(reg.defects)}): regularised with {reg.describe()}; "
            + "; ".join(f"eps {r:.0e}: gamma {g:.6g}" for r, g, _ in sorted(trail, reverse=True))
            + (f"; continuation cut while gamma was falling: {limit}" if limit else "")
        )
    return best


# ---------------------------------------------------------------------------
# LMI route
# ---------------------------------------------------------------------------
def lmi_solve(orig, ny, nu, gmax, options, notes, strict: bool) -> Candidate | None:
    """Candidate from the LMI synthesis (cvxpy), certified on the original plant.

    Parameters
    ----------
    orig : tuple of ndarray
        ``(A, B, C, D)`` of the plant.
    ny, nu : int
        Number of measurements and controls.
    gmax : float or None
        Largest acceptable gamma.
    options : mapping or None
        Keyword options of :func:`muarc.robust.hinf.lmi.hinf_lmi_synthesis`.
    notes : list of str
        Appended with a note on the solve.
    strict : bool
        Raise (ImportError, HinfNumericalError) instead of returning None.

    Returns
    -------
    Candidate or None

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.solve import lmi_solve
    >>> P = ss_arrays(ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                     [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]))
    >>> c = lmi_solve(P, 1, 1, None, None, [], strict=True)
    >>> round(c.level, 3), c.status  # 1 + sqrt(3)
    (2.732, 'lmi')
    """
    try:
        from muarc.robust.hinf.lmi import hinf_lmi_synthesis
    except ImportError as exc:
        if strict:
            raise ImportError(
                f"method='lmi' needs muarc.robust.hinf.lmi and cvxpy (pip install "
                f"'muarc[lmi]'): {exc}"
            ) from exc
        notes.append(f"LMI fallback unavailable: {exc}")
        return None
    try:
        sol = hinf_lmi_synthesis(*orig, ny, nu, gamma_max=gmax, **dict(options or {}))
    except ImportError:
        if strict:
            raise
        notes.append("LMI fallback unavailable: cvxpy is not installed")
        return None
    kk = tuple(np.atleast_2d(np.asarray(m, dtype=float)) for m in (sol.ak, sol.bk, sol.ck, sol.dk))
    nk = kk[0].shape[0] if kk[0].size else 0
    kk = (kk[0].reshape(nk, nk), kk[1].reshape(nk, ny), kk[2].reshape(nu, nk),
          kk[3].reshape(nu, ny))  # fmt: skip
    cert = certify_loop(orig, kk, ny, nu)
    notes.append(
        f"LMI ({sol.solver}, {sol.status}, {sol.time_s:.3g} s): gamma {sol.gamma:.6g}, "
        f"loop {cert.achieved:.6g}"
    )
    if not cert.stable:
        if strict:
            raise HinfNumericalError(
                f"the LMI controller (gamma {sol.gamma:.6g}, {sol.status}) does not stabilise "
                f"P (max Re pole {cert.max_real_pole:.3g})"
            )
        return None
    return Candidate(max(float(sol.gamma), cert.achieved), kk, cert, 0.0, "lmi", "lmi",
                 info={"lmi_gamma": float(sol.gamma), "lmi_status": sol.status})  # fmt: skip
