"""The paper's generalised plant (paper §4.2, Fig. 3, weights eq. 19).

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
from muarc.errors import MuarcInputError
from muarc.robust.genplant import GeneralizedPlant
from muarc.studies.chen2013 import paper

__all__ = [
    "UNIT_SCALE",
    "controller_from_metres",
    "controller_to_metres",
    "paper_blk",
    "paper_generalized_plant",
    "paper_weights",
]

#: error/measurement scale: value in the unit per metre
UNIT_SCALE = {"m": 1.0, "um": 1e6}


def paper_blk() -> np.ndarray:
    """Block structure of the paper's problem: Delta 1x1, performance block 2x2.

    Rows are ``[rows, cols]`` of full complex blocks (MATLAB ``mussv`` style):
    ``[[1, 1], [2, 2]]``.

    Returns
    -------
    numpy.ndarray
        Integer array of shape (2, 2).

    Examples
    --------
    >>> paper_blk().tolist()
    [[1, 1], [2, 2]]
    """
    return np.array([[1, 1], [2, 2]], dtype=int)


def _scale(units: str) -> float:
    try:
        return UNIT_SCALE[units]
    except KeyError:
        raise MuarcInputError(
            f"units must be one of {sorted(UNIT_SCALE)}, got {units!r}"
        ) from None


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

    Examples
    --------
    >>> gp = paper_generalized_plant()
    >>> gp.output_names, gp.nmeas, gp.ncont, gp.sys.nstates
    (('z_unc', 'z_e', 'z_u', 'y'), 1, 1, 16)
    """
    _scale(units)
    if G is None:
        G = paper.G1() * paper.G2()
    # the generic Fig. 3 structure lives in the toolbox (muarc.design.plants)
    return fig3_generalized_plant(G, paper_weights(weights), units=units, perf_scale=perf_scale)


def paper_weights(overrides: Mapping | None = None) -> dict:
    """The weights of eq. 19 (``wunc, wd, wn, wu, we``) with ``overrides`` replacing some.

    Examples
    --------
    >>> sorted(paper_weights({"wd": 2.0}))
    ['wd', 'we', 'wn', 'wu', 'wunc']
    """
    w = dict(paper.weights())
    if overrides is not None:
        unknown = set(overrides) - set(w)
        if unknown:
            raise MuarcInputError(f"unknown weight names {sorted(unknown)}; expected {sorted(w)}")
        w.update(overrides)
    return w


def controller_to_metres(K, units: str = "um"):
    """Controller with input in metres (the eq. 20 convention) from one in ``units``.

    Parameters
    ----------
    K : control LTI
        Controller whose input (the error) is in ``units``.
    units : {"um", "m"}
        Unit of the controller's input.

    Returns
    -------
    control LTI
        ``K * s_e`` (``s_e = 1e6`` for "um"): the same controller, input in m.

    Examples
    --------
    >>> import control as ct
    >>> float(controller_to_metres(ct.tf([0.1], [1.0]), "um").dcgain())  # per m
    100000.0
    """
    return K * _scale(units)


def controller_from_metres(K_m, units: str = "um"):
    """Controller with input in ``units`` from one with input in metres (e.g. eq. 20).

    Parameters
    ----------
    K_m : control LTI
        Controller whose input (the error) is in m.
    units : {"um", "m"}
        Unit of the returned controller's input.

    Returns
    -------
    control LTI
        ``K_m / s_e`` (``s_e = 1e6`` for "um").

    Examples
    --------
    >>> import control as ct
    >>> K_um = controller_from_metres(ct.tf([2e5], [1.0]), "um")
    >>> round(float(K_um.dcgain()), 6)  # per um
    0.2
    >>> round(float(controller_to_metres(K_um, "um").dcgain()), 3)  # and back, per m
    200000.0
    """
    return K_m * (1.0 / _scale(units))
