"""μ-synthesis by D-K iteration (Doyle 1985; Zhou, Doyle & Glover 1996, §11.4).

Each iteration k:

1. K-step: H∞ synthesis on the D-scaled plant
   P_D = diag(D_l(s), I_y) · P · diag(D_r(s)⁻¹, I_u)
   (D = I on the first iteration unless a warm start is given);
2. μ-step: complex μ upper bound of Fl(P, K)(jω) on the grid, with the
   optimal per-frequency D-scale magnitudes d_i(ω);
3. D-fit: stable, minimum-phase D_i(s) fitted to d_i(ω)
   (:mod:`muarc.robust.dfit`), poles and zeros kept within a decade of the
   grid (:mod:`muarc.robust.musyn_dscales`), for the next K-step.  If the
   K-step fails on the D-scaled plant, D is refitted with lower orders.

Since ‖D Fl(P, K_k) D⁻¹‖∞ is what the K-step minimises, the fitted-D peak of
iteration k bounds γ of iteration k+1 from above; μ itself is not monotone, so
the controller with the lowest μ peak is kept (not the last one).

Channel convention (:mod:`muarc.robust.genplant`): inputs ``[w (Σ r_i), u]``,
outputs ``[z (Σ c_i), y]``; ``u = K y``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure, BlockStructureError
from muarc.robust.dfit import DScaleFit, fit_d_scales, fit_d_scales_auto
from muarc.robust.errors import (
    HinfAssumptionError,
    HinfInfeasibleError,
    HinfNumericalError,
    RobustError,
    RobustInputError,
)
from muarc.robust.freqresp import closed_loop_response, default_omega, freqresp_arrays
from muarc.robust.genplant import ss_arrays
from muarc.robust.mussv import mussv
from muarc.robust.musyn_dscales import clamp_d_fit
from muarc.robust.plant_check import as_controller, as_frequency_grid, as_generalized_plant

__all__ = [
    "MusynInputError",
    "MusynIteration",
    "MusynResult",
    "closed_loop_response",
    "default_omega",
    "freqresp_arrays",
    "musyn",
    "scale_plant",
]


class MusynInputError(RobustInputError):
    """Bad arguments to :func:`musyn` (grid, options, non-finite data)."""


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
        ``"converged"`` (relative μ change < tol), ``"max_iter"`` or
        ``"stalled"`` (μ rose in two consecutive iterations) or
        ``"kstep_failed"`` (the H∞ step on a D-scaled plant failed; see
        ``message``; the best earlier controller is returned).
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


def _pick_controller(cands, p_resp, omega, bs, d_fit, nmeas, ncont, sys):
    """Stabilising candidate with the lowest D-scaled peak on the grid (None if none)."""
    from muarc.robust.closed_loop import lft

    best, best_val = None, np.inf
    if d_fit is None:
        dl = np.ones((omega.size, bs.m_shape[0]))
        dr = np.ones((omega.size, bs.m_shape[1]))
    else:
        from muarc.robust.dfit import d_scale_response

        dl, dr = d_scale_response(omega, bs, d_fit.fits)
    for K, gamma in cands:
        ak = ss_arrays(K)[0]
        if not np.all(np.isfinite(ak)):
            continue
        a_cl = ss_arrays(lft(sys, K, nmeas, ncont))[0]
        if a_cl.size and np.max(np.linalg.eigvals(a_cl).real) >= 0:
            continue
        M = closed_loop_response(p_resp, freqresp_arrays(*ss_arrays(K), omega), nmeas, ncont)
        val = float(np.max(np.linalg.norm(dl[:, :, None] * M / dr[:, None, :], 2, axis=(1, 2))))
        if np.isfinite(val) and val < best_val:
            best, best_val = (K, gamma), val
    return best


def _block_diag_ss(parts: Sequence[ct.StateSpace]) -> ct.StateSpace:
    return ct.append(*parts) if len(parts) > 1 else parts[0]


def scale_plant(
    sys: ct.StateSpace, bs: BlockStructure, d_fit: DScaleFit, nmeas: int, ncont: int
) -> ct.StateSpace:
    """D-scaled plant diag(D_l, I_y) P diag(D_r⁻¹, I_u).


    Parameters
    ----------
    sys : control.StateSpace
        Generalized plant.
    bs : BlockStructure
        Block structure (performance block last).
    d_fit : DScaleFit
        Fitted D-scales.
    nmeas, ncont : int
        Number of measurements and controls.

    Returns
    -------
    control.StateSpace

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dfit import fit_d_scales
    >>> from muarc.robust.musyn import scale_plant
    >>> P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0.5, 0], [0.5, 0, 1.0], [0, 1.0, 0]])
    >>> w, blk = np.logspace(-1, 1, 5), [[1, 1], [1, 1]]
    >>> fit = fit_d_scales(w, np.c_[np.full(5, 2.0), np.ones(5)], blk, 0)
    >>> Ps = scale_plant(P, BlockStructure.from_matlab(blk), fit, 1, 1)
    >>> float(Ps.C[0, 0]), float(Ps.B[0, 0])  # D = 2 on the first output, 1/2 on the first input
    (2.0, 0.5)
    """
    one = ct.ss([], [], [], [[1.0]])
    left = [d_fit.fits[i].system for i in bs.out_index] + [one] * nmeas
    right = [d_fit.fits[i].inverse for i in bs.in_index] + [one] * ncont
    if all(f.order == 0 for f in d_fit.fits):
        gl = np.diag([float(np.real(np.asarray(s.D).ravel()[0])) for s in left])
        gr = np.diag([float(np.real(np.asarray(s.D).ravel()[0])) for s in right])
        a, b, c, d = ss_arrays(sys)
        return ct.ss(a, b @ gr, gl @ c, gl @ d @ gr)
    return ct.series(_block_diag_ss(right), sys, _block_diag_ss(left))


def _as_plant(P, nmeas, ncont, blk=None, *, stabilizable=False):
    """The plant boundary (:func:`muarc.robust.plant_check.as_generalized_plant`)."""
    pd = as_generalized_plant(P, nmeas, ncont, blk, stabilizable=stabilizable)
    return pd.sys, pd.nmeas, pd.ncont, pd.blk


#: largest D-scale order accepted (each order adds 2 states per scaled channel to K)
MAX_D_ORDER = 12


def _check_int(value, name: str, lo: int, hi: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise MusynInputError(f"{name} must be an integer >= {lo}, found {value!r}")
    if value < lo or (hi is not None and value > hi):
        rng = f"in [{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise MusynInputError(f"{name} must be an integer {rng}, found {value!r}")
    return int(value)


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


def _call_synthesis(synthesis, p_scaled, nmeas, ncont):
    out = synthesis(p_scaled, nmeas, ncont)
    if not (isinstance(out, tuple | list) and len(out) == 2):
        raise MusynInputError(
            "synthesis(P, nmeas, ncont) must return a pair (K, gamma), returned "
            f"{type(out).__name__}"
        )
    K, gamma = out
    try:
        K, _ = as_controller(K, nmeas, ncont, name="the K returned by synthesis")
        gamma = float(gamma)
    except (RobustError, TypeError, ValueError) as exc:
        raise MusynInputError(f"synthesis returned an unusable (K, gamma): {exc}") from None
    return K, gamma


def _hinf_candidates(
    sys: ct.StateSpace, nmeas: int, ncont: int, gamma_tol: float, bound: float | None = None
) -> list[tuple[ct.StateSpace, float]]:
    """K-step candidates from :func:`muarc.robust.hinfsyn.hinfsyn` (certified gammas).

    The default (own two-Riccati) solver first; SLICOT SB10FD too when it
    fails, or when its gamma exceeds ``1.02 x bound`` (``bound``: the
    D-scaled peak of the previous controller, a level known to be reachable
    up to off-grid peaks): on numerically hard D-scaled plants the two
    solvers' feasibility tests can disagree, and the better loop is picked.
    """
    from muarc.robust.hinfsyn import hinfsyn

    errors = (
        HinfAssumptionError,
        HinfInfeasibleError,
        HinfNumericalError,
        np.linalg.LinAlgError,
        ValueError,
        ArithmeticError,
    )
    out = []
    for kw in ({}, {"method": "slycot"}):
        try:
            res = hinfsyn(sys, nmeas, ncont, gamma_tol=gamma_tol, **kw)
        except errors:
            continue
        out.append((res.K, float(res.gamma)))
        if bound is None or res.gamma <= 1.02 * bound:
            break
    return out


# ----------------------------------------------------------------------------
# D-K iteration
# ----------------------------------------------------------------------------
def musyn(
    P,
    nmeas: int | None = None,
    ncont: int | None = None,
    blk=None,
    omega: np.ndarray | None = None,
    *,
    max_iter: int = 10,
    tol: float = 5e-3,
    d_order: int | Sequence[int] | str = "auto",
    max_d_order: int = 4,
    auto_tol: float = 0.03,
    initial_d: DScaleFit | None = None,
    synthesis: Callable | None = None,
    gamma_tol: float = 1e-3,
    progress: Callable[[MusynIteration], None] | None = None,
) -> MusynResult:
    """μ-synthesis by D-K iteration.

    Parameters
    ----------
    P : control.StateSpace or GeneralizedPlant
        Generalised plant, inputs ``[w, u]``, outputs ``[z, y]``; for a
        GeneralizedPlant ``nmeas``, ``ncont`` and ``blk`` default to its own.
    nmeas, ncont : int
        Number of measurements y and controls u (the last outputs/inputs).
    blk : list of [r, c] or BlockStructure
        All blocks, the performance block last (MATLAB ``mussv`` form); only
        complex full blocks and 1×1 scalars.
    omega : numpy.ndarray, optional
        Analysis grid (rad/s); default :func:`default_omega` (150 points).
    max_iter : int
        Maximum number of D-K iterations (iteration 1 is the D = I design
        unless ``initial_d`` is given); ``max_iter - 1`` D-fits at most.
    tol : float
        Stop when |μ_k − μ_{k−1}| ≤ tol·μ_{k−1}.
    d_order : int, sequence of int or "auto"
        D-scale order for every block but the last, per block, or automatic
        (smallest common order whose fitted-D peak is within ``auto_tol`` of μ,
        at most ``max_d_order`` and at most ``(len(omega) - 1) // 2``).
    initial_d : DScaleFit, optional
        Warm start: D-scales for the first K-step (e.g. ``result.d_fit`` of a
        neighbouring design).
    synthesis : callable, optional
        ``synthesis(P, nmeas, ncont) -> (K, gamma)``; default
        :func:`muarc.robust.hinfsyn.hinfsyn`.
    gamma_tol : float
        Relative tolerance of the K-step's gamma bisection (default solver).
        Tighter is not better: near-optimal H-inf controllers are badly
        conditioned, and on the distillation example 1e-4 gave a higher final
        mu (1.029) than the default 1e-3 (1.026).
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

    Notes
    -----
    An *uncertain* plant (a :class:`muarc.uncertain.USS` with ``ureal``,
    ``ucomplex`` or ``ultidyn`` atoms) is handed to
    :func:`muarc.uncertain.musyn` (D-G-K iteration; its blocks come from the
    model, so ``blk`` must be None), which returns the same ``.K``,
    ``.mu_peak`` and ``.history``.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.robust.musyn import musyn
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> r = musyn(P, 1, 1, [[1, 1], [1, 1]], omega=np.geomspace(0.1, 10.0, 10), max_iter=2)
    >>> round(r.mu_peak, 4), r.status, r.K.nstates
    (2.7323, 'converged', 1)
    """
    if hasattr(P, "_musyn_uncertain"):  # an uncertain plant: D-G-K (it binds itself)
        if blk is not None:
            raise MusynInputError(
                "blk: the blocks of an uncertain plant come from its atoms; pass blk=None"
            )
        return P._musyn_uncertain(
            nmeas, ncont, omega=omega, max_iter=max_iter, tol=tol, max_d_order=max_d_order,
            gamma_tol=gamma_tol,
        )  # fmt: skip
    if blk is not None and not isinstance(blk, BlockStructure):
        blk = BlockStructure.from_matlab(blk)
    sys, nmeas, ncont, bs = _as_plant(P, nmeas, ncont, blk, stabilizable=True)
    if bs is None:
        raise BlockStructureError("blk is required when P is a StateSpace")
    if bs.has_real or bs.has_repeated_scalar:
        raise BlockStructureError(
            "musyn supports complex full blocks and 1x1 complex scalars only, "
            f"found blk {bs.to_matlab().tolist()}"
        )
    _check_int(max_iter, "max_iter", 1)
    for name, v, lo in (("tol", tol, 0.0), ("auto_tol", auto_tol, 0.0)):
        if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
            raise MusynInputError(f"{name} must be a float >= {lo}, found {v!r}")
        if not (np.isfinite(v) and v >= lo):
            raise MusynInputError(f"{name} must be finite and >= {lo}, found {v!r}")
    if isinstance(gamma_tol, bool) or not (np.isfinite(gamma_tol) and 0 < gamma_tol < 1):
        raise MusynInputError(f"gamma_tol must be in (0, 1), found {gamma_tol!r}")
    if initial_d is not None and not isinstance(initial_d, DScaleFit):
        raise MusynInputError(
            f"initial_d must be a DScaleFit (e.g. a previous result's .d_fit) or None, "
            f"found {type(initial_d).__name__}"
        )
    if synthesis is not None and not callable(synthesis):
        raise MusynInputError(
            f"synthesis must be callable (P, nmeas, ncont) -> (K, gamma), found "
            f"{type(synthesis).__name__}"
        )
    if omega is None:
        omega = default_omega(sys)
    else:
        omega = as_frequency_grid(omega, "omega", min_size=2)
    _check_int(max_d_order, "max_d_order", 0, MAX_D_ORDER)
    # the automatic order also stays within what the grid can fit (2 n + 1 parameters)
    max_d_order = min(int(max_d_order), max((omega.size - 1) // 2, 0))
    auto = isinstance(d_order, str)
    _check_d_order(d_order, bs.nblocks, omega.size)
    if initial_d is not None and len(initial_d.fits) != bs.nblocks:
        raise MusynInputError(
            f"initial_d has {len(initial_d.fits)} D-scales, blk has {bs.nblocks} blocks"
        )

    p_resp = freqresp_arrays(*ss_arrays(sys), omega)
    d_fit = initial_d
    history: list[MusynIteration] = []
    best = None  # (mu_peak, iteration, K, gamma, mu_upper, d_scales, d_fit_next, peak_w)
    status = "max_iter"
    notes: list[str] = []
    last_fit = None  # (d_scales, weights, M) of the last mu-step, for a K-step fallback
    last_k = None  # the controller of the last iteration
    rises = 0
    for it in range(1, int(max_iter) + 1):
        t0 = time.perf_counter()
        p_scaled = sys if d_fit is None else scale_plant(sys, bs, d_fit, nmeas, ncont)
        bound = None if d_fit is None else d_fit.scaled_peak
        if synthesis is None:
            cands = _hinf_candidates(p_scaled, nmeas, ncont, gamma_tol, bound)
        else:
            cands = [_call_synthesis(synthesis, p_scaled, nmeas, ncont)]
        kstep_empty = not cands
        if last_k is not None and d_fit is not None and bound is not None:
            # the previous controller reaches ~bound on this D: a K-step that does
            # worse on the grid is not taken (D-K then stops on its best iterate)
            cands.append((last_k, float(bound)))
        picked = _pick_controller(cands, p_resp, omega, bs, d_fit, nmeas, ncont, sys)
        if (picked is None or kstep_empty) and d_fit is not None and last_fit is not None:
            # numerically hard D-scaled plant (e.g. a fitted zero far above the grid
            # next to a slow pole): lower D orders fitted to the same mu-step data
            # (also when only the previous controller is left as a candidate)
            dsc_prev, w_prev, m_prev = last_fit
            for order in range(max(d_fit.orders) - 1, -1, -1):
                d_try = fit_d_scales(omega, dsc_prev, bs, order, weights=w_prev, M=m_prev)
                d_try = clamp_d_fit(d_try, omega, bs, m_prev)
                p_try = scale_plant(sys, bs, d_try, nmeas, ncont)
                if synthesis is None:
                    cands = _hinf_candidates(p_try, nmeas, ncont, gamma_tol)
                else:
                    cands = [_call_synthesis(synthesis, p_try, nmeas, ncont)]
                got = _pick_controller(cands, p_resp, omega, bs, d_try, nmeas, ncont, sys)
                if got is not None:
                    picked = got
                    notes.append(
                        f"iteration {it}: K-step failed with D order {max(d_fit.orders)}; "
                        f"D refitted with order {order}"
                    )
                    d_fit = d_try
                    break
        if picked is None:
            if best is None:
                raise HinfInfeasibleError(
                    "no stabilising H-inf controller found for the "
                    + ("unscaled plant" if d_fit is None else "warm-start D-scaled plant")
                )
            # the D-scaled plant broke an H-inf assumption or the solver (e.g. a
            # fitted D pole near s = 0): keep the best controller so far
            status = "kstep_failed"
            notes.append(f"iteration {it}: no stabilising controller from the K-step")
            break
        K, gamma = picked
        last_k = K
        t1 = time.perf_counter()
        k_resp = freqresp_arrays(*ss_arrays(K), omega)
        M = closed_loop_response(p_resp, k_resp, nmeas, ncont)
        if not np.all(np.isfinite(M)):
            raise MusynInputError(f"iteration {it}: non-finite closed-loop frequency response")
        mu = mussv(M, bs, lower=False)
        upper = np.asarray(mu.upper, dtype=float)
        kpk = int(np.argmax(upper))
        mu_peak = float(upper[kpk])
        t2 = time.perf_counter()
        prev = history[-1].mu_peak if history else None
        done = it == max_iter
        if prev is not None and abs(mu_peak - prev) <= tol * prev:
            status, done = "converged", True
        rises = rises + 1 if prev is not None and mu_peak > prev else 0
        if rises >= 2:
            status, done = "stalled", True
        new_fit = None
        if not done or best is None or mu_peak < best[0]:
            weights = upper / mu_peak
            if auto:
                new_fit = fit_d_scales_auto(
                    omega,
                    mu.d_scales,
                    bs,
                    M,
                    upper,
                    tol=auto_tol,
                    max_order=max_d_order,
                    weights=weights,
                )
            else:
                new_fit = fit_d_scales(omega, mu.d_scales, bs, d_order, weights=weights, M=M)
            new_fit = clamp_d_fit(new_fit, omega, bs, M)
            last_fit = (np.asarray(mu.d_scales), weights, M)
        t3 = time.perf_counter()
        rec = MusynIteration(
            iteration=it,
            gamma=float(gamma),
            mu_peak=mu_peak,
            mu_peak_omega=float(omega[kpk]),
            d_orders=(0,) * bs.nblocks if d_fit is None else tuple(d_fit.orders),
            fit_peak=None if new_fit is None else new_fit.scaled_peak,
            controller_order=int(K.nstates),
            time_k=t1 - t0,
            time_mu=t2 - t1,
            time_fit=t3 - t2,
        )
        history.append(rec)
        if progress is not None:
            progress(rec)
        if best is None or mu_peak < best[0]:
            best = (
                mu_peak,
                it,
                K,
                float(gamma),
                upper,
                np.asarray(mu.d_scales),
                new_fit,
                float(omega[kpk]),
            )
        if done:
            break
        d_fit = new_fit
    mu_peak, it_best, K, gamma, upper, dsc, fit_best, w_pk = best
    return MusynResult(
        K=K,
        mu_peak=mu_peak,
        mu_peak_omega=w_pk,
        gamma=gamma,
        best_iteration=it_best,
        status=status,
        history=tuple(history),
        omega=omega,
        mu_upper=upper,
        d_scales=dsc,
        d_fit=fit_best,
        blk=bs.to_matlab(),
        message="; ".join(notes),
    )
