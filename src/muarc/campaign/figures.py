"""Figures of a campaign report (matplotlib, Agg backend, imported lazily).

Each function takes plain arrays, writes one PNG and returns its path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

# one Agg backend setup and one save (dpi, close) for every report figure of muarc
from muarc.report.figures import _plt, _save

__all__ = ["plot_distributions", "plot_heatmaps", "plot_scatter"]

_MAX_POINTS = 4000  # scatter points per group drawn (a seeded subsample beyond)


def _label(name: str, unit: str) -> str:
    return f"{name} ({unit})" if unit else name


def plot_distributions(
    path: Path, groups: Mapping[str, np.ndarray], metric: str, unit: str
) -> Path:
    """Histogram (left) and empirical CDF (right) of one metric, one colour per group.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> plot_distributions("e.png", {"A": rng.normal(5, 1, 50)}, "eM", "µm").name
    'e.png'
    """
    plt = _plt()
    # fixed margins: a constrained layout doubles the drawing time of these simple panels
    fig, (ax_h, ax_c) = plt.subplots(1, 2, figsize=(9, 3.4))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.15, top=0.9, wspace=0.22)
    finite = [v[np.isfinite(v)] for v in groups.values()]
    allv = np.concatenate(finite) if finite else np.zeros(0)
    bins = np.histogram_bin_edges(allv, bins=30) if allv.size else 10
    for (name, _), v in zip(groups.items(), finite, strict=True):
        if not v.size:
            continue
        ax_h.hist(v, bins=bins, histtype="step", lw=1.2, label=f"{name} (n={v.size})")
        xs = np.sort(v)
        ax_c.step(xs, np.arange(1, xs.size + 1) / xs.size, where="post", lw=1.2, label=name)
    ax_h.set_xlabel(_label(metric, unit))
    ax_h.set_ylabel("runs")
    ax_c.set_xlabel(_label(metric, unit))
    ax_c.set_ylabel("fraction of runs ≤ x")
    ax_c.set_ylim(0, 1.02)
    for ax in (ax_h, ax_c):
        ax.grid(True, alpha=0.3)
    if len(groups) > 1:
        ax_h.legend(fontsize=7)
    ax_h.set_title(f"{metric}: histogram")
    ax_c.set_title(f"{metric}: empirical CDF")
    return _save(fig, path)


def plot_scatter(
    path: Path,
    params: Mapping[str, tuple[np.ndarray, str]],
    y: np.ndarray,
    metric: str,
    unit: str,
    groups: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """A metric against each varied parameter (one panel each), coloured by group.

    ``params``: ``{name: (values, unit)}``; ``groups``: ``{label: boolean mask}``.

    Parameters
    ----------
    path : Path
        Image file to write.
    params : mapping
        ``{name: (values, unit)}`` of the varied parameters.
    y : ndarray
        Metric per run.
    metric, unit : str
        Name and unit of the metric.
    groups : mapping, optional
        ``{label: boolean mask}``.

    Returns
    -------
    Path
        The written file.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.campaign.figures import plot_scatter
    >>> plot_scatter("s.png", {"a": (np.array([1.0, 2.0, 3.0]), "")}, np.array([1.0, 4.0, 9.0]),
    ...              "eM", "um").name
    's.png'
    """
    plt = _plt()
    n = len(params)
    ncol = min(n, 3)
    nrow = int(np.ceil(n / ncol))
    fig, axes = plt.subplots(
        nrow, ncol, figsize=(3.3 * ncol + 0.6, 2.8 * nrow + 0.4), squeeze=False
    )
    fig.subplots_adjust(
        left=0.09,
        right=0.98,
        bottom=0.5 / (2.8 * nrow + 0.4) + 0.08,
        top=1 - 0.55 / (2.8 * nrow + 0.4),
        wspace=0.35,
        hspace=0.45,
    )
    groups = groups or {"": np.ones(y.size, dtype=bool)}
    rng = np.random.default_rng(0)
    for ax, (pname, (x, punit)) in zip(axes.flat, params.items(), strict=False):
        for label, mask in groups.items():
            idx = np.flatnonzero(mask & np.isfinite(y))
            if idx.size > _MAX_POINTS:
                idx = np.sort(rng.choice(idx, _MAX_POINTS, replace=False))
            ax.plot(x[idx], y[idx], ".", ms=2.5, alpha=0.5, label=label or None)
        xf = x[np.isfinite(x)]
        if xf.size and xf.min() > 0 and xf.max() >= 20 * xf.min():
            ax.set_xscale("log")  # e.g. a geometric grid of jerk limits
        ax.set_xlabel(_label(pname, punit))
        ax.set_ylabel(_label(metric, unit))
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    if len(groups) > 1:
        axes.flat[0].legend(fontsize=7, markerscale=3)
    fig.suptitle(f"{metric} against the varied parameters")
    return _save(fig, path)


def plot_heatmaps(
    path: Path,
    x: Sequence[float],
    y: Sequence[float],
    panels: Mapping[str, tuple[np.ndarray, np.ndarray]],
    *,
    xlabel: str,
    ylabel: str,
    title: str,
    ratio_label: str,
) -> Path:
    """Heat maps of a paired ratio (log colour scale around 1) with the win fraction written.

    ``panels``: ``{panel title: (median ratio, win fraction)}``, both of shape
    ``(len(y), len(x))``; a ratio < 1 (blue) means the first value is better.

    Parameters
    ----------
    path : Path
        Image file to write.
    x, y : sequence of float
        Values of the two heat-map parameters.
    panels : mapping
        ``{panel title: (median ratio, win fraction)}``, both of shape
        ``(len(y), len(x))``; a ratio < 1 (blue) means the first value is better.
    xlabel, ylabel, title, ratio_label : str
        Labels.

    Returns
    -------
    Path
        The written file.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.campaign.figures import plot_heatmaps
    >>> panels = {"all": (np.array([[0.5, 2.0]]), np.array([[1.0, 0.0]]))}
    >>> plot_heatmaps("h.png", [1.0, 2.0], [1.0], panels, xlabel="jmax", ylabel="amax",
    ...               title="A/B", ratio_label="eM ratio").name
    'h.png'
    """
    plt = _plt()
    from matplotlib.colors import LogNorm

    n = len(panels)
    ncol = min(n, 2)
    nrow = int(np.ceil(n / ncol))
    fig, axes = plt.subplots(
        nrow, ncol, figsize=(5.2 * ncol, 3.9 * nrow), layout="constrained", squeeze=False
    )
    ratios = np.concatenate([np.ravel(r) for r, _ in panels.values()])
    ratios = ratios[np.isfinite(ratios) & (ratios > 0)]
    span = float(np.max(np.abs(np.log10(ratios)))) if ratios.size else 0.3
    span = max(span, 0.05)
    norm = LogNorm(10**-span, 10**span)
    im = None
    for ax, (ptitle, (ratio, win)) in zip(axes.flat, panels.items(), strict=False):
        im = ax.imshow(
            np.where(np.isfinite(ratio), ratio, np.nan),
            origin="lower",
            cmap="RdBu_r",
            norm=norm,
            aspect="auto",
        )
        for i in range(ratio.shape[0]):
            for j in range(ratio.shape[1]):
                if np.isfinite(ratio[i, j]):
                    ax.text(
                        j,
                        i,
                        f"{ratio[i, j]:.2f}\n{100 * win[i, j]:.0f}%",
                        ha="center",
                        va="center",
                        fontsize=7,
                    )
        ax.set_xticks(range(len(x)), [f"{v:g}" for v in x])
        ax.set_yticks(range(len(y)), [f"{v:g}" for v in y])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(ptitle, fontsize=10)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    if im is not None:
        cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8, label=ratio_label)
        lo, hi = norm.vmin, norm.vmax
        steps = (
            (0.25, 0.5, 1.0, 2.0, 4.0)
            if hi / lo > 4
            else (0.5, 0.67, 0.8, 0.9, 1.0, 1.11, 1.25, 1.5, 2.0)
        )
        ticks = [t for t in steps if lo <= t <= hi]
        cb.ax.minorticks_off()
        cb.set_ticks(ticks, labels=[f"{t:g}" for t in ticks])
    fig.suptitle(title)
    return _save(fig, path)
