"""Scaling steps of D-K iteration: complex D (μ upper bound) and D,G (mixed μ).

:func:`muarc.robust.dk.musyn.dk_iterate` alternates a K-step (H∞ synthesis on a
scaled plant) with one of these steps, which

1. analyse the closed loop ``M(jω) = Fl(P, K)(jω)`` on the grid (μ upper bound
   and the optimal per-frequency scalings);
2. fit rational scalings to that analysis, one or more candidates for the next
   K-step (each candidate is designed and analysed; the lowest μ is kept);
3. build the scaled plant of a candidate.

:class:`ComplexDStep` is classical D-K (Doyle 1985; Zhou, Doyle & Glover 1996,
§11.4): complex D from :func:`muarc.robust.mu.mussv.mussv`, fitted by
:mod:`muarc.robust.dk.dfit` with roots kept near the grid
(:func:`muarc.robust.dk.dscales.clamp_d_fit`), plus an over-relaxed D-step
candidate (see :meth:`ComplexDStep.fit`).  :class:`DGStep` is D-G-K for
real parameters (Young 1996, "Controller design for mixed uncertainties",
Automatica 32(8)): the analysis and the fits of :mod:`muarc.robust.dk.dgk_scaling`
and the scaled plant of :mod:`muarc.robust.dk.dgk_plant`; each K-step designs on the
D,G-scaled plant (two G fits) and on the complex-relaxation D-scaled plant, so it
never does worse than complex D-K from the same point; a candidate more than
``DGStep.dominance`` times worse than the winner is dropped from later iterations.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.dk.dfit import DScaleFit, fit_d_scales, fit_d_scales_auto, refit_d_scales
from muarc.robust.dk.dgk_plant import dg_scaled_plant
from muarc.robust.dk.dgk_scaling import DGFit, dg_analysis, fit_dg
from muarc.robust.dk.dscales import clamp_d_fit
from muarc.robust.genplant import ss_arrays
from muarc.robust.mu.lower import mixed_lower_bound, power_lower_bound
from muarc.robust.mu.mussv import mussv

__all__ = ["ComplexDStep", "DGStep", "DKAnalysis", "scale_plant"]

#: largest over-relaxed change of a D magnitude (a factor 10)
_LN_MAX_STEP = float(np.log(10.0))


@dataclass(frozen=True)
class DKAnalysis:
    """μ analysis of one closed loop on the grid.

    Attributes
    ----------
    upper : numpy.ndarray
        μ upper bound at each frequency (nw,).
    data : object
        The step's own analysis (``mussv`` result or ``DGAnalysis``), for its fits.
    """

    upper: np.ndarray
    data: Any

    @property
    def peak(self) -> float:
        """Peak of ``upper`` over the grid."""
        return float(np.max(self.upper))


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
    >>> from muarc.robust.dk.dfit import fit_d_scales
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


class ComplexDStep:
    """Complex D scalings (μ upper bound of :func:`muarc.robust.mu.mussv.mussv`, D fit).

    Parameters
    ----------
    bs : BlockStructure
        Complex blocks, performance block last.
    omega : numpy.ndarray
        Grid (rad/s).
    d_order : int, sequence of int or "auto"
        D order (all blocks but the last, or per block); "auto": the smallest
        common order whose fitted-D peak is within ``auto_tol`` of μ, at most
        ``max_d_order``.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> step = ComplexDStep(BlockStructure.from_matlab([[1, 1], [1, 1]]), np.ones(3), 0, 0, 0.0)
    >>> M = np.tile(np.array([[0.0, 4.0], [1.0, 0.0]]), (3, 1, 1))
    >>> an = step.analyse(M)
    >>> round(an.peak, 6), step.fit(an, M)[0][1].orders
    (2.0, (0, 0))
    """

    #: the previous controller reaches the fitted-D bound: it is a K-step candidate too
    keep_previous = True
    #: the best iterate's fit is returned as a warm start (``MusynResult.d_fit``)
    fit_best = True
    #: first over-relaxation factor of the ``"d+"`` candidate (2: twice the D-step)
    alpha0 = 2.0
    #: μ within this fraction of its peak: the band where the D-step is over-relaxed
    relax_band = 0.01

    def __init__(self, bs: BlockStructure, omega: np.ndarray, d_order, max_d_order: int,
                 auto_tol: float) -> None:  # fmt: skip
        self.bs, self.omega = bs, omega
        self.d_order, self.max_d_order, self.auto_tol = d_order, max_d_order, auto_tol
        self.alpha = self.alpha0

    def analyse(self, M: np.ndarray) -> DKAnalysis:
        """Complex μ upper bound and its D magnitudes at every frequency."""
        mu = mussv(M, self.bs, lower=False)
        return DKAnalysis(np.asarray(mu.upper, dtype=float), mu)

    def lower(self, an: DKAnalysis, M: np.ndarray) -> float:
        """Not computed for complex D-K (NaN)."""
        return float("nan")

    def _fit(self, d: np.ndarray, an: DKAnalysis, M: np.ndarray) -> DScaleFit:
        weights = an.upper / an.peak
        if isinstance(self.d_order, str):
            f = fit_d_scales_auto(self.omega, d, self.bs, M, an.upper, tol=self.auto_tol,
                                  max_order=self.max_d_order, weights=weights)  # fmt: skip
        else:
            f = fit_d_scales(self.omega, d, self.bs, self.d_order, weights=weights, M=M)
        return clamp_d_fit(f, self.omega, self.bs, M)

    def _relaxed(self, an: DKAnalysis, M: np.ndarray, used: DScaleFit, start: DScaleFit):
        """D for the over-relaxed magnitudes d (d / |D_used|)^(alpha - 1), the step taken
        only where μ is within ``relax_band`` of its peak (elsewhere d is loosely
        determined and a longer step there only disturbs the K-step); refined from the
        classical candidate ``start`` (same orders: data that close need no order search)."""
        d = np.asarray(an.data.d_scales, dtype=float)
        d = d / d[:, -1:]
        resp = np.abs(np.stack([f(self.omega) for f in used.fits], axis=1))
        band = self.relax_band
        near = np.clip((an.upper / an.peak - (1.0 - band)) / band, 0.0, 1.0)[:, None]
        step = (self.alpha - 1.0) * near * np.log(d / resp)
        d = d * np.exp(np.clip(step, -_LN_MAX_STEP, _LN_MAX_STEP))
        f = refit_d_scales(self.omega, d, self.bs, start, weights=an.upper / an.peak, M=M)
        return clamp_d_fit(f, self.omega, self.bs, M)

    def fit(
        self,
        an: DKAnalysis,
        M: np.ndarray,
        *,
        labels: frozenset | None = None,
        used: DScaleFit | None = None,
        label: str = "",
    ) -> list[tuple[str, DScaleFit]]:
        """Candidates for the next K-step.

        ``"d"``: D(s) fitted to the D magnitudes, weighted by μ/μ_peak (classical
        D-K); ``"d+"`` (when ``used``, the D this loop's K was designed with, is
        given): the over-relaxed step.  ``label`` is the candidate that won this
        iteration: the relaxation factor doubles after a ``"d+"`` win and halves
        (down to ``alpha0``) otherwise.  ``labels`` is not used: both candidates are
        fitted every iteration.
        """
        out = [("d", self._fit(np.asarray(an.data.d_scales), an, M))]
        if used is not None:
            grow = label == "d+"
            self.alpha = 2.0 * self.alpha if grow else max(self.alpha0, 0.5 * self.alpha)
            out.append(("d+", self._relaxed(an, M, used, out[0][1])))
        return out

    def refits(self, fit: DScaleFit, an: DKAnalysis, M: np.ndarray):
        """Lower orders fitted to the same analysis (for a K-step that failed on ``fit``)."""
        weights = an.upper / an.peak
        for order in range(max(fit.orders) - 1, -1, -1):
            f = fit_d_scales(self.omega, an.data.d_scales, self.bs, order, weights=weights, M=M)
            yield order, clamp_d_fit(f, self.omega, self.bs, M)

    def scale(self, sys: ct.StateSpace, fit: DScaleFit, nmeas: int, ncont: int) -> ct.StateSpace:
        """The D-scaled plant of :func:`scale_plant`."""
        return scale_plant(sys, self.bs, fit, nmeas, ncont)

    @staticmethod
    def bound(fit: DScaleFit | None) -> float | None:
        """σ̄(D M D⁻¹) peak of the fit on the loop it was fitted to (reachable by that K)."""
        return None if fit is None else fit.scaled_peak

    def orders(self, fit: DScaleFit | None) -> tuple[int, ...]:
        """D orders of ``fit`` (zeros for no fit)."""
        return (0,) * self.bs.nblocks if fit is None else tuple(fit.orders)


class DGStep:
    """D,G scalings for real parameter blocks (mixed μ), plus the complex-relaxation D.

    Parameters
    ----------
    bs : BlockStructure
        Blocks (real ones flagged real), performance block last.
    omega : numpy.ndarray
        Grid (rad/s).
    use_g : bool
        Fit G scalings on the real blocks (False: D only, real blocks still
        analysed with mixed μ).
    max_d_order, g_poles : int
        Largest D order; number of poles of each fitted Ĝ_i.
    rng : numpy.random.Generator
        For the lower-bound power iteration.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> bs = BlockStructure.from_matlab([[-1, 0], [1, 1]])
    >>> step = DGStep(bs, np.ones(1), True, 0, 1, np.random.default_rng(0))
    >>> round(step.analyse(np.array([[[1.0, 2.0], [0.5, 1.0]]])).peak, 4)
    2.0
    """

    keep_previous = False
    fit_best = False
    #: a candidate label > 1.25 x worse than the winner is dropped from later iterations
    dominance = 1.25

    def __init__(self, bs: BlockStructure, omega: np.ndarray, use_g: bool, max_d_order: int,
                 g_poles: int, rng: np.random.Generator) -> None:  # fmt: skip
        self.bs, self.omega, self.use_g = bs, omega, use_g
        self.max_d_order, self.g_poles, self.rng = max_d_order, g_poles, rng

    def analyse(self, M: np.ndarray) -> DKAnalysis:
        """Mixed-μ D,G upper bound (:func:`muarc.robust.dk.dgk_scaling.dg_analysis`)."""
        dga = dg_analysis(M, self.bs, use_g=self.use_g)
        return DKAnalysis(np.asarray(dga.upper, dtype=float), dga)

    def lower(self, an: DKAnalysis, M: np.ndarray, n_top: int = 6) -> float:
        """Certified lower bound at the ``n_top`` frequencies of highest upper bound."""
        idx = np.argsort(an.upper)[::-1][:n_top]
        Ms, ups = M[idx], an.upper[idx]
        lo = power_lower_bound(Ms, self.bs, self.rng, restarts=3, max_iter=80).lower
        if self.bs.has_real:
            lo2 = mixed_lower_bound(Ms, self.bs, self.rng, np.maximum(ups, 1e-12)).lower
            lo = np.maximum(lo, lo2)
        return float(np.max(lo))

    def fit(
        self,
        an: DKAnalysis,
        M: np.ndarray,
        *,
        labels: frozenset | None = None,
        used: DGFit | None = None,
        label: str = "",
    ) -> list[tuple[str, DGFit]]:
        """Candidates ``"dg"`` (least-squares G), ``"dg*"`` (G re-optimised for the fitted D)
        and ``"d"`` (complex-relaxation D); only those in ``labels`` if given (``used``
        and ``label`` are not used: no over-relaxed candidate)."""
        dga, peak, out = an.data, an.peak, []
        weights = np.clip(an.upper / peak, 1e-3, None)
        if self.bs.has_real and self.use_g:
            d_fits = None  # "dg" and "dg*" share the D fit (same data), only G differs
            for name, m_arg in (("dg", None), ("dg*", M)):
                if labels is not None and name not in labels:
                    continue
                f = fit_dg(self.omega, dga.d, dga.g, self.bs, weights, peak,
                           max_d_order=self.max_d_order, g_poles=self.g_poles,
                           M=m_arg, d_fits=d_fits)  # fmt: skip
                d_fits = f.d_fits
                out.append((name, f))
        if labels is not None and "d" not in labels:
            return out
        top = float(np.max(dga.upper_complex))
        wc = np.clip(dga.upper_complex / top, 1e-3, None)
        out.append(("d", fit_dg(self.omega, dga.d_complex, None, self.bs, wc, top,
                                max_d_order=self.max_d_order)))  # fmt: skip
        return out

    def refits(self, fit: DGFit, an: DKAnalysis, M: np.ndarray):
        """No lower-order fallback for D,G fits."""
        return iter(())

    def scale(self, sys: ct.StateSpace, fit: DGFit, nmeas: int, ncont: int) -> ct.StateSpace:
        """The D,G-scaled plant of :func:`muarc.robust.dk.dgk_plant.dg_scaled_plant`."""
        return dg_scaled_plant(sys, self.bs, fit, nmeas, ncont)

    @staticmethod
    def bound(fit: DGFit | None) -> float | None:
        """No reachable level is known for a D,G-scaled plant."""
        return None

    def orders(self, fit: DGFit | None) -> tuple[int, ...]:
        """D orders of ``fit`` (empty for no fit)."""
        return () if fit is None else fit.d_orders
