"""μ-synthesis by D-K iteration with complex D scalings (Doyle 1985; Zhou, Doyle & Glover 1996,
§11.4).

:func:`musyn` is the input boundary (plant, blocks, grid, options) in front of the one
D-K loop, :func:`muarc.robust.dk.driver.dk_iterate`, with the complex-D step
:class:`muarc.robust.dk.steps.ComplexDStep`.  Each iteration k:

1. K-step: H∞ synthesis on the D-scaled plant
   P_D = diag(D_l(s), I_y) · P · diag(D_r(s)⁻¹, I_u)
   (D = I on the first iteration unless a warm start is given);
2. μ-step: complex μ upper bound of Fl(P, K)(jω) on the grid, with the
   optimal per-frequency D-scale magnitudes d_i(ω);
3. D-fit: stable, minimum-phase D_i(s) fitted to d_i(ω)
   (:mod:`muarc.robust.dk.dfit`), poles and zeros kept within a decade of the
   grid (:mod:`muarc.robust.dk.dscales`), for the next K-step; and a second,
   over-relaxed candidate that takes ``alpha`` times the D-step
   ln d_i(ω) − ln|D_i,k(jω)| where μ is within 1 % of its peak (both are
   designed, the lower μ is kept).  If the K-step fails on the D-scaled
   plant, D is refitted with lower orders.

Why the over-relaxed D: the γ-optimal K-step makes σ̄(D M D⁻¹) flat at γ
over the band where μ peaks, and the optimal D of that loop is then almost
the D it was designed with, so classical D-K locks and creeps (e.g. the
distillation robust-performance problem of Skogestad & Postlethwaite 2005,
§8.12.4, with a full input-uncertainty block).  The D-step still points the
right way; ``alpha`` doubles while the longer step wins and halves when the
plain step wins.

Since ‖D Fl(P, K_k) D⁻¹‖∞ is what the K-step minimises, the fitted-D peak of
iteration k bounds γ of iteration k+1 from above; μ itself is not monotone, so
the controller with the lowest μ peak is kept (not the last one).

Channel convention (:mod:`muarc.robust.genplant`): inputs ``[w (Σ r_i), u]``,
outputs ``[z (Σ c_i), y]``; ``u = K y``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.blas_threads import one_blas_thread
from muarc.robust.blocks import BlockStructure, BlockStructureError
from muarc.robust.dk.dfit import DScaleFit
from muarc.robust.dk.driver import (
    DKIterate,
    MusynInputError,
    check_dk_options,
    check_int,
    dk_iterate,
)
from muarc.robust.dk.steps import ComplexDStep
from muarc.robust.errors import RobustTypeError
from muarc.robust.freqresp import default_omega
from muarc.robust.plant_check import as_frequency_grid, as_generalized_plant

__all__ = [
    "MusynInputError",
    "MusynIteration",
    "MusynResult",
    "musyn",
]


@dataclass(frozen=True)
class MusynIteration:
    """One D-K iteration.

    Attributes
    ----------
    iteration : int
        1-based iteration number.
    gamma : float
        H∞ norm achieved by the K-step on the D-scaled plant.
    mu_peak : float
        Peak over the grid of the μ upper bound of Fl(P, K).
    mu_peak_omega : float
        Frequency of that peak (rad/s).
    d_orders : tuple of int
        Orders of the D_i(s) used in this K-step (0 = constant / none).
    fit_peak : float or None
        Peak of σ̄(D M D⁻¹) with the D fitted after this μ-step (the bound the
        next K-step starts from), None if no fit was made.
    controller_order : int
        Number of states of K.
    time_k, time_mu, time_fit : float
        Wall time (s) of the K-step, the μ-step and the D-fit.
    """

    iteration: int
    gamma: float
    mu_peak: float
    mu_peak_omega: float
    d_orders: tuple[int, ...]
    fit_peak: float | None
    controller_order: int
    time_k: float
    time_mu: float
    time_fit: float


@dataclass(frozen=True)
class MusynResult:
    """Result of :func:`musyn`.

    Attributes
    ----------
    K : control.StateSpace
        Best controller found (lowest μ peak), ``u = K y``.
    mu_peak : float
        μ upper-bound peak of Fl(P, K) on ``omega`` for the best controller.
    mu_peak_omega : float
        Frequency of that peak (rad/s).
    gamma : float
        K-step H∞ norm of the best iteration.
    best_iteration : int
        1-based iteration of the best controller.
    status : str
        ``"converged"`` (best μ improved by at most ``tol`` over ``patience``
        iterations, or the K-step found nothing better than the previous
        controller), ``"max_iter"`` or ``"kstep_failed"`` (the H∞ step on a
        D-scaled plant failed; see ``message``; the best earlier controller is
        returned).
    history : tuple of MusynIteration
    omega : numpy.ndarray
        Frequency grid (rad/s).
    mu_upper : numpy.ndarray
        μ upper bound of the best controller on ``omega``.
    d_scales : numpy.ndarray
        Optimal D magnitudes (nw, nblocks) of the best controller's μ-step.
    d_fit : DScaleFit or None
        D-scales fitted to ``d_scales`` (warm start for a further design).
    blk : numpy.ndarray
        Block structure used (MATLAB form).
    message : str
        Reason of a ``"kstep_failed"`` stop, and K-step fallbacks taken (a D
        refitted with a lower order when the K-step failed on the D-scaled
        plant); empty otherwise.
    """

    K: ct.StateSpace
    mu_peak: float
    mu_peak_omega: float
    gamma: float
    best_iteration: int
    status: str
    history: tuple[MusynIteration, ...]
    omega: np.ndarray
    mu_upper: np.ndarray
    d_scales: np.ndarray
    d_fit: DScaleFit | None
    blk: np.ndarray
    message: str = ""


def _as_plant(P, nmeas, ncont, blk=None, *, stabilizable=False):
    """The plant boundary (:func:`muarc.robust.plant_check.as_generalized_plant`)."""
    pd = as_generalized_plant(P, nmeas, ncont, blk, stabilizable=stabilizable)
    return pd.sys, pd.nmeas, pd.ncont, pd.blk


#: largest D-scale order accepted (each order adds 2 states per scaled channel to K)
MAX_D_ORDER = 12


def _check_d_order(d_order, nblocks: int, n_omega: int):
    """'auto', an int, or one int per block; each <= the bound the grid allows."""
    bound = min(MAX_D_ORDER, max((n_omega - 1) // 2, 0))
    why = (
        f"<= {bound} (at most {MAX_D_ORDER}, and 2 n + 1 fit parameters need "
        f"n <= (len(omega) - 1) / 2 = {(n_omega - 1) // 2})"
    )
    if isinstance(d_order, str):
        if d_order != "auto":
            raise MusynInputError(f"d_order must be an int, a list or 'auto', found {d_order!r}")
        return d_order
    items = [d_order] if isinstance(d_order, int | np.integer) else d_order
    try:
        items = list(items)
    except TypeError:
        raise MusynInputError(
            f"d_order must be an int, a list or 'auto', found {d_order!r}"
        ) from None
    for o in items:
        if isinstance(o, bool) or not isinstance(o, int | np.integer) or not 0 <= o <= bound:
            raise MusynInputError(f"d_order entries must be integers >= 0 and {why}, found {o!r}")
    return d_order


def _check_uncertain(P, blk) -> None:
    """An uncertain model goes to :func:`muarc.uncertain.musyn` (built on this driver)."""
    mod = type(P).__module__ or ""
    if mod.startswith("muarc.robust.uncertain."):
        raise RobustTypeError(
            f"P is an uncertain model ({type(P).__name__}): use muarc.uncertain.musyn(P, nmeas, "
            "ncont, ...) (D-G-K iteration; its blocks come from the model"
            + (", so blk is not needed)" if blk is not None else ")")
        )


def _complex_step(P, nmeas, ncont, blk, omega, d_order, max_d_order, auto_tol, initial_d):
    """The input boundary of :func:`musyn`: plant, blocks, grid, D options."""
    _check_uncertain(P, blk)
    if blk is not None and not isinstance(blk, BlockStructure):
        blk = BlockStructure.from_matlab(blk)
    pd = as_generalized_plant(P, nmeas, ncont, blk, stabilizable=True)
    bs = pd.blk
    if bs is None:
        raise BlockStructureError("blk is required when P is a StateSpace")
    if bs.has_real or bs.has_repeated_scalar:
        raise BlockStructureError(
            "musyn supports complex full blocks and 1x1 complex scalars only, "
            f"found blk {bs.to_matlab().tolist()}"
        )
    if isinstance(auto_tol, bool) or not isinstance(auto_tol, int | float | np.number):
        raise MusynInputError(f"auto_tol must be a float >= 0, found {auto_tol!r}")
    if not (np.isfinite(auto_tol) and auto_tol >= 0):
        raise MusynInputError(f"auto_tol must be finite and >= 0, found {auto_tol!r}")
    if initial_d is not None and not isinstance(initial_d, DScaleFit):
        raise MusynInputError(
            f"initial_d must be a DScaleFit (e.g. a previous result's .d_fit) or None, "
            f"found {type(initial_d).__name__}"
        )
    omega = dk_grid(pd.sys, omega)
    check_int(max_d_order, "max_d_order", 0, MAX_D_ORDER)
    # the automatic order also stays within what the grid can fit (2 n + 1 parameters)
    max_d_order = min(int(max_d_order), max((omega.size - 1) // 2, 0))
    _check_d_order(d_order, bs.nblocks, omega.size)
    if initial_d is not None and len(initial_d.fits) != bs.nblocks:
        raise MusynInputError(
            f"initial_d has {len(initial_d.fits)} D-scales, blk has {bs.nblocks} blocks"
        )
    step = ComplexDStep(bs, omega, d_order, max_d_order, float(auto_tol))
    return pd.sys, pd.nmeas, pd.ncont, step


def dk_grid(sys: ct.StateSpace, omega) -> np.ndarray:
    """The D-K grid: ``omega`` checked, or the default grid of ``sys``.

    Default: :func:`muarc.robust.freqresp.default_omega` (log-spaced over the
    plant's pole band widened by a decade each way).

    Examples
    --------
    >>> import control as ct
    >>> w = dk_grid(ct.ss(ct.tf([1], [1, 1])), None)
    >>> w.size, float(w[0]), float(w[-1])
    (150, 0.1, 10.0)
    """
    if omega is None:
        return default_omega(sys)
    return as_frequency_grid(omega, "omega", min_size=2)


def _record(step: ComplexDStep, omega: np.ndarray, r: DKIterate) -> MusynIteration:
    fit_next = r.fits[0][1] if r.fits else None
    return MusynIteration(
        iteration=r.iteration,
        gamma=r.gamma,
        mu_peak=r.mu_peak,
        mu_peak_omega=float(omega[int(np.argmax(r.analysis.upper))]),
        d_orders=step.orders(r.fit_used),
        fit_peak=None if fit_next is None else fit_next.scaled_peak,
        controller_order=int(r.K.nstates),
        time_k=r.time_k,
        time_mu=r.time_mu,
        time_fit=r.time_fit,
    )


@one_blas_thread()  # many small Schur forms and norms: a second BLAS thread only spins
def musyn(
    P,
    nmeas: int | None = None,
    ncont: int | None = None,
    blk=None,
    omega: np.ndarray | None = None,
    *,
    max_iter: int = 10,
    tol: float = 5e-3,
    patience: int = 3,
    d_order: int | Sequence[int] | str = "auto",
    max_d_order: int = 4,
    auto_tol: float = 0.03,
    initial_d: DScaleFit | None = None,
    synthesis: Callable | None = None,
    gamma_tol: float = 1e-3,
    progress: Callable[[MusynIteration], None] | None = None,
) -> MusynResult:
    """μ-synthesis by D-K iteration (complex D scalings).

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalised plant, inputs ``[w, u]``, outputs ``[z, y]``; for a
        GeneralizedPlant ``nmeas``, ``ncont`` and ``blk`` default to its own.
        An uncertain model goes to :func:`muarc.uncertain.musyn` instead.
    nmeas, ncont : int
        Number of measurements y and controls u (the last outputs/inputs).
    blk : list of [r, c] or BlockStructure
        All blocks, the performance block last (MATLAB ``mussv`` form); only
        complex full blocks and 1×1 scalars.
    omega : numpy.ndarray, optional
        Analysis grid (rad/s); default :func:`dk_grid`.
    max_iter : int
        Maximum number of D-K iterations (iteration 1 is the D = I design
        unless ``initial_d`` is given).
    tol, patience : float, int
        Stop when the best μ peak improved by at most ``tol`` (relative) over
        the last ``patience`` iterations.
    d_order : int, sequence of int or "auto"
        D-scale order for every block but the last, per block, or automatic
        (smallest common order whose fitted-D peak is within ``auto_tol`` of μ,
        at most ``max_d_order`` and at most ``(len(omega) - 1) // 2``).
    initial_d : DScaleFit, optional
        Warm start: D-scales for the first K-step (e.g. ``result.d_fit`` of a
        neighbouring design).
    synthesis : callable, optional
        ``synthesis(P, nmeas, ncont) -> (K, gamma)``; default
        :func:`muarc.robust.hinf.hinfsyn.hinfsyn`.
    gamma_tol : float
        Relative tolerance of the K-step's gamma bisection (default solver).
    progress : callable, optional
        Called with each :class:`MusynIteration` record.

    Returns
    -------
    MusynResult

    Raises
    ------
    PartitionError, BlockStructureError, HinfAssumptionError, MusynInputError
        For inconsistent channel counts, a blk not matching P, an
        unstabilisable/undetectable or non-finite plant, or bad options.
    RobustTypeError
        ``P`` is not a system (an uncertain model: use :func:`muarc.uncertain.musyn`).

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.robust.dk.musyn import musyn
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> r = musyn(P, 1, 1, [[1, 1], [1, 1]], omega=np.geomspace(0.1, 10.0, 10), max_iter=2)
    >>> round(r.mu_peak, 4), r.status, r.K.nstates
    (2.7323, 'max_iter', 1)
    """
    sys, nmeas, ncont, step = _complex_step(P, nmeas, ncont, blk, omega, d_order, max_d_order,
                                            auto_tol, initial_d)  # fmt: skip
    max_iter, tol, gamma_tol, patience = check_dk_options(max_iter, tol, gamma_tol, patience)
    if synthesis is not None and not callable(synthesis):
        raise MusynInputError(
            f"synthesis must be callable (P, nmeas, ncont) -> (K, gamma), found "
            f"{type(synthesis).__name__}"
        )
    w = step.omega

    def on_iteration(r: DKIterate) -> None:
        if progress is not None:
            progress(_record(step, w, r))

    run = dk_iterate(sys, nmeas, ncont, step, w, max_iter=max_iter, tol=tol, patience=patience,
                     gamma_tol=gamma_tol, synthesis=synthesis, initial=initial_d,
                     on_iteration=on_iteration)  # fmt: skip
    b = run.best
    return MusynResult(
        K=b.K,
        mu_peak=b.mu_peak,
        mu_peak_omega=float(w[int(np.argmax(b.analysis.upper))]),
        gamma=b.gamma,
        best_iteration=b.iteration,
        status=run.status,
        history=tuple(_record(step, w, r) for r in run.history),
        omega=w,
        mu_upper=b.analysis.upper,
        d_scales=np.asarray(b.analysis.data.d_scales),
        d_fit=b.fits[0][1] if b.fits else None,
        blk=step.bs.to_matlab(),
        message=run.message,
    )
