"""Uncertainty block structures for the structured singular value.

Convention (MATLAB ``mussv``): a row ``[r, c]`` of ``blk`` with ``c > 0`` is a
complex full block Δ_i of size r×c; ``[k, 0]`` is a complex repeated scalar
δ_i·I_k and ``[-k, 0]`` a real repeated scalar δ_i·I_k (δ_i real).
Δ = blockdiag(Δ_i) is (Σ r_i)×(Σ c_i), so M must be (Σ c_i)×(Σ r_i) and
det(I − M Δ) is taken over the (Σ c_i)-dimensional output space of M.

Index convention used throughout ``muarc.robust``: the *output side* of M
(its rows) is split into slices of length c_i, the *input side* (its columns)
into slices of length r_i.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from muarc.errors import MuarcError

__all__ = [
    "BlockStructure",
    "BlockStructureError",
    "ComplexFullBlock",
    "ComplexScalarBlock",
    "RealScalarBlock",
    "UncertaintyBlock",
]


class BlockStructureError(MuarcError, ValueError):
    """A block structure is malformed or does not match the matrix M."""


@dataclass(frozen=True)
class ComplexFullBlock:
    """Complex full block Δ_i ∈ C^{rows×cols} (MATLAB ``[rows, cols]``)."""

    rows: int
    cols: int
    kind: Literal["complex_full"] = "complex_full"

    @property
    def is_real(self) -> bool:
        return False

    @property
    def is_scalar(self) -> bool:
        return False

    def to_matlab(self) -> list[int]:
        return [self.rows, self.cols]


class _RepeatedScalar:
    """Shared part of the repeated-scalar blocks delta_i I_k (square, k x k)."""

    k: int

    @property
    def rows(self) -> int:
        return self.k

    @property
    def cols(self) -> int:
        return self.k

    @property
    def is_scalar(self) -> bool:
        return True


@dataclass(frozen=True)
class ComplexScalarBlock(_RepeatedScalar):
    """Complex repeated scalar δ_i·I_k, δ_i ∈ C (MATLAB ``[k, 0]``)."""

    k: int
    kind: Literal["complex_scalar"] = "complex_scalar"

    @property
    def is_real(self) -> bool:
        return False

    def to_matlab(self) -> list[int]:
        return [self.k, 0]


@dataclass(frozen=True)
class RealScalarBlock(_RepeatedScalar):
    """Real repeated scalar δ_i·I_k, δ_i ∈ R (MATLAB ``[-k, 0]``)."""

    k: int
    kind: Literal["real_scalar"] = "real_scalar"

    @property
    def is_real(self) -> bool:
        return True

    def to_matlab(self) -> list[int]:
        return [-self.k, 0]


UncertaintyBlock = ComplexFullBlock | ComplexScalarBlock | RealScalarBlock


def _as_int(value: Any, where: str) -> int:
    if isinstance(value, bool | str | bytes) or not np.isscalar(value):
        raise BlockStructureError(f"{where}: expected an integer, found {value!r}")
    f = float(np.real(value))
    if not np.isfinite(f) or f != int(f) or (np.iscomplexobj(value) and np.imag(value) != 0):
        raise BlockStructureError(f"{where}: expected an integer, found {value!r}")
    return int(f)


def _block_from_row(row: Any, i: int) -> UncertaintyBlock:
    if isinstance(row, ComplexFullBlock | ComplexScalarBlock | RealScalarBlock):
        return row
    try:
        vals = list(row)
    except TypeError:
        raise BlockStructureError(f"blk row {i}: expected a pair [r, c], found {row!r}") from None
    if len(vals) != 2:
        raise BlockStructureError(
            f"blk row {i}: expected a pair [r, c], found {len(vals)} entries"
        )
    r = _as_int(vals[0], f"blk row {i}")
    c = _as_int(vals[1], f"blk row {i}")
    if c > 0:
        if r <= 0:
            raise BlockStructureError(
                f"blk row {i}: full block [r, c] needs r >= 1, found [{r}, {c}]"
            )
        return ComplexFullBlock(r, c)
    if c < 0:
        raise BlockStructureError(f"blk row {i}: negative column size, found [{r}, {c}]")
    if r > 0:
        return ComplexScalarBlock(r)
    if r < 0:
        return RealScalarBlock(-r)
    raise BlockStructureError(f"blk row {i}: zero-size block [0, 0]")


@dataclass(frozen=True)
class BlockStructure:
    """An ordered tuple of uncertainty blocks with index bookkeeping."""

    blocks: tuple[UncertaintyBlock, ...]

    def __post_init__(self) -> None:
        if len(self.blocks) == 0:
            raise BlockStructureError("block structure is empty: expected at least one block")
        for i, b in enumerate(self.blocks):
            if not isinstance(b, ComplexFullBlock | ComplexScalarBlock | RealScalarBlock):
                raise BlockStructureError(f"block {i}: expected an uncertainty block, found {b!r}")
            if isinstance(b, ComplexFullBlock):
                if b.rows < 1 or b.cols < 1:
                    raise BlockStructureError(
                        f"block {i}: full block needs sizes >= 1, found {b.rows}x{b.cols}"
                    )
            elif b.k < 1:
                raise BlockStructureError(f"block {i}: scalar block needs k >= 1, found {b.k}")

    # ---------------------------------------------------------------- build
    @classmethod
    def from_matlab(cls, blk: Any) -> BlockStructure:
        """Build from a MATLAB ``blk`` array/list, or pass a BlockStructure through."""
        if isinstance(blk, BlockStructure):
            return blk
        arr = blk
        if isinstance(blk, np.ndarray):
            if blk.ndim == 1 and blk.size == 2:
                arr = [blk.tolist()]
            elif blk.ndim != 2 or blk.shape[1] != 2:
                raise BlockStructureError(
                    f"blk: expected an (nblocks, 2) array, found shape {blk.shape}"
                )
            else:
                arr = blk.tolist()
        if isinstance(arr, ComplexFullBlock | ComplexScalarBlock | RealScalarBlock):
            arr = [arr]
        if not isinstance(arr, Iterable) or isinstance(arr, str | bytes):
            raise BlockStructureError(f"blk: expected a list of [r, c] pairs, found {blk!r}")
        rows = list(arr)
        if len(rows) == 0:
            raise BlockStructureError("block structure is empty: expected at least one block")
        if len(rows) == 2 and all(np.isscalar(v) for v in rows):
            rows = [rows]  # a single pair given flat: [r, c]
        return cls(tuple(_block_from_row(row, i) for i, row in enumerate(rows)))

    def to_matlab(self) -> np.ndarray:
        """The MATLAB ``blk`` array (nblocks, 2) of ints."""
        return np.array([b.to_matlab() for b in self.blocks], dtype=int)

    # ---------------------------------------------------------------- sizes
    @property
    def nblocks(self) -> int:
        return len(self.blocks)

    @functools.cached_property
    def out_sizes(self) -> tuple[int, ...]:
        """Block sizes on the output side of M (rows of M): c_i."""
        return tuple(b.cols for b in self.blocks)

    @functools.cached_property
    def in_sizes(self) -> tuple[int, ...]:
        """Block sizes on the input side of M (columns of M): r_i."""
        return tuple(b.rows for b in self.blocks)

    @functools.cached_property
    def m_shape(self) -> tuple[int, int]:
        """Required shape of M: (Σ c_i, Σ r_i)."""
        return (sum(self.out_sizes), sum(self.in_sizes))

    @functools.cached_property
    def delta_shape(self) -> tuple[int, int]:
        """Shape of Δ: (Σ r_i, Σ c_i)."""
        return (sum(self.in_sizes), sum(self.out_sizes))

    @staticmethod
    def _slices(sizes: Sequence[int]) -> tuple[slice, ...]:
        edges = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        return tuple(slice(int(a), int(b)) for a, b in itertools.pairwise(edges))

    @functools.cached_property
    def out_slices(self) -> tuple[slice, ...]:
        return self._slices(self.out_sizes)

    @functools.cached_property
    def in_slices(self) -> tuple[slice, ...]:
        return self._slices(self.in_sizes)

    @property
    def out_index(self) -> np.ndarray:
        """Block number of each row of M."""
        return np.repeat(np.arange(self.nblocks), self.out_sizes)

    @property
    def in_index(self) -> np.ndarray:
        """Block number of each column of M."""
        return np.repeat(np.arange(self.nblocks), self.in_sizes)

    @functools.cached_property
    def has_real(self) -> bool:
        return any(b.is_real for b in self.blocks)

    @functools.cached_property
    def all_real(self) -> bool:
        return all(b.is_real for b in self.blocks)

    @functools.cached_property
    def has_repeated_scalar(self) -> bool:
        """True if a scalar block with k > 1 exists (needs full D_i)."""
        return any(b.is_scalar and b.rows > 1 for b in self.blocks)

    def check_matrix_shape(self, shape: tuple[int, ...]) -> None:
        """Raise BlockStructureError unless the last two dims of ``shape`` equal m_shape."""
        need = self.m_shape
        if tuple(shape[-2:]) != need:
            raise BlockStructureError(
                f"M has shape {tuple(shape[-2:])} but blk {self.to_matlab().tolist()} needs "
                f"M of shape (sum of cols, sum of rows) = {need}"
            )

    # ---------------------------------------------------------------- Δ
    def assemble_delta(self, parts: Sequence[np.ndarray]) -> np.ndarray:
        """Block-diagonal Δ from per-block matrices (scalars allowed for scalar blocks).

        Parts may carry a leading batch dimension (nw, r_i, c_i) or (nw,).
        """
        parts = [np.asarray(p) for p in parts]
        b0 = self.blocks[0]
        full0 = parts[0].ndim >= 2 and parts[0].shape[-2:] == (b0.rows, b0.cols)
        batch = parts[0].shape[:-2] if (not b0.is_scalar or full0) else parts[0].shape
        out = np.zeros((*batch, *self.delta_shape), dtype=complex)
        for b, p, si, so in zip(self.blocks, parts, self.in_slices, self.out_slices, strict=True):
            if b.is_scalar and p.shape[-2:] != (b.rows, b.cols):
                out[..., si, so] = p[..., None, None] * np.eye(b.rows)
            else:
                out[..., si, so] = p
        return out

    def is_member(self, delta: np.ndarray, atol: float = 1e-9) -> bool:
        """True if Δ (2-D) has this block structure (zeros off-block, real/scalar form)."""
        delta = np.asarray(delta)
        if delta.shape != self.delta_shape:
            return False
        return bool(self.are_members(delta[None], atol)[0])

    def are_members(self, deltas: np.ndarray, atol: float | np.ndarray = 1e-9) -> np.ndarray:
        """Batched :meth:`is_member`: which Δ of a stack (N, Σr, Σc) have this structure.

        Parameters
        ----------
        deltas : ndarray
            Stack of perturbations, shape (N, Σr, Σc).
        atol : float or ndarray
            Absolute tolerance (scalar or one per matrix, shape (N,)), applied as
            ``max(1, max|Δ|)·atol`` to the off-block entries, the spread of a
            scalar block's diagonal and the imaginary part of a real scalar.

        Returns
        -------
        ndarray of bool, shape (N,)

        Examples
        --------
        >>> import numpy as np
        >>> bs = BlockStructure.from_matlab([[-1, 0], [1, 1]])
        >>> D = np.array([np.diag([0.5, 2j]), np.diag([0.5j, 2.0])])
        >>> bs.are_members(D).tolist()  # the real scalar of the second Δ is imaginary
        [True, False]
        """
        deltas = np.asarray(deltas)
        if deltas.ndim != 3 or deltas.shape[1:] != self.delta_shape:
            return np.zeros(deltas.shape[0] if deltas.ndim == 3 else 0, dtype=bool)
        nd = deltas.shape[0]
        big = np.max(np.abs(deltas), axis=(1, 2), initial=0.0)
        scale = np.maximum(1.0, big) * np.broadcast_to(np.asarray(atol, dtype=float), (nd,))
        mask = np.zeros(self.delta_shape, dtype=bool)
        ok = np.ones(nd, dtype=bool)
        for b, si, so in zip(self.blocks, self.in_slices, self.out_slices, strict=True):
            mask[si, so] = True
            if b.is_scalar:
                part = deltas[:, si, so]
                s0 = part[:, 0, 0]
                dev = np.abs(part - s0[:, None, None] * np.eye(b.rows))
                ok &= np.max(dev, axis=(1, 2)) <= scale
                if b.is_real:
                    ok &= np.abs(np.imag(s0)) <= scale
        off = np.max(np.abs(np.where(mask, 0, deltas)), axis=(1, 2), initial=0.0)
        return ok & (off <= scale)
