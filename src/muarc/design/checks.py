"""Closed-loop checks and numerical helpers of the design: stability, sampled loop, jw poles."""

from __future__ import annotations

import math

import control as ct
import numpy as np

from muarc.controllers.discrete import DiscreteLTI
from muarc.robust.genplant import ss_arrays
from muarc.robust.report import RobustReport, robust_report

__all__ = ["closed_loop_stable", "robust_report_safe", "sampled_loop_stable", "shift_jw_poles"]


def closed_loop_stable(G: ct.LTI, K_m: ct.LTI) -> tuple[bool, float]:
    """Is ``u = K_m (yd - y)``, ``y = G u`` internally stable? Returns (stable, max Re pole).

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> closed_loop_stable(1 / (s * (s + 1)), ct.tf([2.0], [1.0]))[0]
    True
    """
    cl = ct.feedback(ct.series(ct.ss(K_m), ct.ss(G)), 1, sign=-1)
    a = np.asarray(cl.A, float)
    mre = float(np.max(np.linalg.eigvals(a).real)) if a.size else -math.inf
    return bool(mre < 0), mre


def sampled_loop_stable(G: ct.LTI, Kd: DiscreteLTI) -> tuple[bool, float]:
    """Closed loop of the ZOH-sampled ``G`` with the discrete ``Kd``: (stable, spectral radius).

    Examples
    --------
    >>> import control as ct
    >>> from muarc.controllers import DiscreteLTI
    >>> s = ct.tf("s")
    >>> sampled_loop_stable(1 / (s * (s + 1)), DiscreteLTI([[0.0]], [0.0], [0.0], 2.0, 0.01))[0]
    True
    """
    gd = ct.c2d(ct.ss(G), Kd.Ts, method="zoh")
    cl = ct.feedback(ct.series(Kd.to_statespace(), gd), 1, sign=-1)
    a = np.asarray(cl.A, float)
    r = float(np.max(np.abs(np.linalg.eigvals(a)))) if a.size else 0.0
    return bool(r < 1.0), r


def shift_jw_poles(G: ct.LTI, rel: float = 1e-3) -> ct.StateSpace:
    """``G`` with its imaginary-axis poles moved to ``Re = -eps`` (synthesis model only).

    In mixed sensitivity the reference enters at the output, so an integrating
    plant's integrator is not driven by the exogenous input: ``P21`` has a zero
    at ``s = 0`` and the standard H-infinity assumptions fail (Skogestad &
    Postlethwaite 2005, sec. 9.3.4, use a shifted integrator the same way).
    ``eps = rel`` times the smallest non-zero pole modulus (1 rad/s without one).

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> sorted(np.linalg.eigvals(shift_jw_poles(1 / (s * (s + 10))).A).real.round(4).tolist())
    [-10.0, -0.01]
    """
    g = ct.ss(G)
    a = np.asarray(g.A, float)
    if a.size == 0:
        return g
    ev = np.linalg.eigvals(a)
    jw = np.abs(ev.real) <= 1e-9 * np.maximum(1.0, np.abs(ev))
    if not jw.any():
        return g
    nz = np.abs(ev[~jw])
    eps = rel * (float(nz[nz > 0].min()) if np.any(nz > 0) else 1.0)
    return ct.ss(a + _jw_shift_matrix(a, eps), g.B, g.C, g.D)


def _jw_shift_matrix(a: np.ndarray, eps: float) -> np.ndarray:
    """``-eps`` times the spectral projector onto the imaginary-axis eigenvalues of ``a``."""
    import scipy.linalg as sla

    t, z, n_jw = sla.schur(a, output="real", sort=lambda re, im: abs(re) <= 1e-9 * max(
        1.0, abs(complex(re, im))))  # fmt: skip
    shift = np.zeros_like(t)
    shift[:n_jw, :n_jw] = -eps * np.eye(n_jw)
    return z @ shift @ z.T


def robust_report_safe(gp, K, omega: np.ndarray, **options) -> RobustReport:
    """:func:`muarc.robust.robust_report`, robust to an RS peak exactly at ``omega = 0``.

    With an integrating plant the grid-free RS peak can lie at DC (e.g. ``|W3 T|``
    with ``T(0) = 1`` and ``|W3|`` increasing), where ``robust_report`` evaluates the
    open-loop plant at ``s = 0`` (singular).  Then the report is computed on the
    plant with its imaginary-axis poles moved by ``1e-9`` relative (the closed loop
    changes by that order); reported to the robust-control area. ``options`` go to
    ``robust_report`` (e.g. ``lower=False``, the fast path of the ρ search).

    Examples
    --------
    >>> import control as ct
    >>> from muarc.design.plants import mixsyn_generalized_plant
    >>> s = ct.tf("s")
    >>> gp = mixsyn_generalized_plant(1 / s, {"W1": 0.1, "W2": 0.1, "W3": 0.5}, "m")
    >>> rep = robust_report_safe(gp, ct.ss(ct.tf([0.01], [1.0])), np.geomspace(0.1, 10, 20))
    >>> round(rep.rs_margin, 6)  # |W3 T| peaks at DC: 0.5
    2.0
    """
    try:
        return robust_report(gp, K, omega=omega, **options)
    except np.linalg.LinAlgError:
        a, b, c, d = ss_arrays(gp.sys)
        a2 = a + _jw_shift_matrix(a, 1e-9 * max(1.0, float(np.max(np.abs(np.linalg.eigvals(a))))))
        return robust_report(gp._replace(ct.ss(a2, b, c, d)), K, omega=omega, **options)
