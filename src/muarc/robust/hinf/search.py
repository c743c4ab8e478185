"""gamma search for H-infinity synthesis: bisection on verified fixed-gamma tests.

A fixed-gamma solver ``solve(g) -> (ok, reason, controller, info)`` (own
two-Riccati formulas or SLICOT SB10FD) is only believed after its controller
has been checked on the original plant: "feasible" needs a stabilising
controller (and, with ``verify_norm``, ``||Fl(P, K)||_inf <= g (1 + 1e-6)``
by SLICOT AB13DD).  The bracket ``[lo, hi]`` moves only on such verified
answers; bisection is on ``log gamma``.  The final controller is certified
(:func:`muarc.robust.hinf.certify.certify_loop`); if its loop exceeds
``hi (1 + gamma_tol)`` the level is raised in steps of ``10 gamma_tol``.
Numpy in, numpy out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from muarc.robust.errors import HinfInfeasibleError
from muarc.robust.hinf.certify import LoopCertificate, certify_loop, loop_is_stable

__all__ = ["CERT_RTOL", "SearchOutcome", "gamma_search"]

#: relative slack of a per-step norm verification (AB13DD is accurate to ~1e-10)
CERT_RTOL = 1e-6


@dataclass
class SearchOutcome:
    """Result of :func:`gamma_search` (internal)."""

    hi: float
    lo: float
    kk: tuple
    cert: LoopCertificate
    info: dict
    solver: str
    history: list = field(default_factory=list)
    notes: list = field(default_factory=list)

    @property
    def level(self) -> float:
        """Certified level: the feasible gamma, or the loop's own norm if larger."""
        return max(self.hi, self.cert.achieved) if self.cert.stable else np.inf

    def good(self, gamma_tol: float) -> bool:
        """Stable loop with ``achieved <= hi (1 + gamma_tol)``."""
        return self.cert.within(self.hi, gamma_tol)


def gamma_search(
    solve: Callable,
    p_orig: tuple,
    ny: int,
    nu: int,
    *,
    name: str,
    lo: float,
    gamma_max: float | None,
    gamma_tol: float,
    verify_norm: bool,
    history: list,
    g_start: float | None = None,
    max_up: float = 1e12,
    floor: float = 0.0,
    walk: float = 10.0,
) -> SearchOutcome:
    """Bisection for the smallest verified-feasible gamma (see module docstring).

    ``history`` (a list) receives ``(gamma, feasible)`` for every test.
    ``floor``: resolution limit (``1e-9 x`` the size of P11): no level below it
    is tried (problems whose optimal gamma is 0, e.g. exact disturbance
    cancellation, end at the floor instead of at rounding noise).  ``walk``:
    factor of the downward steps from a feasible ``gamma_max`` (a continuation
    that knows the answer is close below uses a small one).

    Parameters
    ----------
    solve : callable
        ``solve(gamma) -> (ok, reason, kk, info)`` (:func:`muarc.robust.hinf.solve.solver`).
    p_orig : tuple of ndarray
        ``(A, B, C, D)`` of the original plant (for certification).
    ny, nu : int
        Number of measurements and controls.
    name : str
        Solver name recorded in the outcome.
    lo : float
        Known lower bound of gamma.
    gamma_max : float or None
        Upper end of the search (None: walk up from a start).
    gamma_tol : float
        Relative bracket width at which the search stops.
    verify_norm : bool
        Certify each feasible controller on ``p_orig``.
    history : list
        Appended with ``(gamma, feasible)`` pairs.
    g_start, max_up, floor, walk : float
        Start, largest level tried, lowest level, and upward step factor.

    Returns
    -------
    SearchOutcome

    Raises
    ------
    HinfInfeasibleError
        ``gamma_max`` is not feasible, or nothing feasible up to ``max_up`` x start.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import prepare_problem
    >>> from muarc.robust.hinf.search import gamma_search
    >>> from muarc.robust.hinf.solve import solver
    >>> P = ss_arrays(ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                     [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]))
    >>> out = gamma_search(solver(prepare_problem(P, 1, 1, 0.0, True), "riccati"), P, 1, 1,
    ...     name="riccati", lo=0.0, gamma_max=None, gamma_tol=1e-3, verify_norm=True, history=[])
    >>> round(out.level, 3)  # 1 + sqrt(3)
    2.732
    """
    reasons: dict[float, str] = {}
    cache: dict[float, tuple] = {}

    def test(g: float) -> bool:
        ok, why, kk, info = solve(g)
        cert = None
        if ok:
            if verify_norm:
                # the certificate forms the loop and its poles once for both checks
                cert = certify_loop(p_orig, kk, ny, nu)
                stable, mre = bool(cert.max_real_pole < 0), cert.max_real_pole
            else:
                stable, mre = loop_is_stable(p_orig, kk, ny, nu)
            if not stable:
                ok, why = False, f"controller does not stabilise the plant (max Re {mre:.3g})"
            elif cert is not None and not cert.within(g, CERT_RTOL):
                ok, why = False, f"its loop reaches {cert.achieved:.6g} > gamma"
        history.append((float(g), bool(ok)))
        reasons[g] = why
        if ok:
            cache[g] = (kk, info, cert)
        return ok

    lo = max(float(lo), float(floor))
    lo, hi = _feasible_start(test, reasons, lo, gamma_max, g_start, max_up, name)
    # walk down from a feasible hi until infeasible (or the lower bound)
    for _ in range(40):
        if lo > 0 and hi <= lo * walk:
            break
        g = hi / walk
        if test(g):
            hi = g
        else:
            lo = g
            break
    else:
        lo = max(lo, hi / walk**3)
    while hi > lo * (1.0 + gamma_tol):
        g = float(np.sqrt(lo * hi)) if lo > 0 else hi / 10
        if test(g):
            hi = g
        else:
            lo = g
    notes: list[str] = []
    if floor > 0 and lo <= floor:
        notes.append(
            f"{name}: gamma reached the resolution floor {floor:.3g} (1e-9 x |P11|): "
            "the optimal gamma is 0 to working accuracy"
        )
    hi, kk, info, cert = _verified_level(test, cache, p_orig, ny, nu, hi, gamma_tol, name, notes)
    return SearchOutcome(hi, lo, kk, cert, info, name, history, notes)


def _feasible_start(test, reasons, lo, gamma_max, g_start, max_up, name):
    """A feasible upper level: ``gamma_max`` if it passes, else a walk up by tens.

    Returns the raised lower bound and the feasible level ``(lo, hi)``.
    """
    if gamma_max is not None:
        hi = float(gamma_max)
        if not test(hi):
            raise HinfInfeasibleError(
                f"gamma_max = {hi:.6g} infeasible ({name}): {reasons[hi]}", hi, reasons[hi]
            )
    else:
        g = g_start if g_start is not None else (max(2.0 * lo, 1.0) if lo > 0 else 1.0)
        g = max(g, 2.0 * lo) if lo > 0 else g
        start = g
        while not test(g):
            lo = max(lo, g)
            g *= 10.0
            if g > max_up * start:
                last = g / 10.0
                raise HinfInfeasibleError(
                    f"no feasible gamma up to {last:.3g} ({name}): {reasons[last]}",
                    last,
                    reasons[last],
                )
        hi = g
    return lo, hi


def _verified_level(test, cache, p_orig, ny, nu, hi, gamma_tol, name, notes):
    """The final certification; the level is raised while the loop does not reach it.

    Returns ``(hi, kk, info, cert)`` of the kept controller.
    """
    kk, info, cert = cache[hi]
    if cert is None:
        cert = certify_loop(p_orig, kk, ny, nu)
    # final verification; raise the level if the loop does not reach it
    step = 1.0 + 10.0 * gamma_tol
    g = hi
    for _ in range(6):
        if cert.within(hi, gamma_tol):
            break
        g = max(g * step, cert.achieved if np.isfinite(cert.achieved) else 0.0)
        if not test(g):
            continue
        kk2, info2, cert2 = cache[g]
        if cert2 is None:
            cert2 = certify_loop(p_orig, kk2, ny, nu)
        if cert2.stable and (not cert.stable or max(g, cert2.achieved) < max(hi, cert.achieved)):
            notes.append(
                f"{name}: loop at gamma {hi:.6g} reached {cert.achieved:.6g}; "
                f"level raised to {g:.6g} (loop {cert2.achieved:.6g})"
            )
            hi, kk, info, cert = g, kk2, info2, cert2
    return hi, kk, info, cert
