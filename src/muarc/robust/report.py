"""Robust stability / nominal performance / robust performance of a closed loop.

For Fl(P, K) with the block structure Δ = diag(Δ_1, …, Δ_{N−1}, Δ_P) (the last
block the fictitious performance block; Zhou, Doyle & Glover 1996, Thm. 11.9;
Skogestad & Postlethwaite 2005, §8.10):

- RS  ⇔ μ_{Δ_1..Δ_{N−1}}(M_11(jω)) < 1 ∀ω (uncertainty channels only);
- NP  ⇔ σ̄(M_22(jω)) < 1 ∀ω (performance channels, full block);
- RP  ⇔ μ_Δ(M(jω)) < 1 ∀ω (all blocks).

The RS margin is 1/peak μ_RS: the loop stays stable for every structured Δ
with ‖Δ‖∞ < 1/μ_RS.  From the μ lower bound at the RS peak a perturbation Δ
with ‖Δ‖ = 1/μ_lower and det(I − M_11 Δ) = 0 is returned (it destabilises the
loop when realised as a dynamic system matching Δ at that frequency).
No plotting here: the curves are returned for :mod:`muarc.report`.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure, BlockStructureError
from muarc.robust.closed_loop import lft
from muarc.robust.errors import RobustTypeError
from muarc.robust.freqresp import closed_loop_response, default_omega, freqresp_arrays
from muarc.robust.genplant import GeneralizedPlant, ss_arrays
from muarc.robust.mu.mussv import mussv
from muarc.robust.plant_check import (
    as_controller,
    as_frequency_grid,
    as_generalized_plant,
    as_system,
)

__all__ = ["RobustReport", "exact_rs_peak", "refine_grid", "robust_report"]


@dataclass(frozen=True)
class RobustReport:
    """Robustness summary of Fl(P, K); frequencies in rad/s.

    Attributes
    ----------
    stable : bool
        Nominal closed loop Fl(P, K) internally stable (all poles Re < 0).
        When False, Δ = 0 already destabilises the loop: ``mu_rs``, ``mu_np``,
        ``mu_rp`` and ``mu_rs_lower`` are inf, ``rs_margin`` (and
        ``rs_margin_exact`` where defined) 0, the peak frequencies NaN and
        ``destabilizing_delta`` zero; the curves are still the frequency-wise
        values of the (unstable) loop's response.
    closed_loop_poles : numpy.ndarray
    mu_rs, mu_np, mu_rp : float
        Peak upper bounds of μ_RS (uncertainty blocks), σ̄ of the performance
        channels, and μ_RP (all blocks). ``mu_rs`` is the larger of the grid peak
        and, where available, the grid-free peak ``mu_rs_exact``.
    omega_rs, omega_np, omega_rp : float
        Frequencies of those peaks.
    rs_margin : float
        1 / mu_rs (inf if mu_rs == 0; 0 for an unstable nominal loop).
    mu_rs_grid : float
        Peak of μ_RS on the analysis grid alone.
    mu_rs_lower : float
        μ_RS lower bound at the RS peak frequency ``omega_rs``.
    destabilizing_delta : numpy.ndarray
        Structured Δ (Σr × Σc of the uncertainty blocks) at ``omega_rs`` with
        ‖Δ‖ = 1/mu_rs_lower and det(I − M_11 Δ) ≈ 0.
    omega : numpy.ndarray
        Analysis grid: the given (or default) grid plus, with ``refine=True``,
        points around every lightly damped closed-loop pole.
    rs_upper, rs_lower, np_curve, rp_upper, rp_lower : numpy.ndarray
        Per-frequency curves (nw,).
    blk : numpy.ndarray
        Block structure (MATLAB form).
    mu_rs_exact, omega_rs_exact, rs_margin_exact : float
        Grid-free RS peak when the uncertainty is one complex full block
        (μ = σ̄, so the peak is ‖M_11‖∞, :func:`exact_rs_peak`); NaN otherwise.
        Lightly damped modes (e.g. G3 near 1330 rad/s) give peaks narrower
        than a log grid's spacing, so ``mu_rs`` (grid) can be optimistic.
    """

    stable: bool
    closed_loop_poles: np.ndarray
    mu_rs: float
    mu_np: float
    mu_rp: float
    omega_rs: float
    omega_np: float
    omega_rp: float
    rs_margin: float
    mu_rs_lower: float
    destabilizing_delta: np.ndarray
    omega: np.ndarray
    rs_upper: np.ndarray
    rs_lower: np.ndarray
    np_curve: np.ndarray
    rp_upper: np.ndarray
    rp_lower: np.ndarray
    blk: np.ndarray
    mu_rs_grid: float = float("nan")
    mu_rs_exact: float = float("nan")
    omega_rs_exact: float = float("nan")
    rs_margin_exact: float = float("nan")

    def feasible(self, rs_target: float) -> bool:
        """The one test of a design against a robust-stability target: the nominal
        loop is stable and ``rs_margin >= rs_target`` (used by the ρ search of
        :func:`muarc.robust.musyn_rs_target` and by :mod:`muarc.design`).

        Examples
        --------
        >>> import control as ct, numpy as np
        >>> P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [-1.0]],
        ...           [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        >>> r = robust_report(P, ct.ss([], [], [], [[0.5]]), [[1, 1], [1, 1]],
        ...                   np.logspace(-2, 2, 41), refine=False, lower=False)
        >>> r.feasible(1.4), r.feasible(1.6)
        (True, False)
        """
        return bool(self.stable and self.rs_margin >= rs_target)


def refine_grid(omega: np.ndarray, poles: np.ndarray, zeta_max: float = 0.3) -> np.ndarray:
    """``omega`` plus 15 points across each lightly damped pole's resonance.

    A pole ``p = -zeta w_n + j w_d`` with damping ``zeta <= zeta_max`` gives a
    peak of half-power width about ``2 |Re p|``; points are placed at
    ``w_d + k |Re p|``, ``k = -3 .. 3`` (inside the grid's span only).

    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s).
    poles : ndarray
        Poles (rad/s) of the system.
    zeta_max : float
        Largest damping ratio counted as lightly damped.

    Returns
    -------
    ndarray
        Sorted frequencies (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.report import refine_grid
    >>> refine_grid(np.array([1.0, 10.0]), np.array([-0.05 + 3j, -0.05 - 3j])).size
    17
    """
    omega = np.asarray(omega, dtype=float)
    p = np.asarray(poles)
    p = p[(p.imag > 0) & (np.abs(p.real) <= zeta_max * np.abs(p))]
    if p.size == 0:
        return omega
    k = np.linspace(-3.0, 3.0, 15)
    extra = (p.imag[:, None] + np.abs(p.real)[:, None] * k[None, :]).ravel()
    extra = extra[(extra >= omega.min()) & (extra <= omega.max())]
    return np.unique(np.concatenate([omega, extra]))


def ex_possible(bs: BlockStructure) -> bool:
    """The RS peak has a grid-free value: one complex full uncertainty block."""
    unc = bs.blocks[:-1]
    return len(unc) == 1 and unc[0].kind == "complex_full"


def exact_rs_peak(
    sys: ct.StateSpace, K: ct.StateSpace, bs: BlockStructure, nmeas: int, ncont: int
) -> tuple[float, float] | None:
    """Grid-free RS peak (μ_RS, ω) when the uncertainty part of ``bs`` is one full block.

    ``bs`` lists all blocks, performance last.  For a single complex full
    uncertainty block μ equals σ̄ (Zhou, Doyle & Glover 1996, §11.2), so the peak
    over all ω is the H∞ norm of M_11 = Fl(P, K) restricted to the uncertainty
    channels (Hamiltonian bisection, :func:`muarc.robust.norms.hinfnorm`).
    Returns None for other structures; ``(inf, nan)`` if the loop is unstable.

    Parameters
    ----------
    sys : control.StateSpace
        Generalized plant.
    K : control.StateSpace
        Controller, ``u = K y``.
    bs : BlockStructure
        All blocks, performance last.
    nmeas, ncont : int
        Number of measurements and controls.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.report import exact_rs_peak
    >>> P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [-1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> K = ct.ss([], [], [], [[0.5]])
    >>> exact_rs_peak(P, K, BlockStructure.from_matlab([[1, 1], [1, 1]]), 1, 1)  # 1/(s + 1.5)
    (0.6666666666666666, 0.0)
    """
    from muarc.robust.norms import hinfnorm

    unc = bs.blocks[:-1]
    if len(unc) != 1 or unc[0].kind != "complex_full":
        return None
    nc_u, nr_u = BlockStructure(tuple(unc)).m_shape
    a, b, c, d = ss_arrays(lft(sys, K, nmeas, ncont))
    val, w = hinfnorm(ct.ss(a, b[:, :nr_u], c[:nc_u], d[:nc_u, :nr_u]))
    return float(val), float(w)


def robust_report(
    P,
    K,
    blk=None,
    omega: np.ndarray | None = None,
    *,
    nmeas: int | None = None,
    ncont: int | None = None,
    rng: np.random.Generator | None = None,
    refine: bool = True,
    lower: bool = True,
    exact: bool = True,
) -> RobustReport:
    """μ analysis of Fl(P, K): RS, NP and RP peaks, margin and worst Δ.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalised plant, inputs ``[w, u]``, outputs ``[z, y]``.
    K : control.StateSpace, control.TransferFunction or 2-D array (static gain)
        Continuous-time controller (``u = K y``).
    blk : list of [r, c] or BlockStructure, optional
        All blocks, performance block last (default: the GeneralizedPlant's).
    omega : numpy.ndarray, optional
        Grid (rad/s); default 200 points covering P's dynamics.
    nmeas, ncont : int, optional
        Needed for a StateSpace P; default from K's size.
    rng : numpy.random.Generator, optional
        For the μ lower-bound restarts (default ``default_rng(0)``).
    refine : bool
        Add points around lightly damped closed-loop poles to the grid
        (:func:`refine_grid`), where μ peaks are narrower than a log grid.
    lower : bool
        Compute the μ lower bounds and the worst Δ. ``False`` is the fast path of
        design searches (:func:`muarc.robust.musyn_rs_target`, :mod:`muarc.design`):
        upper bounds only, ``mu_rs_lower``/``rs_lower``/``rp_lower`` are 0 and
        ``destabilizing_delta`` is zero. The margins are the same.
    exact : bool
        Use the grid-free peak of μ_RS where it exists (a single complex full
        uncertainty block: :func:`exact_rs_peak`).

    Returns
    -------
    RobustReport

    Raises
    ------
    RobustTypeError, TimeBaseError, PartitionError, HinfAssumptionError, RobustInputError
        Through the plant boundary (:mod:`muarc.robust.plant_check`): P or K
        of the wrong type, discrete-time K or P, NaN/inf entries, wrong sizes,
        a bad grid.
    BlockStructureError
        ``blk`` missing or not matching the channels.

    Examples
    --------
    >>> import control as ct, numpy as np
    >>> P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [-1.0]],
    ...           [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    >>> r = robust_report(P, ct.ss([], [], [], [[0.5]]), [[1, 1], [1, 1]],
    ...                   np.logspace(-2, 2, 41), refine=False)
    >>> r.stable, round(r.mu_rs, 4)
    (True, 0.6667)
    >>> robust_report(P, ct.ss([], [], [], [[-2.0]]), [[1, 1], [1, 1]]).rs_margin
    0.0
    """
    nmeas, ncont = _channel_counts(P, K, nmeas, ncont)
    pd = as_generalized_plant(P, nmeas, ncont)
    sys, nmeas, ncont = pd.sys, pd.nmeas, pd.ncont
    K, _ = as_controller(K, nmeas, ncont)
    bs = _block_structure(pd, blk)
    omega = default_omega(sys, 200) if omega is None else as_frequency_grid(omega, "omega")
    rng = _check_rng(rng)

    cl = lft(sys, K, nmeas, ncont)
    a_cl = ss_arrays(cl)[0]
    poles = np.linalg.eigvals(a_cl) if a_cl.size else np.zeros(0, dtype=complex)
    stable = bool(np.all(poles.real < 0))
    if refine:
        omega = refine_grid(omega, poles)

    M = closed_loop_response(
        freqresp_arrays(*ss_arrays(sys), omega),
        freqresp_arrays(*ss_arrays(K), omega),
        nmeas,
        ncont,
    )
    unc = BlockStructure(bs.blocks[:-1])
    perf = BlockStructure(bs.blocks[-1:])
    nc_u, nr_u = unc.m_shape
    rs = mussv(M[:, :nc_u, :nr_u], unc, omega=omega, rng=rng, lower=lower)
    npf = mussv(M[:, nc_u:, nr_u:], perf, omega=omega, lower=False)
    rp = mussv(M, bs, omega=omega, rng=rng, lower=lower)
    rs_up = np.asarray(rs.upper, dtype=float)
    k_rs = int(np.argmax(rs_up))
    k_np = int(np.argmax(npf.upper))
    k_rp = int(np.argmax(rp.upper))
    mu_grid = float(rs_up[k_rs])
    if not stable:
        # an unstable nominal loop has no robustness margin: Delta = 0 already
        # destabilises it, so mu_RS = mu_NP = mu_RP = inf and every margin is 0
        return RobustReport(
            stable=False, closed_loop_poles=poles, mu_rs=np.inf, mu_np=np.inf, mu_rp=np.inf,
            omega_rs=np.nan, omega_np=np.nan, omega_rp=np.nan, rs_margin=0.0,
            mu_rs_lower=np.inf, destabilizing_delta=np.zeros(unc.delta_shape), omega=omega,
            rs_upper=rs_up, rs_lower=np.asarray(rs.lower, dtype=float),
            np_curve=np.asarray(npf.upper, dtype=float),
            rp_upper=np.asarray(rp.upper, dtype=float),
            rp_lower=np.asarray(rp.lower, dtype=float), blk=bs.to_matlab(), mu_rs_grid=mu_grid,
            mu_rs_exact=np.inf if ex_possible(bs) else np.nan, omega_rs_exact=np.nan,
            rs_margin_exact=0.0 if ex_possible(bs) else np.nan,
        )  # fmt: skip
    ex = exact_rs_peak(sys, K, bs, nmeas, ncont) if exact else None
    mu_ex, w_ex = (np.nan, np.nan) if ex is None else (max(ex[0], mu_grid), ex[1])
    # the reported peak is the best estimate: the grid-free one where it exists
    use_exact = np.isfinite(mu_ex) and mu_ex > mu_grid
    mu_rs = float(mu_ex) if use_exact else mu_grid
    lower_rs, delta_rs = float(rs.lower[k_rs]), np.asarray(rs.delta[k_rs])
    if use_exact and lower:  # lower bound and worst perturbation at the grid-free peak itself
        lower_rs, delta_rs = _rs_lower_at(sys, K, nmeas, ncont, unc, w_ex, rng)
    return RobustReport(
        stable=stable,
        closed_loop_poles=poles,
        mu_rs=mu_rs,
        mu_np=float(npf.upper[k_np]),
        mu_rp=float(rp.upper[k_rp]),
        omega_rs=float(w_ex) if use_exact else float(omega[k_rs]),
        omega_np=float(omega[k_np]),
        omega_rp=float(omega[k_rp]),
        rs_margin=float(np.inf) if mu_rs == 0 else 1.0 / mu_rs,
        mu_rs_lower=lower_rs,
        destabilizing_delta=delta_rs,
        omega=omega,
        rs_upper=rs_up,
        rs_lower=np.asarray(rs.lower, dtype=float),
        np_curve=np.asarray(npf.upper, dtype=float),
        rp_upper=np.asarray(rp.upper, dtype=float),
        rp_lower=np.asarray(rp.lower, dtype=float),
        blk=bs.to_matlab(),
        mu_rs_grid=mu_grid,
        mu_rs_exact=float(mu_ex),
        omega_rs_exact=float(w_ex),
        rs_margin_exact=float(np.inf if mu_ex == 0 else 1.0 / mu_ex),
    )


def _channel_counts(P, K, nmeas, ncont) -> tuple[int | None, int | None]:
    """Measurement and control counts; for a StateSpace P, unset ones from K's size."""
    if not isinstance(P, GeneralizedPlant) and (nmeas is None or ncont is None):
        if isinstance(K, ct.StateSpace | ct.TransferFunction):  # default counts from K's size
            nmeas = K.ninputs if nmeas is None else nmeas
            ncont = K.noutputs if ncont is None else ncont
        else:
            as_system(K, "K", allow_array=True)  # type check with a clear message first
            kd = np.asarray(K, dtype=float)
            nmeas = kd.shape[1] if nmeas is None else nmeas
            ncont = kd.shape[0] if ncont is None else ncont
    return nmeas, ncont


def _block_structure(pd: GeneralizedPlant, blk) -> BlockStructure:
    """The block structure (``blk`` or the plant's), checked against the plant's channels."""
    blk = pd.blk if blk is None else blk
    if blk is None:
        raise BlockStructureError("blk is required when P is a StateSpace")
    bs = blk if isinstance(blk, BlockStructure) else BlockStructure.from_matlab(blk)
    if bs.nblocks < 2:
        raise BlockStructureError(
            "blk needs at least one uncertainty block and the performance block (last)"
        )
    nz, nwi = pd.nz, pd.nw
    if bs.m_shape != (nz, nwi):
        raise BlockStructureError(
            f"blk {bs.to_matlab().tolist()} needs {bs.m_shape[0]} error outputs and "
            f"{bs.m_shape[1]} exogenous inputs, P has {nz} and {nwi}"
        )
    return bs


def _check_rng(rng) -> np.random.Generator:
    """The random generator of the lower-bound restarts (default ``default_rng(0)``)."""
    if rng is None:
        return np.random.default_rng(0)
    if not isinstance(rng, np.random.Generator):
        raise RobustTypeError(
            f"rng must be a numpy.random.Generator (numpy.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    return rng


def _rs_lower_at(sys, K, nmeas, ncont, unc, w_ex, rng) -> tuple[float, np.ndarray]:
    """The μ_RS lower bound and its worst Δ at the single frequency ``w_ex`` (rad/s)."""
    nc_u, nr_u = unc.m_shape
    w1 = np.array([w_ex])
    m1 = closed_loop_response(
        freqresp_arrays(*ss_arrays(sys), w1), freqresp_arrays(*ss_arrays(K), w1), nmeas, ncont
    )
    r1 = mussv(m1[0, :nc_u, :nr_u], unc, rng=rng)
    return float(r1.lower), np.asarray(r1.delta)
