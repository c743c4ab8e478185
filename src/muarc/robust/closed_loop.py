"""The closed loop ``Fl(P, K)`` of a generalised plant and a controller (lower LFT).

Through the plant boundary of :mod:`muarc.robust.plant_check` (types, time base,
partition), then the array formula of :func:`muarc.robust.genplant.lft_lower_arrays`
(positive feedback ``u = K y``, Zhou, Doyle & Glover 1996, ch. 10).
"""

from __future__ import annotations

import control as ct

from muarc.robust.genplant import _ss, lft_lower_arrays
from muarc.robust.plant_check import as_controller, as_generalized_plant

__all__ = ["lft"]


def lft(P, K, nmeas: int | None = None, ncont: int | None = None) -> ct.StateSpace:
    """Lower LFT ``Fl(P, K)``: close ``u = K y`` on the last channels of ``P``.

    Parameters
    ----------
    P : GeneralizedPlant, control.StateSpace or control.TransferFunction
        Continuous-time plant; for a StateSpace give ``nmeas`` and ``ncont``.
    K : control.StateSpace, control.TransferFunction, number or 2-D array
        Continuous-time controller (or static gain), ``ncont x nmeas``.

    Returns
    -------
    control.StateSpace
        Closed loop from the remaining inputs to the remaining outputs.

    Raises
    ------
    RobustTypeError, TimeBaseError, PartitionError, HinfAssumptionError, RobustInputError
        Bad plant or controller (:mod:`muarc.robust.plant_check`); a
        discrete-time K is refused.

    Examples
    --------
    >>> import control as ct
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> cl = lft(P, -2.0, 1, 1)  # u = -2 y:  x' = -3 x + w
    >>> float(cl.A[0, 0])
    -3.0
    """
    pd = as_generalized_plant(P, nmeas, ncont)
    _, kk = as_controller(K, pd.nmeas, pd.ncont)
    return _ss(lft_lower_arrays(pd.arrays, kk, pd.nmeas, pd.ncont))
