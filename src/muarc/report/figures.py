"""Figures of reports (matplotlib, Agg backend, imported lazily).

Every function takes plain numpy arrays, writes one PNG and returns its path;
nothing here calls ``show()``.  Every axis carries its unit.  Each function's
docstring shows a call (e.g. :func:`plot_magnitudes`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from muarc.report import rendering

__all__ = [
    "plot_bode",
    "plot_dk_history",
    "plot_frf",
    "plot_magnitudes",
    "plot_mu",
]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


#: resolution of every report figure (dots per inch)
DPI = 110

#: zlib level of the PNGs: below the default (6) the encoding is cheaper and the files
#: a little larger; the pixels are the same
PNG_COMPRESS_LEVEL = 3


def _save(fig, path: Path) -> Path:
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    path = Path(path)
    rendering.thin_log_minor_ticks(fig)
    fig.set_dpi(DPI)  # the layout is computed at the resolution savefig draws with
    # the renderer of this size and resolution serves the layout and savefig's draw
    rendering.share_mathtext_parser(fig.canvas.get_renderer())
    memos = rendering.tick_memos(fig)
    try:
        engine = fig.get_layout_engine()
        if engine is not None and not isinstance(engine, PlaceHolderLayoutEngine):
            # the layout, then a plain save: with an engine set, savefig draws the whole
            # figure once more only to run it (same pixels)
            engine.execute(fig)
            fig.set_layout_engine(None)
        png = path.suffix.lower() == ".png"
        kwargs = {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if png else {}
        fig.savefig(path, dpi=DPI, **kwargs)
    finally:
        for memo in memos:
            memo.remove()
    _plt().close(fig)
    return path


def _subplots(*args, **kwargs):
    # constrained layout is computed once, by _save (tight_layout renders twice)
    return _plt().subplots(*args, layout="constrained", **kwargs)


def _db(x: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.maximum(np.abs(x), 1e-300))


def _grid(*axes) -> None:
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)


def plot_bode(
    path: Path,
    omega: np.ndarray,
    responses: Mapping[str, np.ndarray],
    *,
    title: str = "",
    styles: Mapping[str, str] | None = None,
    band: tuple[float, float] | None = None,
    phase: bool = True,
) -> Path:
    """Bode plot (magnitude dB, unwrapped phase deg) of complex responses on ``omega`` (rad/s).

    ``phase=False`` draws the magnitude only (see also :func:`plot_magnitudes`).

    Parameters
    ----------
    path : path
        PNG file to write.
    omega : numpy.ndarray
        Frequencies (rad/s).
    responses : mapping
        ``{label: complex response on omega}``.
    title : str
    styles : mapping, optional
        ``{label: matplotlib format string}``.
    band : (float, float), optional
        Frequency band (rad/s) to shade.
    phase : bool
        Draw the phase panel.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> w = np.logspace(0, 3, 20)
    >>> plot_bode(Path("bode.png"), w, {"1/s": 1 / (1j * w)}).name
    'bode.png'
    """
    if not phase:
        return plot_magnitudes(path, omega, responses, title=title, styles=styles, band=band)
    fig, (ax_m, ax_p) = _subplots(2, 1, figsize=(8, 6), sharex=True)
    for name, resp in responses.items():
        style = (styles or {}).get(name, "-")
        resp = np.asarray(resp)
        ax_m.semilogx(omega, _db(resp), style, label=name, lw=1.2, ms=2)
        ax_p.semilogx(omega, np.degrees(np.unwrap(np.angle(resp))), style, lw=1.2, ms=2)
    if band is not None:
        for ax in (ax_m, ax_p):
            ax.axvspan(*band, color="0.9", zorder=0)
    ax_m.set_ylabel("magnitude (dB)")
    ax_p.set_ylabel("phase (deg, unwrapped)")
    ax_p.set_xlabel("frequency (rad/s)")
    ax_m.legend(loc="best", fontsize=8)
    ax_m.set_title(title)
    _grid(ax_m, ax_p)
    return _save(fig, path)


def plot_magnitudes(
    path: Path,
    omega: np.ndarray,
    responses: Mapping[str, np.ndarray],
    *,
    title: str = "",
    ylabel: str = "magnitude (dB)",
    styles: Mapping[str, str] | None = None,
    band: tuple[float, float] | None = None,
) -> Path:
    """Magnitudes (dB) of complex or real responses over ``omega`` (rad/s), one panel.

    Parameters
    ----------
    path : path
        PNG file to write.
    omega : numpy.ndarray
        Frequencies (rad/s).
    responses : mapping
        ``{label: response on omega}`` (complex or magnitudes, same unit for all).
    title, ylabel : str
    styles : mapping, optional
        ``{label: matplotlib format string}``.
    band : (float, float), optional
        Frequency band (rad/s) to shade.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> w = np.logspace(0, 3, 20)
    >>> plot_magnitudes(Path("mag.png"), w, {"|1/s|": 1 / w}, band=(10.0, 100.0)).name
    'mag.png'
    """
    fig, ax = _subplots(figsize=(8, 4.2))
    for name, resp in responses.items():
        ax.semilogx(
            omega, _db(np.asarray(resp)), (styles or {}).get(name, "-"), label=name, lw=1.3
        )
    if band is not None:
        ax.axvspan(*band, color="0.9", zorder=0, label="band of the fit")
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    _grid(ax)
    return _save(fig, path)


def plot_frf(
    path: Path,
    omega_meas: np.ndarray,
    frf: np.ndarray,
    omega: np.ndarray,
    models: Mapping[str, np.ndarray],
    *,
    title: str = "Frequency response of the stage (cf. the paper's Fig. 2)",
    reference: tuple[str, np.ndarray] | None = None,
    coherence: np.ndarray | None = None,
    unit: str = "m/N",
) -> Path:
    """Measured FRF (points on top) against model responses (lines), with fit diagnostics.

    Parameters
    ----------
    omega_meas, frf : numpy.ndarray
        Measured lines (rad/s) and the complex FRF there.
    omega : numpy.ndarray
        Grid of the model responses (rad/s).
    models : mapping
        ``{label: complex response on omega}``.
    reference : (str, numpy.ndarray), optional
        ``(label, model response at omega_meas)``: adds a residual panel
        ``|H / model - 1|`` (%) and aligns the measured phase to the model's
        unwrapped phase (no ±360° jumps from noise).
    coherence : numpy.ndarray, optional
        Per-line coherence (0 … 1): adds a coherence panel.
    unit : str
        Unit of the FRF (for the magnitude axis).

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> w = np.logspace(1, 3, 20)
    >>> H = 1 / (0.6 * (1j * w) ** 2)
    >>> plot_frf(Path("frf.png"), w, H, w, {"model": H}, reference=("model", H)).name
    'frf.png'
    """
    n_rows = 2 + (reference is not None) + (coherence is not None)
    ratios = [2.2, 1.4] + [1.0] * (n_rows - 2)
    fig, axes = _subplots(
        n_rows, 1, figsize=(8, 2.0 * n_rows + 1.5), sharex=True, height_ratios=ratios
    )
    ax_m, ax_p = axes[0], axes[1]
    for i, (name, resp) in enumerate(models.items()):
        resp = np.asarray(resp)
        ax_m.semilogx(omega, _db(resp), lw=1.0, color=f"C{i}", label=name, zorder=2)
        ax_p.semilogx(
            omega, np.degrees(np.unwrap(np.angle(resp))), lw=1.0, color=f"C{i}", zorder=2
        )
    frf = np.asarray(frf)
    if reference is not None:
        ref = np.asarray(reference[1])
        ph = np.unwrap(np.angle(ref)) + np.angle(frf / ref)
    else:
        ph = np.unwrap(np.angle(frf))
    # measured points last and on top: black, small, so the lines stay readable beneath
    meas = {"ls": "none", "marker": ".", "ms": 2.5, "color": "k", "alpha": 0.55, "zorder": 3}
    ax_m.semilogx(omega_meas, _db(frf), label="measured (twin)", **meas)
    ax_p.semilogx(omega_meas, np.degrees(ph), **meas)
    ax_m.set_ylabel(f"|P| (dB re 1 {unit})")
    ax_p.set_ylabel("phase (deg, unwrapped)")
    ax_m.set_title(title)
    ax_m.legend(fontsize=8, loc="lower left")
    row = 2
    if reference is not None:
        ax_r = axes[row]
        row += 1
        rel = 100 * np.abs(frf / ref - 1)
        ax_r.loglog(omega_meas, np.maximum(rel, 1e-3), **meas)
        ax_r.axhline(10, color="C3", lw=0.8, ls="--", label="10 %")
        ax_r.set_ylabel("|H/P_fit - 1| (%)")
        ax_r.set_title(f"residual against {reference[0]}", fontsize=9)
        ax_r.legend(fontsize=7, loc="upper left")
    if coherence is not None:
        ax_c = axes[row]
        ax_c.semilogx(omega_meas, np.asarray(coherence), **meas)
        ax_c.set_ylim(min(0.0, float(np.nanmin(coherence))), 1.05)
        ax_c.set_ylabel("coherence (-)")
    axes[-1].set_xlabel("frequency (rad/s)")
    _grid(*axes)
    return _save(fig, path)


def _mu_panel(ax, items, n0: int, n: int, freq_unit: str, sel) -> None:
    """mu curves of ``items`` (index offset ``n0`` of ``n`` for colours and widths)."""
    for i, (name, (omega, upper, lower)) in enumerate(items, start=n0):
        color = f"C{i}"
        lw = 1.3 + 1.6 * (n - 1 - i)
        omega, upper = np.asarray(omega), np.asarray(upper)
        k = int(np.argmax(upper))
        label = f"{name}, peak {upper[k]:.3g} at {omega[k]:.4g} {freq_unit}"
        if lower is not None:
            label += " (upper bound)"
        m = sel(omega)
        ax.plot(
            omega[m],
            upper[m],
            "-",
            color=color,
            lw=lw,
            alpha=0.9 if i == n - 1 else 0.55,
            label=label,
            zorder=2 + i,
        )
        if lower is not None:
            ax.plot(
                omega[m],
                np.asarray(lower)[m],
                "--",
                color=color,
                lw=0.9,
                label=f"{name} (lower bound)",
                zorder=2 + i,
            )


def _mu_levels(ax, target, floor, with_target: bool) -> None:
    ax.axhline(1.0, color="k", lw=1.0, label="mu = 1 (robustness limit)", zorder=1)
    if target is not None and with_target:
        ax.axhline(
            1.0 / target,
            color="C3",
            ls=":",
            lw=1.2,
            label=f"1/rs_target = 1/{target:g} = {1 / target:.3f}",
            zorder=1,
        )
    if floor is not None:
        ax.axhline(floor[1], color="0.4", ls="-.", lw=1.0, label=floor[0], zorder=1)


def plot_mu(
    path: Path,
    curves: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray | None]],
    *,
    title: str = "Structured singular value",
    ylabel: str = "mu (-)",
    target: float | None = None,
    floor: tuple[str, float] | None = None,
    log: bool = True,
    zoom: tuple[float, float] | None = None,
    freq_unit: str = "rad/s",
    separate: bool = False,
) -> Path:
    """mu upper (solid) and lower (dashed) bounds over frequency, log axis.

    ``curves`` maps a label to ``(frequency, upper, lower or None)`` (frequency in
    ``freq_unit``); each analysis may have its own grid, and its peak is given in
    the legend.  A line marks μ = 1 (the robustness limit); ``target`` adds a line
    at ``1/target`` (e.g. the RS target 1/1.13) and ``floor = (label, value)`` a
    labelled level (e.g. the NP floor 100ρ).  Curves drawn first are wider and
    lighter, so a later one on top of it (e.g. RP on NP) stays visible;
    ``separate=True`` draws one panel per curve instead (shared frequency axis; the
    ``1/target`` line on the panels whose label starts with "RS").  ``zoom = (w0,
    w1)`` (``freq_unit``) adds a right-hand panel with a linear μ axis over that band
    (ignored with ``separate``).

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> w = np.logspace(0, 3, 20)
    >>> plot_mu(Path("mu.png"), {"RS": (w, 0.8 / (1 + w / 100), None)}, target=1.13).name
    'mu.png'
    """
    items = list(curves.items())
    everything = lambda w: slice(None)  # noqa: E731
    if separate:
        fig, axes = _subplots(
            len(items), 1, figsize=(8, 2.2 + 2.0 * len(items)), sharex=True, squeeze=False
        )
        axes = list(axes[:, 0])
        for i, (ax, item) in enumerate(zip(axes, items, strict=True)):
            _mu_panel(ax, [item], i, i + 1, freq_unit, everything)  # own panel: one width
            _mu_levels(ax, target, floor, item[0].startswith("RS"))
            ax.set_xscale("log")
            if log:
                ax.set_yscale("log")
                # five decades below the peak (and 1): the reference lines stay apart
                top = max(float(np.max(item[1][1])), 1.0)
                ax.set_ylim(bottom=max(ax.get_ylim()[0], 1e-5 * top))
            ax.set_ylabel(f"{item[0]}: {ylabel}")
            ax.legend(fontsize=7, loc="best")
            _grid(ax)
        axes[-1].set_xlabel(f"frequency ({freq_unit})")
        axes[0].set_title(title)
        return _save(fig, path)
    if zoom is None:
        fig, ax = _subplots(figsize=(8, 4.4))
        axes = [ax]
    else:
        fig, axes = _subplots(1, 2, figsize=(11, 4.6), width_ratios=[1.7, 1.0])
    for j, ax in enumerate(axes):
        sel = everything if j == 0 else (lambda w: (w >= zoom[0]) & (w <= zoom[1]))
        _mu_panel(ax, items, 0, len(items), freq_unit, sel)
        ax.set_xscale("log")
        if log and j == 0:
            ax.set_yscale("log")
        _mu_levels(ax, target, floor, True)
        ax.set_xlabel(f"frequency ({freq_unit})")
        _grid(ax)
    axes[0].set_ylabel(ylabel)
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, loc="best")
    if zoom is not None:
        axes[1].set_xlim(*zoom)
        axes[1].set_ylim(bottom=0)
        axes[1].set_ylabel(ylabel)
        axes[1].set_title(f"zoom {zoom[0]:g}-{zoom[1]:g} {freq_unit} (linear mu)", fontsize=9)
    return _save(fig, path)


def plot_dk_history(
    path: Path,
    runs: Sequence[tuple[str, Sequence[float], Sequence[float]]],
    *,
    title: str = "D-K iteration history",
    floor: tuple[str, float] | None = None,
) -> Path:
    """Peak μ and K-step γ per D-K iteration, one colour per design run.

    ``floor = (label, value)`` marks a lower limit of both (e.g. the nominal
    performance floor 100ρ); the axis spans at least a factor of 2 around the
    values, so flat histories look flat.

    Parameters
    ----------
    path : path
        PNG file to write.
    runs : sequence of (str, sequence of float, sequence of float)
        ``(label, peak mu per iteration, gamma per K-step)`` (dimensionless).
    title : str
    floor : (str, float), optional
        Labelled lower limit.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> plot_dk_history(Path("dk.png"), [("design", [2.0, 1.5, 1.2], [2.1, 1.6])]).name
    'dk.png'
    """
    fig, ax = _subplots(figsize=(8, 4.2))
    values = []
    for i, (label, mu, gamma) in enumerate(runs):
        it = np.arange(1, len(mu) + 1)
        c = f"C{i % 10}"
        ax.plot(it, mu, "o-", color=c, label=f"{label}: peak mu (upper bound)")
        if len(gamma):
            ax.plot(
                it[: len(gamma)],
                gamma,
                "x--",
                color=c,
                alpha=0.7,
                label=f"{label}: gamma of the K-step",
            )
        for j, (x, y) in enumerate(zip(it, mu, strict=False)):
            text = f"mu {y:.4g}" + (f", gamma {gamma[j]:.4g}" if j < len(gamma) else "")
            ax.annotate(
                text,
                (x, y),
                textcoords="offset points",
                xytext=(4, 6 + 10 * i),
                fontsize=7,
                color=c,
            )
        values += [v for v in (*mu, *gamma) if v > 0]
    if floor is not None:
        ax.axhline(floor[1], color="0.3", ls="-.", lw=1.0, label=floor[0])
        values.append(floor[1])
    ax.set_yscale("log")
    if values:
        lo, hi = min(values), max(values)
        mid = np.sqrt(lo * hi)
        span = max(hi / lo, 4.0)
        ax.set_ylim(mid / np.sqrt(span) / 1.2, mid * np.sqrt(span) * 1.2)
    n_it = max((len(mu) for _, mu, _ in runs), default=1)
    ax.set_xlim(0.7, n_it + 0.8)  # room for the value labels
    ax.set_xlabel("D-K iteration (-)")
    ax.set_ylabel("peak mu, gamma (-)")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_title(title)
    _grid(ax)
    ax.legend(fontsize=7)
    return _save(fig, path)
