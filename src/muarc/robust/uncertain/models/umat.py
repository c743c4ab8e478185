"""Uncertain static matrices (MATLAB ``umat``): numpy-like arithmetic building an LFT.

Semantics follow numpy: ``+ − * /`` and ``**`` act element-wise (a 1×1
operand broadcasts), ``@`` is the matrix product, ``.T`` the transpose,
``[i, j]`` indexing.  Numbers and numeric arrays mix freely
(``2.0 * k``, ``k * np.eye(2)``, ``np.eye(2) @ A``).  Every result is one
upper LFT F_u(N, Δ) with Δ = diag(δ_1 I_{k_1}, …) (see
:mod:`muarc.robust.uncertain.models.uncertain_base` for how repetitions k_i are kept small).
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any

import control as ct
import numpy as np

from muarc.errors import MuarcTypeError
from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.atom_types import Atom, LTIDynamics
from muarc.robust.uncertain.models.lft import Realization, append, connect, inverse, select
from muarc.robust.uncertain.models.sampling import UncertainObject
from muarc.robust.uncertain.models.system import USS
from muarc.robust.uncertain.models.uncertain_base import DeltaBlock, UncertainBase, numeric

__all__ = ["UMat", "assemble", "umat"]


class UMat(UncertainObject):
    """Uncertain matrix Y = F_u(N, Δ) of shape (rows, cols).

    Build with :func:`~muarc.uncertain.ureal` etc., arithmetic, or :func:`umat`.

    Attributes
    ----------
    shape : (int, int)
    nominal : numpy.ndarray
        The value at Δ = 0 (float unless complex data occur).
    atoms : dict
        name → atom definition.
    """

    def __init__(self, r: Realization, blocks: Sequence[DeltaBlock] = (), reduce: bool = True):
        if r.nx:
            raise UncertainDimensionError("an uncertain matrix has no states; use uss for systems")
        self._set(r, tuple(blocks), reduce=reduce)

    # ------------------------------------------------------------- constructors
    @classmethod
    def _from_atom(cls, atom: Atom) -> UMat:
        N = atom.lft_matrix()
        ny, nu = atom.shape
        if isinstance(atom, LTIDynamics):
            nw, nz = ny, nu
        else:
            nw = nz = 1
        return cls(Realization.static(N, nw, nz), (DeltaBlock(atom, nw, nz),), reduce=False)

    @classmethod
    def constant(cls, value: Any) -> UMat:
        a = numeric(value)
        if a is None:
            raise UncertainTypeError(f"expected a number or numeric array, found {value!r}")
        return cls(Realization.static(a), ())

    # ------------------------------------------------------------- properties
    @property
    def shape(self) -> tuple[int, int]:
        return (self._r.ny, self._r.nu)

    @property
    def nominal(self) -> np.ndarray:
        d = self._r.d[self._r.nz :, self._r.nw :]
        return np.array(d)

    @property
    def T(self) -> UMat:
        """Transpose (F_u(N, Δ)ᵀ = F_u(Nᵀ, Δᵀ); Δᵀ = Δ for scalar atoms)."""
        if any(not b.is_scalar for b in self._blocks):
            raise UncertainTypeError(
                "transpose of an uncertain matrix with ultidyn atoms is not supported "
                "(Δᵀ is a different uncertainty)"
            )
        r = self._r
        return UMat(Realization.static(r.d.T, r.nz, r.nw), self._blocks, reduce=False)

    def __repr__(self) -> str:
        return f"UMat {self.shape[0]}x{self.shape[1]}, {self._describe_atoms()}"

    # ------------------------------------------------------------- coercion
    @staticmethod
    def _coerce(x: Any) -> UMat | None:
        if isinstance(x, UMat):
            return x
        if isinstance(x, UncertainBase):
            return None
        a = numeric(x)
        if a is not None:
            return UMat.constant(a)
        if isinstance(x, np.ndarray | list | tuple):
            try:
                return umat(x)
            except (UncertainTypeError, UncertainDimensionError):
                return None
        return None

    def _is_scalar(self) -> bool:
        return self.shape == (1, 1)

    @staticmethod
    def _is_system(x: Any) -> bool:
        return isinstance(x, USS | ct.StateSpace | ct.TransferFunction)

    def _as_system(self) -> USS:
        return USS(self._r, self._blocks, reduce=False)

    # ------------------------------------------------------------- hooks
    is_system = False

    def _rebuild(self, r: Realization, blocks: tuple[DeltaBlock, ...]) -> UMat:
        return UMat(r, blocks)

    def _value(self, r: Realization) -> np.ndarray:
        return np.array(r.d)

    def _lft_model(self) -> np.ndarray:
        return np.array(self._r.d)

    def _broadcast(self, other: UMat) -> tuple[UMat, UMat]:
        a, b = self, other
        if a.shape == b.shape:
            return a, b
        if a._is_scalar():
            return _scalar_to(a, b.shape), b
        if b._is_scalar():
            return a, _scalar_to(b, a.shape)
        raise UncertainDimensionError(
            f"operands could not be broadcast together: shapes {a.shape} and {b.shape}"
        )

    # ------------------------------------------------------------- arithmetic
    def __neg__(self) -> UMat:
        return _series(UMat.constant(-np.eye(self.shape[0])), self)

    def __pos__(self) -> UMat:
        return self

    def __add__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return self._as_system() + other
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        a, b = self._broadcast(o)
        return _parallel(a, b)

    def __radd__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return other + self._as_system()
        return self.__add__(other)

    def __sub__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return self._as_system() - other
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return self + (-o)

    def __rsub__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return other - self._as_system()
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return o + (-self)

    def __mul__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return self._as_system() * other
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return _elementwise_mul(self, o)

    def __rmul__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return other * self._as_system()
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return _elementwise_mul(o, self)

    def __matmul__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return self._as_system() * other
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        if self.shape[1] != o.shape[0]:
            raise UncertainDimensionError(
                f"matmul: shapes {self.shape} and {o.shape} are not aligned"
            )
        return _series(self, o)

    def __rmatmul__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return other * self._as_system()
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return o.__matmul__(self)

    def __truediv__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return self._as_system() / other
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return _elementwise_mul(self, _elementwise_inv(o))

    def __rtruediv__(self, other: Any) -> UMat:
        if UMat._is_system(other):  # a gain in a system interconnection
            return other / self._as_system()
        o = UMat._coerce(other)
        if o is None:
            return NotImplemented
        return _elementwise_mul(o, _elementwise_inv(self))

    def __pow__(self, n: Any) -> UMat:
        if isinstance(n, bool) or not isinstance(n, numbers.Integral):
            raise UncertainTypeError(f"power: expected an integer exponent, found {n!r}")
        n = int(n)
        if not self._is_scalar():
            return _entrywise(self, lambda e: e**n)
        if n == 0:
            return UMat.constant(np.ones((1, 1)))
        base = self if n > 0 else self.inv()
        out: UMat | None = None
        m = abs(n)
        while m:
            if m & 1:
                out = base if out is None else _series(out, base)
            m >>= 1
            if m:
                base = _series(base, base)
        assert out is not None
        return out

    def inv(self) -> UMat:
        """Matrix inverse (needs a nonsingular nominal).

        Examples
        --------
        >>> from muarc.uncertain import ureal
        >>> k = ureal("k", 2.0, plusminus=0.5)
        >>> float((1 / k).usubs({"k": 2.5})[0, 0])
        0.4
        """
        if self.shape[0] != self.shape[1]:
            raise UncertainDimensionError(f"inverse needs a square matrix, found {self.shape}")
        return UMat(inverse(self._r), self._blocks)

    # ------------------------------------------------------------- indexing
    def __getitem__(self, key: Any) -> UMat:
        if not isinstance(key, tuple):
            key = (key, slice(None))
        if len(key) != 2:
            raise UncertainDimensionError(f"index: expected [rows, cols], found {key!r}")
        rows = np.arange(self.shape[0])[key[0]]
        cols = np.arange(self.shape[1])[key[1]]
        return UMat(select(self._r, np.atleast_1d(rows), np.atleast_1d(cols)), self._blocks)

    def __len__(self) -> int:  # pragma: no cover - numpy must treat UMat as a scalar
        raise MuarcTypeError("UMat has no len(); use .shape")

    __iter__ = None  # not iterable: numpy stores a UMat as one object


def _scalar_to(s: UMat, shape: tuple[int, int]) -> UMat:
    """s·ones(shape), with s's Δ entering once (ones(p,1) @ s @ ones(1,m))."""
    p, m = shape
    return _series(_series(UMat.constant(np.ones((p, 1))), s), UMat.constant(np.ones((1, m))))


def _series(a: UMat, b: UMat) -> UMat:
    """Matrix product a @ b (b first)."""
    both = append([a._r, b._r])
    nua, nya = a._r.nu, a._r.ny
    nub, nyb = b._r.nu, b._r.ny
    Q = np.zeros((nua + nub, nya + nyb))
    Q[:nua, nya:] = np.eye(nua)  # a's input <- b's output
    R = np.zeros((nua + nub, nub))
    R[nua:] = np.eye(nub)
    S = np.zeros((nya, nya + nyb))
    S[:, :nya] = np.eye(nya)
    return UMat(connect(both, Q, R, S, np.zeros((nya, nub))), a._blocks + b._blocks)


def _parallel(a: UMat, b: UMat) -> UMat:
    both = append([a._r, b._r])
    p, m = a.shape
    Q = np.zeros((2 * m, 2 * p))
    R = np.vstack([np.eye(m), np.eye(m)])
    S = np.hstack([np.eye(p), np.eye(p)])
    return UMat(connect(both, Q, R, S, np.zeros((p, m))), a._blocks + b._blocks)


def _elementwise_mul(a: UMat, b: UMat) -> UMat:
    if a._is_scalar() and b._is_scalar():
        return _series(a, b)
    if a._is_scalar():
        return _scalar_times(a, b)
    if b._is_scalar():  # a scalar commutes: M ∘ s = s·M
        return _scalar_times(b, a)
    if a.shape != b.shape:
        raise UncertainDimensionError(
            f"operands could not be broadcast together: shapes {a.shape} and {b.shape}"
        )
    return _entrywise_pair(a, b)


def _scalar_times(s: UMat, m: UMat) -> UMat:
    """s·M for 1×1 s: (s I_p) @ M or M @ (s I_m), whichever repeats s's Δ fewer times."""
    p, q = m.shape
    if not s._blocks:
        return _series(UMat.constant(s.nominal[0, 0] * np.eye(p)), m)
    if p <= q:
        return _series(_kron_eye(s, p), m)
    return _series(m, _kron_eye(s, q))


def _kron_eye(s: UMat, n: int) -> UMat:
    """s·I_n as n copies of s on the diagonal."""
    return assemble([[s if i == j else 0.0 for j in range(n)] for i in range(n)])


def _entrywise(a: UMat, f) -> UMat:
    p, q = a.shape
    return assemble([[f(a[i, j]) for j in range(q)] for i in range(p)])


def _entrywise_pair(a: UMat, b: UMat) -> UMat:
    p, q = a.shape
    return assemble([[_series(a[i, j], b[i, j]) for j in range(q)] for i in range(p)])


def _elementwise_inv(a: UMat) -> UMat:
    if a._is_scalar():
        return a.inv()
    return _entrywise(a, lambda e: e.inv())


def assemble(rows: Sequence[Sequence[Any]]) -> UMat:
    """Block matrix from a 2-level list of UMat / numbers / numeric arrays (like np.block).

    All pieces of one block row must have the same number of rows, all pieces of
    one block column the same number of columns.

    Parameters
    ----------
    rows : sequence of sequence
        Blocks, row by row.

    Returns
    -------
    UMat

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.uncertain import ureal
    >>> from muarc.robust.uncertain.models.umat import assemble
    >>> k = ureal("k", 2.0, percentage=10)
    >>> B = assemble([[k, 1.0], [np.zeros((1, 1)), k]])
    >>> B.shape, B.nominal.tolist()
    ((2, 2), [[2.0, 1.0], [0.0, 2.0]])
    """
    pieces = [[_piece(x) for x in row] for row in rows]
    if not pieces or not pieces[0]:
        raise UncertainDimensionError("umat: expected a non-empty block matrix")
    ncolb = len(pieces[0])
    if any(len(row) != ncolb for row in pieces):
        raise UncertainDimensionError("umat: every block row needs the same number of blocks")
    heights = []
    for i, row in enumerate(pieces):
        h = {p.shape[0] for p in row}
        if len(h) != 1:
            raise UncertainDimensionError(f"umat: block row {i} has pieces of heights {sorted(h)}")
        heights.append(h.pop())
    widths = []
    for j in range(ncolb):
        w = {row[j].shape[1] for row in pieces}
        if len(w) != 1:
            raise UncertainDimensionError(
                f"umat: block column {j} has pieces of widths {sorted(w)}"
            )
        widths.append(w.pop())
    flat = [p for row in pieces for p in row]
    both = append([p._r for p in flat])
    ro = np.concatenate([[0], np.cumsum(heights)]).astype(int)
    co = np.concatenate([[0], np.cumsum(widths)]).astype(int)
    nu_all = sum(p.shape[1] for p in flat)
    ny_all = sum(p.shape[0] for p in flat)
    R = np.zeros((nu_all, co[-1]))
    S = np.zeros((ro[-1], ny_all))
    iu = iy = 0
    for i, row in enumerate(pieces):
        for j, p in enumerate(row):
            h, w = p.shape
            R[iu : iu + w, co[j] : co[j] + w] = np.eye(w)
            S[ro[i] : ro[i] + h, iy : iy + h] = np.eye(h)
            iu += w
            iy += h
    r = connect(both, np.zeros((nu_all, ny_all)), R, S, np.zeros((ro[-1], co[-1])))
    return UMat(r, tuple(b for p in flat for b in p._blocks))


def _piece(x: Any) -> UMat:
    if isinstance(x, UMat):
        return x
    if isinstance(x, UncertainBase):
        raise UncertainTypeError(
            f"umat: expected matrices, found a {type(x).__name__} (an uncertain system)"
        )
    a = numeric(x)
    if a is None:
        if isinstance(x, np.ndarray | list | tuple):
            return umat(x)
        raise UncertainTypeError(
            f"umat: expected numbers, numeric arrays or uncertain matrices, found {x!r}"
        )
    return UMat.constant(a)


def umat(value: Any) -> UMat:
    """Uncertain matrix from a number, an array, or a nested list / object array of entries.

    Parameters
    ----------
    value : UMat, number, numpy array (numeric or object) or nested list
        Entries may be numbers or 1×1 uncertain matrices (atoms, expressions); a
        2-level list of matrices is assembled as a block matrix (like ``np.block``).

    Returns
    -------
    UMat

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.uncertain import ureal, umat
    >>> k = ureal("k", 2.0, percentage=10)
    >>> A = umat([[0.0, 1.0], [-k, -1.0]])
    >>> A.shape, A.nominal.tolist()
    ((2, 2), [[0.0, 1.0], [-2.0, -1.0]])
    >>> (k * np.eye(2)).repetitions
    {'k': 2}
    """
    if isinstance(value, UMat):
        return value
    a = numeric(value)
    if a is not None:
        return UMat.constant(a)
    if isinstance(value, UncertainBase):
        raise UncertainTypeError(
            f"umat: expected a matrix, found a {type(value).__name__} (an uncertain system)"
        )
    if not isinstance(value, np.ndarray | list | tuple):
        raise UncertainTypeError(
            f"umat: expected numbers, arrays or uncertain matrices, found {type(value).__name__}"
        )
    arr = np.empty(0, dtype=object)
    try:
        arr = np.array(value, dtype=object)
        entrywise = arr.ndim <= 2 and all(
            (numeric(e) is not None and np.size(e) == 1)
            or (isinstance(e, UMat) and e.shape == (1, 1))
            for e in arr.ravel()
        )
    except ValueError:  # ragged: a block matrix
        entrywise = False
    if entrywise and arr.size:
        arr = arr.reshape(1, -1) if arr.ndim == 1 else arr.reshape(1, 1) if arr.ndim == 0 else arr
        return assemble(arr.tolist())
    if (
        isinstance(value, list | tuple)
        and value
        and all(isinstance(row, list | tuple) for row in value)
    ):
        return assemble(value)
    if isinstance(value, list | tuple) and value:
        return assemble([list(value)])
    raise UncertainDimensionError(f"umat: cannot interpret {value!r} as a matrix")
