"""Identification from a user's measured data: FRF and time records in, models out.

:func:`identify_from_data` chains, on the user's own data:

1. the FRF (:class:`muarc.io.FRFData`, a ``control.FrequencyResponseData``, a
   :class:`muarc.ident.FRFEstimate`, or one estimated from a multisine time
   record by :func:`frf_from_record`); without measured variances they are
   estimated from the line-to-line roughness (:func:`estimate_frf_variance`),
   so the fit stays a weighted (approximately maximum-likelihood) one;
2. the model: the structured stage fit ``P = G1 G2 G3``
   (:func:`muarc.ident.stagefit.fit_stage_model`, any number of modes) or a
   generic rational fit (:func:`muarc.ident.ratfit.fit_rational`); split
   frequency and band are chosen from the data unless given
   (:func:`auto_split`);
3. the data-driven uncertainty weight about the nominal model, a cover of
   ``|H / P_nom - 1| + k std(H) / |P_nom|`` (MATLAB ``ucover``-like,
   :func:`muarc.ident.uncertainty.fit_uncertainty_weight`);
4. optionally the time-domain least squares of the paper's eq. 1 (mass,
   viscous and Coulomb friction, constant force) from a tracking record, with the
   fitted force-path dynamics removed from ``u`` and the arctan sharpness
   ``beta`` estimated (:func:`estimate_beta`) when not given.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import control as ct
import numpy as np

from muarc.ident._checks import check_band, check_real
from muarc.ident.errors import FitError
from muarc.ident.identification import DataIdentification
from muarc.ident.quality import judge_identification
from muarc.ident.ratfit import (
    _check_band_pair,
    _check_orders,
    _fit_rational,
    band_errors,
    fit_percent,
)
from muarc.ident.record_data import (
    line_variances,
    rigid_body_of_record,
)
from muarc.ident.select import select_structure
from muarc.ident.stage_path import stage_branch, stage_predicts_better
from muarc.ident.uncertainty import _weight_orders, identification_weight
from muarc.ident.vectfit import select_vector_fit
from muarc.io.frf import FRFData, as_frf_data
from muarc.io.records import TimeRecord
from muarc.robust.delay import pade_order

__all__ = ["MODAL_STRUCTURES", "STRUCTURES", "identify_from_data"]


def _ss(sys: ct.LTI) -> ct.StateSpace:
    from muarc.controllers.realization import cascade_realization

    return cascade_realization(sys)


#: the modal structures (muarc.ident.modal) and the two others
MODAL_STRUCTURES = ("auto", "modal", "rigid", "suspended")
STRUCTURES = (*MODAL_STRUCTURES, "stage", "rational")


def identify_from_data(
    frf: object,
    *,
    structure: str = "stage",
    n_modes: int | None = None,
    lag: bool | None = None,
    delay: bool | None = None,
    pade: int | None = None,
    high_orders: tuple[int, int] | None = (7, 8),
    band: tuple[float, float] | None = None,
    split: float | None = None,
    orders: tuple[int, int] | None = None,
    integrators: int = 0,
    weight: bool = True,
    weight_max_order: int = 4,
    k_sigma: float = 4.0,
    record: TimeRecord | None = None,
    beta: float | None = None,
    progress: Callable[[str], None] | None = None,
    spread: tuple = (),
) -> DataIdentification:
    """Identify a stage model (and its uncertainty) from measured data.

    Parameters
    ----------
    frf : FRFData, control.FrequencyResponseData, FRFEstimate, path, ...
        Measured FRF (see :func:`muarc.io.as_frf_data`), omega in rad/s.
    structure : {"stage", "auto", "modal", "rigid", "suspended", "rational"}
        ``"stage"``: the paper's ``G1 G2 G3`` (rigid body, collocated modes, lag,
        high-frequency factor); ``"modal"``: the modal model of
        :mod:`muarc.ident.modal` (free or suspended mass, collocated or
        non-collocated modes, lag, input delay) with the structure chosen on
        held-out lines (:func:`muarc.ident.select.select_structure`);
        ``"rigid"``/``"suspended"``: the same with the mass free or on a spring;
        ``"auto"``: ``"modal"``, or ``"stage"`` when its high-frequency factor
        predicts the held-out lines better; ``"rational"``: a generic rational fit.
    n_modes : int, optional
        Flexible modes (stage: default 1; modal: chosen from the data).
    lag, delay : bool, optional
        First-order actuator lag, input delay (modal: chosen when None; stage: lag
        default True, no delay).
    pade : int, optional
        Order of the Pade approximant of the delay in the design model ``nominal``
        (default: the smallest within 1 deg of the delay's phase over the band,
        :func:`muarc.robust.delay.pade_order`).
    high_orders : (int, int) or None
        Zeros and poles of the stage structure's high-frequency factor G3.
    band : (lo, hi), optional
        Fit band (rad/s); default: the whole data (stage: up to ``5 split``).
    split : float, optional
        Split frequency (rad/s) of the stage fit; default :func:`auto_split`.
    orders : (int, int), optional
        Zeros and free poles of the rational fit (Sanathanan-Koerner,
        :func:`muarc.ident.ratfit.fit_rational`); None: a vector fit whose order is
        chosen on held-out lines (:func:`muarc.ident.vectfit.select_vector_fit`).
    integrators : int
        Poles fixed at 0 in the rational fit.
    weight : bool
        Fit the data-driven multiplicative uncertainty weight.
    weight_max_order, k_sigma
        Largest order of the weight, noise margin in standard deviations.
    record : TimeRecord, optional
        Tracking record for the time-domain least squares of eq. 1.
    beta : float, optional
        Arctan sharpness (s/m); estimated from the record when None.
    progress : callable, optional
        Called with a short message after each step.
    spread : sequence of FRF
        Further measured FRFs of the same stage (other machines or positions; anything
        :func:`muarc.io.as_frf_data` reads) that the uncertainty weight also covers.

    Returns
    -------
    DataIdentification

    Raises
    ------
    FitError
        Data that cannot be a stage FRF (modal structures, see
        :func:`muarc.ident.quality.check_stage_frf`), an unusable fit, bad options.

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> s = ct.tf("s")
    >>> P = 1 / (0.5 * s**2 + 5 * s) * 4e4 * (s**2 + 20 * s + 1e5) / (1e5 * (s**2 + 30 * s + 4e4))
    >>> w = np.geomspace(5, 2000, 400)
    >>> res = identify_from_data(ct.frd(P, w), lag=False, high_orders=None, weight=False)
    >>> round(res.stage.M_fd, 3), round(res.fit_percent, 1)
    (0.5, 100.0)
    >>> res = identify_from_data(ct.frd(P, w), structure="modal", lag=False, weight=False)
    >>> res.choice.chosen.label, round(res.modal.mass, 3), round(res.modal.modes[0].omega, 1)
    ('rigid body + 1 mode', 0.5, 200.0)
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    notes: list[str] = []
    # the one input boundary: the options here, the data in as_frf_data; every step below
    # calls the kernels of the ident functions, which trust what was checked
    orders, k_sigma, weight_orders = _check_options(
        structure, orders, weight, k_sigma, weight_max_order
    )
    data = as_frf_data(frf)
    variance, var_m = line_variances(data, structure in MODAL_STRUCTURES, notes)
    req = _FitRequest(
        w=data.omega,
        H=data.H,
        variance=variance,
        var_m=var_m,
        structure=structure,
        n_modes=n_modes,
        lag=lag,
        delay=delay,
        pade=pade,
        band=band,
        split=split,
        high_orders=high_orders,
        orders=orders,
        integrators=integrators,
        notes=notes,
        say=say,
    )
    timings: dict[str, float] = {}
    with _stopwatch(timings, "fit"):
        fitted = _fit(req)
    ident = _identification(data, high_orders, fitted)
    m = (data.omega >= fitted.band[0]) & (data.omega <= fitted.band[1])
    quality, berr = judge_identification(ident, m, fitted.band_errors, notes)
    wfit = None
    if weight:
        with _stopwatch(timings, "weight"):
            wfit = identification_weight(ident, m, k_sigma, spread, weight_orders, say)
    rigid, beta_used, beta_est = None, None, False
    if record is not None:
        with _stopwatch(timings, "time_domain"):
            rigid, beta_used, beta_est = rigid_body_of_record(record, ident, beta, say)
    timings["total"] = time.perf_counter() - t0
    return replace(
        ident,
        weight=wfit,
        rigid=rigid,
        beta=beta_used,
        beta_estimated=beta_est,
        notes=tuple(notes),
        timings=timings,
        band_errors=berr,
        quality=quality,
        status="poor" if quality.poor else "ok",
    )


@contextmanager
def _stopwatch(timings: dict[str, float], key: str) -> Iterator[None]:
    """Record the wall time of the ``with`` body in ``timings[key]`` (s)."""
    t = time.perf_counter()
    yield
    timings[key] = time.perf_counter() - t


def _check_options(structure, orders, weight, k_sigma, max_order):
    """The options that the fit and the weight use, checked before any work:
    ``(orders as ints or None, k_sigma, the weight orders to try or None)``."""
    if structure not in STRUCTURES:
        raise FitError(f"structure must be one of {STRUCTURES}, got {structure!r}")
    if structure == "rational" and orders is not None:
        nz, npl = (int(o) for o in orders)
        orders = _check_orders(nz, npl)
    if not weight:
        return orders, k_sigma, None
    k_sigma = check_real("k_sigma", k_sigma, FitError, lo=0.0, lo_open=False)
    return orders, k_sigma, _weight_orders(max_order)


def _identification(data: FRFData, high_orders, fitted: _Fitted) -> DataIdentification:
    """The identification of the fitted model, before its judgement, weight and time-domain LS."""
    structure, band, parts = fitted.structure, fitted.band, fitted.parts
    return DataIdentification(
        frf=FRFData(
            data.omega,
            data.H,
            variance=fitted.variance,
            coherence=data.coherence,
            source=data.source,
        ),
        variance_estimated=data.variance is None,
        structure=structure,
        nominal=fitted.nominal,
        full=fitted.full,
        high=parts["high"],
        stage=parts["stage"],
        rational=parts["rational"],
        weight=None,
        band=(float(band[0]), float(band[1])),
        split=None if structure != "stage" or high_orders is None else float(fitted.split),
        resonances=tuple(parts["resonances"]),
        fit_percent=float(fitted.fit_percent),
        band_errors=fitted.band_errors,
        rigid=None,
        beta=None,
        beta_estimated=False,
        modal=parts["modal"],
        choice=parts["choice"],
        pade_order=parts["pade_order"],
        vector=parts["vector"],
    )


@dataclass(frozen=True)
class _Fitted:
    """The model :func:`_fit` found: structure, line variances, band and split (rad/s), the
    nominal and full systems, fit (%), band errors and the pieces (``parts``) it is made of."""

    structure: str
    variance: np.ndarray
    band: tuple[float, float]
    split: float | None
    nominal: ct.StateSpace
    full: ct.StateSpace
    fit_percent: float
    band_errors: dict
    parts: dict


@dataclass(frozen=True)
class _FitRequest:
    """What :func:`_fit` needs: the data (omega in rad/s), the structure and its options.

    ``notes`` collects the remarks for the report; ``say`` reports progress.
    """

    w: np.ndarray
    H: np.ndarray
    variance: np.ndarray
    var_m: np.ndarray
    structure: str
    n_modes: int | None
    lag: bool | None
    delay: bool | None
    pade: int | None
    band: tuple[float, float] | None
    split: float | None
    high_orders: tuple[int, int] | None
    orders: tuple[int, int] | None
    integrators: int
    notes: list[str]
    say: Callable[[str], None]


def _fit(req: _FitRequest) -> _Fitted:
    """The model of ``structure`` on the data: modal (chosen), stage or rational.

    ``parts`` of the result holds the fitted pieces for :class:`DataIdentification`.
    """
    w, H, variance, structure, band = req.w, req.H, req.variance, req.structure, req.band
    split, n_modes, lag, say = req.split, req.n_modes, req.lag, req.say
    parts: dict = {
        "stage": None,
        "rational": None,
        "high": None,
        "modal": None,
        "choice": None,
        "pade_order": 0,
        "resonances": (),
        "vector": None,
    }
    if structure in MODAL_STRUCTURES:
        structure, band, choice = _choose_modal(req)
        m = (w >= band[0]) & (w <= band[1]) if band is not None else None
    if structure in MODAL_STRUCTURES:
        structure, variance = "modal", req.var_m
        mod = choice.model
        po = (
            pade_order(mod.delay, band[1]) if req.pade is None else int(req.pade) * (mod.delay > 0)
        )
        nominal = full = mod.system(pade=po)
        parts.update(modal=mod, choice=choice, pade_order=po, resonances=choice.resonances.peaks)
        Gm = mod.response(w[m])
        fitp = fit_percent(H[m], Gm, 1.0 / np.sqrt(variance[m]))
        berr = {}
    elif structure == "stage":
        nm = 1 if n_modes is None else n_modes
        lag = True if lag is None else lag
        band, split, nominal, full, fitp, berr, st_parts = stage_branch(
            w, H, variance, nm, lag, req.high_orders, band, split, say
        )
        parts.update(st_parts)
    else:
        band = _band_or_all(band, w)
        nominal, fitp, berr, fitted = _rational_branch(
            w, H, variance, band, req.orders, req.integrators, say
        )
        full = nominal
        parts.update(fitted)
    return _Fitted(structure, variance, band, split, nominal, full, fitp, berr, parts)


def _choose_modal(req: _FitRequest):
    """The modal structure chosen on held-out lines; with ``auto``, the paper's stage
    structure instead when it predicts them better.  Returns (structure, band, choice)."""
    w, H, var_m, structure, band = req.w, req.H, req.var_m, req.structure, req.band
    n_modes, lag, high_orders, say = req.n_modes, req.lag, req.high_orders, req.say
    band = _band_or_all(band, w)
    m = (w >= band[0]) & (w <= band[1])
    sigma = np.sqrt(var_m) / np.abs(H)
    choice = select_structure(
        w[m],
        H[m],
        n_modes=n_modes,
        lag=lag,
        delay=req.delay,
        sigma=sigma[m],
        suspended={"rigid": False, "suspended": True}.get(structure),
    )
    say(f"structure chosen: {choice.reason}")
    if structure == "auto" and high_orders is not None and band == (float(w[0]), float(w[-1])):
        msgs: list[str] = []
        if stage_predicts_better(
            w, H, var_m, choice, n_modes, lag, high_orders, lambda t: (msgs.append(t), say(t))
        ):
            why = msgs[-1].split(": ", 1)[1].removesuffix(": chosen")
            req.notes.append(
                "structure: the paper's rigid body + mode(s) + lag + "
                f"high-frequency factor G1 G2 G3: {why}"
            )
            return "stage", None, choice
    return structure, band, choice


def _rational_branch(w, H, variance, band, orders, integrators, say):
    """Vector fit (order chosen on held-out lines) or, with ``orders``, the SK rational fit."""
    m = (w >= band[0]) & (w <= band[1])
    if orders is None:
        vf = select_vector_fit(w[m], H[m], sigma=np.sqrt(variance[m]) / np.abs(H[m]))
        fitp = fit_percent(H[m], vf.response(w[m]), 1.0 / np.sqrt(variance[m]))
        say(
            f"vector fit: order {vf.order} chosen on held-out lines (error "
            f"{100 * vf.heldout:.2f} %; orders tried 1 ... {vf.orders[-1][0]})"
        )
        berr = band_errors(w[m], H[m], vf.response(w[m]), (band,))
        return vf.system(), fitp, berr, {"vector": vf}
    nz, npl = orders  # checked by _check_options
    # the SK fit's band is also finite at its top (the vector fit takes an open band)
    rational = _fit_rational(
        w,
        H,
        nz,
        npl,
        variance=variance,
        band=_check_band_pair(band),
        fixed_poles=(0.0,) * int(integrators),
    )
    say(f"rational fit ({nz} zeros, {npl} poles): {rational.fit_percent:.1f} %")
    berr = band_errors(w[m], H[m], rational(1j * w[m]), (band,))
    return _ss(rational.tf), rational.fit_percent, berr, {"rational": rational}


def _band_or_all(band, w) -> tuple[float, float]:
    band = (float(w[0]), float(w[-1])) if band is None else (float(band[0]), float(band[1]))
    check_band(band, w)
    return band
