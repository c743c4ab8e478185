"""Figures of reports (matplotlib, Agg backend, imported lazily).

Every function takes plain numpy arrays, writes one PNG and returns its path;
nothing here calls ``show()``.  Every axis carries its unit.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> from muarc.report import figures
>>> w = np.logspace(0, 3, 50)
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> figures.plot_magnitudes(folder / "w.png", w, {"|1/s|": 1 / w}).name
'w.png'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

__all__ = [
    "loop_margins",
    "plot_bode",
    "plot_dk_history",
    "plot_frf",
    "plot_loop",
    "plot_magnitudes",
    "plot_mu",
    "plot_theta",
    "plot_tracking",
]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    path = Path(path)
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def _subplots(*args, **kwargs):
    # constrained layout is computed once, at save time (tight_layout renders twice)
    return _plt().subplots(*args, layout="constrained", **kwargs)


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
    """Magnitudes (dB) of complex or real responses over ``omega`` (rad/s), one panel."""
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
) -> Path:
    """mu upper (solid) and lower (dashed) bounds over frequency (rad/s), log axis.

    ``curves`` maps a label to ``(omega, upper, lower or None)``; each analysis
    may have its own grid, and its peak is given in the legend.  A line marks
    μ = 1 (the robustness limit); ``target`` adds a line at ``1/target`` (e.g.
    the RS target 1/1.13) and ``floor = (label, value)`` a labelled level
    (e.g. the NP floor 100ρ).  Curves drawn first are wider and lighter, so a
    later one on top of it (e.g. RP on NP) stays visible.  ``zoom = (w0, w1)``
    (rad/s) adds a right-hand panel with a linear μ axis over that band.
    """
    if zoom is None:
        fig, ax = _subplots(figsize=(8, 4.4))
        axes = [ax]
    else:
        fig, axes = _subplots(1, 2, figsize=(11, 4.6), width_ratios=[1.7, 1.0])
    n = len(curves)
    for j, ax in enumerate(axes):
        for i, (name, (omega, upper, lower)) in enumerate(curves.items()):
            color = f"C{i}"
            lw = 1.3 + 1.6 * (n - 1 - i)
            omega, upper = np.asarray(omega), np.asarray(upper)
            k = int(np.argmax(upper))
            label = f"{name}, peak {upper[k]:.3g} at {omega[k]:.0f} rad/s"
            if lower is not None:
                label += " (upper bound)"
            sel = slice(None) if j == 0 else (omega >= zoom[0]) & (omega <= zoom[1])
            ax.plot(omega[sel], upper[sel], "-", color=color, lw=lw,
                    alpha=0.9 if i == n - 1 else 0.55, label=label, zorder=2 + i)  # fmt: skip
            if lower is not None:
                ax.plot(omega[sel], np.asarray(lower)[sel], "--", color=color, lw=0.9,
                        label=f"{name} (lower bound)", zorder=2 + i)  # fmt: skip
        ax.set_xscale("log")
        if log and j == 0:
            ax.set_yscale("log")
        ax.axhline(1.0, color="k", lw=1.0, label="mu = 1 (robustness limit)", zorder=1)
        if target is not None:
            ax.axhline(1.0 / target, color="C3", ls=":", lw=1.2,
                       label=f"1/{target:g} = {1 / target:.3f} (RS target)", zorder=1)  # fmt: skip
        if floor is not None:
            ax.axhline(floor[1], color="0.4", ls="-.", lw=1.0, label=floor[0], zorder=1)
        ax.set_xlabel("frequency (rad/s)")
        _grid(ax)
    axes[0].set_ylabel(ylabel)
    axes[0].set_title(title)
    axes[0].legend(fontsize=7, loc="best")
    if zoom is not None:
        axes[1].set_xlim(*zoom)
        axes[1].set_ylim(bottom=0)
        axes[1].set_ylabel(ylabel)
        axes[1].set_title(f"zoom {zoom[0]:g}-{zoom[1]:g} rad/s (linear mu)", fontsize=9)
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
    """
    fig, ax = _subplots(figsize=(8, 4.2))
    values = []
    for i, (label, mu, gamma) in enumerate(runs):
        it = np.arange(1, len(mu) + 1)
        c = f"C{i % 10}"
        ax.plot(it, mu, "o-", color=c, label=f"{label}: peak mu (upper bound)")
        if len(gamma):
            ax.plot(it[: len(gamma)], gamma, "x--", color=c, alpha=0.7,
                    label=f"{label}: gamma of the K-step")  # fmt: skip
        for j, (x, y) in enumerate(zip(it, mu, strict=False)):
            text = f"mu {y:.4g}" + (f", gamma {gamma[j]:.4g}" if j < len(gamma) else "")
            ax.annotate(text, (x, y), textcoords="offset points", xytext=(4, 6 + 10 * i),
                        fontsize=7, color=c)  # fmt: skip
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


def loop_margins(omega: np.ndarray, L: np.ndarray) -> dict[str, float]:
    """Gain and phase margins of a SISO loop from its response on a grid.

    Parameters
    ----------
    omega : numpy.ndarray
        Increasing frequencies (rad/s).
    L : numpy.ndarray
        Loop response ``K P`` there (negative feedback).

    Returns
    -------
    dict
        ``wc`` (last gain crossover, rad/s), ``pm`` (deg), ``w180`` (first
        -180° phase crossing above ``wc``, rad/s), ``gm_db``; NaN where absent.

    Examples
    --------
    >>> w = np.logspace(-1, 2, 2000)
    >>> m = loop_margins(w, 1 / (1j * w * (1j * w + 1)))
    >>> round(m["pm"])
    52
    """
    mag = np.abs(L)
    ph = np.degrees(np.unwrap(np.angle(L)))
    out = {"wc": np.nan, "pm": np.nan, "w180": np.nan, "gm_db": np.nan}
    down = np.nonzero((mag[:-1] >= 1) & (mag[1:] < 1))[0]
    if down.size:
        k = down[-1]
        out["wc"] = float(omega[k])
        out["pm"] = float((ph[k] + 360) % 360 - 180)  # 180° + phase, in (-180, 180]
    # phase crossings of -180 (mod 360)
    wrapped = (ph + 180) % 360 - 180  # -180 <-> 180 jumps mark the crossings
    cross = np.nonzero(np.abs(np.diff(wrapped)) > 180)[0]
    if np.isfinite(out["wc"]):
        cross = cross[omega[cross] > out["wc"]]
    if cross.size:
        k = cross[0]
        out["w180"] = float(omega[k])
        out["gm_db"] = float(-_db(mag[k]))
    return out


def plot_loop(
    path: Path,
    omega: np.ndarray,
    plants: Mapping[str, np.ndarray],
    controllers: Mapping[str, np.ndarray],
    *,
    plant: np.ndarray,
    wunc: np.ndarray | None = None,
    rs_target: float | None = None,
    title: str = "Plant, controllers and loop",
    controller_unit: str = "N/m",
    plant_unit: str = "m/N",
) -> Path:
    """Loop-shaping figure: plant, controllers, loop gain with margins, S and T against 1/W.

    Six panels: |P| of the plants; |K| of the controllers; |L| = |K P| and the
    phase of L with the gain crossover, phase and gain margins; |S| with its
    peak; |T| against ``1/|wunc|`` (robust stability for a multiplicative
    uncertainty ``wunc Δ``: |T| < 1/|wunc|, and ``1/(rs_target |wunc|)`` for
    the margin target).  ``plant`` is the response the loops are formed with.
    """
    fig, axes = _subplots(3, 2, figsize=(11, 9.5), sharex=True)
    (a_p, a_k), (a_l, a_ph), (a_s, a_t) = axes
    for i, (name, r) in enumerate(plants.items()):
        a_p.semilogx(omega, _db(r), color=f"C{i + 4}", lw=1.2, label=name)
    a_p.set_ylabel(f"|P| (dB re 1 {plant_unit})")
    a_p.set_title("plant", fontsize=9)
    for i, (name, k) in enumerate(controllers.items()):
        c = f"C{i}"
        L = np.asarray(k) * np.asarray(plant)
        S = 1 / (1 + L)
        T = L / (1 + L)
        m = loop_margins(omega, L)
        a_k.semilogx(omega, _db(k), color=c, lw=1.2, label=name)
        a_l.semilogx(omega, _db(L), color=c, lw=1.2, label=name)
        a_ph.semilogx(omega, np.degrees(np.unwrap(np.angle(L))), color=c, lw=1.2)
        if np.isfinite(m["wc"]):
            a_l.plot(m["wc"], 0, "o", color=c, ms=5)
            text = f"{name}: PM {m['pm']:.0f}° at {m['wc']:.0f} rad/s"
            if np.isfinite(m["gm_db"]):
                text += f"; GM {m['gm_db']:.1f} dB at {m['w180']:.0f} rad/s"
            a_ph.annotate(text, xy=(0.02, 0.06 + 0.1 * i), xycoords="axes fraction",
                          fontsize=7, color=c)  # fmt: skip
        a_s.semilogx(omega, _db(S), color=c, lw=1.2, label=f"|S|, {name}")
        k_s = int(np.argmax(np.abs(S)))
        a_s.annotate(f"peak {_db(S[k_s]):.1f} dB", (omega[k_s], _db(S[k_s])), fontsize=7,
                     color=c, textcoords="offset points", xytext=(4, 2 + 9 * i))  # fmt: skip
        a_t.semilogx(omega, _db(T), color=c, lw=1.2, label=f"|T|, {name}")
    if wunc is not None:
        a_t.semilogx(omega, -_db(wunc), color="k", lw=1.2, ls="--", label="1/|wunc|")
        if rs_target is not None:
            a_t.semilogx(omega, -_db(wunc) - _db(rs_target), color="C3", lw=1.0, ls=":",
                         label=f"1/({rs_target:g} |wunc|): RS target")  # fmt: skip
    a_k.set_ylabel(f"|K| (dB re 1 {controller_unit})")
    a_k.set_title("controllers (e in m -> u)", fontsize=9)
    a_l.axhline(0, color="k", lw=0.8)
    a_l.set_ylabel("|L| = |K P| (dB)")
    a_ph.axhline(-180, color="k", lw=0.8)
    a_ph.set_ylabel("phase of L (deg, unwrapped)")
    a_s.axhline(0, color="k", lw=0.8)
    a_s.set_ylabel("|S| = |1/(1+L)| (dB)")
    a_t.set_ylabel("|T| = |L/(1+L)| (dB)")
    for ax in (a_s, a_t):
        ax.set_ylim(-80, 30)
        ax.set_xlabel("frequency (rad/s)")
    for ax in (a_p, a_k, a_l, a_s, a_t):
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title)
    _grid(*axes.ravel())
    return _save(fig, path)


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
    """
    n = len(errors)
    ncol = 2 if zoom is not None else 1
    fig, axes = _subplots(
        n + 1, ncol, figsize=(11 if ncol == 2 else 8, 1.9 * n + 2.4), squeeze=False,
        sharex="col", sharey="row", height_ratios=[1.0] + [1.3] * n,
        width_ratios=[2.2, 1.0] if ncol == 2 else None,
    )  # fmt: skip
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
                a.text(0.01, 0.93, f"max |e| = {1e6 * abs(e[k]):.1f} µm", fontsize=7,
                       transform=a.transAxes, va="top")  # fmt: skip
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
    """Estimated parameters over time (s), with the true values and the bounds of Ω_θ."""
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
