"""Open-loop figure and margins: L, S, T against the weights' bounds."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from muarc.report.figures import _db, _grid, _save, _subplots

__all__ = ["loop_margins", "plot_loop"]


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

    Parameters
    ----------
    path : path
        PNG file to write.
    omega : numpy.ndarray
        Frequencies (rad/s).
    plants, controllers : mapping
        ``{label: complex response on omega}`` (``plant_unit``, ``controller_unit``).
    plant : numpy.ndarray
        Complex plant response the loops ``L = K P`` are formed with.
    wunc : numpy.ndarray, optional
        Response of the multiplicative uncertainty weight (dimensionless).
    rs_target : float, optional
        Robust-stability margin target (-).
    title, controller_unit, plant_unit : str

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> w = np.logspace(0, 3, 20)
    >>> P = 1 / (0.6 * (1j * w) ** 2)
    >>> plot_loop(Path("loop.png"), w, {"P": P}, {"PD": 6e3 + 120j * w}, plant=P).name
    'loop.png'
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
