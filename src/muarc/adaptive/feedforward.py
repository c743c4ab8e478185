"""ARC feedforward from the desired trajectory (paper §4.1, eq. 9)."""

from __future__ import annotations

import numpy as np

from muarc.adaptive.estimator import regressor

__all__ = ["arc_feedforward", "desired_regressor"]


def desired_regressor(ad: np.ndarray, vd: np.ndarray, beta: float) -> np.ndarray:
    """``phi_d = [-yd'', -yd', -Sf(yd'), 1]`` (shape ``(N, 4)``), ``Sf = arctan(beta v)``."""
    return regressor(ad, vd, beta)


def arc_feedforward(phi_d: np.ndarray, theta_hat: np.ndarray) -> np.ndarray:
    """``u_ff = -phi_d' theta_hat`` (eq. 9), row-wise for stacks (input units)."""
    phi_d = np.asarray(phi_d, float)
    theta_hat = np.asarray(theta_hat, float)
    if theta_hat.ndim == 1:
        return -(phi_d @ theta_hat)
    return -np.einsum("...i,...i->...", phi_d, theta_hat)
