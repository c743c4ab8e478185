"""Nonlinear digital twin of a linear-motor stage with a flexible bearing mode.

Signal path (continuous time)::

    u --limit--> force-path sections (optional high-frequency dynamics) --> lag p/(s+p) --> F
    F --> two-DOF flexible mechanics (muarc.plant.flexible) --> y --encoder--> y_meas

Friction acts at both guideways: viscous ``B_i v_i`` plus the smooth Coulomb
term ``Af_i arctan(beta v_i)`` of Chen, Yao & Wang (2013), eq. (1) (``Af``
multiplies the arctan, so the physical Coulomb level is ``Af pi/2``).  A
constant lumped disturbance ``Fdis``, an optional position-periodic force ripple
(cogging) and an optional load mass act at the driven guideway.

The parameters say which stage this is; this module holds no stage's numbers
(:class:`TwinParameters` takes them, e.g. from :func:`muarc.plant.derive_parameters`).

Examples
--------
>>> from muarc.plant.twin import DigitalTwin, TwinParameters
>>> p = TwinParameters(M=1.0, B=0.5, Af=0.1, beta=50.0, J=2e-3, K_rot=500.0,
...                    c_alpha=0.01, l1=0.1, l2=0.1)
>>> tw = DigitalTwin(p)
>>> tw.n_states        # mechanics (4); no lag (lag_pole = inf), no force-path sections
4
>>> round(p.B_small_signal, 6)
5.5
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import cached_property, lru_cache
from typing import TYPE_CHECKING

import numpy as np

from muarc.errors import MuarcError
from muarc.plant.flexible import StageParameters, mechanics_matrices
from muarc.plant.stage_model import StageModel

if TYPE_CHECKING:
    import control as ct  # imported where a model is built (see muarc.plant.flexible)

__all__ = ["DigitalTwin", "LinearPart", "TwinParameterError", "TwinParameters"]


class TwinParameterError(MuarcError, ValueError):
    """A twin parameter has the wrong type or an impossible value."""


#: one section of the force path: (numerator, denominator) coefficients, highest power first
Section = tuple[tuple[float, ...], tuple[float, ...]]


@dataclass(frozen=True)
class TwinParameters:
    """Parameters of the digital twin (SI units, input u in the actuator's units).

    Parameters
    ----------
    M : float
        Moving mass (input units per m/s^2, kg for a force input).
    B : float
        Total large-motion viscous friction (per m/s).
    Af : float
        Total Coulomb coefficient of ``Af arctan(beta v)``.
    beta : float
        Arctan sharpness (s/m); the small-signal damping is ``B + Af beta``.
    J, K_rot, c_alpha, l1, l2 : float
        Rotation mode: inertia (kg m^2), bearing stiffness (N m/rad),
        bearing damping (N m s/rad), guideway distances (m).
    split : float
        Fraction of friction (viscous and Coulomb) at the driven guideway.
    Fdis : float
        Constant lumped disturbance force at the driven guideway.
    ripple_amplitude, ripple_period : float
        Position-periodic force ripple ``a sin(2 pi y / period)`` (cogging);
        amplitude 0 disables it. Period in m.
    load_mass : float
        Extra mass carried by the stage, added to M.
    lag_pole : float
        Pole of the first-order force lag (rad/s); ``inf`` removes it.
    force_path : tuple of (num, den)
        Optional high-frequency dynamics on the force path, as a cascade of
        proper sections (polynomial coefficients, highest power first); ``()``
        removes them.
    encoder_resolution : float
        Encoder quantum (m); 0 disables quantisation.
    noise_std : float
        Standard deviation of additive measurement noise (m) before
        quantisation.
    u_max : float
        Input limit, |u| <= u_max (``inf``: none).
    """

    M: float
    B: float
    Af: float
    beta: float
    J: float
    K_rot: float
    c_alpha: float
    l1: float
    l2: float
    split: float = 0.5
    Fdis: float = 0.0
    ripple_amplitude: float = 0.0
    ripple_period: float = 0.03
    load_mass: float = 0.0
    lag_pole: float = float("inf")
    force_path: tuple[Section, ...] = ()
    encoder_resolution: float = 0.0
    noise_std: float = 0.0
    u_max: float = float("inf")

    def __post_init__(self) -> None:
        positive = {"M", "beta", "J", "K_rot", "l1", "lag_pole", "ripple_period", "u_max"}
        unit_interval = {"split"}
        free_sign = {"Fdis", "ripple_amplitude"}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "force_path":
                object.__setattr__(self, "force_path", _check_sections(v))
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
                raise TwinParameterError(f"TwinParameters.{f.name} must be a number, got {v!r}")
            if f.name in free_sign:
                if not math.isfinite(v):
                    raise TwinParameterError(f"TwinParameters.{f.name} must be finite, got {v!r}")
            elif f.name in positive:
                if not v > 0:
                    raise TwinParameterError(f"TwinParameters.{f.name} must be > 0, got {v!r}")
            elif f.name in unit_interval:
                if not 0.0 <= v <= 1.0:
                    raise TwinParameterError(
                        f"TwinParameters.{f.name} must be in [0, 1], got {v!r}"
                    )
            elif not (v >= 0 and math.isfinite(v)):
                raise TwinParameterError(
                    f"TwinParameters.{f.name} must be finite and >= 0, got {v!r}"
                )

    @property
    def B_small_signal(self) -> float:
        """Equivalent viscous damping around v = 0: ``B + Af beta`` (N s/m)."""
        return self.B + self.Af * self.beta

    def stage(self, small_signal: bool = False) -> StageParameters:
        """Mechanical parameters; viscous terms small-signal (with arctan slope) or not."""
        b = self.B_small_signal if small_signal else self.B
        return StageParameters(
            M=self.M + self.load_mass, J=self.J, l1=self.l1, l2=self.l2, b1=0.05, b2=0.05,
            kf=self.K_rot * 1.5 / (2 * 0.05**3), B1=b * self.split, B2=b * (1 - self.split),
            c_alpha=self.c_alpha,
        )  # fmt: skip


@dataclass(frozen=True)
class LinearPart:
    """Linear part of the twin: ``x' = A x + b_u sat(u) + E f(x)``.

    ``f(x) = [f1, f2]`` are the nonlinear forces at guideway 1 (Coulomb,
    disturbance, ripple) and guideway 2 (Coulomb), see
    :meth:`DigitalTwin.nonlinear_forces`.  ``y = c_y x``, ``v1 = c_v x``,
    ``v2 = c_v2 x``.
    """

    A: np.ndarray
    b_u: np.ndarray
    E: np.ndarray
    c_y: np.ndarray
    c_v: np.ndarray
    c_v2: np.ndarray


def _check_sections(value) -> tuple[Section, ...]:
    """Validate ``force_path``: proper sections of finite coefficients, stable."""
    try:
        secs = tuple((tuple(float(c) for c in num), tuple(float(c) for c in den))
                     for num, den in value)  # fmt: skip
    except (TypeError, ValueError):
        raise TwinParameterError(
            "TwinParameters.force_path must be a tuple of (num, den) coefficient sequences, "
            f"got {value!r}"
        ) from None
    for i, (num, den) in enumerate(secs):
        if not num or not den or not np.all(np.isfinite(num + den)) or den[0] == 0:
            raise TwinParameterError(
                f"TwinParameters.force_path[{i}] must have finite coefficients and a nonzero "
                f"leading denominator coefficient, got {(num, den)!r}"
            )
        if len(num) > len(den):
            raise TwinParameterError(
                f"TwinParameters.force_path[{i}] must be proper (deg num <= deg den), got "
                f"degrees {len(num) - 1} > {len(den) - 1}"
            )
        if len(den) > 1 and np.max(np.roots(den).real) >= 0:
            raise TwinParameterError(f"TwinParameters.force_path[{i}] must be stable")
    return secs


@lru_cache(maxsize=16)
def _force_path_state_space(sections: tuple[Section, ...]) -> ct.StateSpace:
    # cached: a campaign builds one twin per run with the same force path (the
    # python-control series products cost ~0.1 s a twin); callers only read A, B, C, D.
    # cascade of low-order sections: far better conditioned than tf2ss of the
    # product polynomial (coefficients up to 1e26 for an 8th-order G3)
    import control as ct

    out = ct.ss(ct.tf(*sections[0]))
    for num, den in sections[1:]:
        out = ct.series(out, ct.ss(ct.tf(num, den)))
    return out


@lru_cache(maxsize=64)
def _linear_part(p: TwinParameters) -> LinearPart:
    """Linear part of the twin with parameters ``p`` (cached: parameters are frozen)."""
    stage = p.stage(small_signal=False)
    Am, bm, c_y, c_v = mechanics_matrices(stage)
    c_v2 = np.array([0.0, 0.0, 1.0, -stage.l2])
    b2 = np.array([0.0, 0.0, 1.0 / stage.M, -stage.l2 / stage.J])
    blocks_A, blocks_B, blocks_C, blocks_D = [], [], [], []
    if p.force_path:
        g3 = _force_path_state_space(p.force_path)
        blocks_A.append(np.asarray(g3.A))
        blocks_B.append(np.asarray(g3.B).ravel())
        blocks_C.append(np.asarray(g3.C).ravel())
        blocks_D.append(float(np.asarray(g3.D).squeeze()))
    if math.isfinite(p.lag_pole):
        blocks_A.append(np.array([[-p.lag_pole]]))
        blocks_B.append(np.array([p.lag_pole]))
        blocks_C.append(np.array([1.0]))
        blocks_D.append(0.0)
    # chain the force-path filters in series, then the mechanics
    nf = sum(a.shape[0] for a in blocks_A)
    n = nf + 4
    A = np.zeros((n, n))
    b_u = np.zeros(n)
    # signal entering the current section: (row vector on x, feedthrough from u)
    sig_x, sig_u = np.zeros(n), 1.0
    i = 0
    for Ab, Bb, Cb, Db in zip(blocks_A, blocks_B, blocks_C, blocks_D, strict=True):
        k = Ab.shape[0]
        A[i : i + k, i : i + k] = Ab
        A[i : i + k, :] += np.outer(Bb, sig_x)
        b_u[i : i + k] += Bb * sig_u
        new_x = np.zeros(n)
        new_x[i : i + k] = Cb
        sig_x, sig_u = new_x + Db * sig_x, Db * sig_u
        i += k
    A[nf:, nf:] = Am
    A[nf:, :] += np.outer(bm, sig_x)
    b_u[nf:] += bm * sig_u

    def pad(v: np.ndarray) -> np.ndarray:
        return np.concatenate([np.zeros(nf), v])

    E = np.column_stack([pad(bm), pad(b2)])
    out = LinearPart(A=A, b_u=b_u, E=E, c_y=pad(c_y), c_v=pad(c_v), c_v2=pad(c_v2))
    for v in (A, b_u, E, out.c_y, out.c_v, out.c_v2):
        v.setflags(write=False)  # shared by every twin with these parameters
    return out


@lru_cache(maxsize=64)
def _stage_model(p: TwinParameters) -> StageModel:
    lin = _linear_part(p)
    rest = np.zeros(lin.A.shape[0])
    rest[-4] = 1.0  # y = yc of the mechanics state [yc, alpha, yc', alpha']
    return StageModel(
        A=lin.A, b_u=lin.b_u, E=lin.E, c_y=lin.c_y, c_v=lin.c_v, c_v2=lin.c_v2,
        rest_state=rest, mass=p.M + p.load_mass, viscous=p.B, a1=p.split * p.Af,
        a2=(1.0 - p.split) * p.Af, beta=p.beta, fdis=p.Fdis,
        ripple_amplitude=p.ripple_amplitude, ripple_period=p.ripple_period,
        encoder_resolution=p.encoder_resolution, noise_std=p.noise_std, u_max=p.u_max,
    )  # fmt: skip


@dataclass(frozen=True)
class DigitalTwin:
    """The simulated stage. State ``x = [x_force_path, x_lag (0 or 1), yc, alpha, yc', alpha']``.

    Use :attr:`linear` for exact integration of the linear part and
    :meth:`nonlinear_forces` for the friction/disturbance terms, or
    :meth:`derivative` for a generic ODE solver.
    """

    params: TwinParameters

    @cached_property
    def linear(self) -> LinearPart:
        """The linear part (read-only arrays, shared by twins of equal parameters)."""
        return _linear_part(self.params)

    def stage_model(self) -> StageModel:
        """This twin in the form :func:`muarc.sim.simulate` integrates (cached).

        Examples
        --------
        >>> p = TwinParameters(M=1.0, B=0.5, Af=0.1, beta=50.0, J=2e-3, K_rot=500.0,
        ...                    c_alpha=0.01, l1=0.1, l2=0.1, split=0.5)
        >>> m = DigitalTwin(p).stage_model()
        >>> m.n_states, m.a1, m.mass
        (4, 0.05, 1.0)
        """
        return _stage_model(self.params)

    @property
    def n_states(self) -> int:
        """Number of states."""
        return self.linear.A.shape[0]

    def initial_state(self, y0: float = 0.0) -> np.ndarray:
        """State at rest at position ``y0`` (m), alpha = 0."""
        x = np.zeros(self.n_states)
        x[-4] = y0
        return x

    def position(self, x: np.ndarray) -> np.ndarray:
        """Position of the driven guideway y (m); works on stacks of states."""
        return np.asarray(x) @ self.linear.c_y

    def velocity(self, x: np.ndarray) -> np.ndarray:
        """Velocity of the driven guideway (m/s)."""
        return np.asarray(x) @ self.linear.c_v

    def friction_force(self, v: np.ndarray, Af: float | None = None) -> np.ndarray:
        """Coulomb term ``Af arctan(beta v)`` (eq. 1) of total coefficient ``Af``."""
        a = self.params.Af if Af is None else Af
        return a * np.arctan(self.params.beta * np.asarray(v))

    def nonlinear_forces(self, x: np.ndarray) -> np.ndarray:
        """Forces ``[f1, f2]`` entering through ``E`` (shape ``(..., 2)``).

        ``f1 = -split Af Sf(v1) + Fdis + ripple(y)``, ``f2 = -(1-split) Af Sf(v2)``.
        """
        p, lin = self.params, self.linear
        x = np.asarray(x)
        v1, v2, y = x @ lin.c_v, x @ lin.c_v2, x @ lin.c_y
        f1 = -p.split * self.friction_force(v1) + p.Fdis
        if p.ripple_amplitude:
            f1 = f1 + p.ripple_amplitude * np.sin(2 * np.pi * y / p.ripple_period)
        f2 = -(1.0 - p.split) * self.friction_force(v2)
        if x.ndim == 1:  # one state (an ODE solver's call): np.stack costs more than the forces
            return np.array([f1, f2])
        return np.stack([f1, f2], axis=-1)

    def limit(self, u: float) -> tuple[float, bool]:
        """Apply the input limit; returns (u_limited, limit_hit)."""
        um = self.params.u_max
        if u > um:
            return um, True
        if u < -um:
            return -um, True
        return u, False

    def derivative(self, t: float, x: np.ndarray, u: float) -> np.ndarray:
        """Continuous-time state derivative for input ``u`` (limited here)."""
        lin = self.linear
        ul, _ = self.limit(float(u))
        return lin.A @ x + lin.b_u * ul + lin.E @ self.nonlinear_forces(x)

    def measure(self, y: np.ndarray | float, rng: np.random.Generator | None = None) -> np.ndarray:
        """Encoder reading: optional noise, then rounding to the resolution (m)."""
        p = self.params
        y = np.asarray(y, dtype=float)
        if p.noise_std > 0:
            if rng is None:
                raise TwinParameterError(
                    "noise_std > 0 needs an rng (numpy.random.default_rng(seed))"
                )
            y = y + rng.normal(0.0, p.noise_std, size=y.shape)
        if p.encoder_resolution > 0:
            y = p.encoder_resolution * np.round(y / p.encoder_resolution)
        return y

    def linearize(self) -> ct.StateSpace:
        """Small-signal model u -> y around v = 0 (Coulomb term replaced by its slope)."""
        p, lin = self.params, self.linear
        slope = p.Af * p.beta
        A = (
            lin.A
            - np.outer(lin.E[:, 0], p.split * slope * lin.c_v)
            - np.outer(lin.E[:, 1], (1 - p.split) * slope * lin.c_v2)
        )
        import control as ct

        return ct.ss(A, lin.b_u[:, None], lin.c_y[None, :], [[0.0]])

    def with_params(self, **changes: float | bool) -> DigitalTwin:
        """A new twin with some parameters changed."""
        return DigitalTwin(replace(self.params, **changes))
