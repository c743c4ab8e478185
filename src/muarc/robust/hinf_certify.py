"""Certification of an H-infinity controller on the plant it is returned for.

A gamma is only reported after the closed loop ``Fl(P, K)`` on the *original*
plant (not balanced, not jw-shifted, not regularised) has been checked:
internally stable (every eigenvalue of its A-matrix in Re < 0) and its H-inf
norm, computed independently of the synthesis by SLICOT AB13DD
(Bruinsma & Steinbuch 1990 two-step algorithm, plus the gain at s = 0), at
most ``gamma (1 + tol)``; a second AB13DD evaluation with state equilibration
measures how well the loop's norm is known (``spread``).
Numpy in, numpy out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.robust.errors import PartitionError
from muarc.robust.genplant import lft_lower_arrays

__all__ = ["LoopCertificate", "certify_loop", "loop_is_stable", "loop_norm"]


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
    >>> from muarc.robust.hinf_certify import loop_is_stable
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
    >>> from muarc.robust.hinf_certify import loop_norm
    >>> nrm, w = loop_norm(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))  # 1/(s+1)
    >>> round(nrm, 6), round(w, 6)
    (1.0, 0.0)
    """
    from muarc.robust.norms import hinfnorm_arrays

    return hinfnorm_arrays(a, b, c, d, stable=True)


def certify_loop(p_arrays, kk, ny: int, nu: int) -> LoopCertificate:
    """Stability and H-inf norm of ``Fl(P, K)`` with ``P`` the original plant.


    Parameters
    ----------
    p_arrays : tuple of ndarray
        ``(A, B, C, D)`` of the plant.
    kk : tuple of ndarray
        ``(A, B, C, D)`` of the controller, ``u = K y``.
    ny, nu : int
        Number of measurements and controls.

    Returns
    -------
    LoopCertificate

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf_certify import certify_loop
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
        g2, _ = _ab13dd(*cl, equil="S", tol=1e-10)
    except Exception:  # SLICOT failure: no second opinion
        g2 = nrm
    if np.isfinite(g2) and nrm > 0:
        spread = max(spread, abs(g2 - nrm) / max(g2, nrm))
    elif not np.isfinite(g2):
        spread = np.inf
    return LoopCertificate(True, mre, float(nrm), float(w), cl, float(spread))
