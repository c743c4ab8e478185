"""Tracking and control-effort metrics (paper §5) and servo-error scanning measures.

Definitions (``e`` = measured tracking error, m; ``u`` = applied input)::

    eM   = max |e|                                   (whole run: maximal tracking error)
    eF   = max |e| over the last ``final_window`` s  (final tracking accuracy; paper: 10 s)
    eS   = max |e| while parked, at least ``settle`` s after a move, in the final window
    L2e  = sqrt(1/T int e^2 dt),  L2u = sqrt(1/T int u^2 dt)   (whole run)
    c_u  = L2[du] / L2[u],  du_k = u_k - u_k-1        (control variation, Yao's ARC papers)

Integrals use the rectangle rule on the sampling grid (uniform ``Ts``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["control_variation", "l2_norm", "moving_average", "moving_std", "tracking_metrics"]


def l2_norm(x: np.ndarray) -> float:
    """Root-mean-square value ``sqrt(1/T int x^2 dt)`` on a uniform grid."""
    x = np.asarray(x, float)
    if x.size == 0:
        raise ValueError("l2_norm needs at least one sample")
    return float(np.sqrt(np.mean(x * x)))


def control_variation(u: np.ndarray) -> float:
    """``c_u = L2[u_k - u_k-1] / L2[u]`` (dimensionless); 0 for a zero input."""
    u = np.asarray(u, float)
    if u.size < 2:
        raise ValueError("control_variation needs at least two samples")
    den = l2_norm(u)
    return 0.0 if den == 0 else l2_norm(np.diff(u)) / den


def _window(n: int) -> int:
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"window must be an integer >= 1 (samples), got {n!r}")
    return int(n)


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over ``window`` samples (shorter at the start)."""
    x = np.asarray(x, float)
    w = _window(window)
    c = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(1, x.size + 1)
    lo = np.maximum(idx - w, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def moving_std(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving standard deviation (population) over ``window`` samples."""
    x = np.asarray(x, float)
    w = _window(window)
    m = moving_average(x, w)
    c2 = np.concatenate([[0.0], np.cumsum((x - m.mean()) ** 2)])
    c1 = np.concatenate([[0.0], np.cumsum(x - m.mean())])
    idx = np.arange(1, x.size + 1)
    lo = np.maximum(idx - w, 0)
    n = idx - lo
    mean_c = (c1[idx] - c1[lo]) / n
    var = (c2[idx] - c2[lo]) / n - mean_c**2
    return np.sqrt(np.maximum(var, 0.0))


def tracking_metrics(result: object, final_window: float = 10.0, settle: float = 0.2) -> dict:
    """eM, eF, eS, L2e, L2u, c_u of a simulation result (m and input units).

    Parameters
    ----------
    result
        Object with arrays ``t``, ``e``, ``u`` and, for eS, ``vd`` and ``ad``
        (e.g. :class:`muarc.sim.SimResult`).
    final_window : float
        Length of the final window for eF and eS (s); paper: 10 s.
    settle : float
        Time after a move before parking counts for eS (s).
    """
    t = np.asarray(result.t, float)
    e = np.asarray(result.e, float)
    u = np.asarray(result.u, float)
    if not (t.shape == e.shape == u.shape) or t.size < 2:
        raise ValueError(f"t, e, u must be equal-length arrays (>= 2), got {t.shape}, "
                         f"{e.shape}, {u.shape}")  # fmt: skip
    if not final_window > 0:
        raise ValueError(f"final_window must be > 0, got {final_window!r}")
    final = t >= t[-1] - final_window
    out = {
        "eM": float(np.max(np.abs(e))),
        "eF": float(np.max(np.abs(e[final]))),
        "L2e": l2_norm(e),
        "L2u": l2_norm(u),
        "c_u": control_variation(u),
    }
    es = float("nan")
    if hasattr(result, "vd") and hasattr(result, "ad"):
        moving = (np.asarray(result.vd) != 0) | (np.asarray(result.ad) != 0)
        last_move = np.where(moving, t, -np.inf)
        since = t - np.maximum.accumulate(last_move)
        parked = final & (since >= settle)
        if np.any(parked):
            es = float(np.max(np.abs(e[parked])))
    out["eS"] = es
    return out
