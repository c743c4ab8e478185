"""Δ-block bookkeeping shared by uncertain matrices and systems.

An uncertain object holds a :class:`~muarc.robust.uncertain.models.lft.Realization` and a
tuple of :class:`DeltaBlock` (one per block of Δ, in channel order).  After
every operation :func:`canonical` puts the blocks in a canonical form:

1. all occurrences of one scalar atom (real or complex parameter) are merged
   into one repeated-scalar block δ·I_k (channels permuted together);
2. each repeated scalar is reduced by
   :func:`~muarc.robust.uncertain.models.lft.reduce_scalar_channels` (drops uncontrollable
   or unobservable δ channels, e.g. ``k + k`` needs one, ``k*k`` two);
3. blocks are sorted by atom name (occurrences of one ``ultidyn`` stay
   separate full blocks: Δ appearing twice is diag(Δ, Δ), which μ analysis
   treats as two independent blocks, see :func:`muarc.uncertain.lftdata`).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from muarc.robust.blocks import ComplexFullBlock, ComplexScalarBlock, RealScalarBlock
from muarc.robust.uncertain.errors import AtomConflictError
from muarc.robust.uncertain.models.atom_types import Atom, LTIDynamics
from muarc.robust.uncertain.models.lft import Realization, permute, reduce_scalar_channels

__all__ = ["DeltaBlock", "UncertainBase", "canonical", "merge_atoms", "numeric"]


def numeric(x: Any) -> np.ndarray | None:
    """2-D numeric array of a number/numeric array, else None.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.uncertain_base import numeric
    >>> numeric(2.0).tolist(), numeric(np.arange(2)).shape, numeric("x")
    ([[2.0]], (1, 2), None)
    """
    if isinstance(x, bool):
        return None
    if isinstance(x, numbers.Number):
        return np.array([[x]], dtype=complex if isinstance(x, complex) else float)
    if isinstance(x, np.ndarray) and x.dtype != object:
        if x.dtype.kind not in "biufc":
            return None
        a = np.asarray(x, dtype=complex if x.dtype.kind == "c" else float)
        if a.ndim > 2:
            return None
        return np.atleast_2d(a) if a.ndim else a.reshape(1, 1)
    return None


@dataclass(frozen=True)
class DeltaBlock:
    """One block of Δ: an atom occurring with ``rows`` w-channels and ``cols`` z-channels."""

    atom: Atom
    rows: int
    cols: int

    @property
    def name(self) -> str:
        return self.atom.name

    @property
    def is_scalar(self) -> bool:
        return not isinstance(self.atom, LTIDynamics)

    def mu_block(self) -> ComplexFullBlock | ComplexScalarBlock | RealScalarBlock:
        """The block in :mod:`muarc.robust.blocks` form (normalised to the unit ball)."""
        if self.atom.kind == "real":
            return RealScalarBlock(self.rows)
        if self.atom.kind == "complex":
            return ComplexScalarBlock(self.rows)
        return ComplexFullBlock(self.rows, self.cols)


def merge_atoms(*groups: dict[str, Atom]) -> dict[str, Atom]:
    """Union of name → atom maps; two different atoms with one name are an error.

    Parameters
    ----------
    *groups : dict
        Maps name -> atom.

    Returns
    -------
    dict

    Raises
    ------
    AtomConflictError
        Two different atoms share a name.

    Examples
    --------
    >>> from muarc.uncertain import ureal
    >>> from muarc.robust.uncertain.models.uncertain_base import merge_atoms
    >>> k, m = ureal("k", 2.0, percentage=10), ureal("m", 1.0, plusminus=0.1)
    >>> sorted(merge_atoms({"k": k}, {"m": m, "k": k}))
    ['k', 'm']
    """
    out: dict[str, Atom] = {}
    for g in groups:
        for name, atom in g.items():
            old = out.get(name)
            if old is not None and old != atom:
                raise AtomConflictError(
                    f"two different uncertain atoms are named {name!r}: {old} and {atom}; "
                    "give them different names or use the same object"
                )
            out[name] = atom
    return out


def _offsets(blocks: tuple[DeltaBlock, ...]) -> tuple[np.ndarray, np.ndarray]:
    w = np.concatenate([[0], np.cumsum([b.rows for b in blocks])]).astype(int)
    z = np.concatenate([[0], np.cumsum([b.cols for b in blocks])]).astype(int)
    return w, z


def canonical(
    r: Realization, blocks: tuple[DeltaBlock, ...], reduce: bool = True
) -> tuple[Realization, tuple[DeltaBlock, ...]]:
    """Merge, reduce and sort the Δ blocks of ``r`` (see the module docstring).

    Parameters
    ----------
    r : Realization
        The realisation.
    blocks : tuple of DeltaBlock
        Its Δ blocks.
    reduce : bool
        Remove channels that do not matter.

    Returns
    -------
    tuple
        ``(realisation, blocks)``.

    Examples
    --------
    >>> from muarc.uncertain import umat, ureal
    >>> from muarc.robust.uncertain.models.uncertain_base import canonical
    >>> k = ureal("k", 2.0, percentage=10)
    >>> A = umat([[k, k]])
    >>> r, blocks = canonical(A.realization, A.blocks)
    >>> r.nw, [(b.name, b.rows, b.cols) for b in blocks]
    (1, [('k', 1, 1)])
    """
    merge_atoms(*[{b.name: b.atom} for b in blocks])  # conflict check
    wo, zo = _offsets(blocks)
    names = sorted({b.name for b in blocks})
    new_blocks: list[DeltaBlock] = []
    w_perm: list[int] = []
    z_perm: list[int] = []
    for name in names:
        idx = [i for i, b in enumerate(blocks) if b.name == name]
        atom = blocks[idx[0]].atom
        if isinstance(atom, LTIDynamics):
            for i in idx:
                new_blocks.append(blocks[i])
                w_perm.extend(range(wo[i], wo[i + 1]))
                z_perm.extend(range(zo[i], zo[i + 1]))
        else:
            k = sum(blocks[i].rows for i in idx)
            new_blocks.append(DeltaBlock(atom, k, k))
            for i in idx:
                w_perm.extend(range(wo[i], wo[i + 1]))
                z_perm.extend(range(zo[i], zo[i + 1]))
    r = permute(r, np.array(w_perm, int), np.array(z_perm, int))
    if not reduce:
        return r, tuple(new_blocks)
    # reduce each scalar block; reduce_scalar_channels moves it to the end
    cur = [(j, b.rows, b.cols) for j, b in enumerate(new_blocks)]  # current channel order
    for j, blk in enumerate(new_blocks):
        if not blk.is_scalar:
            continue
        pos = next(p for p, e in enumerate(cur) if e[0] == j)
        w0 = sum(e[1] for e in cur[:pos])
        z0 = sum(e[2] for e in cur[:pos])
        k = cur[pos][1]
        r, k2 = reduce_scalar_channels(r, np.arange(w0, w0 + k), np.arange(z0, z0 + k))
        cur.pop(pos)
        cur.append((j, k2, k2))
    # back to name order, dropping blocks reduced to nothing
    start = {}
    acc_w = acc_z = 0
    for j, rw, cz in cur:
        start[j] = (acc_w, rw, acc_z, cz)
        acc_w += rw
        acc_z += cz
    w_perm, z_perm = [], []
    final: list[DeltaBlock] = []
    for j, b in enumerate(new_blocks):
        w0, rw, z0, cz = start[j]
        if rw == 0 and cz == 0:
            continue
        w_perm.extend(range(w0, w0 + rw))
        z_perm.extend(range(z0, z0 + cz))
        final.append(DeltaBlock(b.atom, rw, cz) if b.is_scalar else b)
    r = permute(r, np.array(w_perm, int), np.array(z_perm, int))
    r = Realization(r.a, r.b, r.c, r.d, sum(b.rows for b in final), sum(b.cols for b in final))
    return r, tuple(final)


class UncertainBase:
    """Common part of :class:`~muarc.robust.uncertain.models.umat.UMat` and
    :class:`~muarc.robust.uncertain.models.uss.USS`.

    Not constructed directly.  ``__array_ufunc__ = None`` makes numpy defer to
    the reflected operators (``np.eye(2) * k`` calls ``k.__rmul__``).
    """

    __array_ufunc__ = None
    __array_priority__ = 1000

    _r: Realization
    _blocks: tuple[DeltaBlock, ...]

    def _set(self, r: Realization, blocks: tuple[DeltaBlock, ...], reduce: bool = True) -> None:
        r, blocks = canonical(r, tuple(blocks), reduce=reduce)
        self._r = r
        self._blocks = blocks

    # ------------------------------------------------------------- structure
    @property
    def atoms(self) -> dict[str, Atom]:
        """Uncertain atoms by name (sorted by name)."""
        return {b.name: b.atom for b in self._blocks}

    @property
    def blocks(self) -> tuple[DeltaBlock, ...]:
        """Blocks of the normalised Δ in channel order."""
        return self._blocks

    @property
    def blk(self) -> np.ndarray:
        """MATLAB-style block structure (nblocks, 2) of the normalised Δ."""
        if not self._blocks:
            return np.zeros((0, 2), dtype=int)
        return np.array([b.mu_block().to_matlab() for b in self._blocks], dtype=int)

    @property
    def repetitions(self) -> dict[str, int]:
        """Number of Δ channels per atom (scalar atoms: the k of δ·I_k)."""
        out: dict[str, int] = {}
        for b in self._blocks:
            out[b.name] = out.get(b.name, 0) + (b.rows if b.is_scalar else 1)
        return out

    @property
    def realization(self) -> Realization:
        return self._r

    def _describe_atoms(self) -> str:
        if not self._blocks:
            return "no uncertain atoms"
        parts = []
        for name, atom in self.atoms.items():
            n = self.repetitions[name]
            if atom.kind == "real":
                desc = f"real [{atom.lo:g}, {atom.hi:g}] nominal {atom.nominal:g}"
            elif atom.kind == "complex":
                desc = f"complex disc {atom.nominal:g} ± {atom.radius:g}"
            else:
                desc = f"LTI dynamics {atom.ny}x{atom.nu}, bound {atom.bound:g}"
            parts.append(f"{name}: {desc}, {n} occurrence{'s' if n != 1 else ''}")
        return "; ".join(parts)

    # ------------------------------------------------------------- hooks
    #: a system (states, signal labels) rather than a static matrix
    is_system: bool = False

    def _rebuild(self, r: Realization, blocks: tuple[DeltaBlock, ...]) -> UncertainBase:
        """An object of this kind with realisation ``r`` and Δ blocks ``blocks``."""
        raise NotImplementedError  # pragma: no cover - every concrete class overrides it

    def _value(self, r: Realization) -> Any:
        """The certain value of realisation ``r`` (no Δ channels left)."""
        raise NotImplementedError  # pragma: no cover - every concrete class overrides it

    def _lft_model(self) -> Any:
        """M of ``lftdata``: inputs [w; u], outputs [z; y]."""
        raise NotImplementedError  # pragma: no cover - every concrete class overrides it
