"""μ-synthesis on uncertain plants: the D-K driver of :mod:`muarc.robust` with D,G scalings.

``musyn(P_uncertain, nmeas, ncont)`` pulls the uncertainty out with
:func:`muarc.uncertain.lftdata`, appends a complex full performance block
(robust H∞ performance, Zhou, Doyle & Glover 1996, §11.3) and runs
:func:`muarc.robust.dk.driver.dk_iterate` with the D,G step
(:class:`muarc.robust.dk.steps.DGStep`; Young 1996, "Controller design for mixed
uncertainties", Automatica 32(8)): each K-step designs on the D,G-scaled plants
and on the complex-relaxation D-scaled plant, the candidate with the lowest
mixed-μ upper bound of the true closed loop is kept (a candidate kind clearly
beaten is not designed again).  The controller of the
iterate with the lowest bound is returned, with that bound refined around its
peak (:func:`muarc.robust.mu.sweep.mu_upper_sweep`) and a certified lower
bound — both computed on the actual closed loop, not on a fitted scaled norm.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.blas_threads import one_blas_thread
from muarc.robust.blocks import BlockStructure, ComplexScalarBlock
from muarc.robust.closed_loop import lft
from muarc.robust.dk.driver import DKIterate, check_dk_options, check_int, dk_iterate
from muarc.robust.dk.musyn import dk_grid
from muarc.robust.dk.steps import DGStep
from muarc.robust.freqresp import freqresp_arrays
from muarc.robust.genplant import ss_arrays
from muarc.robust.plant_check import as_generalized_plant
from muarc.robust.uncertain.errors import UncertainError, UncertainTypeError
from muarc.robust.uncertain.models.sampling import lftdata
from muarc.robust.uncertain.models.uss import USS

__all__ = ["MusynUncertainError", "UMusynIteration", "UMusynResult", "musyn"]


class MusynUncertainError(UncertainError, ValueError):
    """An uncertain plant :func:`musyn` cannot use (no atom, or no performance channel)."""


@dataclass(frozen=True)
class UMusynIteration:
    """One iteration.

    Attributes
    ----------
    iteration : int
        1-based.
    step : str
        Scaling used by the K-step of the kept candidate: ``"none"`` (first
        iteration), ``"dg"`` (D,G-scaled plant, least-squares G fit), ``"dg*"``
        (D,G-scaled plant, G re-optimised for the fitted D and polished on the
        scaled peak) or ``"d"`` (complex-relaxation D-scaled plant).
    gamma : float
        H∞ norm of the K-step (on its scaled plant) of the kept candidate.
    mu_upper : float
        Peak over the grid of the mixed-μ upper bound of the closed loop.
    mu_lower : float
        Peak over the grid of a certified mixed-μ lower bound.
    mu_peak_omega : float
        Frequency (rad/s) of the upper-bound peak.
    candidates : tuple of (str, float)
        (step, mixed-μ upper peak) of every candidate analysed.
    d_orders : tuple of int
        Orders of the fitted D_i(s) made after this analysis.
    g_blocks : tuple of int
        Indices of the blocks that got a fitted G in those fits.
    controller_order : int
    time_k, time_mu : float
        Wall time (s) of the K-step(s) and of the analyses and fits.
    """

    iteration: int
    step: str
    gamma: float
    mu_upper: float
    mu_lower: float
    mu_peak_omega: float
    candidates: tuple[tuple[str, float], ...]
    d_orders: tuple[int, ...]
    g_blocks: tuple[int, ...]
    controller_order: int
    time_k: float
    time_mu: float


@dataclass(frozen=True)
class UMusynResult:
    """Result of :func:`musyn` on an uncertain plant.

    Attributes
    ----------
    K : control.StateSpace
        Controller of the best iterate (lowest mixed-μ upper bound), ``u = K y``.
    mu_peak : float
        Mixed-μ upper bound of the closed loop with K: the grid analysis refined
        around its peak (robust performance for 1/mu_peak times the stated
        uncertainty when mu_peak < 1).
    mu_peak_omega : float
        Frequency (rad/s) of that peak.
    mu_lower : float
        Certified lower bound of the peak of mixed μ (grid maximum).
    closed_loop : control.StateSpace
        F_l(M, K): the LFT data of the closed loop, inputs ``[w_Δ, w]``, outputs
        ``[z_Δ, z]`` (``blk`` order); its μ w.r.t. ``blk`` is ``mu_peak``.
    closed_loop_nominal : control.StateSpace
        The nominal closed loop w → z.
    blk : numpy.ndarray
        Block structure of the analysis (MATLAB form), the performance block last.
    names : tuple of str
        Atom name of each block, ``"performance"`` last.
    real_blocks : tuple of str
        Names of the blocks analysed as real parameters.
    best_iteration : int
    history : tuple of UMusynIteration
    status : str
        ``"converged"``, ``"max_iter"`` or ``"kstep_failed"`` (see ``message``).
    omega : numpy.ndarray
        Analysis grid (rad/s).
    mu_upper : numpy.ndarray
        Grid upper bound of the best iterate.
    message : str
    time : float
        Total wall time (s).
    """

    K: ct.StateSpace
    mu_peak: float
    mu_peak_omega: float
    mu_lower: float
    closed_loop: ct.StateSpace
    closed_loop_nominal: ct.StateSpace
    blk: np.ndarray
    names: tuple[str, ...]
    real_blocks: tuple[str, ...]
    best_iteration: int
    history: tuple[UMusynIteration, ...]
    status: str
    omega: np.ndarray
    mu_upper: np.ndarray
    message: str
    time: float


def _structure(blk, nwp: int, nzp: int, real_as_complex: bool) -> BlockStructure:
    bs = BlockStructure.from_matlab(np.vstack([np.asarray(blk, int), [[nwp, nzp]]]))
    if real_as_complex:
        bs = BlockStructure(
            tuple(ComplexScalarBlock(b.rows) if b.is_real else b for b in bs.blocks)
        )
    return bs


def _lft_problem(P_uncertain, nmeas, ncont, real_as_complex):
    """LFT data M, the block structure (performance block last) and the block names."""
    M, blk, names = lftdata(P_uncertain)
    if len(names) == 0:
        raise MusynUncertainError(
            "P_uncertain has no uncertain atoms; use muarc.robust.hinfsyn for a certain plant"
        )
    # the one plant boundary of muarc.robust (channel counts, finite, stabilisable)
    pd = as_generalized_plant(M, nmeas, ncont, stabilizable=True, name="P_uncertain")
    n_zd, n_wd = BlockStructure.from_matlab(blk).m_shape
    nwp = M.ninputs - n_wd - pd.ncont
    nzp = M.noutputs - n_zd - pd.nmeas
    if nwp < 1 or nzp < 1:
        raise MusynUncertainError(
            f"nmeas={nmeas}, ncont={ncont} leave no performance channels: P_uncertain has "
            f"{P_uncertain.noutputs} outputs and {P_uncertain.ninputs} inputs"
        )
    return pd, _structure(blk, nwp, nzp, real_as_complex), names


def _record(r: DKIterate, omega: np.ndarray) -> UMusynIteration:
    nxt = r.fits[0][1] if r.fits else None
    g_blocks = () if nxt is None else tuple(i for i, g in enumerate(nxt.g_fits) if g is not None)
    return UMusynIteration(
        iteration=r.iteration,
        step=r.label,
        gamma=r.gamma,
        mu_upper=r.mu_peak,
        mu_lower=r.lower,
        mu_peak_omega=float(omega[int(np.argmax(r.analysis.upper))]),
        candidates=r.candidates,
        d_orders=() if nxt is None else nxt.d_orders,
        g_blocks=g_blocks,
        controller_order=int(r.K.nstates),
        time_k=r.time_k,
        time_mu=r.time_mu + r.time_fit,
    )


def musyn(
    P_uncertain: USS,
    nmeas: int,
    ncont: int,
    *,
    omega: np.ndarray | None = None,
    max_iter: int = 8,
    tol: float = 5e-3,
    patience: int = 3,
    use_g: bool = True,
    real_as_complex: bool = False,
    max_d_order: int = 4,
    g_poles: int = 3,
    gamma_tol: float = 1e-2,
    refine: bool = True,
    rng: np.random.Generator | None = None,
) -> UMusynResult:
    """μ-synthesis (D-G-K iteration) for an uncertain generalised plant.

    Parameters
    ----------
    P_uncertain : USS
        Uncertain generalised plant, inputs ``[w, u]``, outputs ``[z, y]``
        (u, y last); its uncertain atoms become the uncertainty blocks and a
        complex full block w ← z the performance block.
    nmeas, ncont : int
        Number of measurements y and controls u.
    omega : numpy.ndarray, optional
        Analysis grid (rad/s); default :func:`muarc.robust.dk.musyn.dk_grid` of
        the LFT data.
    max_iter : int
        Maximum number of iterations (the first is the unscaled H∞ design).
    tol, patience : float, int
        Stop when the best mixed-μ peak improved by at most ``tol`` (relative)
        over the last ``patience`` iterations.
    use_g : bool
        Fit G-scalings on the real blocks (D-G-K); False gives D-K on the
        uncertain plant (real blocks still analysed with mixed μ).
    real_as_complex : bool
        Treat every real parameter as a complex scalar (complex-only D-K; the
        reported μ is then the complex μ).
    max_d_order : int
        Maximum order of each fitted D_i(s).
    g_poles : int
        Number of poles of each fitted Ĝ_i(s) (the K-step plant grows by
        3·g_poles states per real channel, plus the spectral factor).
    gamma_tol : float
        Relative tolerance of the K-step's γ bisection (1 %: the certificate is
        the mixed-μ analysis of the closed loop, not γ, and each bisection step
        costs Riccati solves and an H∞ norm of a scaled plant of ~50 states).
    refine : bool
        Refine the final upper bound around its peak
        (:func:`muarc.robust.mu.sweep.mu_upper_sweep`, inserts frequencies).
    rng : numpy.random.Generator, optional
        For the lower-bound power iteration (default ``default_rng(0)``).

    Returns
    -------
    UMusynResult

    Raises
    ------
    UncertainTypeError
        ``P_uncertain`` is not a USS, ``rng`` not a Generator.
    MusynUncertainError
        No uncertain atom, or nmeas/ncont leave no performance channel.
    PartitionError, RobustTypeError, MusynInputError, HinfInfeasibleError
        Bad channel counts or options (the checks of :func:`muarc.robust.musyn`),
        no stabilising controller from the first K-step.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.uncertain import ureal, uss, musyn
    >>> a = ureal("a", -1.0, percentage=30)
    >>> P = uss([[a]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...         [[0.0, 0.0, 0.0], [0.0, 0.0, 0.1], [0.0, 0.1, 0.0]])
    >>> r = musyn(P, 1, 1, omega=np.geomspace(0.1, 10.0, 8), max_iter=1, refine=False)
    >>> r.real_blocks, bool(r.mu_lower <= r.mu_peak * 1.001)
    (('a',), True)
    """
    t_start = time.perf_counter()
    if not isinstance(P_uncertain, USS):
        raise UncertainTypeError(
            "P_uncertain must be an uncertain system (muarc.uncertain.USS), found "
            f"{type(P_uncertain).__name__}"
        )
    max_iter, tol, gamma_tol, patience = check_dk_options(max_iter, tol, gamma_tol, patience)
    max_d_order = check_int(max_d_order, "max_d_order", 0)
    g_poles = check_int(g_poles, "g_poles", 1)
    if rng is None:
        rng = np.random.default_rng(0)
    if not isinstance(rng, np.random.Generator):
        raise UncertainTypeError(
            f"rng must be a numpy.random.Generator, found {type(rng).__name__}"
        )
    # small dense problems (≲ 100 states): a second BLAS thread gains nothing, and on a
    # busy machine its spin-waits stall every Schur form and H∞ norm of the K-steps
    with one_blas_thread():
        pd, bs, names = _lft_problem(P_uncertain, nmeas, ncont, real_as_complex)
        nmeas, ncont = pd.nmeas, pd.ncont
        omega = dk_grid(pd.sys, omega)
        step = DGStep(bs, omega, use_g, max_d_order, g_poles, rng)
        run = dk_iterate(pd.sys, nmeas, ncont, step, omega, max_iter=max_iter, tol=tol,
                         patience=patience, gamma_tol=gamma_tol)  # fmt: skip
        b = run.best
        peak, w_peak = b.mu_peak, float(omega[int(np.argmax(b.analysis.upper))])
        if refine:
            peak, w_peak = _refine(pd.sys, nmeas, ncont, bs, b.K, omega, peak, w_peak)
        cl = lft(pd.sys, b.K, nmeas, ncont)
        a, bb, c, d = ss_arrays(cl)
        n_zd, n_wd = BlockStructure(bs.blocks[:-1]).m_shape
        nom = ct.ss(a, bb[:, n_wd:], c[n_zd:, :], d[n_zd:, n_wd:])
        return UMusynResult(
            K=b.K,
            mu_peak=float(peak),
            mu_peak_omega=float(w_peak),
            mu_lower=b.lower,
            closed_loop=cl,
            closed_loop_nominal=nom,
            blk=bs.to_matlab(),
            names=(*names, "performance"),
            real_blocks=tuple(n for n, blk in zip(names, bs.blocks, strict=False) if blk.is_real),
            best_iteration=b.iteration,
            history=tuple(_record(r, omega) for r in run.history),
            status=run.status,
            omega=omega,
            mu_upper=np.asarray(b.analysis.upper),
            message=run.message,
            time=time.perf_counter() - t_start,
        )


def _refine(M, nmeas, ncont, bs, K, omega, peak, w_peak) -> tuple[float, float]:
    """Grid-refined upper bound of sup_ω μ of the closed loop (and its rad/s)."""
    from muarc.robust.mu.sweep import mu_upper_sweep

    a, b, c, d = ss_arrays(lft(M, K, nmeas, ncont))
    nz, nw = bs.m_shape

    def mfun(w):
        return freqresp_arrays(a, b[:, :nw], c[:nz, :], d[:nz, :nw], np.asarray(w, float))

    try:
        sw = mu_upper_sweep(mfun, omega, bs)
    except (np.linalg.LinAlgError, ValueError, FloatingPointError):
        return float(peak), float(w_peak)
    # the sweep's bound holds on a superset of the grid: report the larger of the two
    # grid peaks so the certificate covers the refined points too
    if sw.peak >= peak:
        return float(sw.peak), float(sw.peak_omega)
    return float(peak), float(w_peak)
