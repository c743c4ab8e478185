"""Certification of an H-infinity controller on the plant it is returned for.

A gamma is only reported after the closed loop ``Fl(P, K)`` on the *original*
plant (not balanced, not jw-shifted, not regularised) has been checked:
internally stable (every eigenvalue of its A-matrix in Re < 0) and its H-inf
norm, computed independently of the synthesis by SLICOT AB13DD
(Bruinsma & Steinbuch 1990 two-step algorithm, plus the gain at s = 0), at
most ``gamma (1 + tol)``; a second AB13DD evaluation with state equilibration
measures how well the loop's norm is known (``spread``).  Where they disagree,
the final certificate re-reads the peak with a refined evaluation (solve and
sum with twice-precise residuals, :func:`sigma_max_refined`) and the norm is
at least that reading.
Numpy in, numpy out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.accurate import dot2
from muarc.robust.errors import PartitionError
from muarc.robust.genplant import lft_lower_arrays

__all__ = ["LoopCertificate", "certify_loop", "loop_is_stable", "loop_norm", "sigma_max_refined"]

#: relative disagreement of the norm evaluations above which the peak is re-read accurately
_RECHECK = 1e-6


@dataclass(frozen=True)
class LoopCertificate:
    """Closed-loop facts of one controller on the original plant.

    Attributes
    ----------
    stable : bool
        Internally stable.
    max_real_pole : float
        Largest real part of the closed-loop poles (-inf without states).
    achieved : float
        H-inf norm of ``Fl(P, K)`` (inf if unstable or ill-posed).
    peak_omega : float
        Frequency of the peak (rad/s; inf for a peak at infinite frequency).
    arrays : tuple of ndarray or None
        ``(A, B, C, D)`` of the closed loop (None if ill-posed).
    spread : float
        ``|achieved - sigma_max(G(j peak_omega))| / achieved``: how well the
        frequency response of this realisation can be evaluated (large for
        badly conditioned loops, whose norm is then only known to about this).
    """

    stable: bool
    max_real_pole: float
    achieved: float
    peak_omega: float
    arrays: tuple | None
    spread: float = 0.0

    def within(self, gamma: float, rtol: float) -> bool:
        """Stable and ``achieved <= gamma (1 + rtol)``."""
        return bool(self.stable and self.achieved <= gamma * (1.0 + rtol))


def _max_real(acl: np.ndarray) -> float:
    if acl.size == 0:
        return -np.inf
    if not np.all(np.isfinite(acl)):
        return np.inf
    return float(np.max(np.linalg.eigvals(acl).real))


def loop_is_stable(p_arrays, kk, ny: int, nu: int) -> tuple[bool, float]:
    """``(stable, max Re pole)`` of ``Fl(P, K)`` (False for an ill-posed loop).

    Parameters
    ----------
    p_arrays : tuple of ndarray
        ``(A, B, C, D)`` of the plant.
    kk : tuple of ndarray
        ``(A, B, C, D)`` of the controller.
    ny, nu : int
        Number of measurements and controls.

    Returns
    -------
    stable : bool
    max_real_pole : float
        Largest real part of the closed-loop poles (rad/s).

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.certify import loop_is_stable
    >>> P = ct.ss([[1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> loop_is_stable(ss_arrays(P), ss_arrays(-3.0), 1, 1)  # pole 1 - 3
    (True, -2.0)
    """
    try:
        acl = lft_lower_arrays(p_arrays, kk, ny, nu)[0]
    except (PartitionError, np.linalg.LinAlgError):
        return False, np.inf
    mre = _max_real(acl)
    return bool(mre < 0), mre


def loop_norm(a, b, c, d) -> tuple[float, float]:
    """H-inf norm and peak frequency of a stable continuous-time system (SLICOT AB13DD).

    Falls back to :func:`muarc.robust.norms.hinfnorm_hamiltonian` if AB13DD
    reports a failure.

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices.

    Returns
    -------
    norm : float
    peak_omega : float
        Frequency of the peak (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.certify import loop_norm
    >>> nrm, w = loop_norm(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))  # 1/(s+1)
    >>> round(nrm, 6), round(w, 6)
    (1.0, 0.0)
    """
    from muarc.robust.norms import hinfnorm_arrays

    return hinfnorm_arrays(a, b, c, d, stable=True)


def sigma_max_refined(a, b, c, d, w: float) -> float:
    """``sigma_max(C (jwI - A)^-1 B + D)`` to the accuracy the matrices hold.

    The solve is refined with residuals in twice the working precision
    (Dot2 of Ogita, Rump & Oishi 2005, via :mod:`muarc.controllers._refine`) and
    the sum ``C x + D`` is a Dot2 sum: on an ill-conditioned loop (a near-optimal
    controller's, ``cond(A)`` ~ 1e13) the plain evaluation and AB13DD are off by
    ``cond eps``; refined (Higham 2002, ch. 12, mixed-precision refinement) it is not while
    ``cond(jwI - A) eps < 1``.

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices.
    w : float
        Frequency (rad/s, finite).

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.certify import sigma_max_refined
    >>> round(sigma_max_refined(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)), 1.0), 12)
    0.707106781187
    """
    n, m = b.shape
    if n == 0:
        return float(np.linalg.norm(d, 2)) if d.size else 0.0
    mat = 1j * w * np.eye(n) - a
    x = np.linalg.solve(mat, b.astype(complex))
    # row (i, k) of the stacked products: entry i of column k (i major)
    a_rows, ones = np.repeat(a, m, axis=0), np.ones((n * m, 1))
    # real and imaginary rows in one Dot2 call (its loop runs over the columns): the
    # imaginary rows end in a 0 * 0 term, which leaves a Dot2 sum unchanged
    zero = np.zeros((n * m, 1))
    lhs = np.vstack(
        [
            np.hstack([a_rows, np.full((n * m, 1), w), b.reshape(-1, 1)]),
            np.hstack([a_rows, np.full((n * m, 1), -w), zero]),
        ]
    )
    dx = np.zeros_like(x)
    for _ in range(3):
        # (jwI - A) dx = b - (jwI - A) x = (A xr + w xi + b) + j (A xi - w xr)
        x = x + dx
        xr, xi = x.real, x.imag
        rhs = np.vstack(
            [
                np.hstack([np.tile(xr.T, (n, 1)), xi.reshape(-1, 1), ones]),
                np.hstack([np.tile(xi.T, (n, 1)), xr.reshape(-1, 1), zero]),
            ]
        )
        re, im = np.split(dot2(lhs, rhs), 2)
        dx = np.linalg.solve(mat, (re + 1j * im).reshape(n, m))
    # the last correction is kept apart (x + dx unrounded): C x cancels on such loops, and
    # x rounded to working precision would cost cond eps of the sum
    p = c.shape[0]
    cd = np.hstack([np.repeat(c, m, axis=0), np.repeat(c, m, axis=0), d.reshape(-1, 1)])

    def rows(v):
        return np.tile(v.T, (p, 1))

    g_re, g_im = np.split(
        dot2(np.vstack([cd, cd]),
             np.vstack([np.hstack([rows(x.real), rows(dx.real), np.ones((p * m, 1))]),
                        np.hstack([rows(x.imag), rows(dx.imag), np.zeros((p * m, 1))])])),
        2,
    )  # fmt: skip
    g = g_re + 1j * g_im
    return float(np.linalg.norm(g.reshape(p, m), 2)) if g.size else 0.0


def _refined_peak(cl, peaks) -> float:
    """Largest refined ``sigma_max`` at the peak of the frequency response: located
    from both AB13DD peaks and the largest points of a sweep by a local ascent on
    the plain evaluation, read with :func:`sigma_max_refined` (a lower bound of the
    norm, to rounding; the peak is flat, so the location error hardly matters)."""
    from muarc.robust.norms import sigma_max

    mags = np.abs(np.linalg.eigvals(cl[0]))
    mags = mags[mags > 0]
    lo, hi = (mags.min() / 10, mags.max() * 10) if mags.size else (1e-2, 1e2)
    grid = np.geomspace(lo, hi, 120)
    coarse = np.array([sigma_max(*cl, w) for w in grid])
    starts = [0.0, *grid[np.argsort(coarse)[-2:]], *(w for w in peaks if np.isfinite(w))]
    # plain evaluation near each start, then the refined one from the best of them:
    # on an ill-conditioned loop the plain values are noise at the 1e-3 level, so only
    # the refined ascent locates the peak
    found = [_ascend(lambda x: sigma_max(*cl, x), w, lo, 1e-7) for w in starts]
    found.sort(reverse=True)
    reads = [_ascend(lambda x: sigma_max_refined(*cl, x), w, lo, 1e-6) for _, w in found[:2]]
    return float(max(v for v, _ in reads))


def _ascend(f, w, lo, rtol, iters=40) -> tuple[float, float]:
    """Local maximum of ``f`` over ``w >= 0`` by a compass search (halving steps)."""
    val, step = f(w), 0.02 * max(w, lo)
    for _ in range(iters):
        if step <= rtol * max(w, lo):
            break
        v, x = max((f(x), x) for x in (w - step, w + step) if x >= 0)
        if v > val:
            val, w = v, x
        else:
            step /= 2
    return val, w


def certify_loop(p_arrays, kk, ny: int, nu: int, refine: bool = False) -> LoopCertificate:
    """Stability and H-inf norm of ``Fl(P, K)`` with ``P`` the original plant.

    ``refine=True``: if the two AB13DD evaluations (plain and equilibrated) and the
    frequency response at the peak disagree by more than 1e-6 (relative), the peak
    is re-read with :func:`sigma_max_refined` (near both AB13DD peaks and the
    largest points of a sweep, then a local ascent) and ``achieved`` is at least
    that value: on an ill-conditioned loop AB13DD can read the peak low.

    Parameters
    ----------
    p_arrays : tuple of ndarray
        ``(A, B, C, D)`` of the plant.
    kk : tuple of ndarray
        ``(A, B, C, D)`` of the controller, ``u = K y``.
    ny, nu : int
        Number of measurements and controls.
    refine : bool
        Re-read a disputed peak accurately (see above; costs up to ~100 solves).

    Returns
    -------
    LoopCertificate

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.certify import certify_loop
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> cert = certify_loop(ss_arrays(P), ss_arrays(-3.0), 1, 1)
    >>> cert.stable, round(cert.achieved, 6), cert.peak_omega
    (True, 3.0, inf)
    """
    try:
        cl = lft_lower_arrays(p_arrays, kk, ny, nu)
    except (PartitionError, np.linalg.LinAlgError):
        return LoopCertificate(False, np.inf, np.inf, np.nan, None)
    mre = _max_real(cl[0])
    if not mre < 0:
        return LoopCertificate(False, mre, np.inf, np.nan, cl)
    if not all(np.all(np.isfinite(m)) for m in cl):
        return LoopCertificate(False, mre, np.inf, np.nan, cl)
    nrm, w = loop_norm(*cl)
    from muarc.robust.norms import _ab13dd, sigma_max

    try:
        at_peak = sigma_max(*cl, w) if np.isfinite(w) else float(np.linalg.norm(cl[3], 2))
        spread = abs(nrm - at_peak) / nrm if nrm > 0 else 0.0
    except np.linalg.LinAlgError:
        spread = np.inf
    # second opinion: AB13DD with state equilibration, as control.linfnorm calls it.  On
    # badly conditioned loops (e.g. the near-optimal controllers of singular problems,
    # gains ~1e9) the two disagree (on the cases seen, the equilibrated one was the
    # outlier against direct evaluations); the disagreement goes into ``spread``
    try:
        g2, w2 = _ab13dd(*cl, equil="S", tol=1e-10)
    except Exception:  # SLICOT failure: no second opinion
        g2, w2 = nrm, w
    if np.isfinite(g2) and nrm > 0:
        spread = max(spread, abs(g2 - nrm) / max(g2, nrm))
    elif not np.isfinite(g2):
        spread = np.inf
    if refine and spread > _RECHECK:
        # the evaluations disagree: AB13DD may have missed (or misread) the peak; a
        # refined evaluation is a lower bound of the norm, so the certified value is
        # at least that (a gamma must bound the loop it is returned with)
        try:
            ref = _refined_peak(cl, (w, w2))
        except np.linalg.LinAlgError:
            ref = nrm
        if ref > nrm:
            nrm, spread = ref, max(spread, (ref - nrm) / ref)
    return LoopCertificate(True, mre, float(nrm), float(w), cl, float(spread))
