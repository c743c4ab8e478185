"""The case ``paper``: one run of section 5's experiment on the digital twin.

:func:`run_paper` runs :func:`muarc.studies.chen2013.run_paper_case` and
scores it with :func:`muarc.metrics.tracking_metrics`.  The case's settings
are the controller (``C1``/``C2``), the speed, the feedback ``K`` of C1
(``"paper"``: the printed eq. 20; ``"synthesised"``: the study's own μ
design, see :mod:`.synthesis`; ``"synthesised-quick"``: its ``--quick``
variant), the trajectory (``amax``, ``jmax``, ``dwell``, ``start_dwell``,
``duration``), ``final_window`` of eF, simulator options, and every numeric
field of :class:`muarc.plant.TwinParameters` (defaults: the paper's twin).
Importing this module registers :data:`PAPER_CASE`;
:mod:`muarc.studies.chen2013.campaigns` registers it by reference, so this
module is imported only by a process that runs the case.

Units: lengths in m, times in s, the input ``u`` in the paper's normalised
force units (written ``u``).  Metrics are stored in SI units (m) and shown
in µm.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from muarc.campaign.registry import Case, register_case
from muarc.errors import MuarcError, MuarcInputError
from muarc.plant.twin import TwinParameters
from muarc.sim.loop import SimulationDivergedError
from muarc.sim.trajectory import DEFAULT_AMAX, DEFAULT_JMAX
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.cases import PAPER_DURATION
from muarc.studies.chen2013.twin import TWIN_PARAMETERS

__all__ = ["METRICS", "PAPER_CASE", "run_paper"]

METRICS = ("eM", "eF", "eS", "L2e", "L2u", "c_u")

_TWIN_FIELDS = tuple(f.name for f in dataclasses.fields(TwinParameters) if f.name != "force_path")
_TS = 1.0 / paper.SAMPLE_RATE_HZ
_K_CHOICES = ("paper", "synthesised", "synthesised-quick")

_SETTINGS: dict[str, Any] = {
    "controller": "C1",
    "speed": "low",
    "K": "paper",
    "duration": PAPER_DURATION,
    "final_window": paper.TRAJECTORY["final_window_s"],
    "amax": DEFAULT_AMAX,
    "jmax": DEFAULT_JMAX,
    "dwell": 1.0,
    "start_dwell": 0.5,
    "n_sub": 1,
    "delay": False,
    "e_max": 0.01,
    **{f: float(getattr(TWIN_PARAMETERS, f)) for f in _TWIN_FIELDS},
}

_UNITS = {
    "duration": "s",
    "final_window": "s",
    "dwell": "s",
    "start_dwell": "s",
    "amax": "m/s²",
    "jmax": "m/s³",
    "e_max": "m",
    "M": "u·s²/m",
    "load_mass": "u·s²/m",
    "B": "u·s/m",
    "Af": "u",
    "Fdis": "u",
    "beta": "s/m",
    "J": "kg·m²",
    "K_rot": "N·m/rad",
    "c_alpha": "N·m·s/rad",
    "l1": "m",
    "l2": "m",
    "ripple_amplitude": "u",
    "ripple_period": "m",
    "lag_pole": "rad/s",
    "encoder_resolution": "m",
    "noise_std": "m",
    "u_max": "u",
    "eM": "m",
    "eF": "m",
    "eS": "m",
    "L2e": "m",
    "L2u": "u",
    "c_u": "u",
}


@lru_cache(maxsize=8)
def _discretised(kind: str, A=None, B=None, C=None, D=None):
    """C1's feedback as a DiscreteLTI at the paper's 5 kHz (Tustin, as run_paper_case)."""
    import control as ct

    from muarc.controllers.discrete import DiscreteLTI

    K = paper.K_paper() if kind == "paper" else ct.ss(*(np.array(m) for m in (A, B, C, D)))
    return DiscreteLTI.from_continuous(K, _TS, method="tustin", name="K")


def _feedback(value: Any, cache_dir: Path | None = None):
    from muarc.controllers.discrete import DiscreteLTI

    if isinstance(value, DiscreteLTI):
        return value
    if value == "paper":
        return _discretised("paper")
    if value in ("synthesised", "synthesised-quick"):
        from muarc.studies.chen2013.campaigns.synthesis import synthesised_controller

        K = synthesised_controller(cache_dir, quick=value.endswith("quick"))
        mats = tuple(tuple(map(tuple, np.atleast_2d(np.asarray(m)))) for m in (K.A, K.B, K.C, K.D))
        return _discretised("ss", *mats)
    raise MuarcInputError(f"K must be one of {list(_K_CHOICES)} or a DiscreteLTI, got {value!r}")


def prepare_paper(settings: Mapping[str, Any], cache_dir: Path) -> dict[str, Any]:
    """Replace ``K`` by the discretised feedback (C1) once, in the campaign's client."""
    s = dict(settings)
    s["K"] = _feedback(s["K"], cache_dir) if s["controller"] == "C1" else None
    return s


def check_paper(settings: Mapping[str, Any]) -> list[str]:
    """Problems of one grid point: trajectory limits, input limit, final window, twin values."""
    from muarc.studies.chen2013.cases import paper_trajectory

    s = settings
    problems = []
    try:
        traj = paper_trajectory(
            s["speed"],
            duration=s["duration"],
            amax=s["amax"],
            jmax=s["jmax"],
            dwell=s["dwell"],
            start_dwell=s["start_dwell"],
        )
    except MuarcError as exc:
        problems.append(str(exc))
    else:
        vmax, amax = traj.limits
        need = (s["M"] + s["load_mass"]) * amax + s["B"] * vmax + s["Af"] * math.pi / 2
        if need > s["u_max"]:
            problems.append(
                f"the trajectory needs about {need:.3g} u, more than u_max = {s['u_max']:g}"
            )
    if not 0 < s["final_window"] <= s["duration"]:
        problems.append(
            f"final_window must be in (0, duration = {s['duration']:g}] s, got "
            f"{s['final_window']:g}"
        )
    if s["n_sub"] < 1:
        problems.append(f"n_sub must be >= 1, got {s['n_sub']}")
    try:
        dataclasses.replace(TWIN_PARAMETERS, **{f: s[f] for f in _TWIN_FIELDS})
    except MuarcError as exc:
        problems.append(str(exc))
    return problems


def run_paper(settings: Mapping[str, Any], params: Mapping[str, float], seed: int) -> dict:
    """One run of the paper's experiment; returns :data:`METRICS` (m, and u for L2u, c_u).

    ``settings`` as :data:`PAPER_CASE.settings <PAPER_CASE>` (``K`` may be a
    name or, after :func:`prepare_paper`, a DiscreteLTI); measurement noise
    (``noise_std > 0``) is drawn from ``numpy.random.default_rng([seed, 1])``.

    Parameters
    ----------
    settings : mapping
        Case settings (controller, speed, twin parameters, ``duration`` in s, ...).
    params : mapping
        Parameters drawn by the campaign (override ``settings``).
    seed : int
        Seed of the measurement noise.

    Returns
    -------
    dict
        ``{metric: value}`` (m; input units for L2u; c_u dimensionless).

    Examples
    --------
    A shortened (2 s) run of the low-speed C1 case:

    >>> from muarc.studies.chen2013.campaigns import PAPER_CASE, run_paper
    >>> m = run_paper(dict(PAPER_CASE.settings, duration=2.0, final_window=0.5), {}, 0)
    >>> sorted(m), f"eM = {m['eM'] * 1e6:.0f} um"
    (['L2e', 'L2u', 'c_u', 'eF', 'eM', 'eS'], 'eM = 79 um')
    """
    from muarc.metrics import tracking_metrics
    from muarc.plant.twin import DigitalTwin
    from muarc.studies.chen2013.cases import run_paper_case

    s = settings
    twin = DigitalTwin(dataclasses.replace(TWIN_PARAMETERS, **{f: s[f] for f in _TWIN_FIELDS}))
    kw = {"K": _feedback(s["K"])} if s["controller"] == "C1" else {}
    res = run_paper_case(
        s["controller"],
        s["speed"],
        twin=twin,
        rng=np.random.default_rng([seed, 1]),
        duration=s["duration"],
        amax=s["amax"],
        jmax=s["jmax"],
        dwell=s["dwell"],
        start_dwell=s["start_dwell"],
        n_sub=s["n_sub"],
        delay=s["delay"],
        e_max=s["e_max"],
        **kw,
    )
    m = tracking_metrics(res, final_window=s["final_window"])
    return {k: float(m[k]) for k in METRICS}


#: the case ``paper`` (registered on import)
PAPER_CASE = register_case(
    Case(
        name="paper",
        run=run_paper,
        settings=_SETTINGS,
        metrics=METRICS,
        description="one experiment of section 5 (C1 or C2, back-and-forth 0.4 m) on the "
        "digital twin, scored by eM, eF, eS, L2e (m) and L2u, c_u",
        units=_UNITS,
        display={m: (1e6, "µm") for m in ("eM", "eF", "eS", "L2e")},
        choices={"controller": ("C1", "C2"), "speed": ("low", "high"), "K": _K_CHOICES},
        prepare=prepare_paper,
        check=check_paper,
        diverged=(SimulationDivergedError,),
    )
)
