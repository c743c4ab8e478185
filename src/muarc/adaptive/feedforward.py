"""ARC feedforward from the desired trajectory (paper §4.1, eq. 9)."""

from __future__ import annotations

import numpy as np

from muarc.adaptive.estimator import regressor

__all__ = ["arc_feedforward", "desired_regressor"]


def desired_regressor(ad: np.ndarray, vd: np.ndarray, beta: float) -> np.ndarray:
    """``phi_d = [-yd'', -yd', -Sf(yd'), 1]`` (shape ``(N, 4)``), ``Sf = arctan(beta v)``.

    Parameters
    ----------
    ad : numpy.ndarray
        Desired acceleration ``yd''`` (m/s^2), shape ``(N,)``.
    vd : numpy.ndarray
        Desired velocity ``yd'`` (m/s), shape ``(N,)``.
    beta : float
        Sharpness of ``Sf`` (s/m).

    Returns
    -------
    numpy.ndarray
        ``phi_d``, shape ``(N, 4)`` (the regressor of eq. 8 on the desired trajectory).

    Examples
    --------
    >>> phi_d = desired_regressor(np.array([1.0, 0.0]), np.array([0.1, 0.4]), 80.0)
    >>> phi_d.round(3).tolist()
    [[-1.0, -0.1, -1.446, 1.0], [-0.0, -0.4, -1.54, 1.0]]
    """
    return regressor(ad, vd, beta)


def arc_feedforward(phi_d: np.ndarray, theta_hat: np.ndarray) -> np.ndarray:
    """``u_ff = -phi_d' theta_hat`` (eq. 9), row-wise for stacks (input units).

    Parameters
    ----------
    phi_d : numpy.ndarray
        Desired regressor, shape ``(p,)`` or ``(N, p)`` (see :func:`desired_regressor`).
    theta_hat : numpy.ndarray
        Parameter estimate ``[M, B, Af, Fdis]``, shape ``(p,)`` (one for all rows) or
        ``(N, p)`` (one per row); units: input units per m/s^2, per m/s, input units,
        input units.

    Returns
    -------
    numpy.ndarray or float
        Feedforward input ``u_ff`` (input units), shape ``(N,)`` (a scalar for one row).

    Examples
    --------
    >>> phi_d = desired_regressor(np.array([1.0]), np.array([0.4]), 80.0)
    >>> arc_feedforward(phi_d, np.array([0.61, 0.23, 0.15, 0.1])).round(4).tolist()
    [0.8329]
    """
    phi_d = np.asarray(phi_d, float)
    theta_hat = np.asarray(theta_hat, float)
    if theta_hat.ndim == 1:
        return -(phi_d @ theta_hat)
    return -np.einsum("...i,...i->...", phi_d, theta_hat)
