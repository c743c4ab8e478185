"""The paper's generalised plant (SPEC section 4, Fig. 3, weights eq. 19).

Signals (SI unless ``units="um"``)::

    inputs  [w_unc, d, n, u_fb]          outputs [z_unc, z_e, z_u, y]
    plant input   u_p  = u_fb + w_unc + wd*d            (input multiplicative uncertainty)
    error         e    = G * u_p                        (m; regulation, yd = 0)
    z_unc = wunc * u_fb,   z_e = we * e,   z_u = wu * u_fb
    y     = -(e + wn*n) * s_e                           (s_e = 1 for "m", 1e6 for "um")

so ``w_unc = Delta z_unc`` gives ``G (1 + wunc Delta)``.  The measurement is the
*negated* noisy error: the controller law ``u_fb = K y`` is then the paper's
negative feedback ``u_fb = -K (e + n_meas)`` with e = y_stage - yd.  Performance
outputs are always in the weights' units (we = 1e4 per metre of error), so
gamma does not depend on ``units``; only the controller's input unit does.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from muarc.design.plants import fig3_generalized_plant
from muarc.robust.genplant import GeneralizedPlant
from muarc.studies.chen2013 import paper

__all__ = [
    "UNIT_SCALE",
    "controller_from_metres",
    "controller_to_metres",
    "paper_blk",
    "paper_generalized_plant",
]

#: error/measurement scale: value in the unit per metre
UNIT_SCALE = {"m": 1.0, "um": 1e6}


def paper_blk() -> np.ndarray:
    """Block structure of the paper's problem: Delta 1x1, performance block 2x2.

    Rows are ``[rows, cols]`` of full complex blocks (MATLAB ``mussv`` style):
    ``[[1, 1], [2, 2]]``.
    """
    return np.array([[1, 1], [2, 2]], dtype=int)


def _scale(units: str) -> float:
    try:
        return UNIT_SCALE[units]
    except KeyError:
        raise ValueError(f"units must be one of {sorted(UNIT_SCALE)}, got {units!r}") from None


def paper_generalized_plant(
    G=None,
    weights: Mapping | None = None,
    units: str = "um",
    perf_scale: float = 1.0,
) -> GeneralizedPlant:
    """Generalised plant of the paper's mu-synthesis problem (Fig. 3, eq. 19).

    Parameters
    ----------
    G : control.TransferFunction or StateSpace, optional
        Nominal plant u -> position (m); default ``G1*G2`` of eq. (7).
    weights : mapping, optional
        Overrides of ``wunc, wd, wn, wu, we`` (default :func:`.paper.weights`).
    units : {"um", "m"}
        Unit of the measurement ``y`` (and thus of the controller input).
    perf_scale : float
        rho multiplying the performance outputs ``[z_e, z_u]``.

    Returns
    -------
    GeneralizedPlant
        inputs ``[w_unc, d, n, u_fb]``, outputs ``[z_unc, z_e, z_u, y]``;
        1 uncertainty channel, 2x2 performance channels, nmeas = ncont = 1.
    """
    _scale(units)
    if G is None:
        G = paper.G1() * paper.G2()
    w = dict(paper.weights())
    if weights is not None:
        unknown = set(weights) - set(w)
        if unknown:
            raise ValueError(f"unknown weight names {sorted(unknown)}; expected {sorted(w)}")
        w.update(weights)
    # the generic Fig. 3 structure lives in the toolbox (muarc.design.plants)
    return fig3_generalized_plant(G, w, units=units, perf_scale=perf_scale)


def controller_to_metres(K, units: str = "um"):
    """Controller with input in metres (the eq. 20 convention) from one in ``units``."""
    return K * _scale(units)


def controller_from_metres(K_m, units: str = "um"):
    """Controller with input in ``units`` from one with input in metres (e.g. eq. 20)."""
    return K_m * (1.0 / _scale(units))
