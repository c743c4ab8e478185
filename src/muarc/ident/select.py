"""Structure and order of a stage model chosen from the data, on held-out frequency lines.

Every ``holdout``-th line of the FRF is kept out of the fits; each candidate
structure (:class:`muarc.ident.modal.ModalStructure`: number of flexible modes,
free or suspended mass, lag, delay) is fitted to the other lines and scored by
the RMS complex logarithmic error on the held-out ones
(:func:`heldout_error`), a cross-validation estimate of the prediction error
(Hastie, Tibshirani & Friedman, *The Elements of Statistical Learning*, 2nd
ed., section 7.10).  The chosen structure is the one with the fewest parameters
whose held-out error is within ``tol`` (relative) of the best; a factor is thus
added only when it improves the prediction of lines it was not fitted to.  The
starts come from the resonances in the data
(:func:`muarc.ident.resonances.detect_resonances`): ``n`` peaks give candidates with
``n - 1``, ``n`` and ``n + 1`` modes (one peak fewer for a suspended mass, whose
own resonance is a peak).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from muarc.ident.errors import FitError
from muarc.ident.modal import (
    ModalModel,
    ModalStructure,
    fit_modal,
    line_weights,
    log_error,
)
from muarc.ident.resonances import Resonances, detect_resonances

__all__ = [
    "Candidate",
    "StructureChoice",
    "heldout_error",
    "heldout_mask",
    "noise_floor",
    "select_structure",
]

MAX_MODES = 8
ABS_TOL = 1e-3  # held-out error (0.1 %) below which candidates are not told apart


@dataclass(frozen=True)
class Candidate:
    """One scored candidate: its name, parameter count and held-out / training errors.

    Errors are RMS complex log errors (``|log(G/H)|``; 0.01 is 1 % or 0.087 dB and
    0.57 deg); ``model`` is the fit to the training lines that was scored.
    """

    label: str
    n_params: int
    heldout: float
    train: float
    structure: ModalStructure | None = None
    model: ModalModel | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class StructureChoice:
    """Result of :func:`select_structure`: the model refitted on every line and why."""

    model: ModalModel
    chosen: Candidate
    candidates: tuple[Candidate, ...]
    reason: str
    resonances: Resonances


def heldout_mask(n: int, holdout: int = 4) -> np.ndarray:
    """Lines held out for validation: every ``holdout``-th, never the first or last.

    Examples
    --------
    >>> heldout_mask(10).nonzero()[0].tolist()
    [2, 6]
    """
    m = np.zeros(n, bool)
    if holdout >= 2 and n >= 2 * holdout:
        m[holdout // 2 :: holdout] = True
        m[0] = m[-1] = False
    return m


def heldout_error(
    omega: np.ndarray,
    H: np.ndarray,
    G: np.ndarray,
    mask: np.ndarray,
    sigma: np.ndarray | None = None,
) -> float:
    """Weighted RMS complex log error of the model response ``G`` on the lines ``mask``.

    The weights of the fit (:func:`muarc.ident.modal.line_weights`): each line's
    share of ``log omega`` (a dense linear grid does not let the top decade
    dominate) over its relative std ``sigma`` when given (noisy lines count for
    little).  With ``G`` the data's noise-free response this is about the noise level
    (:func:`noise_floor`).

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(1.0, 100.0, 9)
    >>> round(heldout_error(w, np.ones(9), np.full(9, 1.01), np.ones(9, bool)), 5)
    0.00995
    """
    d = line_weights(np.asarray(omega, float), sigma)[mask] ** 2
    e = np.abs(log_error(np.asarray(G)[mask], np.asarray(H)[mask])) ** 2
    return float(np.sqrt(np.sum(d * e) / np.sum(d)))


def noise_floor(omega: np.ndarray, sigma: np.ndarray) -> float:
    """The held-out error a perfect model would have: the weighted RMS of ``sigma``.

    Examples
    --------
    >>> import numpy as np
    >>> round(noise_floor(np.geomspace(1.0, 100.0, 9), np.full(9, 0.015)), 4)
    0.015
    """
    d = line_weights(np.asarray(omega, float), sigma) ** 2
    return float(np.sqrt(np.sum(d * np.asarray(sigma, float) ** 2) / np.sum(d)))


def _score(w, H, st, train, res, sigma):
    m = fit_modal(w, H, st, train=train, resonances=res, sigma=sigma)
    G = m.response(w)
    return Candidate(
        st.label,
        st.n_params,
        heldout_error(w, H, G, ~train, sigma),
        heldout_error(w, H, G, train, sigma),
        st,
        m,
    )


def _pick(cands: list[Candidate], tol: float) -> Candidate:
    """The fewest parameters among the candidates within ``tol`` of the best held-out error.

    An absolute 0.1 % (far below any measured FRF's noise) is added, so that on exact
    data the differences of rounding do not choose.
    """
    best = min(c.heldout for c in cands)
    ok = [c for c in cands if c.heldout <= best * (1.0 + tol) + ABS_TOL]
    return min(ok, key=lambda c: (c.n_params, c.heldout))


def select_structure(
    omega: np.ndarray,
    H: np.ndarray,
    *,
    n_modes: int | None = None,
    suspended: bool | None = None,
    lag: bool | None = None,
    delay: bool | None = None,
    holdout: int = 4,
    tol: float = 0.05,
    sigma: np.ndarray | None = None,
) -> StructureChoice:
    """Choose and fit the modal structure of a stage FRF (options fix a part of it).

    Parameters
    ----------
    omega, H : ndarray
        Lines (rad/s, increasing) and response (m per input unit).
    n_modes : int, optional
        Number of flexible modes (default: from the resonances, chosen on held-out lines).
    suspended, lag, delay : bool, optional
        Fix the spring to ground, the actuator lag, the input delay (default: chosen).
    holdout : int
        Every ``holdout``-th line is held out for the choice.
    tol : float
        Relative held-out error within which the candidate with fewer parameters wins.
    sigma : ndarray, optional
        Relative std ``std(H)/|H|`` per line: weights of the fits and of the scores.

    Returns
    -------
    StructureChoice

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(10.0, 1e4, 400)
    >>> s = 1j * w
    >>> H = 1 / (2.0 * s**2 + 4.0 * s) + 0.2 / (s**2 + 2 * 0.01 * 1000 * s + 1000**2)
    >>> ch = select_structure(w, H * (1 + 0.01 * np.cos(7 * np.arange(400))), lag=False)
    >>> ch.chosen.label, len(ch.candidates)  # modes, suspension and delay chosen; no lag
    ('rigid body + 1 mode', 7)
    """
    w = np.asarray(omega, float)
    H = np.asarray(H, complex)
    res = detect_resonances(w, H, sigma=sigma)
    hold = heldout_mask(w.size, holdout)
    if not hold.any():
        raise FitError(
            f"{w.size} line(s) are too few to choose a structure on held-out lines "
            f"(need >= {2 * holdout})"
        )
    train = ~hold
    n_peaks = len(res.peaks)

    def n_of(susp: bool) -> int:
        return n_modes if n_modes is not None else min(max(n_peaks - int(susp), 0), MAX_MODES)

    first = []
    for susp in [suspended] if suspended is not None else [False, True]:
        st = ModalStructure(
            n_of(susp), susp, True if lag is None else lag, True if delay is None else delay
        )
        first.append(_score(w, H, st, train, res, sigma))
    susp = _pick(first, tol).structure.suspended
    n0 = n_of(susp)
    ns = [n0] if n_modes is not None else sorted({max(n0 - 1, 0), n0, min(n0 + 1, MAX_MODES)})
    lags = [lag] if lag is not None else [False, True]
    delays = [delay] if delay is not None else [False, True]
    cands = {c.label: c for c in first}
    while ns:
        for n in ns:
            for lg in lags:
                for dl in delays:
                    st = ModalStructure(n, susp, lg, dl)
                    if st.label not in cands:
                        cands[st.label] = _score(w, H, st, train, res, sigma)
        # the fewest modes tried won: try one fewer (a peak may not be a mode)
        low = _pick(list(cands.values()), tol).structure.n_modes
        ns = [low - 1] if n_modes is None and low > 0 and low == min(ns) else []
    ranked = sorted(cands.values(), key=lambda c: (c.heldout, c.n_params))
    best = ranked[0].heldout
    chosen = _pick(ranked, tol)
    model = fit_modal(w, H, chosen.structure, resonances=res, sigma=sigma)
    reason = (
        f"'{chosen.label}' ({chosen.n_params} parameters): held-out error "
        f"{100 * chosen.heldout:.2f} % on {int(hold.sum())} lines (every {holdout}th), "
        f"the fewest parameters within {100 * tol:g} % (+0.1 %) of the best of {len(ranked)} "
        f"candidates ('{ranked[0].label}', {100 * best:.2f} %); "
        f"{n_peaks} resonance(s) seen at "
        + (", ".join(f"{p / (2 * np.pi):.4g}" for p in res.peaks) or "-")
        + " Hz"
    )
    return StructureChoice(model, chosen, tuple(ranked), reason, res)
