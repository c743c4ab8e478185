"""Time-domain figures: tracking errors (one panel per controller) and parameter estimates."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from muarc.report.figures import _grid, _save, _subplots

__all__ = ["THETA_UNITS", "plot_signals", "plot_theta", "plot_tracking"]


def _envelope(t: np.ndarray, y: np.ndarray, max_points: int = 8000) -> tuple[np.ndarray, ...]:
    """Min/max decimation for plotting: keeps every peak of a long signal visible."""
    t, y = np.asarray(t), np.asarray(y)
    n = len(y)
    k = int(np.ceil(2 * n / max_points))
    if k <= 1:
        return t, y
    m = n // k
    yb = y[: m * k].reshape(m, k)
    tb = t[: m * k].reshape(m, k)
    lo, hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(m)
    idx_t = np.stack([tb[rows, first], tb[rows, second]], axis=1).ravel()
    idx_y = np.stack([yb[rows, first], yb[rows, second]], axis=1).ravel()
    return idx_t, idx_y


def plot_tracking(
    path: Path,
    t: np.ndarray,
    yd: np.ndarray,
    errors: Mapping[str, np.ndarray],
    *,
    title: str = "",
    times: Mapping[str, np.ndarray] | None = None,
    zoom: tuple[float, float] | None = None,
) -> Path:
    """Desired trajectory and the tracking error of each controller in its own panel.

    All error panels share their axes (µm against s), as in the paper's
    Figs. 4–7; with ``zoom = (t0, t1)`` (s) a right-hand column shows that
    interval (e.g. one motion) in every panel.

    Parameters
    ----------
    path : path
        PNG file to write.
    t : numpy.ndarray
        Time (s).
    yd : numpy.ndarray
        Desired position on ``t`` (m).
    errors : mapping
        ``{label: tracking error (m)}`` (drawn in µm).
    title : str
    times : mapping, optional
        ``{label: time of that error (s)}`` where it differs from ``t``.
    zoom : (float, float), optional
        Interval (s) of the right-hand column.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> plot_tracking(Path("track.png"), t, 0.4 * t, {"C1": 1e-6 * np.sin(6 * t)}).name
    'track.png'
    """
    n = len(errors)
    ncol = 2 if zoom is not None else 1
    fig, axes = _subplots(
        n + 1,
        ncol,
        figsize=(11 if ncol == 2 else 8, 1.9 * n + 2.4),
        squeeze=False,
        sharex="col",
        sharey="row",
        height_ratios=[1.0] + [1.3] * n,
        width_ratios=[2.2, 1.0] if ncol == 2 else None,
    )
    emax = max((float(np.max(np.abs(e))) for e in errors.values()), default=1e-6) * 1e6
    for col in range(ncol):
        ax = axes[0, col]
        ax.plot(*_envelope(t, yd), color="k", lw=1)
        for r, (name, e) in enumerate(errors.items(), start=1):
            tt = t if times is None else times.get(name, t)
            a = axes[r, col]
            if col == 0:
                a.plot(*_envelope(tt, 1e6 * np.asarray(e)), lw=0.7, color=f"C{r - 1}")
                k = int(np.argmax(np.abs(e)))
                a.set_ylabel(f"{name}\ne (µm)", fontsize=8)
                a.text(
                    0.01,
                    0.93,
                    f"max |e| = {1e6 * abs(e[k]):.1f} µm",
                    fontsize=7,
                    transform=a.transAxes,
                    va="top",
                )
            else:
                sel = (tt >= zoom[0]) & (tt <= zoom[1])
                a.plot(tt[sel], 1e6 * np.asarray(e)[sel], lw=0.8, color=f"C{r - 1}")
            a.set_ylim(-1.08 * emax, 1.08 * emax)
        if col == 1:
            axes[0, 1].set_xlim(*zoom)
            axes[0, 1].set_title("zoom on one motion", fontsize=9)
        axes[-1, col].set_xlabel("time (s)")
    axes[0, 0].set_ylabel("y_d (m)")
    axes[0, 0].set_title(title)
    if ncol == 2:
        for a in axes[:, 0]:
            a.axvspan(*zoom, color="0.92", zorder=0)
    _grid(*axes.ravel())
    return _save(fig, path)


#: units of θ = [M, B, Af, Fdis] of eq. 8 with u a force (N)
THETA_UNITS = ("kg", "N·s/m", "N", "N")


def plot_theta(
    path: Path,
    t: np.ndarray,
    theta_hat: np.ndarray,
    *,
    true: Sequence[float] | None = None,
    bounds: tuple[Sequence[float], Sequence[float]] | None = None,
    names: Sequence[str] = ("M", "B", "Af", "Fdis"),
    units: Sequence[str] = THETA_UNITS,
    title: str = "Parameter estimates of C1",
) -> Path:
    """Estimated parameters over time (s), with the true values and the bounds of Ω_θ.

    Parameters
    ----------
    path : path
        PNG file to write.
    t : numpy.ndarray
        Time (s), shape (N,).
    theta_hat : numpy.ndarray
        Estimates, shape (N, p) (units ``units``).
    true : sequence of float, optional
        True values (horizontal dashed lines).
    bounds : (sequence of float, sequence of float), optional
        ``(theta_min, theta_max)`` of the box.
    names, units : sequence of str
        Parameter names and units (default ``M, B, Af, Fdis`` of eq. 8).
    title : str

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 11)
    >>> plot_theta(Path("theta.png"), t, np.tile([0.61, 0.23, 0.15, 0.0], (11, 1))).name
    'theta.png'
    """
    n = theta_hat.shape[1]
    fig, axes = _subplots(n, 1, figsize=(8, 1.6 * n + 1), sharex=True)
    axes = np.atleast_1d(axes)
    for i, ax in enumerate(axes):
        ax.plot(*_envelope(t, theta_hat[:, i]), lw=1, label="estimate")
        if true is not None:
            ax.axhline(true[i], color="k", ls="--", lw=0.8, label="twin value")
        if bounds is not None:
            ax.axhline(bounds[0][i], color="r", ls=":", lw=0.8)
            ax.axhline(bounds[1][i], color="r", ls=":", lw=0.8, label="bounds")
        unit = units[i] if i < len(units) else ""
        ax.set_ylabel(f"{names[i]} ({unit})" if unit else names[i])
        ax.grid(True, alpha=0.3)
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    return _save(fig, path)


def plot_signals(
    path: Path,
    t: np.ndarray,
    traces: Mapping[str, tuple[Mapping[str, np.ndarray], str]],
    *,
    title: str = "",
) -> Path:
    """Time signals, one panel per trace: ``{ylabel: ({legend: values}, unit)}``.

    Parameters
    ----------
    path : path
        PNG file to write.
    t : numpy.ndarray
        Time (s).
    traces : mapping
        Per panel, its curves ``{legend: values on t}`` and the unit of the y axis.
    title : str

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> t = np.linspace(0.0, 1.0, 101)
    >>> plot_signals(Path("signals.png"), t, {"u": ({"u": np.sin(6 * t)}, "N")}).name
    'signals.png'
    """
    n = len(traces)
    fig, axes = _subplots(n, 1, figsize=(8, 1.7 * n + 1), sharex=True, squeeze=False)
    for ax, (label, (curves, unit)) in zip(axes[:, 0], traces.items(), strict=True):
        for i, (name, v) in enumerate(curves.items()):
            ax.plot(*_envelope(t, np.asarray(v)), lw=0.8, color=f"C{i}", label=name)
        ax.set_ylabel(f"{label} ({unit})" if unit else label, fontsize=8)
        if len(curves) > 1:
            ax.legend(fontsize=7, loc="upper right")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("time (s)")
    _grid(*axes.ravel())
    return _save(fig, path)
