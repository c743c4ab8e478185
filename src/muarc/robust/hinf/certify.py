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

from dataclasses import dataclass, field, replace

import numpy as np

from muarc.accurate import dot2
from muarc.robust.errors import PartitionError
from muarc.robust.genplant import lft_lower_arrays

__all__ = [
    "LoopCertificate",
    "certify_loop",
    "loop_is_stable",
    "loop_norm",
    "refine_certificate",
    "sigma_max_refined",
]

#: relative disagreement of the norm evaluations above which the peak is re-read accurately
_RECHECK = 1e-6
#: rounds of each compass search guessed ahead (see _ascend)
_AHEAD = 2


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
    peak_omega_equil : float
        Peak frequency of the second AB13DD evaluation (with state equilibration).
    """

    stable: bool
    max_real_pole: float
    achieved: float
    peak_omega: float
    arrays: tuple | None
    spread: float = 0.0
    peak_omega_equil: float = field(default=np.nan, repr=False)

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


def sigma_max_refined(a, b, c, d, w):
    """``sigma_max(C (jwI - A)^-1 B + D)`` to the accuracy the matrices hold.

    The solve is refined with residuals in twice the working precision
    (Dot2 of Ogita, Rump & Oishi 2005, :func:`muarc.accurate.dot2`) and the sum
    ``C x + D`` is a Dot2 sum: on an ill-conditioned loop (a near-optimal
    controller's, ``cond(A)`` ~ 1e13) the plain evaluation and AB13DD are off by
    ``cond eps``; refined (Higham 2002, ch. 12, mixed-precision refinement) it is not while
    ``cond(jwI - A) eps < 1``.

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices.
    w : float or array_like
        Frequency (rad/s, finite), or frequencies: one stacked solve and one Dot2 call
        per step for all of them (Dot2 sums row by row, so each value is the same as
        alone).

    Returns
    -------
    float or ndarray
        A float for a scalar ``w``, else an array of ``w``'s shape.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.certify import sigma_max_refined
    >>> one = np.eye(1)
    >>> round(sigma_max_refined(-one, one, one, 0 * one, 1.0), 12)
    0.707106781187
    >>> sigma_max_refined(-one, one, one, 0 * one, [0.0, 1.0]).round(12).tolist()
    [1.0, 0.707106781187]
    """
    ws = np.asarray(w, dtype=float)
    n, m = b.shape
    p = c.shape[0]
    if n == 0 or not d.size:
        s = np.full(ws.shape, float(np.linalg.norm(d, 2)) if d.size else 0.0)
        return float(s) if ws.ndim == 0 else s
    k, nm, pm = ws.size, n * m, p * m
    mat = 1j * ws.reshape(-1, 1, 1) * np.eye(n) - a
    x = np.linalg.solve(mat, np.broadcast_to(b.astype(complex), (k, n, m)))
    # Dot2 factors, per frequency its real rows [0] above its imaginary rows [1]; row
    # (i, l) of a block: entry i of column l (i major).  Real and imaginary rows go in one
    # Dot2 call (its loop runs over the columns): the imaginary rows end in a 0 * 0 term,
    # which leaves a Dot2 sum unchanged
    lhs = np.zeros((k, 2, nm, n + 2))
    lhs[..., :n] = np.repeat(a, m, axis=0)
    lhs[:, 0, :, n], lhs[:, 1, :, n] = ws.reshape(-1, 1), -ws.reshape(-1, 1)
    lhs[:, 0, :, n + 1] = b.ravel()
    rhs = np.zeros((k, 2, nm, n + 2))
    rhs[:, 0, :, n + 1] = 1.0

    def spread(out, v, times):
        """``out[f]`` (``times * m`` rows) = ``v[f].T`` repeated ``times`` times down the rows."""
        out.reshape(k, times, m, -1)[...] = np.swapaxes(v, 1, 2)[:, None]

    dx = np.zeros_like(x)
    for _ in range(3):
        # (jwI - A) dx = b - (jwI - A) x = (A xr + w xi + b) + j (A xi - w xr)
        x = x + dx
        xr, xi = x.real, x.imag
        spread(rhs[:, 0, :, :n], xr, n)
        spread(rhs[:, 1, :, :n], xi, n)
        rhs[:, 0, :, n], rhs[:, 1, :, n] = xi.reshape(k, nm), xr.reshape(k, nm)
        res = dot2(lhs.reshape(-1, n + 2), rhs.reshape(-1, n + 2)).reshape(k, 2, nm)
        dx = np.linalg.solve(mat, (res[:, 0] + 1j * res[:, 1]).reshape(k, n, m))
    # the last correction is kept apart (x + dx unrounded): C x cancels on such loops, and
    # x rounded to working precision would cost cond eps of the sum
    cd = np.zeros((k, 2, pm, 2 * n + 1))
    cd[..., :n] = cd[..., n : 2 * n] = np.repeat(c, m, axis=0)
    cd[..., 2 * n] = d.ravel()
    xs = np.zeros((k, 2, pm, 2 * n + 1))
    for part, v in enumerate((x.real, x.imag)):
        spread(xs[:, part, :, :n], v, p)
    for part, v in enumerate((dx.real, dx.imag)):
        spread(xs[:, part, :, n : 2 * n], v, p)
    xs[:, 0, :, 2 * n] = 1.0
    g = dot2(cd.reshape(-1, 2 * n + 1), xs.reshape(-1, 2 * n + 1)).reshape(k, 2, pm)
    g = (g[:, 0] + 1j * g[:, 1]).reshape(k, p, m)
    s = np.linalg.svd(g, compute_uv=False).max(axis=-1).reshape(ws.shape)
    return float(s) if ws.ndim == 0 else s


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
    coarse = sigma_max(*cl, grid)
    starts = [0.0, *grid[np.argsort(coarse)[-2:]], *(w for w in peaks if np.isfinite(w))]
    # plain evaluation near each start, then the refined one from the best of them:
    # on an ill-conditioned loop the plain values are noise at the 1e-3 level, so only
    # the refined ascent locates the peak
    found = sorted(_ascend(lambda x: sigma_max(*cl, x), starts, lo, 1e-7), reverse=True)
    reads = _ascend(lambda x: sigma_max_refined(*cl, x), [w for _, w in found[:2]], lo, 1e-6)
    return float(max(v for v, _ in reads))


def _ascend(f, starts, lo, rtol, iters=40) -> list[tuple[float, float]]:
    """``(value, w)`` of a local maximum of ``f`` over ``w >= 0`` from each start.

    One compass search (halving steps) per start.  The searches run side by side and
    ``f``, which maps an array of frequencies to their values, is called once a round
    for the candidates of all of them, together with those of the next ``_AHEAD``
    rounds if each search does again what it did last (runs of moves or of halvings
    are the common case): a correct guess saves calls.  The values are looked up by
    frequency, so every search visits the same points, and takes the same steps, as
    alone.
    """
    seen: dict[float, float] = {}
    ws = [float(w) for w in starts]
    _evaluate(f, seen, ws, [])
    vals = [seen[w] for w in ws]
    steps = [0.02 * max(w, lo) for w in ws]
    last: list[int | None] = [None] * len(ws)  # last round: moved -1 / +1, halved 0
    live = list(range(len(ws)))

    def cands(w, step):
        return [x for x in (w - step, w + step) if x >= 0]

    for _ in range(iters):
        live = [i for i in live if not steps[i] <= rtol * max(ws[i], lo)]
        if not live:
            break
        now = {i: cands(ws[i], steps[i]) for i in live}
        guess = []
        for i in (i for i in live if last[i] is not None):
            w, step = ws[i], steps[i]
            for _ahead in range(_AHEAD):
                if last[i] == 0:
                    step /= 2
                else:
                    w = w + step if last[i] > 0 else w - step
                if w < 0 or step <= rtol * max(w, lo):
                    break
                guess += cands(w, step)
        _evaluate(f, seen, [x for xs in now.values() for x in xs], guess)
        for i in live:
            v, x = max((seen[x], x) for x in now[i])
            if v > vals[i]:
                last[i] = 1 if x > ws[i] else -1
                vals[i], ws[i] = v, x
            else:
                last[i] = 0
                steps[i] /= 2
    return list(zip(vals, ws, strict=True))


def _evaluate(f, seen: dict, need, guess) -> None:
    """Store ``f`` at the points of ``need`` not yet in ``seen``, and at those of ``guess``
    in the same call; should the guessed points make it fail, at ``need``'s alone."""
    need = [x for x in dict.fromkeys(need) if x not in seen]
    if not need:
        return
    extra = [x for x in dict.fromkeys(guess) if x not in seen and x not in need]
    try:
        pts = need + extra
        vals = f(np.array(pts))
    except np.linalg.LinAlgError:
        if not extra:
            raise
        pts, vals = need, f(np.array(need))
    seen.update(zip(pts, np.asarray(vals, dtype=float).tolist(), strict=True))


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
        Re-read a disputed peak accurately (see above; a few tens of stacked solves).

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
    cert = LoopCertificate(True, mre, float(nrm), float(w), cl, float(spread), float(w2))
    return refine_certificate(cert) if refine else cert


def refine_certificate(cert: LoopCertificate) -> LoopCertificate:
    """The certificate ``certify_loop(..., refine=True)`` gives, from the plain one.

    Parameters
    ----------
    cert : LoopCertificate
        A certificate of :func:`certify_loop` with ``refine=False``.

    Returns
    -------
    LoopCertificate
        ``cert`` itself unless its norm evaluations disagree by more than 1e-6;
        otherwise with ``achieved`` (and ``spread``) raised to the refined reading
        of the peak where that is higher.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.certify import certify_loop, refine_certificate
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> cert = certify_loop(ss_arrays(P), ss_arrays(-3.0), 1, 1)
    >>> refine_certificate(cert) is cert  # a well-conditioned loop: nothing to re-read
    True
    """
    nrm, spread = cert.achieved, cert.spread
    if not (cert.stable and spread > _RECHECK):
        return cert
    # the evaluations disagree: AB13DD may have missed (or misread) the peak; a
    # refined evaluation is a lower bound of the norm, so the certified value is
    # at least that (a gamma must bound the loop it is returned with)
    try:
        ref = _refined_peak(cert.arrays, (cert.peak_omega, cert.peak_omega_equil))
    except np.linalg.LinAlgError:
        ref = nrm
    if not ref > nrm:
        return cert
    return replace(cert, achieved=float(ref), spread=float(max(spread, (ref - nrm) / ref)))
