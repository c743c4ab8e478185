"""The paper's structured stage fit ``G1 G2 G3`` inside :func:`muarc.ident.identify_from_data`.

:func:`auto_split` finds the split frequency from the collocated resonances;
``stage_branch`` runs the fit on the data; ``stage_predicts_better`` compares
it, on held-out lines, with the modal structure chosen by
:func:`muarc.ident.select.select_structure` (the ``auto`` structure).
"""

from __future__ import annotations

import control as ct
import numpy as np
from scipy.signal import find_peaks

from muarc.ident._checks import check_band
from muarc.ident.errors import FitError
from muarc.ident.select import heldout_error, heldout_mask, noise_floor
from muarc.ident.stagefit import DEFAULT_BANDS, _check_stage_options, _fit_stage_model

# stage_branch and stage_predicts_better are steps of identify_from_data, not a public face
__all__ = ["auto_split"]


def auto_split(omega: np.ndarray, H: np.ndarray, n_modes: int = 1) -> tuple[float, list[float]]:
    """Split frequency (rad/s) of the structured fit: twice the ``n_modes``-th resonance.

    Resonances are the local maxima of the rigid-body-normalised magnitude
    ``|omega^2 H|`` (flat ``1/M`` for a pure mass; running median over +-5 % in
    frequency, so dense noisy grids are smoothed and sparse log grids are not) with
    a prominence of at least 6 dB that follow an anti-resonance: a local minimum
    at least 6 dB lower within a factor 3 below in frequency (the collocated
    pattern of a stage mode, paper Fig. 2).  The rise of ``|omega^2 H|`` below the
    viscous corner ``B/M`` is not a resonance.

    Returns
    -------
    split : float
    resonances : list of float
        Every resonance found (rad/s).

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> s = ct.tf("s")
    >>> P = 1 / s**2 * 1e5 * (s**2 + 20 * s + 4e4) / (4e4 * (s**2 + 30 * s + 1e5))
    >>> w = np.geomspace(5, 5000, 400)
    >>> split, peaks = auto_split(w, ct.frd(P, w).frdata[0, 0])
    >>> round(split), [round(p) for p in peaks]
    (638, [319])
    """
    omega = np.asarray(omega, float)
    g = 20 * np.log10(np.maximum(np.abs(np.asarray(H, complex)) * omega**2, 1e-300))
    lo_i = np.searchsorted(omega, omega / 1.05, side="left")
    hi_i = np.searchsorted(omega, omega * 1.05, side="right")
    g = np.array([np.median(g[a:b]) for a, b in zip(lo_i, hi_i, strict=True)])
    idx, _ = find_peaks(g, prominence=6.0)
    peaks = []
    for i in idx:
        lo = int(np.searchsorted(omega, omega[i] / 3.0))
        if i - lo < 2:
            continue
        j = lo + int(np.argmin(g[lo:i]))
        if lo < j < i and g[i] - g[j] >= 6.0:  # an interior minimum: the anti-resonance
            peaks.append(float(omega[i]))
    if len(peaks) < max(n_modes, 1):
        raise FitError(
            f"found {len(peaks)} resonance(s) of |omega^2 H| (6 dB prominence) for "
            f"{n_modes} mode(s): give the split frequency (rad/s) explicitly"
        )
    return 2.0 * peaks[max(n_modes, 1) - 1], peaks


def stage_predicts_better(w, H, variance, choice, n_modes, lag, high_orders, say) -> bool:
    """Whether the paper's ``G1 G2 G3`` predicts held-out lines better than the modal choice.

    Both are fitted to the same training lines and compared on the held-out lines
    of the stage band (up to ``5 split``); the stage structure must be better by the
    selection tolerance (5 %), as any factor with more parameters.
    """
    import warnings

    from muarc.ident.modal import fit_modal

    sigma = np.sqrt(variance) / np.abs(H)
    noise = noise_floor(w, sigma)
    if choice.chosen.heldout <= 1.1 * noise:
        say(
            f"stage structure G1 G2 G3 not tried: '{choice.chosen.label}' predicts the "
            f"held-out lines to the noise ({100 * choice.chosen.heldout:.2f} % against "
            f"{100 * noise:.2f} %)"
        )
        return False
    hold = heldout_mask(w.size)
    train = ~hold
    nm = 1 if n_modes is None else n_modes
    try:
        # a trial: a start that overflows is one the comparison does without
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            split, _ = auto_split(w[train], H[train], nm)
            top = min(float(w[-1]), 5.0 * split)
            # the first fit's band (w[0], split) lies inside the checked lines
            nm = _check_stage_options(nm, split, float(w[0]), top, high_orders)
            st = _fit_stage_model(
                w[train],
                H[train],
                variance[train],
                split=split,
                omega_min=float(w[0]),
                omega_max=top,
                g3_orders=high_orders,
                n_modes=nm,
                lag=True if lag is None else lag,
            )
    except (FitError, np.linalg.LinAlgError):
        say("stage structure G1 G2 G3: no fit on these data (not chosen)")
        return False
    inb = w <= top
    # the choice was made on these lines, held-out mask and weights: its scored training
    # fit is the one to compare with
    mod = choice.chosen.model or fit_modal(
        w, H, choice.chosen.structure, train=train, resonances=choice.resonances, sigma=sigma
    )
    e_st = heldout_error(w[inb], H[inb], st.response(w[inb]), hold[inb], sigma[inb])
    e_mod = heldout_error(w[inb], H[inb], mod.response(w[inb]), hold[inb], sigma[inb])
    better = e_st * 1.05 < e_mod
    say(
        f"stage structure G1 G2 G3: held-out error {100 * e_st:.2f} % against "
        f"{100 * e_mod:.2f} % for '{choice.chosen.label}' up to {top:.4g} rad/s: "
        + ("chosen" if better else "not chosen")
    )
    return better


def stage_branch(w, H, variance, n_modes, lag, high_orders, band, split, say):
    """The paper's structured fit ``G1 G2 G3`` (split and band from the data unless given)."""
    resonances: tuple[float, ...] = ()
    if split is None:
        split, peaks = auto_split(w, H, n_modes) if high_orders is not None else (None, [])
        resonances = tuple(peaks)
    if band is None:
        top = w[-1] if split is None else min(w[-1], 5.0 * split)
        if split is not None and np.count_nonzero((w >= split) & (w <= top)) < 2 * sum(
            high_orders
        ):  # sparse data: use every line above the split for the high-frequency factor
            top = w[-1]
        band = (float(w[0]), float(top))
    check_band(band, w)
    resonances = tuple(r for r in resonances if r <= band[1])
    if split is not None and not band[0] < split < band[1]:
        raise FitError(
            f"the split frequency {split:.4g} rad/s must lie inside the band "
            f"({band[0]:.4g}, {band[1]:.4g}) rad/s"
        )
    if high_orders is not None:
        n_hi = int(np.count_nonzero((w >= split) & (w <= band[1])))
        if n_hi < sum(high_orders) + 1:
            raise FitError(
                f"only {n_hi} line(s) between the split {split:.4g} rad/s and the band top "
                f"{band[1]:.4g} rad/s for a high-frequency factor with {high_orders[0]} "
                f"zeros and {high_orders[1]} poles: lower the orders, widen the band, or "
                "fit without it (--no-high)"
            )
    bands = tuple(b for b in DEFAULT_BANDS if b[0] < band[1] and b[1] > band[0]) or (band,)
    split_fit = split if split is not None else 1.0
    n_modes = _check_stage_options(
        n_modes, split_fit, band[0], band[1], high_orders, with_band=True
    )
    stage = _fit_stage_model(
        w,
        H,
        variance,
        split=split_fit,
        omega_min=band[0],
        omega_max=band[1],
        g3_orders=high_orders,
        n_modes=n_modes,
        lag=lag,
        bands=bands,
    )
    from muarc.controllers.realization import zpk_realization

    # from the fitted roots (the expanded polynomials lose digits)
    nominal = zpk_realization(stage.low.zeros, stage.low.poles, stage.low.gain)
    full = nominal
    if high_orders is not None:
        hf = stage.high
        full = ct.series(nominal, zpk_realization(hf.zeros, hf.poles, hf.gain))
    high = stage.G3 if high_orders is not None else None
    fitp, berr = stage.fit_percent, stage.band_errors
    say(f"stage fit: {fitp:.1f} % over {band[0]:.4g} ... {band[1]:.4g} rad/s")
    parts = {"stage": stage, "high": high, "resonances": resonances}
    return band, split, nominal, full, fitp, berr, parts
