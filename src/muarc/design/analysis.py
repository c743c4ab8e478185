"""Analysis of a given controller against a model and a weight set.

:func:`analyze_controller` reports, for ``u = K (yd - y)`` (error in metres) on the
user's nominal model ``G`` (and optionally a full model):

- mu_RS / mu_NP / mu_RP of the generalised plant of the weight structure
  (:func:`muarc.robust.robust_report`, rho-scaled performance channels);
- classic loop margins of ``L = G K`` (gain and phase margins, their
  frequencies, and the stability margin ``min |1 + L|``) from a dense
  frequency response (:func:`control.stability_margins`);
- the balanced (skew 0) disk margin ``alpha = 1/||S - 1/2||_inf`` with its
  gain and phase margins ``[(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)]``
  and ``2 arctan(alpha/2)`` (Seiler, Packard & Gahinet, IEEE Control Systems
  Magazine 40(5), 2020, sec. "Disk margins for SISO feedback loops");
- ``|S|, |T|, |KS|, |GS|`` against the inverse weights of each closed-loop
  channel (each entry of the performance block must stay below 1 for nominal
  performance: ``|curve| < 1/|weight|``);
- with the discrete controller and plant, the margins of the loop that runs
  (:func:`muarc.design.margins.loop_summary`: crossover, lower and upper gain
  margins, phase and delay margins of the sampled loop).

:func:`loop_plants` rebuilds, from a plant model file, the plants a design was
made on (the w-plane model of the sampled plant with its delay, or the model
itself) and checks them against the design plant a controller file records.

The disk margin comes from :func:`muarc.robust.diskmargin`; when that gives no
finite margin, the closed form above is computed instead (``disk_source`` says
which).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import control as ct
import numpy as np

from muarc.design.checks import robust_report_safe
from muarc.design.margins import LoopMargins, loop_margins, loop_summary
from muarc.design.plants import generalized_plant, unit_scale
from muarc.robust.report import RobustReport

__all__ = [
    "W_PLANE_KINDS",
    "ControllerAnalysis",
    "LoopPlants",
    "analyze_controller",
    "loop_plants",
]

#: kinds of ``data.design.design_plant`` whose ``K`` is the w-plane prototype of ``K_discrete``
#: on the nominal model with its delay, sampled by a zero-order hold with computation delay
W_PLANE_KINDS = ("w_plane", "frf_tuned")


@dataclass(frozen=True)
class ControllerAnalysis:
    """Result of :func:`analyze_controller`.

    Attributes
    ----------
    structure : str
        ``"fig3"``, ``"mixsyn"``, or ``"none"`` (no weights: margins only).
    rho : float
        Performance scale used for mu_NP, mu_RP and the bounds.
    report : RobustReport or None
        None without weights.
    mu_rs, mu_np, mu_rp, rs_margin : float
        NaN without weights.
    stable : bool
        Nominal closed loop stable.
    margins : LoopMargins
        On the nominal model.
    margins_full : LoopMargins or None
        On the full model.
    omega : ndarray
        Grid of the curves (rad/s).
    curves : dict
        ``"S", "T", "KS", "GS"``: magnitudes on ``omega`` (nominal model).
    bounds : dict
        ``label -> (curve name, |1/weight| on omega, peak of |curve weight|)``.
    notes : tuple of str
    loop : dict
        :func:`muarc.design.margins.loop_summary` of the loop (sampled when the
        discrete controller and plant were given); empty if not computed.
    """

    structure: str
    rho: float
    report: RobustReport | None
    mu_rs: float
    mu_np: float
    mu_rp: float
    rs_margin: float
    stable: bool
    margins: LoopMargins
    margins_full: LoopMargins | None
    omega: np.ndarray
    curves: Mapping[str, np.ndarray]
    bounds: Mapping[str, tuple[str, np.ndarray, float]]
    notes: tuple[str, ...] = field(default_factory=tuple)
    loop: Mapping[str, object] = field(default_factory=dict)

    def summary(self) -> dict:
        """JSON-compatible numbers of the analysis."""
        r, nan = self.report, math.nan
        return {
            "structure": self.structure,
            "rho": self.rho,
            "stable": self.stable,
            "mu_rs": self.mu_rs,
            "omega_rs_rad_s": nan if r is None else r.omega_rs,
            "mu_rs_lower": nan if r is None else r.mu_rs_lower,
            "mu_np": self.mu_np,
            "omega_np_rad_s": nan if r is None else r.omega_np,
            "mu_rp": self.mu_rp,
            "omega_rp_rad_s": nan if r is None else r.omega_rp,
            "rs_margin": self.rs_margin,
            "margins_nominal": self.margins.to_dict(),
            "margins_full": None if self.margins_full is None else self.margins_full.to_dict(),
            "weight_bounds": {
                k: {"curve": c, "peak_ratio": p} for k, (c, _, p) in self.bounds.items()
            },
            "loop": dict(self.loop),
            "notes": list(self.notes),
        }


def _resp(sys: ct.LTI, omega: np.ndarray) -> np.ndarray:
    return np.asarray(ct.frequency_response(sys, omega).complex).reshape(-1)


def analyze_controller(
    K_m: ct.LTI,
    G: ct.LTI,
    weights: Mapping[str, ct.LTI] | None,
    *,
    structure: str = "fig3",
    full: ct.LTI | None = None,
    rho: float = 1.0,
    units: str = "um",
    omega: np.ndarray | None = None,
    K_discrete: ct.StateSpace | None = None,
    G_sampled: ct.StateSpace | None = None,
) -> ControllerAnalysis:
    """mu, margins and weighted sensitivities of ``u = K_m (yd - y)`` on ``G``.

    Parameters
    ----------
    K_m : control system
        Controller, input the error ``yd - y`` in metres, output ``u``.
    G : control system
        Nominal model (u -> position in m).
    weights : mapping or None
        Weights of ``structure`` (see :mod:`muarc.design.plants`); None for the
        margins and curves only (no mu, no bounds; ``structure`` becomes ``"none"``).
    structure : {"fig3", "mixsyn"}
    full : control system, optional
        Full model for a second set of margins.
    rho : float
        Performance scale (e.g. the design's).
    units : str
        Measurement unit of the generalised plant (numerical scaling).
    omega : ndarray, optional
        Grid (rad/s), default 241 points over 0.1 ... 1e5 rad/s.
    K_discrete, G_sampled : control.StateSpace, optional
        The controller that runs and the sampled plant (same ``dt``): the loop
        margins (``loop``) are then those of the sampled loop.

    Returns
    -------
    ControllerAnalysis

    Examples
    --------
    >>> import control as ct
    >>> s = ct.tf("s")
    >>> w = {"W1": ct.tf([0.5, 5.0], [1.0, 0.05]), "W2": 0.01,
    ...      "W3": ct.tf([1.0, 1.0], [0.01, 10.0])}
    >>> a = analyze_controller(ct.tf([20.0, 20.0], [0.01, 1.0]), 1 / (s * (s + 1)), w,
    ...                        structure="mixsyn", units="m", omega=np.geomspace(0.01, 1e3, 60))
    >>> a.stable, sorted(a.curves), round(a.rs_margin, 2) > 0
    (True, ['GS', 'KS', 'S', 'T'], True)
    >>> m = analyze_controller(ct.tf([20.0, 20.0], [0.01, 1.0]), 1 / (s * (s + 1)), None)
    >>> m.structure, m.report, m.bounds, round(m.margins.disk_alpha, 3) > 0
    ('none', None, {}, True)
    """
    omega = np.geomspace(0.1, 1e5, 241) if omega is None else np.asarray(omega, float)
    margins = loop_margins(G, K_m)
    margins_full = None if full is None else loop_margins(full, K_m)
    g, k = _resp(G, omega), _resp(K_m, omega)
    L = g * k
    S = 1.0 / (1.0 + L)
    curves = {"S": np.abs(S), "T": np.abs(L * S), "KS": np.abs(k * S), "GS": np.abs(g * S)}
    nan = math.nan
    if weights is None:
        rep, structure, bounds, stable = None, "none", {}, margins.stable
        mu_rs = mu_np = mu_rp = rs_margin = nan
    else:
        gp = generalized_plant(structure, G, weights, units, rho)
        K_design = ct.ss(K_m) * (1.0 / unit_scale(units))
        rep = robust_report_safe(gp, K_design, omega=omega)
        bounds = _bounds(structure, weights, curves, omega, rho)
        stable, mu_rs, mu_np, mu_rp = rep.stable, rep.mu_rs, rep.mu_np, rep.mu_rp
        rs_margin = rep.rs_margin
    notes = []
    if not stable:
        notes.append("nominal closed loop UNSTABLE")
    if margins_full is not None and not margins_full.stable:
        notes.append("closed loop on the full model UNSTABLE")
    both = K_discrete is not None and G_sampled is not None
    loop = loop_summary(G, K_m, K_discrete if both else None, G_sampled if both else None,
                        margins=margins)  # fmt: skip
    return ControllerAnalysis(
        structure=structure,
        rho=float(rho),
        report=rep,
        mu_rs=mu_rs,
        mu_np=mu_np,
        mu_rp=mu_rp,
        rs_margin=rs_margin,
        stable=stable,
        margins=margins,
        margins_full=margins_full,
        omega=omega,
        curves=curves,
        bounds=bounds,
        notes=tuple(notes),
        loop=loop,
    )


def _bounds(structure, weights, curves, omega, rho) -> dict:
    """``label -> (curve, |1/weight|, peak of |curve weight|)`` of each closed-loop channel."""
    w = {
        name: _resp(sys if isinstance(sys, ct.LTI) else ct.tf([float(sys)], [1.0]), omega)
        for name, sys in weights.items()
    }
    if structure == "fig3":
        spec = {
            "RS: T < 1/|wunc|": ("T", np.abs(w["wunc"])),
            "d->z_e: GS < 1/|rho we wd|": ("GS", rho * np.abs(w["we"] * w["wd"])),
            "d->z_u: T < 1/|rho wu wd|": ("T", rho * np.abs(w["wu"] * w["wd"])),
            "n->z_e: T < 1/|rho we wn|": ("T", rho * np.abs(w["we"] * w["wn"])),
            "n->z_u: KS < 1/|rho wu wn|": ("KS", rho * np.abs(w["wu"] * w["wn"])),
        }
    else:
        spec = {
            "S < 1/|rho W1|": ("S", rho * np.abs(w["W1"])),
            "KS < 1/|rho W2|": ("KS", rho * np.abs(w["W2"])),
        }
        if "W3" in w:
            spec["RS: T < 1/|W3|"] = ("T", np.abs(w["W3"]))
    bounds = {}
    tiny = np.finfo(float).tiny
    for label, (cname, wmag) in spec.items():
        bounds[label] = (cname, 1.0 / np.maximum(wmag, tiny), float(np.max(curves[cname] * wmag)))
    return bounds


@dataclass(frozen=True)
class LoopPlants:
    """The plants a controller is analysed on (:func:`loop_plants`).

    Attributes
    ----------
    G : control.StateSpace
        Continuous (or w-plane) design model ``K`` is analysed on (u -> m).
    full : control.StateSpace or None
        Full model for a second set of continuous margins.
    sampled : control.StateSpace or None
        Discrete plant of the loop that runs (None without a sampling rate).
    description : str
        How the plants were made, for the report.
    w_plane : bool
        ``G`` is the w-plane model of ``sampled`` (its frequency is Tustin's
        ``nu = (2/T) tan(w T/2)``, rad/s), and ``K`` the w-plane prototype of the
        controller that runs.
    """

    G: ct.StateSpace
    full: ct.StateSpace | None
    sampled: ct.StateSpace | None
    description: str
    w_plane: bool = False


def _misfit(a: ct.LTI, b: ct.LTI, omega: np.ndarray) -> tuple[float, float]:
    """Largest ``|a - b| / (|a| + |b|)`` on ``omega`` (rad/s) and where (rad/s)."""
    ra, rb = _resp(a, omega), _resp(b, omega)
    r = np.abs(ra - rb) / np.maximum(np.abs(ra) + np.abs(rb), np.finfo(float).tiny)
    k = int(np.argmax(r))
    return float(r[k]), float(omega[k])


def loop_plants(
    model,
    facts: Mapping | None = None,
    *,
    design_plant: ct.LTI | None = None,
    sample_rate_hz: float | None = None,
    rtol: float = 1e-6,
    source: str = "the controller file",
) -> LoopPlants:
    """The design's plants rebuilt from a plant model file, checked against ``design_plant``.

    ``facts["kind"] == "w_plane"`` (a design of ``muarc design`` with derived
    weights) or ``"frf_tuned"`` (a controller of ``muarc tune``, made for the
    measured plant times a zero-order hold and ``z^-n_c``): the nominal model with
    its input delay (Pade) sampled by a zero-order hold with
    ``computation_delay_samples`` (``n_c``) of computation
    (:func:`muarc.design.default_weights.sampled_design_plant`) and its w-plane
    model (:func:`muarc.design.default_weights.w_plane`).  Otherwise (``"model"``,
    or no facts): the model's ``nominal`` and ``full`` systems, the loop that runs
    being the full (else nominal) model sampled by a zero-order hold.

    Parameters
    ----------
    model : muarc.io.ModelFile
        Plant model file.
    facts : mapping, optional
        ``data.design.design_plant`` of the controller file.
    design_plant : control LTI, optional
        The recorded ``G_design``; it must have the response of the rebuilt design
        model within ``rtol`` (relative), else the controller was designed on
        another model.
    sample_rate_hz : float, optional
        Sampling rate of the controller that runs (Hz); required for ``"w_plane"``
        and ``"frf_tuned"``.
    rtol : float
        Relative tolerance of the check (the same computation gives ~1e-14).
    source : str
        Name of the controller file, for the message.

    Returns
    -------
    LoopPlants

    Raises
    ------
    ModelFileError
        ``design_plant`` does not fit the model (the message gives the largest
        relative difference and its frequency), or a w-plane design without a rate.

    Examples
    --------
    >>> from muarc.io import ModelFile
    >>> s = ct.tf("s")
    >>> mf = ModelFile("plant", "demo", {"nominal": ct.ss(1 / (2.0 * s**2 + 4.0 * s))})
    >>> lp = loop_plants(mf, {"kind": "w_plane", "delay_s": 0.0,
    ...                       "computation_delay_samples": 1}, sample_rate_hz=1000.0)
    >>> lp.sampled.dt, lp.G.nstates, lp.G.isctime(), lp.w_plane
    (0.001, 3, True, True)
    >>> loop_plants(mf, design_plant=1 / s)
    Traceback (most recent call last):
    ...
    muarc.io.errors.ModelFileError: the controller file records a design plant G_design that ...
    """
    from muarc.design.default_weights import sampled_design_plant, stage_model_from_file, w_plane
    from muarc.io.errors import ModelFileError

    facts = dict(facts or {"kind": "model"})
    fs = sample_rate_hz
    kind = facts.get("kind")
    if kind in W_PLANE_KINDS:
        what = "a w-plane design" if kind == "w_plane" else "a controller tuned on FRFs"
        if fs is None:
            raise ModelFileError(f"{source}: {what} needs its sampling rate (Hz), found none")
        stage = stage_model_from_file(model)
        n_c = int(facts.get("computation_delay_samples", 1))
        Gd, _ = sampled_design_plant(stage.nominal, stage.delay_s, fs, n_c)
        G, full = w_plane(Gd), None
        nyq = math.pi * fs
        omega = (2.0 * fs) * np.tan(np.geomspace(1e-4 * nyq, 0.999 * nyq, 400) / (2.0 * fs))
        desc = (
            f"w-plane model of the nominal model with its {stage.delay_s * 1e6:.4g} us "
            f"delay (Pade), zero-order hold at {fs:g} Hz, {n_c} sample(s) of "
            "computation"
        )
        if kind == "frf_tuned":
            desc += " (the loop muarc tune assumed on the measured FRFs)"
    else:
        G, full = ct.ss(model.system("nominal")), model.systems.get("full")
        Gd = (
            None
            if fs is None
            else ct.ss(ct.c2d(ct.ss(full if full is not None else G), 1.0 / fs, method="zoh"))
        )
        omega = np.geomspace(0.1, math.pi * fs if fs else 1e6, 400)
        desc = (
            "the model's nominal system"
            + (" and full system" if full is not None else "")
            + ("" if fs is None else f"; sampled loop: zero-order hold at {fs:g} Hz")
        )
    if design_plant is not None:
        err, w_err = _misfit(design_plant, G, omega)
        if not err <= rtol:
            raise ModelFileError(
                f"{source} records a design plant G_design that does not fit the model: the "
                f"responses differ by up to {err:.3g} (relative; expected <= {rtol:g}) at "
                f"{w_err:.4g} rad/s; give the model file the controller was designed on"
            )
    return LoopPlants(
        G=ct.ss(G), full=full, sampled=Gd, description=desc, w_plane=kind in W_PLANE_KINDS
    )
