"""Uncertain state-space systems: the class and their series, parallel and feedback connection.

A system is y = F_u(R(s), Δ) u with R a :class:`~muarc.robust.uncertain.models.lft.Realization`
(states closed by 1/s).  Systems compose like python-control systems: ``*`` is
the series connection (``G * H`` means H first), ``+`` parallel, :func:`feedback`
negative feedback by default, and they mix with ``control.StateSpace``/
``TransferFunction``, numbers, numeric arrays and uncertain matrices on either
side (an uncertain matrix is a static system with the same Δ).  The constructor
from uncertain A, B, C, D matrices is :func:`muarc.uncertain.uss`.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import control as ct
import numpy as np

from muarc.errors import MuarcTypeError
from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.lft import (
    Realization,
    append,
    connect,
    ct_realization,
    inverse,
    select,
)
from muarc.robust.uncertain.models.sampling import UncertainObject
from muarc.robust.uncertain.models.uncertain_base import DeltaBlock, UncertainBase, numeric

__all__ = ["USS", "as_uss", "feedback"]


def _labels(given: Any, n: int, prefix: str, what: str) -> tuple[str, ...]:
    if given is None:
        return tuple(f"{prefix}[{i}]" for i in range(n))
    if isinstance(given, str):
        given = [given] if n == 1 else [f"{given}[{i}]" for i in range(n)]
    labels = tuple(str(x) for x in given)
    if len(labels) != n:
        raise UncertainDimensionError(f"{what}: expected {n} names, found {len(labels)}")
    return labels


class USS(UncertainObject):
    """Uncertain continuous-time system y = F_u(R(s), Δ) u.

    Attributes
    ----------
    nstates, ninputs, noutputs : int
    nominal : control.StateSpace
        The system at Δ = 0.
    input_labels, output_labels : tuple of str
        Signal names used by :func:`muarc.uncertain.interconnect`.
    atoms : dict
        name → atom definition.
    """

    def __init__(
        self,
        r: Realization,
        blocks: Sequence[DeltaBlock] = (),
        *,
        inputs: Any = None,
        outputs: Any = None,
        reduce: bool = True,
    ):
        self._set(r, tuple(blocks), reduce=reduce)
        self.input_labels = _labels(inputs, self._r.nu, "u", "inputs")
        self.output_labels = _labels(outputs, self._r.ny, "y", "outputs")

    # ------------------------------------------------------------- properties
    @property
    def nstates(self) -> int:
        return self._r.nx

    @property
    def ninputs(self) -> int:
        return self._r.nu

    @property
    def noutputs(self) -> int:
        return self._r.ny

    @property
    def shape(self) -> tuple[int, int]:
        return (self.noutputs, self.ninputs)

    @property
    def nominal(self) -> ct.StateSpace:
        r = self._r
        return ct.ss(
            r.a,
            r.b[:, r.nw :],
            r.c[r.nz :],
            r.d[r.nz :, r.nw :],
            inputs=list(self.input_labels),
            outputs=list(self.output_labels),
        )

    def __repr__(self) -> str:
        return (
            f"USS with {self.noutputs} outputs, {self.ninputs} inputs, {self.nstates} states; "
            f"{self._describe_atoms()}"
        )

    def with_labels(self, inputs: Any = None, outputs: Any = None) -> USS:
        """A copy with new signal names (for :func:`muarc.uncertain.interconnect`).

        Examples
        --------
        >>> from muarc.uncertain import ureal, uss
        >>> G = uss([[-1.0]], [[1.0]], [[ureal("k", 1.0, percentage=10)]], [[0.0]])
        >>> G.with_labels(inputs="u", outputs="y").input_labels
        ('u',)
        """
        return USS(
            self._r,
            self._blocks,
            reduce=False,
            inputs=self.input_labels if inputs is None else inputs,
            outputs=self.output_labels if outputs is None else outputs,
        )

    # ------------------------------------------------------------- coercion
    @staticmethod
    def _coerce(x: Any) -> USS | None:
        if isinstance(x, USS):
            return x
        if isinstance(x, UncertainBase):  # an uncertain matrix: a static system
            return USS(x.realization, x.blocks, reduce=False)
        if isinstance(x, ct.StateSpace | ct.TransferFunction):
            return USS(
                ct_realization(x),
                (),
                inputs=list(x.input_labels),
                outputs=list(x.output_labels),
            )
        a = numeric(x)
        if a is None and isinstance(x, list | tuple):
            try:
                a = numeric(np.asarray(x))
            except ValueError:  # ragged
                a = None
        if a is not None:
            return USS(Realization.static(a), ())
        return None

    # ------------------------------------------------------------- hooks
    is_system = True

    def _rebuild(self, r: Realization, blocks: tuple[DeltaBlock, ...]) -> USS:
        return USS(r, blocks, inputs=self.input_labels, outputs=self.output_labels)

    def _value(self, r: Realization) -> ct.StateSpace:
        return ct.ss(
            r.a, r.b, r.c, r.d, inputs=list(self.input_labels), outputs=list(self.output_labels)
        )

    def _lft_model(self) -> ct.StateSpace:
        r = self._r
        labels_in = [f"w[{i}]" for i in range(r.nw)] + list(self.input_labels)
        labels_out = [f"z[{i}]" for i in range(r.nz)] + list(self.output_labels)
        return ct.ss(r.a, r.b, r.c, r.d, inputs=labels_in, outputs=labels_out)

    def _is_siso(self) -> bool:
        return self.shape == (1, 1)

    # ------------------------------------------------------------- arithmetic
    def __neg__(self) -> USS:
        return series(USS._coerce(-np.eye(self.noutputs)), self)

    def __pos__(self) -> USS:
        return self

    def __add__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return parallel(self, o)

    def __radd__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return parallel(o, self)

    def __sub__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return parallel(self, -o)

    def __rsub__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return parallel(o, -self)

    def __mul__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return series(self, o)

    def __rmul__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return series(o, self)

    def __truediv__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return series(self, o.inv())

    def __rtruediv__(self, other: Any) -> USS:
        o = USS._coerce(other)
        if o is None:
            return NotImplemented
        return series(o, self.inv())

    def __pow__(self, n: Any) -> USS:
        if isinstance(n, bool) or not isinstance(n, numbers.Integral):
            raise UncertainTypeError(f"power: expected an integer exponent, found {n!r}")
        if self.ninputs != self.noutputs:
            raise UncertainDimensionError(f"power needs a square system, found {self.shape}")
        n = int(n)
        out = USS._coerce(np.eye(self.ninputs))
        base = self if n >= 0 else self.inv()
        for _ in range(abs(n)):
            out = series(out, base)
        return out

    def inv(self) -> USS:
        """Inverse system (needs a nonsingular nominal feedthrough D)."""
        return USS(inverse(self._r), self._blocks)

    def feedback(self, other: Any = 1, sign: int = -1) -> USS:
        """Closed loop of ``self`` with ``other`` in its feedback path (sign −1: negative).

        Examples
        --------
        >>> import control as ct
        >>> from muarc.uncertain import ureal, uss
        >>> k = ureal("k", 2.0, percentage=10)
        >>> T = uss(ct.tf([1.0], [1.0, 0.0])) * k
        >>> [round(float(p.real), 6) for p in T.feedback(1).nominal.poles()]
        [-2.0]
        """
        return feedback(self, other, sign)

    def __getitem__(self, key: Any) -> USS:
        if not isinstance(key, tuple) or len(key) != 2:
            raise UncertainDimensionError(f"index: expected [outputs, inputs], found {key!r}")
        rows = np.atleast_1d(np.arange(self.noutputs)[key[0]])
        cols = np.atleast_1d(np.arange(self.ninputs)[key[1]])
        return USS(
            select(self._r, rows, cols),
            self._blocks,
            inputs=[self.input_labels[i] for i in cols],
            outputs=[self.output_labels[i] for i in rows],
        )

    def __len__(self) -> int:  # pragma: no cover - numpy must treat USS as a scalar
        raise MuarcTypeError("USS has no len(); use .shape")

    __iter__ = None


def _promote(a: USS, b: USS, how: str) -> tuple[USS, USS]:
    """python-control's SISO promotion: a SISO operand becomes a diagonal system."""
    if how == "series":
        if a._is_siso() and not b._is_siso():
            a = _diag(a, b.noutputs)
        elif b._is_siso() and not a._is_siso():
            b = _diag(b, a.ninputs)
    else:
        if a._is_siso() and not b._is_siso():
            a = _ones(a, b.shape)
        elif b._is_siso() and not a._is_siso():
            b = _ones(b, a.shape)
    return a, b


def _diag(s: USS, n: int) -> USS:
    """s·I_n (n copies of s on the diagonal)."""
    both = append([s._r] * n)
    return USS(
        connect(both, np.zeros((n, n)), np.eye(n), np.eye(n), np.zeros((n, n))),
        s._blocks * n,
    )


def _ones(s: USS, shape: tuple[int, int]) -> USS:
    """ones(p,1)·s·ones(1,m): s in every entry, its Δ once."""
    p, m = shape
    return series(series(USS._coerce(np.ones((p, 1))), s), USS._coerce(np.ones((1, m))))


def series(a: USS, b: USS) -> USS:
    """a * b: the series connection with b first (y = a(b(u)))."""
    a, b = _promote(a, b, "series")
    if a.ninputs != b.noutputs:
        raise UncertainDimensionError(
            f"series: the left system has {a.ninputs} inputs but the right one "
            f"{b.noutputs} outputs"
        )
    both = append([a._r, b._r])
    nua, nya, nub, nyb = a.ninputs, a.noutputs, b.ninputs, b.noutputs
    Q = np.zeros((nua + nub, nya + nyb))
    Q[:nua, nya:] = np.eye(nua)
    R = np.zeros((nua + nub, nub))
    R[nua:] = np.eye(nub)
    S = np.zeros((nya, nya + nyb))
    S[:, :nya] = np.eye(nya)
    r = connect(both, Q, R, S, np.zeros((nya, nub)))
    return USS(r, a._blocks + b._blocks, inputs=b.input_labels, outputs=a.output_labels)


def parallel(a: USS, b: USS) -> USS:
    """a + b: the parallel connection (same inputs, outputs summed)."""
    a, b = _promote(a, b, "parallel")
    if a.shape != b.shape:
        raise UncertainDimensionError(
            f"parallel: systems of sizes {a.shape} and {b.shape} (outputs x inputs) differ"
        )
    p, m = a.shape
    both = append([a._r, b._r])
    r = connect(
        both,
        np.zeros((2 * m, 2 * p)),
        np.vstack([np.eye(m)] * 2),
        np.hstack([np.eye(p)] * 2),
        np.zeros((p, m)),
    )
    return USS(r, a._blocks + b._blocks, inputs=a.input_labels, outputs=a.output_labels)


def feedback(sys1: Any, sys2: Any = 1, sign: int = -1) -> USS:
    """Feedback interconnection y = sys1 (u + sign·sys2 y) (python-control convention).

    Parameters
    ----------
    sys1 : USS, UMat, control.StateSpace/TransferFunction, array or number
        Forward path.
    sys2 : same types, default 1
        Feedback path.
    sign : int
        −1 (default) for negative feedback, +1 for positive.

    Returns
    -------
    USS

    Raises
    ------
    UncertainDimensionError
        Sizes do not fit (sys2 must be sys1.ninputs × sys1.noutputs).
    IllPosedError
        The algebraic loop I − sign·D2 D1 is singular.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.uncertain import feedback, ureal
    >>> k = ureal("k", 4.0, percentage=25)
    >>> T = feedback(k * ct.tf([1.0], [1.0, 1.0]))
    >>> [round(float(p.real), 6) for p in T.nominal.poles()]
    [-5.0]
    """
    if sign not in (-1, 1):
        raise UncertainTypeError(f"sign: expected -1 or +1, found {sign!r}")
    a, b = USS._coerce(sys1), USS._coerce(sys2)
    for x, nm in ((a, "sys1"), (b, "sys2")):
        if x is None:
            raise UncertainTypeError(
                f"feedback: {nm} must be an uncertain/LTI system, matrix or number"
            )
    assert a is not None and b is not None
    if b._is_siso() and not a._is_siso() and a.ninputs == a.noutputs:
        b = _diag(b, a.noutputs)
    if (b.ninputs, b.noutputs) != (a.noutputs, a.ninputs):
        raise UncertainDimensionError(
            f"feedback: sys2 must have {a.noutputs} inputs and {a.ninputs} outputs, "
            f"found {b.ninputs} and {b.noutputs}"
        )
    both = append([a._r, b._r])
    m, p = a.ninputs, a.noutputs
    Q = np.zeros((m + p, p + m))
    Q[:m, p:] = sign * np.eye(m)  # u1 = v + sign y2
    Q[m:, :p] = np.eye(p)  # u2 = y1
    R = np.zeros((m + p, m))
    R[:m] = np.eye(m)
    S = np.zeros((p, p + m))
    S[:, :p] = np.eye(p)
    r = connect(both, Q, R, S, np.zeros((p, m)))
    return USS(r, a._blocks + b._blocks, inputs=a.input_labels, outputs=a.output_labels)


def as_uss(sys: Any, what: str = "sys") -> USS:
    """``sys`` as an uncertain system: a USS, or a python-control system without Δ.

    Raises
    ------
    UncertainTypeError
        Anything else (matrices, numbers: give them as systems explicitly).

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.uncertain.models.system import as_uss
    >>> as_uss(ct.tf([1.0], [1.0, 1.0])).nstates
    1
    """
    if isinstance(sys, USS):
        return sys
    if isinstance(sys, ct.StateSpace | ct.TransferFunction):
        out = USS._coerce(sys)
        assert out is not None
        return out
    raise UncertainTypeError(
        f"{what}: expected an uncertain system (USS) or control.StateSpace, found "
        f"{type(sys).__name__}"
    )
