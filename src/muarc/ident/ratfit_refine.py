"""Joint refinement of a product of rational factors.

After the per-factor fits of :mod:`muarc.ident.ratfit`, the stage model G1·G2·G3 is
refined as one product (:func:`refine_product`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from muarc.ident._checks import finite_1d, same_length
from muarc.ident.factors import _factor_of, _zpk_tf, fit_percent, refine_factors
from muarc.ident.ratfit import RationalFit, _weights

__all__ = ["refine_product"]


def refine_product(
    omega: np.ndarray,
    H: np.ndarray,
    fits: Sequence[RationalFit],
    *,
    variance: np.ndarray | None = None,
    weight: np.ndarray | None = None,
    band: tuple[float, float] | None = None,
) -> tuple[tuple[RationalFit, ...], float, str]:
    """Jointly refine factors so that their product fits ``H`` (weights as :func:`fit_rational`).

    Returns the refined factors (each keeps its structure and constraints),
    the weighted NRMSE fit (%) of the product and a status string.


    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s).
    H : ndarray
        Response the product should fit.
    fits : sequence of RationalFit
        Starting factors.
    variance, weight, band
        As in :func:`fit_rational`.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.ident.ratfit import fit_rational
    >>> from muarc.ident.ratfit_refine import refine_product
    >>> w = np.logspace(0, 2, 30); H = ct.tf([10.0], [1.0, 2.0, 10.0])(1j * w)
    >>> fits, fit_pct, status = refine_product(w, H, [fit_rational(w, H, 0, 2)])
    >>> len(fits), round(fit_pct, 4), status
    (1, 100.0, 'converged')
    """
    omega = finite_1d("omega", omega)
    H = finite_1d("H", H, complex_ok=True)
    same_length(omega=omega, H=H)
    return _refine_product(omega, H, fits, variance=variance, weight=weight, band=band)


def _refine_product(
    omega: np.ndarray,
    H: np.ndarray,
    fits: Sequence[RationalFit],
    *,
    variance: np.ndarray | None = None,
    weight: np.ndarray | None = None,
    band: tuple[float, float] | None = None,
) -> tuple[tuple[RationalFit, ...], float, str]:
    """:func:`refine_product` on checked ``omega`` (rad/s), ``H``: finite, 1-D, one length."""
    m = np.ones(len(omega), bool) if band is None else (omega >= band[0]) & (omega <= band[1])
    w = _weights(
        H[m],
        None if variance is None else np.asarray(variance)[m],
        None if weight is None else np.asarray(weight)[m],
    )
    facs = [_factor_of(f) for f in fits]
    xs, hist, status = refine_factors(omega[m], H[m], facs, weight=w)
    s = 1j * omega[m]
    out = []
    total = np.ones(int(m.sum()), complex)
    for fac, x, old in zip(facs, xs, fits, strict=True):
        zeros, poles, gain = fac.zpk(x)
        resp = fac.evaluate(x, s)
        total = total * resp
        out.append(
            RationalFit(
                tf=_zpk_tf(zeros, poles, gain),
                zeros=zeros,
                poles=poles,
                gain=gain,
                omega=omega[m],
                response=resp,
                fit_percent=float("nan"),
                cost_history=(*old.cost_history, *hist),
                status=status,
                spec=old.spec,
            )
        )
    return tuple(out), fit_percent(H[m], total, w), status
