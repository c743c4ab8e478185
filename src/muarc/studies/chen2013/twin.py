"""The paper's stage as a digital twin: parameters derived from the printed models.

How the defaults reconcile the paper's two values of B
-------------------------------------------------------
Large motions (|v| >> 1/beta) see ``B = 0.23`` and a constant Coulomb force,
as the paper's time-domain least squares found (section 2: M = 0.61,
B = 0.23, Af = 0.15).  A small-signal excitation around v = 0 sees the arctan
slope: ``B_ss = B + Af beta``.  Choosing ``beta = (12.3 - 0.23)/0.15 = 80.5 s/m``
makes the linearisation reproduce the frequency-domain ``B = 12.3`` of G1
(eq. 7).  The split of friction between the guideways (``split``) and the
rotational stiffness, inertia and bearing damping were obtained with
:func:`muarc.plant.flexible.derive_parameters` from the paper's G1 G2 (with
M = 0.61, l1 = l2 = 0.1 m) and reproduce G2 within 0.01 dB over 1-2000 rad/s.
The mass of the linearisation is 0.61 (eq. 7 prints 0.56: a 0.75 dB offset of
G1 that the reproduction reports).  The force path carries the 800 rad/s lag of
G2 and the high-frequency dynamics G3 of eq. 7.

Examples
--------
>>> from muarc.studies.chen2013.twin import default_twin, twin_parameters
>>> tw = default_twin()
>>> tw.n_states                         # G3 (8) + lag (1) + mechanics (4)
13
>>> twin_parameters(load_mass=0.1).M
0.61
"""

from __future__ import annotations

from muarc.plant.twin import DigitalTwin, Section, TwinParameters
from muarc.studies.chen2013 import paper

__all__ = ["G3_SECTIONS", "TWIN_PARAMETERS", "default_twin", "twin_parameters"]

# derived once with flexible.derive_parameters(G1(M=0.61) G2, M=0.61, l1=l2=0.1)
_B1_SS, _B2_SS = 5.0731, 7.2279  # small-signal viscous at guideway 1 and 2
_J, _K_ROT, _C_ALPHA = 3.62584e-3, 792.669, 0.022048

#: G3 of eq. 7 as a cascade of low-order sections (gain, then three notch pairs)
G3_SECTIONS: tuple[Section, ...] = (
    ((paper.G3_GAIN, paper.G3_GAIN * 2000.0), (1.0, 7000.0, 1.2e7)),
    ((1.0, 180.0, 1.474e6), (1.0, 120.0, 1.774e6)),
    ((1.0, 144.5, 2.324e6), (1.0, 112.3, 2.436e6)),
    ((1.0, 103.0, 4.9e6), (1.0, 84.0, 5.066e6)),
)

#: the twin of the paper's stage (validated defaults of the reproduction)
TWIN_PARAMETERS = TwinParameters(
    M=paper.TIME_DOMAIN["M"],
    B=paper.TIME_DOMAIN["B"],
    Af=paper.TIME_DOMAIN["Af"],
    beta=(12.3 - paper.TIME_DOMAIN["B"]) / paper.TIME_DOMAIN["Af"],
    J=_J,
    K_rot=_K_ROT,
    c_alpha=_C_ALPHA,
    l1=0.1,
    l2=0.1,
    split=_B1_SS / (_B1_SS + _B2_SS),
    Fdis=0.1,
    lag_pole=800.0,
    force_path=G3_SECTIONS,
    encoder_resolution=paper.ENCODER_RESOLUTION_M,
    u_max=50.0,
)


def twin_parameters(**changes) -> TwinParameters:
    """The paper twin's parameters with some changed (``TwinParameters`` field names).

    Parameters
    ----------
    **changes
        New values of :class:`muarc.plant.TwinParameters` fields (SI units, e.g.
        ``M`` in kg, ``Fdis`` in input units).

    Returns
    -------
    TwinParameters
        A copy of :data:`TWIN_PARAMETERS` with ``changes`` applied.

    Examples
    --------
    >>> p = twin_parameters(M=0.7)
    >>> p.M, p.Af, p.M == TWIN_PARAMETERS.M
    (0.7, 0.15, False)
    """
    from dataclasses import replace

    return replace(TWIN_PARAMETERS, **changes)


def default_twin() -> DigitalTwin:
    """The digital twin of the paper's stage with the documented defaults.

    Returns
    -------
    DigitalTwin
        Built from :data:`TWIN_PARAMETERS` (M = 0.61 input units per m/s^2,
        beta = 80.5 s/m).

    Examples
    --------
    >>> tw = default_twin()
    >>> tw.n_states, tw.params.M, round(tw.params.beta, 1)  # -, input units s^2/m, s/m
    (13, 0.61, 80.5)
    """
    return DigitalTwin(TWIN_PARAMETERS)
