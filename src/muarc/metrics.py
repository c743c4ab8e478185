"""Tracking and control-effort metrics (paper §5) and servo-error scanning measures.

Definitions (``e`` = measured tracking error, m; ``u`` = applied input)::

    eM   = max |e|                                   (whole run: maximal tracking error)
    eF   = max |e| over the last ``final_window`` s  (final tracking accuracy; paper: 10 s)
    eS   = max |e| while parked, at least ``settle`` s after a move, in the final window
    L2e  = sqrt(1/T int e^2 dt),  L2u = sqrt(1/T int u^2 dt)   (whole run)
    c_u  = L2[du] / L2[u],  du_k = u_k - u_k-1        (control variation, Yao's ARC papers)

Integrals use the rectangle rule on the sampling grid (uniform ``Ts``).  Norms are
computed as ``s·sqrt(mean((x/s)^2))`` with ``s = max|x|``, so they neither overflow nor
underflow for any finite samples.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from muarc.errors import MuarcInputError, MuarcTypeError

__all__ = [
    "MetricsInputError",
    "MetricsTypeError",
    "control_variation",
    "l2_norm",
    "moving_average",
    "moving_std",
    "tracking_metrics",
]


class MetricsInputError(MuarcInputError):
    """A signal or option of a metric has an impossible value (NaN, wrong length, ...)."""


class MetricsTypeError(MuarcTypeError):
    """A signal or option of a metric has the wrong type."""


def _real_1d(name: str, x: Any) -> np.ndarray:
    """``x`` as a finite, real 1-D float array, else an error naming ``name``."""
    if isinstance(x, str | bytes) or x is None:
        raise MetricsTypeError(f"{name}: expected a 1-D array of real samples, found {x!r}")
    arr = np.asarray(x)
    if np.iscomplexobj(arr):
        raise MetricsTypeError(f"{name}: expected real samples, found complex dtype {arr.dtype}")
    try:
        arr = np.asarray(arr, dtype=float)
    except (TypeError, ValueError):
        raise MetricsTypeError(
            f"{name}: expected a 1-D array of real samples, found {type(x).__name__}"
        ) from None
    if arr.ndim != 1:
        raise MetricsInputError(f"{name}: expected a 1-D array, found shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise MetricsInputError(
            f"{name}: expected finite samples, found {int(bad.sum())} NaN/inf, "
            f"first at index {k} ({arr[k]!r})"
        )
    return arr


def _rms(x: np.ndarray) -> float:
    """sqrt(mean(x^2)) without overflow/underflow: scale by max|x| before squaring."""
    s = float(np.max(np.abs(x)))
    if s == 0.0:
        return 0.0
    y = x / s
    return s * float(np.sqrt(np.mean(y * y)))


def l2_norm(x: np.ndarray) -> float:
    """Root-mean-square value ``sqrt(1/T int x^2 dt)`` on a uniform grid.

    Examples
    --------
    >>> from muarc.metrics import l2_norm
    >>> l2_norm([3.0, 4.0]) == (12.5) ** 0.5
    True
    >>> f"{l2_norm([3e300, 4e300]):.6e}"  # no overflow
    '3.535534e+300'
    """
    x = _real_1d("x", x)
    if x.size == 0:
        raise MetricsInputError("x: l2_norm needs at least one sample, found none")
    return _rms(x)


def control_variation(u: np.ndarray) -> float:
    """``c_u = L2[u_k - u_k-1] / L2[u]`` (dimensionless); 0 for a zero input.

    Parameters
    ----------
    u : array_like
        Control input samples (input units), at least two.

    Returns
    -------
    float
        ``c_u`` (dimensionless).

    Examples
    --------
    >>> from muarc.metrics import control_variation
    >>> round(control_variation([1.0, 2.0, 1.0, 2.0]), 4)
    0.6325
    >>> control_variation([0.0, 0.0])
    0.0
    """
    u = _real_1d("u", u)
    if u.size < 2:
        raise MetricsInputError(f"u: control_variation needs at least two samples, found {u.size}")
    s = float(np.max(np.abs(u)))
    if s == 0.0:
        return 0.0
    un = u / s  # the ratio is scale free; np.diff of un cannot overflow
    return _rms(np.diff(un)) / _rms(un)


def _window(n: int) -> int:
    if isinstance(n, bool) or not (isinstance(n, int | np.integer) and n >= 1):
        raise MetricsInputError(f"window must be an integer >= 1 (samples), got {n!r}")
    return int(n)


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average over ``window`` samples (shorter at the start).

    Parameters
    ----------
    x : array_like
        Samples (any unit).
    window : int
        Window length (samples, >= 1).

    Returns
    -------
    ndarray
        Moving average, same length and unit as ``x``.

    Examples
    --------
    >>> from muarc.metrics import moving_average
    >>> moving_average([1.0, 2.0, 3.0, 4.0], 2).tolist()
    [1.0, 1.5, 2.5, 3.5]
    """
    x = np.asarray(x, float)
    w = _window(window)
    c = np.concatenate([[0.0], np.cumsum(x)])
    idx = np.arange(1, x.size + 1)
    lo = np.maximum(idx - w, 0)
    return (c[idx] - c[lo]) / (idx - lo)


def moving_std(x: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving standard deviation (population) over ``window`` samples.

    Parameters
    ----------
    x : array_like
        Samples (any unit).
    window : int
        Window length (samples, >= 1).

    Returns
    -------
    ndarray
        Moving standard deviation, same length and unit as ``x``.

    Examples
    --------
    >>> from muarc.metrics import moving_std
    >>> moving_std([1.0, 2.0, 3.0, 4.0], 2).round(6).tolist()
    [0.0, 0.5, 0.5, 0.5]
    """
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


def _positive_seconds(name: str, value: Any, allow_zero: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise MetricsTypeError(f"{name}: expected a number of seconds, found {value!r}")
    v = float(value)
    ok = np.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise MetricsInputError(f"{name} must be {bound} and finite (s), got {value!r}")
    return v


def tracking_metrics(result: object, final_window: float = 10.0, settle: float = 0.2) -> dict:
    """eM, eF, eS, L2e, L2u, c_u of a simulation result (m and input units).

    Parameters
    ----------
    result
        Object with arrays ``t``, ``e``, ``u`` and, for eS, ``vd`` and ``ad``
        (e.g. :class:`muarc.sim.SimResult`).  ``t`` (s) must be finite and
        strictly increasing; all signals finite, real and of the length of ``t``.
    final_window : float
        Length of the final window for eF and eS (s, > 0); paper: 10 s.
    settle : float
        Time after a move before parking counts for eS (s, >= 0).

    Returns
    -------
    dict
        ``eM``, ``eF``, ``eS``, ``L2e`` (m), ``L2u`` (input units), ``c_u`` (-).
        ``eS`` is NaN when the result has no ``vd``/``ad`` or the final window
        holds no parked sample.

    Raises
    ------
    MetricsTypeError
        ``result`` lacks ``t``/``e``/``u``, a signal is complex or not numeric,
        an option is not a number.
    MetricsInputError
        A signal holds NaN/inf, lengths differ, ``t`` is not strictly increasing,
        or an option is out of range.

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from muarc.metrics import tracking_metrics
    >>> t = np.arange(0.0, 2.0, 1e-3)
    >>> r = SimpleNamespace(t=t, e=1e-6 * np.sin(2 * np.pi * t), u=np.ones_like(t))
    >>> m = tracking_metrics(r, final_window=1.0)
    >>> round(m["eM"] * 1e6, 6), round(m["L2u"], 12), m["c_u"]
    (1.0, 1.0, 0.0)
    """
    missing = [k for k in ("t", "e", "u") if not hasattr(result, k)]
    if missing:
        raise MetricsTypeError(
            "result: expected an object with arrays t, e, u (e.g. muarc.sim.SimResult), "
            f"found {type(result).__name__} without {', '.join(missing)}"
        )
    final_window = _positive_seconds("final_window", final_window, allow_zero=False)
    settle = _positive_seconds("settle", settle, allow_zero=True)
    t = _real_1d("t", result.t)
    e = _real_1d("e", result.e)
    u = _real_1d("u", result.u)
    if not (t.shape == e.shape == u.shape) or t.size < 2:
        raise MetricsInputError(
            f"t, e, u must be equal-length arrays (>= 2), got {t.shape}, {e.shape}, {u.shape}"
        )
    dt = np.diff(t)
    if not np.all(dt > 0):
        k = int(np.flatnonzero(~(dt > 0))[0])
        raise MetricsInputError(
            f"t: expected strictly increasing times, found t[{k + 1}] = {t[k + 1]!r} "
            f"<= t[{k}] = {t[k]!r}"
        )
    final = t >= t[-1] - final_window
    out = {
        "eM": float(np.max(np.abs(e))),
        "eF": float(np.max(np.abs(e[final]))),
        "L2e": _rms(e),
        "L2u": _rms(u),
        "c_u": control_variation(u),
    }
    es = float("nan")
    if hasattr(result, "vd") and hasattr(result, "ad"):
        vd = _real_1d("vd", result.vd)
        ad = _real_1d("ad", result.ad)
        for name, arr in (("vd", vd), ("ad", ad)):
            if arr.shape != t.shape:
                raise MetricsInputError(
                    f"{name}: expected {t.size} samples (the length of t), found {arr.size}"
                )
        moving = (vd != 0) | (ad != 0)
        last_move = np.where(moving, t, -np.inf)
        since = t - np.maximum.accumulate(last_move)
        parked = final & (since >= settle)
        if np.any(parked):
            es = float(np.max(np.abs(e[parked])))
    out["eS"] = es
    return out
