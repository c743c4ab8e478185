"""The synthesised controller of the study, computed once and cached as a file.

:func:`synthesised_controller` runs the study's pipeline with the defaults of
``muarc reproduce`` (:func:`muarc.studies.chen2013.config.load_config`):
identification of the twin (section 2), then the μ design of section 4 on
the identified nominal model with the weights of eq. 19
(:func:`muarc.studies.chen2013.design.design_mu_controller`).  It takes
about a minute, so a campaign computes it once, in the client, stores the
controller's matrices in its ``cache/`` folder (reused on ``--resume``) and
ships the discretised controller to the workers with the run plan.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import control as ct
import numpy as np

__all__ = ["synthesised_controller"]


def _design(quick: bool) -> tuple[ct.StateSpace, dict]:
    from muarc.studies.chen2013 import paper
    from muarc.studies.chen2013.config import load_config
    from muarc.studies.chen2013.design import design_mu_controller
    from muarc.studies.chen2013.identification import identify_twin
    from muarc.studies.chen2013.twin import default_twin

    t0 = time.perf_counter()
    cfg = load_config(quick=quick)
    ident = identify_twin(
        default_twin(),
        rng=np.random.default_rng(cfg.ident.seed),
        quick=cfg.quick,
        n_periods=cfg.ident.periods,
        velocity_target=cfg.ident.velocity_target,
    )
    d = cfg.design
    weights = paper.weights()
    if d.use_data_weight:
        weights = {**weights, "wunc": ident.weight.tf}
    des = design_mu_controller(
        G=ident.stage.nominal,
        weights=weights,
        rs_target=d.rs_target,
        max_order=d.max_order,
        omega=np.geomspace(d.omega_min, d.omega_max, d.n_omega),
        dk_iterations=d.dk_iterations,
        d_order=d.d_order,
        rho_iterations=d.rho_iterations,
    )
    info = {
        "order": int(des.order),
        "rho": float(des.rho),
        "rs_margin": float(des.rs_margin),
        "status": des.status,
        "quick": quick,
        "time_s": round(time.perf_counter() - t0, 1),
    }
    return ct.ss(des.K), info


def synthesised_controller(cache_dir: str | Path | None, quick: bool = False) -> ct.StateSpace:
    """The study's μ controller K (metres convention of eq. 20), from the cache if present.

    Parameters
    ----------
    cache_dir : str or Path or None
        Folder of ``K_synthesised[_quick].npz`` (created; ``None``: no cache).
    quick : bool
        The ``muarc reproduce --quick`` design (coarser grids; for tests).

    Returns
    -------
    control.StateSpace

    Examples
    --------
    Without a cached controller this runs the study's μ-synthesis (minutes), so it
    is not run as a doctest:

    >>> from muarc.studies.chen2013.campaigns.synthesis import synthesised_controller
    >>> K = synthesised_controller("cache", quick=True)  # doctest: +SKIP
    >>> K.nstates <= 9  # doctest: +SKIP
    True
    """
    name = "K_synthesised_quick" if quick else "K_synthesised"
    path = None if cache_dir is None else Path(cache_dir) / f"{name}.npz"
    if path is not None and path.is_file():
        with np.load(path) as z:
            return ct.ss(z["A"], z["B"], z["C"], z["D"])
    K, info = _design(quick)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{name}.tmp.npz")
        np.savez(tmp, A=K.A, B=K.B, C=K.C, D=K.D)
        tmp.replace(path)
        path.with_suffix(".json").write_text(json.dumps(info, indent=1), encoding="utf-8")
    return K
