"""Named-signal interconnection of uncertain and LTI systems (a ``control.interconnect`` subset).

Signals are referred to by the systems' input/output labels
(``control.StateSpace.input_labels``, :attr:`USS.input_labels`).  A name
matches a label exactly or, for vector signals, every label ``name[i]``.
Implicit mode (``connections=None``): every system input whose label equals
some system output label is driven by that output.  Explicit mode: a list of
``[destination_input, source_output, ...]`` rows, a source prefixed with
``-`` entering with a minus sign; several sources are summed.
``control.summing_junction`` blocks can be used as systems.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.lft import append, connect
from muarc.robust.uncertain.models.uss import USS

__all__ = ["interconnect"]


def _match(name: str, labels: Sequence[str]) -> list[int]:
    exact = [i for i, lab in enumerate(labels) if lab == name]
    if exact:
        return exact
    return [i for i, lab in enumerate(labels) if lab.startswith(name + "[") and lab.endswith("]")]


def _signed(name: Any, what: str) -> tuple[float, str]:
    if not isinstance(name, str) or not name.strip("-+ "):
        raise UncertainTypeError(f"{what}: expected a signal name (str), found {name!r}")
    name = name.strip()
    if name.startswith("-"):
        return -1.0, name[1:].strip()
    if name.startswith("+"):
        return 1.0, name[1:].strip()
    return 1.0, name


def interconnect(
    systems: Sequence[Any],
    inplist: Sequence[str],
    outlist: Sequence[str],
    connections: Sequence[Sequence[str]] | None = None,
) -> USS:
    """Connect systems by signal name.

    Parameters
    ----------
    systems : list of USS, control.StateSpace/TransferFunction (with labels)
    inplist : list of str
        External inputs; each drives every system input with that name.
    outlist : list of str
        External outputs: system output names, optionally prefixed with ``-``.
    connections : list of list of str, optional
        ``[destination_input, source_output, ...]`` rows (sources summed, ``-``
        for a minus sign).  None: connect equal names (implicit mode).

    Returns
    -------
    USS
        Inputs ``inplist``, outputs ``outlist`` (expanded to vector labels).

    Raises
    ------
    UncertainDimensionError
        A name that matches nothing, vector signals of different lengths, or a
        system input left without a source.
    IllPosedError
        An algebraic loop without a solution.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.uncertain import interconnect, ureal, uss
    >>> k = ureal("k", 2.0, percentage=10)
    >>> P = uss(ct.tf([1.0], [1.0, 1.0])).with_labels(inputs="u", outputs="y")
    >>> C = uss(k).with_labels(inputs="e", outputs="u")
    >>> err = ct.summing_junction(inputs=["r", "-y"], output="e")
    >>> T = interconnect([P, C, err], inplist=["r"], outlist=["y"])
    >>> [round(float(p.real), 6) for p in T.nominal.poles()]
    [-3.0]
    """
    parts = _coerce_all(systems)
    in_labels = [lab for p in parts for lab in p.input_labels]
    out_labels = [lab for p in parts for lab in p.output_labels]
    if connections is None:
        Q, driven = _implicit_wiring(in_labels, out_labels)
    else:
        Q, driven = _explicit_wiring(connections, in_labels, out_labels)
    R, ext_in = _external_inputs(inplist, in_labels, driven)
    if not driven.all():
        missing = sorted({in_labels[i] for i in np.flatnonzero(~driven)})
        raise UncertainDimensionError(
            f"system inputs {missing} have no source: connect them or list them in inplist"
        )
    S, ext_out = _external_outputs(outlist, out_labels)
    both = append([p._r for p in parts])
    r = connect(both, Q, R, S, np.zeros((S.shape[0], R.shape[1])))
    return USS(r, tuple(b for p in parts for b in p._blocks), inputs=ext_in, outputs=ext_out)


def _coerce_all(systems: Sequence[Any]) -> list[USS]:
    """Each system as a USS (an LTI system with no uncertainty as it is)."""
    if isinstance(systems, str | bytes) or not isinstance(systems, Sequence) or not systems:
        raise UncertainTypeError("systems: expected a non-empty list of systems")
    parts = []
    for i, s in enumerate(systems):
        u = USS._coerce(s)
        if u is None:
            raise UncertainTypeError(
                f"systems[{i}]: expected an uncertain or LTI system, found {type(s).__name__}"
            )
        parts.append(u)
    return parts


def _sources(name: str, what: str, out_labels: Sequence[str]) -> tuple[float, list[int]]:
    """The sign and the output channels of a (possibly ``-``-prefixed) source name."""
    sign, nm = _signed(name, what)
    idx = _match(nm, out_labels)
    if not idx:
        raise UncertainDimensionError(f"{what}: no system output is named {nm!r}")
    return sign, idx


def _implicit_wiring(in_labels: list[str], out_labels: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Implicit mode: each input driven by the output of the same label.

    Returns the connection matrix ``Q`` (inputs x outputs) and which inputs are driven.
    """
    Q = np.zeros((len(in_labels), len(out_labels)))
    driven = np.zeros(len(in_labels), dtype=bool)
    for i, lab in enumerate(in_labels):
        src = [j for j, o in enumerate(out_labels) if o == lab]
        if len(src) > 1:
            raise UncertainDimensionError(
                f"signal {lab!r} is the output of {len(src)} systems; connect explicitly"
            )
        if src:
            Q[i, src[0]] = 1.0
            driven[i] = True
    return Q, driven


def _explicit_wiring(
    connections: Sequence[Sequence[str]], in_labels: list[str], out_labels: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Explicit mode: ``[destination, source, ...]`` rows, the sources summed with their signs.

    Returns the connection matrix ``Q`` (inputs x outputs) and which inputs are driven.
    """
    Q = np.zeros((len(in_labels), len(out_labels)))
    driven = np.zeros(len(in_labels), dtype=bool)
    for row in connections:
        if isinstance(row, str) or len(row) < 2:
            raise UncertainTypeError(
                f"connections: expected [destination, source, ...] rows, found {row!r}"
            )
        dsign, dname = _signed(row[0], "connections destination")
        dest = _match(dname, in_labels)
        if not dest:
            raise UncertainDimensionError(f"connections: no system input is named {dname!r}")
        for src in row[1:]:
            sign, idx = _sources(src, "connections source", out_labels)
            if len(idx) != len(dest):
                raise UncertainDimensionError(
                    f"connections: {dname!r} has {len(dest)} channels but {src!r} has {len(idx)}"
                )
            for di, si in zip(dest, idx, strict=True):
                Q[di, si] += dsign * sign
                driven[di] = True
    return Q, driven


def _external_inputs(
    inplist: Sequence[str], in_labels: list[str], driven: np.ndarray
) -> tuple[np.ndarray, list[str]]:
    """The input matrix ``R`` of the external inputs and their labels; marks what they drive."""
    nu_all = len(in_labels)
    ext_in: list[str] = []
    R_cols = []
    for name in inplist:
        sign, nm = _signed(name, "inplist")
        idx = _match(nm, in_labels)
        if not idx:
            raise UncertainDimensionError(f"inplist: no system input is named {nm!r}")
        # a vector name drives the labels name[0], name[1], ... in order; equal labels share
        groups: dict[str, list[int]] = {}
        for i in idx:
            groups.setdefault(in_labels[i], []).append(i)
        for lab, members in groups.items():
            col = np.zeros(nu_all)
            col[members] = sign
            driven[members] = True
            R_cols.append(col)
            ext_in.append(lab)
    R = np.array(R_cols).T if R_cols else np.zeros((nu_all, 0))
    return R, ext_in


def _external_outputs(
    outlist: Sequence[str], out_labels: list[str]
) -> tuple[np.ndarray, list[str]]:
    """The output matrix ``S`` of the external outputs and their labels."""
    ny_all = len(out_labels)
    ext_out: list[str] = []
    S_rows = []
    for name in outlist:
        sign, idx = _sources(name, "outlist", out_labels)
        for j in idx:
            row = np.zeros(ny_all)
            row[j] = sign
            S_rows.append(row)
            ext_out.append(out_labels[j])
    S = np.array(S_rows) if S_rows else np.zeros((0, ny_all))
    return S, ext_out
