"""Figures of the "own stage" path: fit quality, uncertainty cover, sensitivities, loop.

matplotlib (Agg) is imported lazily; every function writes one PNG and returns
its path.  Frequencies in rad/s, magnitudes in dB.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from muarc.report.figures import _db, _subplots

__all__ = [
    "plot_fit_quality",
    "plot_loop",
    "plot_own_stage_summary",
    "plot_sensitivities",
    "plot_time_fit",
    "plot_weight_cover",
]


def _save(fig, path: Path) -> Path:
    from muarc.report.figures import _save as save

    return save(fig, path)


def plot_fit_quality(
    path: Path,
    omega: np.ndarray,
    H: np.ndarray,
    models: Mapping[str, np.ndarray],
    *,
    band: tuple[float, float] | None = None,
    coherence: np.ndarray | None = None,
    std: np.ndarray | None = None,
    title: str = "Measured FRF and fitted models",
    marks: Mapping[str, float] | None = None,
) -> Path:
    """Data against model responses on the data grid: magnitude, phase and relative error.

    The bottom panel shows ``|H_model / H - 1|`` (dB) per model and, when given,
    the noise level ``std/|H|`` and the coherence.  ``marks`` (label -> rad/s, e.g.
    the identified modes) are drawn as dotted vertical lines; the phase panel has
    the -180 deg line.

    Examples
    --------
    >>> w = np.geomspace(1, 100, 30)
    >>> H = 1 / (1j * w + 1)
    >>> plot_fit_quality("fit.png", w, H, {"model": H * 1.01}).name
    'fit.png'
    """
    n_ax = 3
    fig, axes = _subplots(
        n_ax, 1, figsize=(8, 8), sharex=True, gridspec_kw={"height_ratios": [2, 1.3, 1.3]}
    )
    ax_m, ax_p, ax_e = axes
    ax_m.semilogx(omega, _db(H), ".", ms=1.5, color="0.5", label="data")
    ax_p.semilogx(omega, np.degrees(np.angle(H)), ".", ms=1.5, color="0.5")
    for i, (name, resp) in enumerate(models.items()):
        resp = np.asarray(resp)
        ax_m.semilogx(omega, _db(resp), lw=1.2, color=f"C{i}", label=name)
        ax_p.semilogx(omega, np.degrees(np.angle(resp)), lw=1.0, color=f"C{i}")
        ax_e.semilogx(omega, _db(resp / H - 1.0), lw=0.8, color=f"C{i}", label=f"{name} error")
    if std is not None:
        ax_e.semilogx(
            omega,
            _db(np.asarray(std) / np.abs(H)),
            color="k",
            lw=0.6,
            alpha=0.6,
            label="noise std/|H|",
        )
    if coherence is not None:
        ax_c = ax_e.twinx()
        ax_c.semilogx(omega, coherence, color="0.6", lw=0.6)
        ax_c.set_ylabel("coherence", color="0.5")
        ax_c.set_ylim(0, 1.05)
    if band is not None:
        for ax in axes:
            ax.axvspan(band[0], band[1], color="0.93", zorder=0)
    for i, (label, wm) in enumerate((marks or {}).items()):
        for ax in axes:
            ax.axvline(wm, color="0.4", ls=":", lw=0.8)
        ax_m.annotate(
            label,
            (wm, 0.98 - 0.06 * (i % 3)),
            xycoords=("data", "axes fraction"),
            fontsize=7,
            ha="left",
            va="top",
            rotation=0,
        )
    ax_p.axhline(-180.0, color="0.3", lw=0.6, ls="--")
    ax_m.set_ylabel("|H| (dB)")
    ax_p.set_ylabel("phase (deg)")
    ax_e.set_ylabel("|H_model/H - 1| (dB)")
    ax_e.set_xlabel("frequency (rad/s)")
    ax_m.set_title(title)
    ax_m.legend(fontsize=8)
    ax_e.legend(fontsize=7, loc="lower right")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def plot_weight_cover(
    path: Path,
    omega: np.ndarray,
    bound: np.ndarray,
    weights: Mapping[str, np.ndarray],
    *,
    title: str = "Multiplicative model error and uncertainty weights",
) -> Path:
    """The per-line error bound (dots) and weight magnitudes (lines), both in dB.

    Examples
    --------
    >>> w = np.geomspace(1, 100, 30)
    >>> plot_weight_cover("w.png", w, 0.1 * w / 10, {"W": 0.2 * w / 10}).suffix
    '.png'
    """
    fig, ax = _subplots(figsize=(8, 4.2))
    ax.semilogx(omega, _db(bound), ".", ms=1.5, color="0.5", label="error bound (data)")
    for i, (name, mag) in enumerate(weights.items()):
        ax.semilogx(omega, _db(mag), lw=1.3, color=f"C{i}", label=name)
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("magnitude (dB)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_time_fit(
    path: Path,
    t: np.ndarray,
    u: np.ndarray,
    u_model: np.ndarray,
    *,
    title: str = "Time-domain least squares: measured input and model force",
) -> Path:
    """Measured input against ``M a + B v + Af Sf(v) - Fdis`` of the estimate, and the residual.

    Examples
    --------
    >>> t = np.linspace(0, 1, 50)
    >>> plot_time_fit("td.png", t, np.sin(t), np.sin(t) + 0.01).name
    'td.png'
    """
    fig, (ax_u, ax_r) = _subplots(
        2, 1, figsize=(8, 5), sharex=True, gridspec_kw={"height_ratios": [2, 1]}
    )
    ax_u.plot(t, u, lw=0.6, color="0.5", label="measured u")
    ax_u.plot(t, u_model, lw=0.8, label="model")
    ax_r.plot(t, np.asarray(u) - np.asarray(u_model), lw=0.6, color="C3")
    ax_u.set_ylabel("input")
    ax_r.set_ylabel("residual")
    ax_r.set_xlabel("time (s)")
    ax_u.set_title(title)
    ax_u.legend(fontsize=8)
    for ax in (ax_u, ax_r):
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


def plot_sensitivities(
    path: Path,
    omega: np.ndarray,
    curves: Mapping[str, np.ndarray],
    bounds: Mapping[str, tuple[str, np.ndarray, float]],
    *,
    title: str = "Closed-loop functions against inverse weights",
) -> Path:
    """``|S|, |T|, |KS|, |GS|`` (one panel each) with the bounds ``1/|W|`` that apply to them.

    Examples
    --------
    >>> w = np.geomspace(1, 100, 20)
    >>> c = {k: np.ones(20) for k in ("S", "T", "KS", "GS")}
    >>> plot_sensitivities("s.png", w, c, {"T < 1/|W3|": ("T", 2 * np.ones(20), 0.5)}).name
    's.png'
    """
    names = list(curves)
    fig, axes = _subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, name in zip(np.ravel(axes), names, strict=False):
        ax.semilogx(omega, _db(curves[name]), lw=1.4, color="k", label=f"|{name}|")
        for i, (label, (cname, inv, peak)) in enumerate(bounds.items()):
            if cname == name:
                ax.semilogx(
                    omega,
                    _db(inv),
                    "--",
                    lw=1.0,
                    color=f"C{i}",
                    label=f"{label} (peak ratio {peak:.3g})",
                )
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("dB")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6, loc="best")
    for ax in np.ravel(axes)[2:]:
        ax.set_xlabel("frequency (rad/s)")
    fig.suptitle(title)
    return _save(fig, path)


def plot_loop(
    path: Path,
    omega: np.ndarray,
    L: np.ndarray,
    *,
    margins: Mapping[str, float] | None = None,
    title: str = "Loop gain L = G K",
) -> Path:
    """Bode plot of the loop gain and its Nyquist curve with the unit circle around -1.

    Examples
    --------
    >>> w = np.geomspace(0.1, 10, 50)
    >>> plot_loop("L.png", w, 1 / (1j * w * (1j * w + 1)), margins={"pm": 51.8}).name
    'L.png'
    """
    fig, (ax_b, ax_n) = _subplots(1, 2, figsize=(11, 4.5))
    ax_b.semilogx(omega, _db(L), lw=1.3, label="|L| (dB)")
    ax_b.axhline(0, color="k", lw=0.6)
    ax2 = ax_b.twinx()
    ax2.semilogx(omega, np.degrees(np.unwrap(np.angle(L))), lw=0.9, color="C1")
    ax2.set_ylabel("phase (deg)", color="C1")
    ax_b.set_xlabel("frequency (rad/s)")
    ax_b.set_ylabel("|L| (dB)")
    ax_b.grid(True, which="both", alpha=0.3)
    m = np.abs(L) < 20
    ax_n.plot(L.real[m], L.imag[m], lw=1.2)
    ax_n.plot(L.real[m], -L.imag[m], lw=0.6, ls=":", color="C0")
    th = np.linspace(0, 2 * np.pi, 200)
    ax_n.plot(-1 + np.cos(th), np.sin(th), color="0.6", lw=0.6)
    ax_n.plot([-1], [0], "r+", ms=10)
    ax_n.set_xlim(-3, 1.5)
    ax_n.set_ylim(-2.5, 2.5)
    ax_n.set_aspect("equal")
    ax_n.grid(True, alpha=0.3)
    ax_n.set_title("Nyquist (|L| < 20)", fontsize=9)
    if margins:
        txt = "\n".join(f"{k}: {v:.3g}" for k, v in margins.items())
        ax_n.text(0.02, 0.02, txt, transform=ax_n.transAxes, fontsize=7, va="bottom")
    ax_b.set_title(title)
    return _save(fig, path)


def plot_own_stage_summary(
    path: Path,
    omega: np.ndarray,
    H: np.ndarray,
    model: np.ndarray,
    t: np.ndarray,
    errors: Mapping[str, np.ndarray],
    *,
    title: str = "Own stage: measured FRF and fitted model; compiled controller on the twin",
) -> Path:
    """Two panels: FRF data against the fitted model (dB), tracking errors (um) per runtime.

    Examples
    --------
    >>> w = np.geomspace(1, 100, 30)
    >>> t = np.linspace(0, 1, 40)
    >>> plot_own_stage_summary("own.png", w, 1 / (1j * w), 1 / (1j * w), t,
    ...                        {"C": 1e-6 * np.sin(t)}).name
    'own.png'
    """
    from muarc.report.timefigures import _envelope

    fig, (ax_f, ax_e) = _subplots(1, 2, figsize=(11, 4.2))
    ax_f.semilogx(omega, _db(H), ".", ms=1.5, color="0.55", label="measured FRF")
    ax_f.semilogx(omega, _db(model), lw=1.2, color="C0", label="fitted stage model")
    ax_f.set_xlabel("frequency (rad/s)")
    ax_f.set_ylabel("|P| (dB, m per input unit)")
    ax_f.grid(True, which="both", alpha=0.3)
    ax_f.legend(fontsize=8)
    styles = ("-", "--", ":")
    for i, (name, e) in enumerate(errors.items()):
        ax_e.plot(*_envelope(t, 1e6 * np.asarray(e)), styles[i % 3], lw=0.8, label=name)
    ax_e.set_xlabel("time (s)")
    ax_e.set_ylabel("tracking error (um)")
    ax_e.grid(True, alpha=0.3)
    ax_e.legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)
