"""Band-weighted rational fit of a frequency response (structured, stable).

Model (one *factor*)::

    F(s) = K * prod_i Z_i(s/w0) / prod_j P_j(s/w0) * prod_m 1/(s - p_m)

with first- and second-order sections in the scaled variable ``s/w0``,
optional fixed poles ``p_m`` (e.g. the rigid-body integrator at 0) and an
optional known factor multiplying the model (e.g. already-fitted dynamics).

1. Linear start: Levy's linearised least squares, then Sanathanan-Koerner
   (SK) iterations ``min sum |w (N - T D) / D_prev|^2`` (D monic), unstable
   poles reflected into the left half plane after every iteration.
2. Nonlinear least squares on ``w (F - H)`` with the sections as
   parameters.  A second-order section ``s^2 + b s + c`` with ``b, c > 0``
   is Hurwitz (real or complex pair), so stability is enforced by
   parametrising ``b = e^beta, c = e^gamma``; the same trick gives minimum
   phase zeros when asked.  With ``w = 1/std(H)`` this is the
   frequency-domain maximum-likelihood (output-error) estimate; without
   variances the default weight ``1/|H|`` fits relative (log-like) errors.

Several factors can be refined jointly (:func:`refine_factors`), which is
how the paper's two-range approach (rigid body + fundamental mode below
~1000 rad/s, high-frequency factor above) is finished.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.ident._checks import check_int, check_real, finite_1d, same_length
from muarc.ident.errors import FitError
from muarc.ident.factors import (
    FactorSpec,
    _Factor,
    _zpk_tf,
    fit_percent,
    refine_factors,
)

__all__ = [
    "FactorSpec",
    "RationalFit",
    "band_errors",
    "fit_rational",
    "fit_percent",
]


def band_errors(
    omega: np.ndarray,
    H: np.ndarray,
    H_model: np.ndarray,
    bands: Sequence[tuple[float, float]],
) -> dict[tuple[float, float], tuple[float, float]]:
    """Per band ``[lo, hi]`` (rad/s): max ``|20 log10 |H_model/H||`` (dB) and max phase error.

    Returns ``{(lo, hi): (max_db, max_deg)}`` (NaN for an empty band).


    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s).
    H, H_model : ndarray
        Measured and model responses (same units).
    bands : sequence of (float, float)
        Bands ``(lo, hi)`` (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.ident.ratfit import band_errors
    >>> w = np.array([1.0, 10.0, 100.0]); H = 1 / (1j * w)
    >>> db, deg = band_errors(w, H, 1.1 * H, [(1.0, 10.0)])[(1.0, 10.0)]
    >>> round(db, 4), round(deg, 4)
    (0.8279, 0.0)
    """
    out = {}
    ratio = np.asarray(H_model) / np.asarray(H)
    for lo, hi in bands:
        m = (omega >= lo) & (omega <= hi)
        if not m.any():
            out[(lo, hi)] = (float("nan"), float("nan"))
            continue
        out[(lo, hi)] = (
            float(np.max(np.abs(20 * np.log10(np.abs(ratio[m]))))),
            float(np.max(np.abs(np.angle(ratio[m], deg=True)))),
        )
    return out


@dataclass(frozen=True)
class RationalFit:
    """Result of a rational fit.

    Attributes
    ----------
    tf : control.TransferFunction
        The fitted factor (fixed poles included, the known factor excluded).
    zeros, poles : ndarray
        Its zeros and poles (rad/s).
    gain : float
        ``K`` of ``K prod(s - z) / prod(s - p)``.
    omega : ndarray
        Frequencies used (rad/s).
    response : ndarray
        Model response at ``omega`` (including the known factor).
    fit_percent : float
        Weighted NRMSE fit (%), see :func:`fit_percent`.
    cost_history : tuple of float
        Weighted cost after each SK iteration, then after the refinement.
    status : str
        ``"converged"`` or a short reason.
    """

    tf: ct.TransferFunction
    zeros: np.ndarray
    poles: np.ndarray
    gain: float
    omega: np.ndarray
    response: np.ndarray
    fit_percent: float
    cost_history: tuple[float, ...]
    status: str
    spec: FactorSpec

    def __call__(self, s: np.ndarray) -> np.ndarray:
        """Factor response at complex ``s`` (evaluated from zeros/poles, well conditioned)."""
        s = np.asarray(s, complex)
        val = np.full(s.shape, self.gain, complex)
        for z in self.zeros:
            val = val * (s - z)
        for p in self.poles:
            val = val / (s - p)
        return val.real if np.isrealobj(s) else val


def _weights(H: np.ndarray, variance: np.ndarray | None, weight: np.ndarray | None) -> np.ndarray:
    """Per-line weight ``1/std`` (variance given) or ``1/|H|``, times ``weight``."""
    if variance is not None:
        v = np.asarray(variance, float)
        bad = ~(v > 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise FitError(
                "variance must be > 0 at every line (weights 1/std), "
                f"got {float(v[i])!r} at index {i}"
            )
        w = 1.0 / np.sqrt(v)
    else:
        aH = np.abs(H)
        zero = aH == 0
        if zero.all():
            raise FitError("H is zero at every line: there is nothing to fit")
        if zero.any():
            i = int(np.flatnonzero(zero)[0])
            raise FitError(
                f"H is zero at {int(zero.sum())} line(s), first at index {i}: the default "
                "weight 1/|H| is undefined there; give variance (weights 1/std)"
            )
        w = 1.0 / aH
    if weight is not None:
        w = w * weight
    if not np.all(np.isfinite(w)):
        raise FitError("the line weights overflow: rescale H, variance or weight")
    return w


def _sk(
    q: np.ndarray, T: np.ndarray, w: np.ndarray, nz: int, np_: int, iters: int, stable: bool
) -> tuple[np.ndarray, np.ndarray, float, list[float]]:
    """Levy + SK iterations on ``T ~ N(q)/D(q)`` (D monic); roots in ``q``."""
    dprev = np.ones_like(q)
    hist = []
    vn = np.vander(q, nz + 1, increasing=True)
    vd = np.vander(q, np_ + 1, increasing=True)
    num, den = np.zeros(nz + 1), np.zeros(np_ + 1)
    best = (np.inf, num, den)
    for _ in range(max(1, iters)):
        ww = w / dprev
        A = np.hstack([ww[:, None] * vn, -(ww * T)[:, None] * vd[:, :np_]])
        b = ww * T * vd[:, np_]
        Ar = np.vstack([A.real, A.imag])
        br = np.concatenate([b.real, b.imag])
        scale = np.linalg.norm(Ar, axis=0)
        scale[scale == 0] = 1.0
        # normal equations of the column-scaled problem: tall LAPACK solvers are slow under
        # thread oversubscription, and the (scaled) linear start needs no more accuracy
        As = Ar / scale
        if not (np.all(np.isfinite(As)) and np.all(np.isfinite(br))):
            # LAPACK would print "DLASCL parameter number 4 had an illegal value" and fail
            raise FitError(
                f"the linear (Levy/SK) start overflows for n_zeros={nz}, n_poles={np_}: "
                "lower the orders or narrow the band"
            )
        try:
            sol = np.linalg.lstsq(As.T @ As, As.T @ br, rcond=None)[0] / scale
        except np.linalg.LinAlgError as exc:
            raise FitError(f"the linear (Levy/SK) start failed: {exc}") from None
        num = sol[: nz + 1]
        den = np.concatenate([sol[nz + 1 :], [1.0]])
        proots = np.roots(den[::-1])
        if stable and np.any(proots.real > 0):
            proots = np.where(proots.real > 0, -np.conj(proots), proots)
            den = np.real(np.poly(proots))[::-1]
        dprev = np.polyval(den[::-1], q)
        hist.append(float(np.linalg.norm(w * (np.polyval(num[::-1], q) / dprev - T))))
        if hist[-1] < best[0]:
            best = (hist[-1], num, den)
    _, num, den = best  # SK is not monotone: keep the best iterate
    zroots = np.roots(num[::-1]) if nz > 0 else np.zeros(0)
    lead = num[-1] if nz > 0 else num[0]
    return zroots, np.roots(den[::-1]), float(lead), hist


def fit_rational(
    omega: np.ndarray,
    H: np.ndarray,
    n_zeros: int,
    n_poles: int,
    *,
    variance: np.ndarray | None = None,
    weight: np.ndarray | None = None,
    band: tuple[float, float] | None = None,
    fixed_poles: Sequence[float] = (),
    known: np.ndarray | None = None,
    dc_gain: float | None = None,
    minimum_phase: bool = False,
    sk_iterations: int = 20,
    refine: bool = True,
    w0: float | None = None,
) -> RationalFit:
    """Fit ``H(jw) ~ known(jw) F(jw)`` with a stable rational factor ``F``.

    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s), > 0.
    H : ndarray
        Complex frequency response at ``omega``.
    n_zeros, n_poles : int
        Free zeros and poles of ``F`` (fixed poles not counted).
    variance : ndarray, optional
        Variance of ``H`` per line: weights ``1/std`` (maximum likelihood).
    weight : ndarray, optional
        Extra (band) weighting per line, multiplies the statistical weight.
    band : (lo, hi), optional
        Use only ``lo <= omega <= hi`` (rad/s).
    fixed_poles : sequence of float
        Real poles kept fixed (rad/s), e.g. ``(0.0,)`` for the integrator.
    known : ndarray, optional
        Known factor at ``omega`` (complex); the fit targets ``H / known``.
    dc_gain : float, optional
        Constrain ``F(0)``.
    minimum_phase : bool
        Keep the zeros in the left half plane.
    sk_iterations : int
        Levy (first) + SK iterations.
    refine : bool
        Finish with nonlinear least squares.
    w0 : float, optional
        Frequency scaling (default: geometric mean of the band).

    Returns
    -------
    RationalFit


    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from muarc.ident.ratfit import fit_rational
    >>> w = np.logspace(0, 2, 30); H = ct.tf([10.0], [1.0, 2.0, 10.0])(1j * w)
    >>> fit = fit_rational(w, H, n_zeros=0, n_poles=2)
    >>> np.round(fit.poles, 3).tolist(), round(fit.gain, 3), fit.status
    ([(-1+3j), (-1-3j)], 10.0, 'converged')
    """
    omega, H = _check_data(omega, H)
    n_zeros, n_poles = _check_orders(n_zeros, n_poles)
    fixed_poles = tuple(check_real("fixed_poles", p, FitError) for p in fixed_poles)
    if dc_gain is not None:
        dc_gain = check_real("dc_gain", dc_gain, FitError)
        if dc_gain == 0.0:
            raise FitError("dc_gain must be nonzero (a zero DC gain is a zero at s = 0)")
    if w0 is not None:
        w0 = check_real("w0", w0, FitError, lo=0.0, unit="rad/s")
    sk_iterations = check_int("sk_iterations", sk_iterations, 1, FitError)
    variance, weight, known, band = _check_lines(omega, H, variance, weight, known, band)
    return _fit_rational(
        omega,
        H,
        n_zeros,
        n_poles,
        variance=variance,
        weight=weight,
        band=band,
        fixed_poles=fixed_poles,
        known=known,
        dc_gain=dc_gain,
        minimum_phase=minimum_phase,
        sk_iterations=sk_iterations,
        refine=refine,
        w0=w0,
    )


def _fit_rational(
    omega: np.ndarray,
    H: np.ndarray,
    n_zeros: int,
    n_poles: int,
    *,
    variance: np.ndarray | None = None,
    weight: np.ndarray | None = None,
    band: tuple[float, float] | None = None,
    fixed_poles: tuple[float, ...] = (),
    known: np.ndarray | None = None,
    dc_gain: float | None = None,
    minimum_phase: bool = False,
    sk_iterations: int = 20,
    refine: bool = True,
    w0: float | None = None,
) -> RationalFit:
    """:func:`fit_rational` on checked inputs (the arrays finite, 1-D, of one length, omega
    > 0; the orders proper; ``band`` a float pair or None; the options as floats/ints).

    What depends on the band's lines is tested here: their count, ``known != 0``, the
    weights (``variance > 0``, ``H != 0``), the scale and the linear start.
    """
    n_par = n_zeros + n_poles + (dc_gain is None)
    orders = f"n_zeros={n_zeros}, n_poles={n_poles}{'' if dc_gain is None else ', dc_gain'}"
    data = _band_data(omega, H, variance, weight, known, band, w0, n_par, orders)
    dc_n = None if dc_gain is None else dc_gain / data.ratio
    spec_n = FactorSpec(n_zeros, n_poles, fixed_poles, dc_n, minimum_phase, data.w0)
    fac_n, hist = _linear_start(data, spec_n, sk_iterations)
    status = "converged"
    x = fac_n.x0
    if refine:
        res = refine_factors(data.om, data.Hn, [fac_n], weight=data.wn, known=data.knn)
        x, hist = res[0][0], hist + list(res[1])
        status = res[2]
    spec = FactorSpec(n_zeros, n_poles, fixed_poles, dc_gain, minimum_phase, data.w0)
    return _fit_in_units(data, spec, fac_n, x, hist, status)


def _check_data(omega, H) -> tuple[np.ndarray, np.ndarray]:
    """``omega`` (> 0, rad/s), ``H`` (complex) as finite 1-D arrays of one length."""
    omega = finite_1d("omega", omega)
    H = finite_1d("H", H, complex_ok=True)
    same_length(omega=omega, H=H)
    if np.any(omega <= 0):
        raise FitError("omega must be > 0 (rad/s)")
    return omega, H


def _check_orders(n_zeros: object, n_poles: object) -> tuple[int, int]:
    """Free zeros and poles of a proper factor as ints >= 0, else :class:`FitError`."""
    for name, val in (("n_zeros", n_zeros), ("n_poles", n_poles)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer):
            raise FitError(f"{name} must be an integer (orders must be >= 0), got {val!r}")
    n_zeros, n_poles = int(n_zeros), int(n_poles)
    if n_zeros < 0 or n_poles < 0:
        raise FitError(f"orders must be >= 0, got n_zeros={n_zeros}, n_poles={n_poles}")
    if n_zeros > n_poles + 1:  # the fixed poles count on both sides of the degree test
        raise FitError(f"improper factor: {n_zeros} zeros > {n_poles} poles + 1")
    return n_zeros, n_poles


@dataclass(frozen=True)
class _BandData:
    """The lines of the band, their weights, and the same scaled to a unit peak.

    Scale invariance: the fit of ``F_n = F c_k / c_h`` to ``Hn = H / c_h`` with the known
    factor ``knn = known / c_k`` gives ``F = F_n c_h / c_k`` (``ratio = c_h / c_k``), and
    ``wn = w c_h`` keeps the costs and the fit % unchanged: ``wn (knn F_n - Hn) = w (kn F - H)``.
    """

    om: np.ndarray
    Hm: np.ndarray
    knm: np.ndarray
    w: np.ndarray
    Hn: np.ndarray
    knn: np.ndarray
    wn: np.ndarray
    ratio: float
    w0: float


def _check_lines(omega, H, variance, weight, known, band) -> tuple:
    """The per-line arrays (finite, 1-D, the length of ``omega``; ``weight >= 0``) and the
    band as a float pair ``0 <= lo <= hi`` (rad/s) or None: ``(variance, weight, known, band)``.
    """
    var = None if variance is None else finite_1d("variance", variance)
    wt = None if weight is None else finite_1d("weight", weight)
    kn = np.ones(len(H), complex) if known is None else finite_1d("known", known, complex_ok=True)
    same_length(
        omega=omega,
        H=H,
        **({} if var is None else {"variance": var}),
        **({} if wt is None else {"weight": wt}),
        known=kn,
    )
    if wt is not None and np.any(wt < 0):
        raise FitError("weight must be >= 0 at every line")
    band = None if band is None else _check_band_pair(band)
    return var, wt, None if known is None else kn, band


def _check_band_pair(band: object) -> tuple[float, float]:
    """A fit band as floats ``0 <= lo <= hi`` (rad/s), else :class:`FitError`."""
    try:
        lo, hi = band
    except (TypeError, ValueError):
        raise FitError(f"band must be a pair (lo, hi) in rad/s, got {band!r}") from None
    lo = check_real("band[0]", lo, FitError, lo=0.0, lo_open=False, unit="rad/s")
    hi = check_real("band[1]", hi, FitError, lo=lo, lo_open=False, unit="rad/s")
    return lo, hi


def _band_data(omega, H, var, wt, known, band, w0, n_par, orders) -> _BandData:
    """The band's lines (checked arrays, ``band`` a float pair or None), their count
    against ``n_par`` parameters, weights and scale."""
    kn = np.ones(len(H), complex) if known is None else known
    m = np.ones(len(omega), bool)
    if band is not None:
        m = (omega >= band[0]) & (omega <= band[1])
    n_lines = int(m.sum())
    if n_lines < 2 * n_par:
        # two lines per free parameter: the Levy/SK start is in the monomial basis, whose
        # numerical rank stops growing long before the count of real equations is reached
        raise FitError(
            f"{n_lines} lines in the band, need >= {2 * n_par} (two per free parameter) for "
            f"{orders}"
        )
    om, Hm, knm = omega[m], H[m], kn[m]
    if np.any(knm == 0):
        raise FitError("known must be nonzero at every line of the band (the fit targets H/known)")
    w = _weights(Hm, None if var is None else var[m], None if wt is None else wt[m])
    c_h = float(np.max(np.abs(Hm)))
    c_k = float(np.max(np.abs(knm)))
    ratio = c_h / c_k
    if not (np.isfinite(ratio) and ratio > 0):
        raise FitError(f"max|H| / max|known| = {ratio:g} is not representable")
    scale0 = float(np.sqrt(om.min() * om.max())) if w0 is None else float(w0)
    return _BandData(om, Hm, knm, w, Hm / c_h, knm / c_k, w * c_h, ratio, scale0)


def _linear_start(data: _BandData, spec_n: FactorSpec, sk_iterations: int) -> tuple:
    """Levy + SK on ``T = Hn / (knn * fixed)`` (weights moved to ``T``); the factor, costs."""
    s = 1j * data.om
    fixed = np.ones_like(s)
    for p in spec_n.fixed_poles:
        fixed = fixed / (s - p)
    T = data.Hn / (data.knn * fixed)
    wT = data.wn * np.abs(data.knn * fixed)
    nz, npl, scale0 = spec_n.n_zeros, spec_n.n_poles, data.w0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        zq, pq, lead, hist = _sk(s / scale0, T, wT, nz, npl, sk_iterations, True)
    if not (np.all(np.isfinite(zq)) and np.all(np.isfinite(pq)) and np.isfinite(lead)):
        raise FitError(
            f"the linear (Levy/SK) start failed for n_zeros={nz}, n_poles={npl}: "
            "lower the orders or narrow the band"
        )
    return _Factor.from_roots(spec_n, zq * scale0, pq * scale0, lead), hist


def _fit_in_units(data: _BandData, spec: FactorSpec, fac_n: _Factor, x, hist, status):
    """The :class:`RationalFit` in the units of ``H``: the same sections, gain times ratio."""
    fac = _Factor(spec, fac_n.zf, fac_n.zs, fac_n.pf, fac_n.ps, fac_n.x0)
    x = np.array(x, dtype=float)
    if spec.dc_gain is None:
        x[-1] *= data.ratio
    with np.errstate(over="ignore", invalid="ignore"):
        resp = data.knm * fac.evaluate(x, 1j * data.om)
    if not np.all(np.isfinite(resp)):
        raise FitError(
            f"the fitted model is not finite on the grid (n_zeros={spec.n_zeros}, "
            f"n_poles={spec.n_poles}): lower the orders or narrow the band"
        )
    zeros, poles, gain = fac.zpk(x)
    fitp = fit_percent(data.Hm, resp, data.w)
    if not fitp > 0.0:
        status = f"failed: fit {fitp:.3g} % (the model is no better than zero)"
    return RationalFit(
        tf=_zpk_tf(zeros, poles, gain),
        zeros=zeros,
        poles=poles,
        gain=gain,
        omega=data.om,
        response=resp,
        fit_percent=fitp,
        cost_history=tuple(hist),
        status=status,
        spec=spec,
    )
