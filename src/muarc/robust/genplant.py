"""Generalised plant object and the arrays of linear fractional transformations.

The checked lower LFT of systems, ``Fl(P, K)``, is :func:`muarc.robust.closed_loop.lft`.

Channel ordering convention (used by every module of :mod:`muarc.robust`)::

    inputs  = [w_unc (n_unc_in), w_perf (n_perf_in), u (ncont)]
    outputs = [z_unc (n_unc_out), z_perf (n_perf_out), y (nmeas)]

``w_unc = Delta z_unc`` closes the uncertainty, ``u = K y`` the controller
(positive feedback convention of the lower LFT, Zhou-Doyle-Glover 1996 ch. 10).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import control as ct
import numpy as np

from muarc.robust.errors import PartitionError

__all__ = [
    "GeneralizedPlant",
    "build_generalized_plant",
    "lft_lower_arrays",
    "ss_arrays",
    "upper_lft",
]

Arrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def ss_arrays(sys) -> Arrays:
    """(A, B, C, D) as float arrays of a StateSpace/TransferFunction/array (static gain).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or array_like
        The system (an array is a static gain).

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)``.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> [m.shape for m in ss_arrays(ct.tf([1], [1, 1]))]
    [(1, 1), (1, 1), (1, 1), (1, 1)]
    >>> [m.shape for m in ss_arrays(2.0)]
    [(0, 0), (0, 1), (1, 0), (1, 1)]
    """
    if isinstance(sys, ct.TransferFunction):
        sys = ct.tf2ss(sys)
    if isinstance(sys, ct.StateSpace):
        return (
            np.asarray(sys.A, dtype=float).reshape(sys.nstates, sys.nstates),
            np.asarray(sys.B, dtype=float).reshape(sys.nstates, sys.ninputs),
            np.asarray(sys.C, dtype=float).reshape(sys.noutputs, sys.nstates),
            np.asarray(sys.D, dtype=float).reshape(sys.noutputs, sys.ninputs),
        )
    d = np.atleast_2d(np.asarray(sys, dtype=float))
    return np.zeros((0, 0)), np.zeros((0, d.shape[1])), np.zeros((d.shape[0], 0)), d


def lft_lower_arrays(p: Arrays, k: Arrays, nmeas: int, ncont: int) -> Arrays:
    """Lower LFT Fl(P, K) on arrays; ``u = K y`` closes the last channels.

    Raises
    ------
    PartitionError
        If sizes do not match or the loop ``I - D22 Dk`` is singular (ill-posed).

    Parameters
    ----------
    p : tuple of ndarray
        ``(A, B, C, D)`` of P.
    k : tuple of ndarray
        ``(A, B, C, D)`` of K (``nmeas`` inputs, ``ncont`` outputs).
    nmeas, ncont : int
        Number of measurements (last outputs) and controls (last inputs) of P.

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)`` of the closed loop.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import lft_lower_arrays, ss_arrays
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    >>> a, b, c, d = lft_lower_arrays(ss_arrays(P), ss_arrays(-2.0), 1, 1)  # u = -2 y
    >>> a.tolist(), b.tolist(), c.tolist()
    ([[-3.0]], [[1.0]], [[1.0]])
    """
    a, b, c, d = p
    ak, bk, ck, dk = k
    n, nk = a.shape[0], ak.shape[0]
    nw = b.shape[1] - ncont
    nz = c.shape[0] - nmeas
    if nw < 0 or nz < 0:
        raise PartitionError(
            f"plant has {b.shape[1]} inputs / {c.shape[0]} outputs, fewer than "
            f"ncont={ncont} / nmeas={nmeas}"
        )
    if dk.shape != (ncont, nmeas):
        raise PartitionError(
            f"controller must be {ncont}x{nmeas} (ncont x nmeas), got {dk.shape[0]}x{dk.shape[1]}"
        )
    b1, b2 = b[:, :nw], b[:, nw:]
    c1, c2 = c[:nz], c[nz:]
    d11, d12, d21, d22 = d[:nz, :nw], d[:nz, nw:], d[nz:, :nw], d[nz:, nw:]
    m = np.eye(nmeas) - d22 @ dk
    if np.linalg.cond(m) > 1e12:
        raise PartitionError("ill-posed interconnection: I - D22*Dk is singular")
    f = np.linalg.inv(m)
    yx, yk, yw = f @ c2, f @ d22 @ ck, f @ d21
    ux, uk, uw = dk @ yx, ck + dk @ yk, dk @ yw
    acl = np.block([[a + b2 @ ux, b2 @ uk], [bk @ yx, ak + bk @ yk]])
    bcl = np.vstack([b1 + b2 @ uw, bk @ yw])
    ccl = np.hstack([c1 + d12 @ ux, d12 @ uk])
    dcl = d11 + d12 @ uw
    return (
        acl.reshape(n + nk, n + nk),
        bcl.reshape(n + nk, nw),
        ccl.reshape(nz, n + nk),
        dcl.reshape(nz, nw),
    )


def _ss(arr: Arrays) -> ct.StateSpace:
    return ct.ss(*arr)


def upper_lft(P, Delta, n_out: int | None = None, n_in: int | None = None) -> ct.StateSpace:
    """Upper LFT ``Fu(P, Delta)``: close ``w_1 = Delta z_1`` on the FIRST channels.

    Parameters
    ----------
    P : GeneralizedPlant or control.StateSpace
        For a GeneralizedPlant the uncertainty channels are closed.
    Delta : system or array
        ``n_in x n_out`` (rows = number of closed inputs of P).
    n_out, n_in : int
        Number of first outputs (z_1) and first inputs (w_1) of a StateSpace P.

    Returns
    -------
    control.StateSpace
        The closed system on the remaining channels.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.robust.genplant import upper_lft
    >>> P = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))
    >>> upper_lft(P, 0.5, n_out=1, n_in=1).A.tolist()  # w1 = 0.5 z1: x' = -0.5 x + w2
    [[-0.5]]
    """
    if isinstance(P, GeneralizedPlant):
        n_out, n_in, sys = P.n_unc_out, P.n_unc_in, P.sys
    else:
        sys = P
        if n_out is None or n_in is None:
            raise PartitionError("upper_lft on a StateSpace needs n_out and n_in")
    a, b, c, d = ss_arrays(sys)
    # move the first channels to the end and use the lower LFT
    b = np.hstack([b[:, n_in:], b[:, :n_in]])
    c = np.vstack([c[n_out:], c[:n_out]])
    d = np.vstack([d[n_out:], d[:n_out]])
    d = np.hstack([d[:, n_in:], d[:, :n_in]])
    return _ss(lft_lower_arrays((a, b, c, d), ss_arrays(Delta), n_out, n_in))


@dataclass(frozen=True)
class GeneralizedPlant:
    """Generalised plant ``P`` with its channel partition.

    Attributes
    ----------
    sys : control.StateSpace
        inputs ``[w_unc, w_perf, u]``, outputs ``[z_unc, z_perf, y]``.
    n_unc_in, n_unc_out : int
        Uncertainty channel counts (inputs w_unc = Delta z_unc, outputs z_unc).
    n_perf_in, n_perf_out : int
        Performance channel counts (exogenous w_perf, errors z_perf).
    nmeas, ncont : int
        Measurements y (to K) and controls u (from K).
    input_names, output_names : tuple of str
        Signal names in channel order (informative only).
    """

    sys: ct.StateSpace
    n_unc_in: int
    n_unc_out: int
    n_perf_in: int
    n_perf_out: int
    nmeas: int
    ncont: int
    input_names: tuple[str, ...] = field(default=())
    output_names: tuple[str, ...] = field(default=())

    def __post_init__(self):
        counts = (self.n_unc_in, self.n_unc_out, self.n_perf_in, self.n_perf_out)
        if min(*counts, self.nmeas, self.ncont) < 0:
            raise PartitionError(f"channel counts must be >= 0, got {counts}")
        if self.nmeas < 1 or self.ncont < 1:
            raise PartitionError(
                f"need nmeas >= 1 and ncont >= 1, got nmeas={self.nmeas}, ncont={self.ncont}"
            )
        nin = self.n_unc_in + self.n_perf_in + self.ncont
        nout = self.n_unc_out + self.n_perf_out + self.nmeas
        if (nin, nout) != (self.sys.ninputs, self.sys.noutputs):
            raise PartitionError(
                f"partition expects {nin} inputs / {nout} outputs, "
                f"sys has {self.sys.ninputs} / {self.sys.noutputs}"
            )

    # ------------------------------------------------------------------ sizes
    @property
    def nw(self) -> int:
        """Number of exogenous inputs (uncertainty + performance)."""
        return self.n_unc_in + self.n_perf_in

    @property
    def nz(self) -> int:
        """Number of regulated outputs (uncertainty + performance)."""
        return self.n_unc_out + self.n_perf_out

    def blk(self) -> np.ndarray:
        """Block structure ``[[n_unc_in, n_unc_out], [n_perf_in, n_perf_out]]``
        (rows: full complex blocks, each ``[rows, cols]`` of the Delta block;
        one uncertainty block and one performance block)."""
        rows = []
        if self.n_unc_in or self.n_unc_out:
            rows.append([self.n_unc_in, self.n_unc_out])
        if self.n_perf_in or self.n_perf_out:
            rows.append([self.n_perf_in, self.n_perf_out])
        return np.array(rows, dtype=int)

    # ------------------------------------------------------------- operations
    def close_uncertainty(self, Delta) -> ct.StateSpace:
        """Upper LFT ``Fu(P, Delta)`` (inputs ``[w_perf, u]``, outputs ``[z_perf, y]``)."""
        return upper_lft(self, Delta)

    def scale_performance(self, rho: float) -> GeneralizedPlant:
        """Plant with the performance outputs ``z_perf`` multiplied by ``rho``."""
        rho = float(rho)
        if not np.isfinite(rho) or rho <= 0:
            raise PartitionError(f"rho must be finite and > 0, got {rho}")
        a, b, c, d = ss_arrays(self.sys)
        s = np.ones(c.shape[0])
        s[self.n_unc_out : self.n_unc_out + self.n_perf_out] = rho
        return self._replace(ct.ss(a, b, s[:, None] * c, s[:, None] * d))

    def select(self, uncertainty: bool = True, performance: bool = True) -> GeneralizedPlant:
        """Sub-plant keeping only the uncertainty and/or performance channels."""
        a, b, c, d = ss_arrays(self.sys)
        ki = np.r_[
            np.arange(self.n_unc_in) if uncertainty else [],
            self.n_unc_in + np.arange(self.n_perf_in) if performance else [],
            self.nw + np.arange(self.ncont),
        ].astype(int)
        ko = np.r_[
            np.arange(self.n_unc_out) if uncertainty else [],
            self.n_unc_out + np.arange(self.n_perf_out) if performance else [],
            self.nz + np.arange(self.nmeas),
        ].astype(int)
        names_in = tuple(self.input_names[i] for i in ki) if self.input_names else ()
        names_out = tuple(self.output_names[i] for i in ko) if self.output_names else ()
        return GeneralizedPlant(
            ct.ss(a, b[:, ki], c[ko], d[np.ix_(ko, ki)]),
            self.n_unc_in if uncertainty else 0,
            self.n_unc_out if uncertainty else 0,
            self.n_perf_in if performance else 0,
            self.n_perf_out if performance else 0,
            self.nmeas,
            self.ncont,
            names_in,
            names_out,
        )

    def _replace(self, sys: ct.StateSpace) -> GeneralizedPlant:
        return GeneralizedPlant(
            sys,
            self.n_unc_in,
            self.n_unc_out,
            self.n_perf_in,
            self.n_perf_out,
            self.nmeas,
            self.ncont,
            self.input_names,
            self.output_names,
        )


def build_generalized_plant(
    systems: Sequence,
    *,
    unc_inputs: Sequence[str],
    perf_inputs: Sequence[str],
    control_inputs: Sequence[str],
    unc_outputs: Sequence[str],
    perf_outputs: Sequence[str],
    measurements: Sequence[str],
    connections=None,
) -> GeneralizedPlant:
    """Build a :class:`GeneralizedPlant` from named blocks with ``control.interconnect``.

    Parameters
    ----------
    systems : sequence of control I/O systems
        Blocks with named inputs/outputs (e.g. ``ct.ss(..., inputs="u", outputs="y")``
        and ``ct.summing_junction``); equal names are connected automatically.
    unc_inputs, perf_inputs, control_inputs : sequence of str
        External input signal names in channel order.
    unc_outputs, perf_outputs, measurements : sequence of str
        External output signal names in channel order.
    connections : optional
        Passed to ``control.interconnect`` (default: connect by signal name).

    Returns
    -------
    GeneralizedPlant
        Channels ordered (uncertainty, performance, control/measurement).

    Examples
    --------
    A first-order plant with sensor noise ``n`` and the output as performance:

    >>> import control as ct
    >>> from muarc.robust.genplant import build_generalized_plant
    >>> G = ct.ss(ct.tf([1], [1, 1]), inputs="u", outputs="y")
    >>> sensor = ct.summing_junction(["y", "n"], "ym")
    >>> gp = build_generalized_plant([G, sensor], unc_inputs=[], perf_inputs=["n"],
    ...     control_inputs=["u"], unc_outputs=[], perf_outputs=["y"], measurements=["ym"])
    >>> gp.input_names, gp.output_names, gp.nmeas, gp.ncont
    (('n', 'u'), ('y', 'ym'), 1, 1)
    """
    inplist = [*unc_inputs, *perf_inputs, *control_inputs]
    outlist = [*unc_outputs, *perf_outputs, *measurements]
    kw = {} if connections is None else {"connections": connections}
    sys = ct.interconnect(
        list(systems), inplist=inplist, outlist=outlist, inputs=inplist, outputs=outlist, **kw
    )
    sys = ct.ss(sys.A, sys.B, sys.C, sys.D)
    return GeneralizedPlant(
        sys,
        len(unc_inputs),
        len(unc_outputs),
        len(perf_inputs),
        len(perf_outputs),
        len(measurements),
        len(control_inputs),
        tuple(inplist),
        tuple(outlist),
    )
