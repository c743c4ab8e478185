"""Two-degree-of-freedom model of the stage on elastic bearings (paper §2).

The stage translates (mass-centre position ``yc``) and rotates by a small
angle ``alpha`` because the ball bearings of the two guideways are elastic.
Geometry (Fig. 1 of the paper): the motor force ``u`` and the encoder act at
the left guideway, at distance ``l1`` from the mass centre; the right guideway
is at distance ``l2`` on the other side; ``l = l1 + l2``.

Equations (paper eqs. 2-5, plus an optional rotational bearing damping
``c_alpha`` that the paper does not have)::

    y  = yc + l1 alpha             (measured, left guideway)
    y2 = yc - l2 alpha             (right guideway)
    M yc''   = u - B1 y' - B2 y2'
    J alpha'' = u l1 - B1 y' l1 + B2 y2' l2 - K alpha - c_alpha alpha'
    K = (2/3) kf (b1^3 + b2^3)

No assumption ``B1 l1 = B2 l2`` is made here; under it (and ``c_alpha = 0``)
the transfer function equals the closed form :func:`closed_form_tf`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING

import numpy as np

from muarc.errors import MuarcInputError

if TYPE_CHECKING:
    # imported where a model is built: the simulator imports this package for its
    # StageModel, and python-control (with scipy.signal) takes seconds to import
    import control as ct

__all__ = [
    "StageParameters",
    "closed_form_tf",
    "derive_parameters",
    "mechanics_matrices",
    "resonances",
    "state_space",
]


@dataclass(frozen=True)
class StageParameters:
    """Physical parameters of the flexible stage (SI units).

    Parameters
    ----------
    M : float
        Moving mass (kg, or input units per m/s^2).
    J : float
        Moment of inertia about the mass centre (kg m^2).
    l1, l2 : float
        Distances from the mass centre to the driven (measured) guideway and to
        the other guideway (m).
    b1, b2 : float
        Half-lengths of the bearing contact on either side of the centre (m).
    kf : float
        Bearing stiffness per unit length and unit deflection (N/m^2).
    B1, B2 : float
        Viscous friction at the driven and the other guideway (N s/m).
    c_alpha : float
        Rotational bearing damping (N m s/rad); 0 in the paper's model.
    """

    M: float = 0.61
    J: float = 3.627e-3
    l1: float = 0.1
    l2: float = 0.1
    b1: float = 0.05
    b2: float = 0.05
    kf: float = 3.17e6
    B1: float = 0.115
    B2: float = 0.115
    c_alpha: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise MuarcInputError(
                    f"StageParameters.{f.name} must be a finite number, got {v!r}"
                )
            positive = f.name in ("M", "J", "l1", "kf")
            if positive and v <= 0:
                raise MuarcInputError(f"StageParameters.{f.name} must be > 0, got {v!r}")
            if not positive and v < 0:
                raise MuarcInputError(f"StageParameters.{f.name} must be >= 0, got {v!r}")
        if self.b1 + self.b2 <= 0:
            raise MuarcInputError("StageParameters: b1 + b2 must be > 0 (no bearing contact)")

    @property
    def K(self) -> float:
        """Rotational stiffness K = (2/3) kf (b1^3 + b2^3) (N m/rad), paper eq. 5."""
        return 2.0 / 3.0 * self.kf * (self.b1**3 + self.b2**3)

    @property
    def l(self) -> float:  # noqa: E743
        """Distance between the guideways (m)."""
        return self.l1 + self.l2


def mechanics_matrices(p: StageParameters) -> tuple[np.ndarray, ...]:
    """Linear mechanics as matrices.

    State ``x = [yc, alpha, yc', alpha']``; ``x' = A x + b u + b f`` where ``f``
    is any extra force acting at the driven guideway (friction, disturbance).

    Parameters
    ----------
    p : StageParameters
        Physical parameters (SI units).

    Returns
    -------
    A : (4, 4) ndarray
    b : (4,) ndarray
        Input direction of a force at the driven guideway (u, friction).
    c_y : (4,) ndarray
        ``y = c_y @ x`` (position at the driven guideway, m).
    c_v : (4,) ndarray
        ``y' = c_v @ x`` (velocity at the driven guideway, m/s).

    Examples
    --------
    >>> A, b, c_y, c_v = mechanics_matrices(StageParameters())
    >>> A.shape, c_y.tolist()
    ((4, 4), [1.0, 0.1, 0.0, 0.0])
    >>> round(float(np.abs(np.linalg.eigvals(A)).max()), 1)  # resonance (rad/s)
    381.7
    """
    l1, l2 = p.l1, p.l2
    c_y = np.array([1.0, l1, 0.0, 0.0])
    c_v = np.array([0.0, 0.0, 1.0, l1])
    c_v2 = np.array([0.0, 0.0, 1.0, -l2])
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2] = (-p.B1 * c_v - p.B2 * c_v2) / p.M
    A[3] = (-p.B1 * l1 * c_v + p.B2 * l2 * c_v2) / p.J
    A[3, 1] -= p.K / p.J
    A[3, 3] -= p.c_alpha / p.J
    b = np.array([0.0, 0.0, 1.0 / p.M, l1 / p.J])
    return A, b, c_y, c_v


def state_space(p: StageParameters) -> ct.StateSpace:
    """Transfer from force ``u`` (at the driven guideway) to position ``y`` (m).

    Parameters
    ----------
    p : StageParameters
        Physical parameters (SI units).

    Returns
    -------
    control.StateSpace
        SISO, 4 states ``[yc, alpha, yc', alpha']``, input ``u`` (N), output ``y`` (m).

    Examples
    --------
    >>> G = state_space(StageParameters())
    >>> G.nstates, round(abs(complex(G(10j))) * 1e3, 3)  # |G(j 10 rad/s)| in mm/N
    (4, 16.363)
    """
    import control as ct

    A, b, c_y, _ = mechanics_matrices(p)
    return ct.ss(A, b[:, None], c_y[None, :], [[0.0]])


def resonances(p: StageParameters) -> tuple[float, float]:
    """Anti-resonance and resonance (rad/s) of the rotation mode, paper §2.

    ``omega_ar = sqrt(K / (J + M l1^2))``, ``omega_r = sqrt(K / J)``.

    Parameters
    ----------
    p : StageParameters
        Physical parameters (SI units).

    Returns
    -------
    omega_ar, omega_r : float
        Anti-resonance and resonance (rad/s).

    Examples
    --------
    >>> w_ar, w_r = resonances(StageParameters())
    >>> round(w_ar, 1), round(w_r, 1)
    (233.1, 381.7)
    """
    return math.sqrt(p.K / (p.J + p.M * p.l1**2)), math.sqrt(p.K / p.J)


def closed_form_tf(p: StageParameters) -> ct.TransferFunction:
    """Closed form y/u = G1 G2 of paper §2 (valid when B1 l1 = B2 l2).

    ``G1 = 1/(M s^2 + B s)``, ``G2 = ((J + M l1^2) s^2 + B2 l^2 s + K) /
    (J s^2 + B2 l l2 s + K)`` with ``B = B1 + B2``.

    Parameters
    ----------
    p : StageParameters
        Physical parameters (SI units) with ``B1 l1 = B2 l2`` and ``c_alpha = 0``.

    Returns
    -------
    control.TransferFunction
        ``y/u`` (m/N), 4th order.

    Raises
    ------
    ValueError
        ``B1 l1 != B2 l2`` or ``c_alpha != 0``.

    Examples
    --------
    The closed form equals the state-space model when its assumptions hold:

    >>> import control as ct
    >>> p = StageParameters()
    >>> w = [10.0, 300.0, 1000.0]
    >>> H = ct.frequency_response(closed_form_tf(p), w).complex
    >>> bool(np.allclose(H, ct.frequency_response(state_space(p), w).complex))
    True
    """
    if not math.isclose(p.B1 * p.l1, p.B2 * p.l2, rel_tol=1e-9, abs_tol=1e-15):
        raise MuarcInputError(
            f"closed form needs B1*l1 == B2*l2, got {p.B1 * p.l1:.6g} != {p.B2 * p.l2:.6g}"
        )
    if p.c_alpha != 0.0:
        raise MuarcInputError(f"closed form needs c_alpha == 0, got {p.c_alpha!r}")
    import control as ct

    g1 = ct.tf([1.0], [p.M, p.B1 + p.B2, 0.0])
    g2 = ct.tf(
        [p.J + p.M * p.l1**2, p.B2 * p.l**2, p.K],
        [p.J, p.B2 * p.l * p.l2, p.K],
    )
    return g1 * g2


def derive_parameters(
    G12: ct.TransferFunction | ct.StateSpace,
    *,
    J: float | None = None,
    l1: float = 0.1,
    l2: float = 0.1,
    b1: float = 0.05,
    b2: float = 0.05,
    lag: float | None = 800.0,
    M: float | None = None,
    omega: np.ndarray | None = None,
) -> StageParameters:
    """Physical parameter set whose model matches an identified G1 G2.

    The identified factor may include a first-order lag (the paper's pole at
    800 rad/s) that the mechanics cannot produce; it is divided out first.
    The remaining parameters (M, J, K, B1, B2, c_alpha) are found by nonlinear
    least squares on the complex log-frequency response over ``omega``.

    Parameters
    ----------
    G12 : control LTI
        Identified transfer u -> y (m per input unit).
    J : float, optional
        Fix the moment of inertia (kg m^2); if None it is fitted.
    l1, l2, b1, b2 : float
        Geometry (m).
    lag : float or None
        Pole (rad/s) of a first-order lag ``lag/(s + lag)`` to divide out.
    M : float, optional
        Fix the mass (kg); if None it is fitted.
    omega : ndarray, optional
        Fit grid (rad/s); default 60 log points in 1..2000 rad/s.

    Returns
    -------
    StageParameters

    Examples
    --------
    Recover stiffness and damping of a known stage (mass and inertia fixed, coarse grid):

    >>> true = StageParameters(B1=5.0, B2=7.0, c_alpha=0.02)
    >>> fit = derive_parameters(state_space(true), J=true.J, M=true.M, lag=None,
    ...                         omega=np.logspace(1.5, 3.0, 6))
    >>> round(fit.K, 1), round(fit.B2, 3), round(fit.c_alpha, 3)  # N m/rad, N s/m, N m s/rad
    (528.3, 7.0, 0.02)
    """
    import control as ct
    from scipy.optimize import least_squares

    w = np.logspace(0, np.log10(2000.0), 60) if omega is None else np.asarray(omega, float)
    target = np.asarray(ct.frequency_response(G12, w).complex).reshape(-1)
    if lag is not None:
        target = target * (1j * w + lag) / lag
    names = ["M", "J", "K", "B1", "B2", "c_alpha"]
    fixed = {"M": M, "J": J}
    free = [n for n in names if fixed.get(n) is None]
    # starting point from the low-frequency asymptote and the resonance pair
    k0 = 1.0 / np.abs(target[0] * (1j * w[0]) ** 2)
    x0 = {"M": M or k0, "J": J or 3e-3, "K": 800.0, "B1": 5.0, "B2": 5.0, "c_alpha": 1e-2}

    def build(x: np.ndarray) -> StageParameters:
        vals = dict(x0)
        vals.update(fixed_v for fixed_v in ((n, v) for n, v in fixed.items() if v is not None))
        vals.update({n: float(np.exp(v)) for n, v in zip(free, x, strict=True)})
        kf = vals["K"] * 1.5 / (b1**3 + b2**3)
        return StageParameters(
            M=vals["M"],
            J=vals["J"],
            l1=l1,
            l2=l2,
            b1=b1,
            b2=b2,
            kf=kf,
            B1=vals["B1"],
            B2=vals["B2"],
            c_alpha=vals["c_alpha"],
        )

    def resid(x: np.ndarray) -> np.ndarray:
        resp = np.asarray(ct.frequency_response(state_space(build(x)), w).complex).reshape(-1)
        r = np.log(resp / target)
        return np.concatenate([r.real, r.imag])

    sol = least_squares(resid, np.log([x0[n] for n in free]), method="lm", max_nfev=4000)
    return build(sol.x)


def with_changes(p: StageParameters, **kw: float) -> StageParameters:
    """Copy of ``p`` with some fields replaced (validated)."""
    return replace(p, **kw)
