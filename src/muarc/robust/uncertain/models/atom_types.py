"""Uncertain atom definitions: real parameters, complex parameters and LTI dynamics.

The frozen descriptions of the atoms (name, nominal, range, normalisation),
below every uncertain object; :mod:`muarc.robust.uncertain.models.atoms` has the constructors
``ureal``/``ucomplex``/``ultidyn`` that wrap them in uncertain matrices.  The
normalisations are described there.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from muarc.robust.blocks import ComplexFullBlock, ComplexScalarBlock, RealScalarBlock
from muarc.robust.uncertain.errors import AtomError, UncertainTypeError

__all__ = ["Atom", "ComplexParameter", "LTIDynamics", "RealParameter"]


def _check_name(name: Any) -> str:
    if not isinstance(name, str):
        raise UncertainTypeError(f"name: expected a str, found {type(name).__name__}")
    if not name.isidentifier():
        raise AtomError(f"name: expected a Python identifier such as 'k_spring', found {name!r}")
    return name


def _real_number(value: Any, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise UncertainTypeError(f"{what}: expected a real number, found {value!r}")
    f = float(value)
    if not np.isfinite(f):
        raise AtomError(f"{what}: expected a finite number, found {f}")
    return f


def _pair(value: Any, what: str) -> tuple[float, float] | float:
    """A real scalar or a (low, high) pair of reals."""
    if isinstance(value, list | tuple | np.ndarray):
        vals = list(np.asarray(value, dtype=object).ravel())
        if len(vals) != 2:
            raise AtomError(f"{what}: expected a number or a pair (low, high), found {value!r}")
        return (_real_number(vals[0], what), _real_number(vals[1], what))
    return _real_number(value, what)


@dataclass(frozen=True)
class RealParameter:
    """Real uncertain parameter ``name`` ∈ [lo, hi] with nominal value (see module doc).

    Attributes
    ----------
    name : str
    nominal, lo, hi : float
        Nominal value and range (same units as the parameter).
    """

    name: str
    nominal: float
    lo: float
    hi: float

    kind = "real"

    @property
    def c(self) -> float:
        """Bilinear coefficient c of the normalisation (0 for a symmetric range)."""
        return (2.0 * self.nominal - self.hi - self.lo) / (self.hi - self.lo)

    @property
    def g(self) -> float:
        """Gain g of the normalisation p = p₀ + g δ/(1 + c δ)."""
        return (self.hi - self.nominal) * (1.0 + self.c)

    @property
    def block(self) -> RealScalarBlock:
        return RealScalarBlock(1)

    @property
    def shape(self) -> tuple[int, int]:
        return (1, 1)

    def lft_matrix(self) -> np.ndarray:
        """N = [[N11, N12], [N21, N22]] with value = F_u(N, δ)."""
        return np.array([[-self.c, 1.0], [self.g, self.nominal]])

    def from_normalized(self, delta: Any) -> Any:
        """Parameter value for normalised δ (array-friendly)."""
        d = np.asarray(delta, dtype=float)
        return self.nominal + self.g * d / (1.0 + self.c * d)

    def to_normalized(self, value: Any) -> float:
        """Normalised δ of a parameter value (the inverse of :meth:`from_normalized`)."""
        v = _real_number(value, f"value of {self.name!r}")
        den = self.g - self.c * (v - self.nominal)
        if den == 0.0:
            raise AtomError(
                f"value of {self.name!r}: {v} is the asymptote of the normalisation "
                "(an infinite normalised δ); choose another value"
            )
        return (v - self.nominal) / den

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n values uniformly distributed on [lo, hi]."""
        return rng.uniform(self.lo, self.hi, size=n)


@dataclass(frozen=True)
class ComplexParameter:
    """Complex uncertain parameter ``nominal + radius·δ``, |δ| ≤ 1."""

    name: str
    nominal: complex
    radius: float

    kind = "complex"

    @property
    def block(self) -> ComplexScalarBlock:
        return ComplexScalarBlock(1)

    @property
    def shape(self) -> tuple[int, int]:
        return (1, 1)

    def lft_matrix(self) -> np.ndarray:
        return np.array([[0.0, 1.0], [self.radius, self.nominal]], dtype=complex)

    def from_normalized(self, delta: Any) -> Any:
        return self.nominal + self.radius * np.asarray(delta, dtype=complex)

    def to_normalized(self, value: Any) -> complex:
        if isinstance(value, bool) or not isinstance(value, numbers.Number):
            raise UncertainTypeError(
                f"value of {self.name!r}: expected a complex number, found {value!r}"
            )
        v = complex(value)
        if not np.isfinite(v):
            raise AtomError(f"value of {self.name!r}: expected a finite number, found {v}")
        return (v - self.nominal) / self.radius

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n values uniformly distributed on the disc."""
        r = self.radius * np.sqrt(rng.uniform(0.0, 1.0, size=n))
        return self.nominal + r * np.exp(2j * np.pi * rng.uniform(0.0, 1.0, size=n))


@dataclass(frozen=True)
class LTIDynamics:
    """Unmodelled stable LTI dynamics Δ(s), ny×nu, ‖Δ‖∞ ≤ bound."""

    name: str
    ny: int
    nu: int
    bound: float

    kind = "ltidyn"

    @property
    def block(self) -> ComplexFullBlock:
        return ComplexFullBlock(self.ny, self.nu)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nu)

    def lft_matrix(self) -> np.ndarray:
        ny, nu = self.ny, self.nu
        return np.block(
            [
                [np.zeros((nu, ny)), np.eye(nu)],
                [self.bound * np.eye(ny), np.zeros((ny, nu))],
            ]
        )


Atom = RealParameter | ComplexParameter | LTIDynamics
