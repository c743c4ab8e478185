"""Substitution, random sampling and LFT data of uncertain matrices and systems."""

from __future__ import annotations

import numbers
from typing import Any

import control as ct
import numpy as np

from muarc.errors import MuarcInputError
from muarc.robust.uncertain.errors import (
    AtomConflictError,
    UncertainDimensionError,
    UncertainTypeError,
)
from muarc.robust.uncertain.models.atom_types import LTIDynamics
from muarc.robust.uncertain.models.lft import Realization, close_inputs, ct_realization, lower_lft
from muarc.robust.uncertain.models.realize import random_ltidyn
from muarc.robust.uncertain.models.uncertain_base import UncertainBase

__all__ = ["UncertainObject", "lftdata", "usample", "usubs"]


def _check_obj(obj: Any, what: str = "sys") -> UncertainBase:
    if not isinstance(obj, UncertainBase):
        raise UncertainTypeError(
            f"{what}: expected an uncertain matrix or system (UMat/USS), "
            f"found {type(obj).__name__}"
        )
    return obj


def _offsets(obj: UncertainBase) -> list[tuple[int, int, int, int]]:
    out, w, z = [], 0, 0
    for b in obj.blocks:
        out.append((w, b.rows, z, b.cols))
        w += b.rows
        z += b.cols
    return out


def _normalized_part(atom, value: Any, normalized: bool, dynamic_ok: bool):
    """Normalised value of one atom: complex/float scalar, ndarray or Realization."""
    if isinstance(atom, LTIDynamics):
        shape = (atom.ny, atom.nu)
        if isinstance(value, ct.StateSpace | ct.TransferFunction):
            if not dynamic_ok:
                raise UncertainTypeError(
                    f"value of {atom.name!r}: a dynamic system cannot be substituted into "
                    "an uncertain matrix; give a numeric matrix"
                )
            r = ct_realization(value)
            if (r.ny, r.nu) != shape:
                raise UncertainDimensionError(
                    f"value of {atom.name!r}: expected a {shape[0]}x{shape[1]} system, "
                    f"found {r.ny}x{r.nu}"
                )
            s = 1.0 if normalized else 1.0 / atom.bound
            return Realization(r.a, r.b, s * r.c, s * r.d, 0, 0)
        try:
            arr = np.atleast_2d(np.asarray(value, dtype=complex))
        except (TypeError, ValueError):
            raise UncertainTypeError(
                f"value of {atom.name!r}: expected a {shape[0]}x{shape[1]} matrix or system, "
                f"found {type(value).__name__}"
            ) from None
        if arr.shape != shape:
            raise UncertainDimensionError(
                f"value of {atom.name!r}: expected shape {shape}, found {arr.shape}"
            )
        return arr if normalized else arr / atom.bound
    if normalized:
        if isinstance(value, bool) or not isinstance(value, numbers.Number):
            raise UncertainTypeError(f"value of {atom.name!r}: expected a number, found {value!r}")
        if atom.kind == "real" and np.iscomplexobj(value) and np.imag(value) != 0:
            raise UncertainTypeError(f"value of {atom.name!r}: a real atom needs a real value")
        return complex(value) if atom.kind == "complex" else float(np.real(value))
    return atom.to_normalized(value)


def _substitute(obj: UncertainBase, norm: dict[str, Any]):
    """Close the Δ channels of the atoms in ``norm`` (normalised values)."""
    r = obj.realization
    offs = _offsets(obj)
    static_w, static_z, static_parts = [], [], []
    dynamic = []
    keep_blocks = []
    for b, (w0, nr, z0, nc) in zip(obj.blocks, offs, strict=True):
        if b.name not in norm:
            keep_blocks.append(b)
            continue
        v = norm[b.name]
        w_idx, z_idx = np.arange(w0, w0 + nr), np.arange(z0, z0 + nc)
        if isinstance(v, Realization):
            dynamic.append((w_idx, z_idx, v))
            continue
        part = v * np.eye(nr) if np.ndim(v) == 0 else np.asarray(v)
        static_w.append(w_idx)
        static_z.append(z_idx)
        static_parts.append(part)
    # dynamic blocks first (their channel indices refer to the current realisation);
    # close them one at a time from the highest index down so earlier indices stay valid
    closed_w = np.concatenate(static_w) if static_w else np.zeros(0, int)
    closed_z = np.concatenate(static_z) if static_z else np.zeros(0, int)
    if static_parts:
        from scipy.linalg import block_diag

        K = block_diag(*static_parts)
        r = close_inputs(r, closed_w, closed_z, K)
    for w_idx, z_idx, k in sorted(dynamic, key=lambda t: -t[0][0]):
        # indices shift down by the statically closed channels before them
        w_sh = w_idx - np.sum(closed_w < w_idx[0])
        z_sh = z_idx - np.sum(closed_z < z_idx[0]) if z_idx.size else z_idx
        r = lower_lft(r, w_sh, z_sh, k)
    return r, tuple(keep_blocks)


def usubs(obj: UncertainBase, values: dict[str, Any], *, normalized: bool = False):
    """Substitute values for uncertain atoms.

    Parameters
    ----------
    obj : UMat or USS
    values : dict
        atom name → value: a number for ``ureal``/``ucomplex`` (in the
        parameter's units), a numeric ny×nu matrix or (systems only) a
        ``control.StateSpace``/``TransferFunction`` for ``ultidyn``.
    normalized : bool
        Values are normalised Δ (δ ∈ [−1, 1], Δ/bound) instead of actual values.

    Returns
    -------
    numpy.ndarray or control.StateSpace, if every atom is substituted;
    otherwise a UMat / USS in the remaining atoms.

    Raises
    ------
    AtomConflictError
        A name that is not an atom of ``obj``.
    IllPosedError
        The substitution makes the LFT singular.

    Examples
    --------
    >>> from muarc.uncertain import ureal, usubs
    >>> k = ureal("k", 2.0, percentage=20)
    >>> m = ureal("m", 1.0, range=(0.5, 2.0))
    >>> e = k / m + 1
    >>> usubs(e, {"k": 2.1, "m": 0.7}).item() == 2.1 / 0.7 + 1
    True
    >>> usubs(e, {"m": 0.7}).atoms.keys()
    dict_keys(['k'])
    """
    _check_obj(obj, "obj")
    if not isinstance(values, dict):
        raise UncertainTypeError(f"values: expected a dict name -> value, found {values!r}")
    atoms = obj.atoms
    unknown = sorted(set(values) - set(atoms))
    if unknown:
        raise AtomConflictError(
            f"values: {unknown} name no atom of this object (its atoms: {sorted(atoms)})"
        )
    dyn_ok = obj.is_system
    norm = {
        name: _normalized_part(atoms[name], v, normalized, dyn_ok) for name, v in values.items()
    }
    r, keep = _substitute(obj, norm)
    if r.nx and not obj.is_system:
        raise UncertainTypeError("a dynamic value turned an uncertain matrix into a system")
    out = obj._rebuild(r, keep)
    return out.nominal if not keep else out


def _frequency_span(obj: UncertainBase) -> tuple[float, float]:
    a = obj.realization.a
    mags = np.abs(np.linalg.eigvals(a)) if a.size else np.zeros(0)
    mags = mags[mags > 1e-8 * max(1.0, float(np.max(mags, initial=1.0)))]
    if mags.size == 0:
        return 0.1, 10.0
    return float(mags.min()) / 10.0, float(mags.max()) * 10.0


#: most samples one usample call draws
USAMPLE_MAX = 10**6


def usample(
    obj: UncertainBase,
    n: int = 1,
    rng: np.random.Generator | None = None,
    *,
    ltidyn_order: int = 1,
) -> tuple[list[Any], list[dict[str, Any]]]:
    """Random samples of an uncertain matrix or system.

    Real parameters are uniform on [lo, hi], complex ones uniform on their disc;
    ``ultidyn`` atoms are a random real matrix of gain uniform on [0, bound] times,
    in systems, a first-order all-pass ±(α − s)/(α + s) (``ltidyn_order=1``, α
    log-uniform over the nominal's frequency span) or nothing (``ltidyn_order=0``).

    Parameters
    ----------
    obj : UMat or USS
    n : int
        Number of samples (1 ... ``USAMPLE_MAX`` = 10**6).
    rng : numpy.random.Generator, optional
        Default ``numpy.random.default_rng(0)``.
    ltidyn_order : int
        0 or 1, the state dimension of sampled ``ultidyn`` atoms in systems.

    Returns
    -------
    (samples, values)
        ``samples``: list of numpy arrays (UMat) or control.StateSpace (USS);
        ``values``: list of dicts atom name → the sampled value (actual units).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.uncertain import ureal, usample
    >>> k = ureal("k", 2.0, percentage=20)
    >>> samples, values = usample(k * k, 3, rng=np.random.default_rng(1))
    >>> all(abs(s.item() - v["k"] ** 2) < 1e-12 for s, v in zip(samples, values))
    True
    """
    _check_obj(obj, "obj")
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise UncertainTypeError(f"n: expected an integer >= 1, found {n!r}")
    if n > USAMPLE_MAX:
        raise MuarcInputError(
            f"n: expected at most {USAMPLE_MAX} samples (each one a system or matrix held in "
            f"memory; draw in batches), found {n}"
        )
    if rng is None:
        rng = np.random.default_rng(0)
    if not isinstance(rng, np.random.Generator):
        raise UncertainTypeError(
            f"rng: expected a numpy.random.Generator, found {type(rng).__name__}"
        )
    if ltidyn_order not in (0, 1):
        raise UncertainTypeError(f"ltidyn_order: expected 0 or 1, found {ltidyn_order!r}")
    is_sys = obj.is_system
    wmin, wmax = _frequency_span(obj) if is_sys else (1.0, 1.0)
    samples, values = [], []
    for _ in range(int(n)):
        vals: dict[str, Any] = {}
        norm: dict[str, Any] = {}
        for name, atom in obj.atoms.items():
            if isinstance(atom, LTIDynamics):
                order = ltidyn_order if is_sys else 0
                d = random_ltidyn(rng, atom.ny, atom.nu, atom.bound, order, wmin, wmax)
                if is_sys and d.nx:
                    vals[name] = ct.ss(d.a, d.b, d.c, d.d)
                    norm[name] = Realization(d.a, d.b, d.c / atom.bound, d.d / atom.bound, 0, 0)
                else:
                    vals[name] = d.d.copy()
                    norm[name] = d.d / atom.bound
            else:
                v = atom.sample(rng, 1)[0]
                vals[name] = complex(v) if atom.kind == "complex" else float(v)
                norm[name] = atom.to_normalized(vals[name])
        r, _ = _substitute(obj, norm)
        samples.append(obj._value(r))
        values.append(vals)
    return samples, values


def lftdata(obj: UncertainBase) -> tuple[Any, np.ndarray, tuple[str, ...]]:
    """Normalised LFT data: ``obj = F_u(M, Δ)`` with Δ = blockdiag(Δ_1, …) in ``blk`` order.

    Parameters
    ----------
    obj : UMat or USS

    Returns
    -------
    M : control.StateSpace (USS) or numpy.ndarray (UMat)
        Inputs [w; u], outputs [z; y]: the first Σr_i inputs are fed by Δ
        (w = Δ z), the first Σc_i outputs feed Δ; M[:Σc, :Σr] is the matrix
        μ analysis needs (``mussv(M11(jω), blk)``).
    blk : numpy.ndarray (nblocks, 2) int
        MATLAB convention (``muarc.robust.blocks.BlockStructure``): ``[-k, 0]``
        real parameter repeated k times, ``[k, 0]`` complex parameter repeated k
        times, ``[ny, nu]`` an ultidyn block (Δ is ny×nu).  Every block is
        normalised to the unit ball (|δ| ≤ 1, ‖Δ‖∞ ≤ 1).
    names : tuple of str
        Atom name of each block (an ultidyn used twice appears twice).

    Examples
    --------
    >>> from muarc.uncertain import ureal, lftdata
    >>> from muarc.robust import mussv
    >>> k = ureal("k", 1.0, plusminus=0.5)
    >>> M, blk, names = lftdata(1 / (1 + k))      # singular at k = -1, i.e. δ = -4
    >>> blk.tolist(), names
    ([[-1, 0]], ('k',))
    >>> round(mussv(M[:1, :1], blk).upper, 6)      # μ = 1/4
    0.25
    """
    _check_obj(obj, "obj")
    names = tuple(b.name for b in obj.blocks)
    return obj._lft_model(), obj.blk, names


class UncertainObject(UncertainBase):
    """:class:`UncertainBase` with substitution and sampling: the base of UMat and USS.

    Not constructed directly; the concrete classes provide the hooks
    ``is_system``, ``_rebuild``, ``_value`` and ``_lft_model``.
    """

    def usample(self, n: int = 1, rng: np.random.Generator | None = None, **kw: Any):
        """Random samples, see :func:`muarc.uncertain.usample`."""
        return usample(self, n, rng=rng, **kw)

    def usubs(self, values: dict[str, Any], **kw: Any):
        """Substitute atom values, see :func:`muarc.uncertain.usubs`."""
        return usubs(self, values, **kw)

    def lftdata(self):
        """(M, blk, names), see :func:`muarc.uncertain.lftdata`."""
        return lftdata(self)
