"""Discrete LTI controller runtime (state space, with an optional anti-windup input).

Convention used everywhere in muarc: a feedback controller maps the tracking
error with the sign of a reference error, ``r - y = -e`` (``e = y - yd``), to
``u_fb``.  The paper's ``K(s)`` of eq. (20) has positive gain in this
convention.

Realisation: a continuous transfer function is first realised as a cascade of
first- and second-order sections built from its poles and zeros
(:func:`muarc.controllers.realization.cascade_realization`; the expanded
polynomials of eq. 20 have coefficients up to 1e27, badly conditioned for a
companion form), then discretised by Tustin (optionally prewarped) or ZOH.
The discrete poles are checked against the exact pole map; a mismatch or a
pole outside the unit circle raises :class:`UnstableControllerError`.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import cached_property

import control as ct
import numpy as np

from muarc.controllers.errors import (
    ControllerInputError,
    ControllerTypeError,
    SamplingPeriodError,
    UnstableControllerError,
)
from muarc.controllers.realization import _siso_model, cascade_realization

__all__ = ["DiscreteLTI"]


def _lti_key(sys: ct.StateSpace | ct.TransferFunction) -> tuple:
    """Hashable content of a SISO python-control model (the discretisation cache key)."""
    if isinstance(sys, ct.TransferFunction):
        num = np.asarray(sys.num[0][0], float)
        den = np.asarray(sys.den[0][0], float)
        return ("tf", sys.dt, num.tobytes(), den.tobytes())
    mats = tuple(np.asarray(getattr(sys, k), float) for k in ("A", "B", "C", "D"))
    return ("ss", sys.dt, *(m.shape for m in mats), *(m.tobytes() for m in mats))


_DISCRETISED: OrderedDict = OrderedDict()  # content key -> DiscreteLTI (read-only arrays)


def _check_ts(Ts: float) -> float:
    if (
        isinstance(Ts, bool)
        or not isinstance(Ts, (int, float))
        or not (math.isfinite(Ts) and Ts > 0)
    ):
        raise SamplingPeriodError(f"Ts must be a finite number > 0 (s), got {Ts!r}")
    return float(Ts)


@dataclass(frozen=True)
class DiscreteLTI:
    """Discrete controller ``x+ = A x + B w + Baw (u_app - u_cmd)``, ``u = C x + D w``.

    ``w = -e = yd - y`` (m); ``u`` in input units; ``Baw`` feeds back the
    saturation excess (anti-windup), zero unless given.

    Parameters
    ----------
    A, B, C, D : ndarray
        Discrete state-space matrices (``B``, ``C`` as 1-D vectors).
    Ts : float
        Sampling period (s).
    Baw : ndarray, optional
        Anti-windup input vector.
    name : str
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float
    Ts: float
    Baw: np.ndarray = field(default=None)  # type: ignore[assignment]
    name: str = "K"

    def __post_init__(self) -> None:
        _check_ts(self.Ts)
        try:
            A = np.array(self.A, dtype=float, ndmin=2)
            n = A.shape[0] if A.size else 0
            vals = {k: np.array(getattr(self, k), dtype=float) for k in ("B", "C", "D")}
            baw = np.zeros(n) if self.Baw is None else np.array(self.Baw, dtype=float)
        except (TypeError, ValueError):
            raise ControllerTypeError(
                f"DiscreteLTI {self.name!r}: A, B, C, D, Baw must be numeric arrays"
            ) from None
        if (A.size != n * n or vals["B"].size != n or vals["C"].size != n
                or vals["D"].size != 1 or baw.size != n):  # fmt: skip
            raise ControllerInputError(
                f"DiscreteLTI {self.name!r} must be SISO with n states: A (n, n), B, C, Baw "
                f"of n entries, scalar D; got A {np.shape(self.A)}, B {vals['B'].shape}, "
                f"C {vals['C'].shape}, D {vals['D'].shape}, Baw {baw.shape}"
            )
        arrays = {"A": A.reshape(n, n), "B": vals["B"].reshape(n), "C": vals["C"].reshape(n),
                  "Baw": baw.reshape(n)}  # fmt: skip
        for k, v in arrays.items():
            if not np.all(np.isfinite(v)):
                raise UnstableControllerError(f"controller matrix {k} has non-finite entries")
            v.setflags(write=False)  # frozen: shared safely (e.g. by the discretisation cache)
            object.__setattr__(self, k, v)
        D = float(vals["D"].reshape(()))
        if not math.isfinite(D):
            raise UnstableControllerError("controller matrix D has non-finite entries")
        object.__setattr__(self, "D", D)

    @property
    def n_states(self) -> int:
        """Controller order."""
        return self.A.shape[0]

    @property
    def spectral_radius(self) -> float:
        """Largest pole magnitude."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A)))) if self.n_states else 0.0

    def check_stable(self, marginal_tol: float = 1e-9) -> None:
        """Raise :class:`UnstableControllerError` if a pole has ``|z| > 1 + tol``."""
        r = self.spectral_radius
        if r > 1.0 + marginal_tol:
            raise UnstableControllerError(
                f"controller {self.name!r} is unstable: spectral radius {r:.12g} > 1 "
                "(pass allow_unstable=True to accept)"
            )

    @classmethod
    def from_continuous(
        cls,
        sys: ct.TransferFunction | ct.StateSpace,
        Ts: float,
        method: str = "tustin",
        prewarp: float | None = None,
        allow_unstable: bool = False,
        name: str = "K",
    ) -> DiscreteLTI:
        """Discretise a continuous SISO controller (``w = -e -> u_fb``).

        Parameters
        ----------
        method : {"tustin", "zoh"}
        prewarp : float, optional
            Tustin prewarping frequency (rad/s), below the Nyquist ``pi/Ts``.
        """
        Ts = _check_ts(Ts)
        sys = _siso_model(sys, "sys")
        if sys.isdtime(strict=True):
            raise SamplingPeriodError(
                f"expected a continuous-time controller (dt = 0), got a discrete-time one with "
                f"dt = {sys.dt!r}: use DiscreteLTI.from_discrete"
            )
        if method not in ("tustin", "zoh"):
            raise ControllerInputError(f"method must be 'tustin' or 'zoh', got {method!r}")
        if prewarp is not None and not (0 < prewarp < math.pi / Ts):
            raise ControllerInputError(
                f"prewarp must be in (0, pi/Ts = {math.pi / Ts:.6g}), got {prewarp}"
            )
        key = (_lti_key(sys), Ts, method, prewarp, bool(allow_unstable), name)
        hit = _DISCRETISED.get(key)
        if hit is not None:
            _DISCRETISED.move_to_end(key)
            return hit
        out = cls._discretise(sys, Ts, method, prewarp, allow_unstable, name)
        _DISCRETISED[key] = out
        if len(_DISCRETISED) > 64:
            _DISCRETISED.popitem(last=False)
        return out

    @classmethod
    def _discretise(cls, sys, Ts, method, prewarp, allow_unstable, name) -> DiscreteLTI:
        if isinstance(sys, ct.TransferFunction):
            ss = cascade_realization(sys)
        else:
            ss = ct.ss(sys)
        pc = np.linalg.eigvals(ss.A) if ss.nstates else np.zeros(0)
        if not allow_unstable and np.any(pc.real > 1e-9 * np.maximum(1, abs(pc))):
            raise UnstableControllerError(
                f"controller {name!r} has right-half-plane poles {pc[pc.real > 0]}"
            )
        if method == "zoh":
            d = ct.c2d(ss, Ts, method="zoh")
            mapped = np.exp(pc * Ts)
        else:
            d = ct.c2d(ss, Ts, method="tustin", prewarp_frequency=prewarp)
            c = 2 / Ts if prewarp is None else prewarp / math.tan(prewarp * Ts / 2)
            mapped = (1 + pc / c) / (1 - pc / c)
        out = cls(np.asarray(d.A), np.asarray(d.B), np.asarray(d.C), d.D, Ts, name=name)
        if out.n_states:
            got = np.linalg.eigvals(out.A)
            err = max(np.min(np.abs(got - m)) for m in mapped)
            if err > 1e-6:
                raise UnstableControllerError(
                    f"controller {name!r}: discrete poles differ from the mapped continuous "
                    f"poles by {err:.3g} (ill-conditioned realisation)"
                )
        if not allow_unstable:
            out.check_stable()
        return out

    @classmethod
    def from_discrete(
        cls, sys: ct.StateSpace | ct.TransferFunction, allow_unstable: bool = False,
        name: str = "K",
    ) -> DiscreteLTI:  # fmt: skip
        """Wrap a discrete-time python-control model (its ``dt`` is the period)."""
        ss = ct.ss(_siso_model(sys, "sys"))
        if not ss.isdtime(strict=True) or ss.dt is True:
            raise SamplingPeriodError(f"expected a discrete system with numeric dt, got {ss.dt!r}")
        out = cls(np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C), ss.D, float(ss.dt),
                  name=name)  # fmt: skip
        if not allow_unstable:
            out.check_stable()
        return out

    def to_statespace(self) -> ct.StateSpace:
        """python-control discrete model ``w -> u`` (without anti-windup)."""
        n = self.n_states
        return ct.ss(self.A, self.B.reshape(n, 1), self.C.reshape(1, n), [[self.D]], self.Ts)

    def initial_state(self) -> np.ndarray:
        """Zero state."""
        return np.zeros(self.n_states)

    def output(self, x: np.ndarray, w: float) -> float:
        """Controller output ``u = C x + D w``."""
        cx = self.C.dot(x) if self._blas_dot else self.C @ x
        return float(cx) + self.D * w

    def update(self, x: np.ndarray, w: float, excess: float = 0.0) -> np.ndarray:
        """Next state for input ``w`` and saturation excess ``u_app - u_cmd``."""
        ax = self.A.dot(x) if self._blas_dot else self.A @ x
        return ax + self.B * w + self.Baw * excess

    @cached_property
    def _blas_dot(self) -> bool:
        # With two states or more, ``M.dot(v)`` makes the BLAS call of ``M @ v`` (the same
        # dgemv, or for two vectors the same ddot loop, with the same arguments) at half the
        # call overhead.  With one state ``dot`` multiplies the two entries directly where
        # ``@`` adds the product to 0.0: a product -0.0 would come out as -0.0, not 0.0.
        return self.n_states > 1
