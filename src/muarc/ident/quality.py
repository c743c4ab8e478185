"""Can these data be a stage FRF, and how well does a model fit them, band by band.

:func:`check_stage_frf` refuses, with one line saying why, data that cannot be
the FRF of a motion stage (too few lines, lines not increasing, a zero
response, a response that is noise on its own line spacing, or one that does not
fall with frequency as a force-to-position response does).
:func:`fit_quality` reports the model error per band (about a decade each) in dB
and degrees, judged against the noise of the data: a band whose RMS error is
well above the noise is *poor*; a model whose error over the whole band is
several dB is *unusable*.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from muarc.ident._checks import finite_1d, same_length
from muarc.ident.errors import FitError
from muarc.ident.modal import log_error

__all__ = ["MIN_LINES", "BandError", "FitQuality", "check_stage_frf", "fit_quality", "noise_level"]

#: fewest lines a stage model is identified from (mass, damping, a mode, held-out lines)
MIN_LINES = 12
_NOISE_MAX = 0.3  # relative line-to-line scatter above which the data are noise
_DB = 20.0 / np.log(10.0)
_UNUSABLE = 0.35  # RMS complex log error over the band (3 dB and 20 deg)


def noise_level(H: np.ndarray, variance: np.ndarray) -> float:
    """Median relative standard deviation ``std(H) / |H|`` of the lines (-).

    Examples
    --------
    >>> import numpy as np
    >>> noise_level(np.full(5, 2.0), np.full(5, 0.04))
    0.1
    """
    return float(np.median(np.sqrt(np.asarray(variance, float)) / np.abs(H)))


def check_stage_frf(omega: object, H: object, variance: np.ndarray, source: str = "") -> None:
    """Raise :class:`FitError` (one line, naming why) if the data cannot be a stage FRF.

    Parameters
    ----------
    omega, H : array_like
        Lines (rad/s) and complex response.
    variance : ndarray
        Per-line variance (measured or estimated from the roughness).
    source : str
        File name for the message.

    Examples
    --------
    >>> import numpy as np
    >>> w = np.geomspace(10.0, 1e3, 5)
    >>> try:
    ...     check_stage_frf(w, 1 / (1j * w) ** 2, np.full(5, 1e-12), "x.csv")
    ... except FitError as exc:
    ...     print(exc)
    x.csv: 5 line(s) (1.592 ... 159.2 Hz) cannot identify a stage model: need at least 12
    """
    w = finite_1d("omega", omega)
    H = finite_1d("H", H, complex_ok=True)
    same_length(omega=w, H=H)
    _check_stage_frf(w, H, variance, source)


def _check_stage_frf(w: np.ndarray, H: np.ndarray, variance: np.ndarray, source: str) -> None:
    """:func:`check_stage_frf` on checked arrays (finite, 1-D, of one length)."""
    src = f"{source}: " if source else ""
    n = w.size
    if n < MIN_LINES:
        span = f" ({w[0] / (2 * np.pi):.4g} ... {w[-1] / (2 * np.pi):.4g} Hz)" if n else ""
        raise FitError(
            f"{src}{n} line(s){span} cannot identify a stage model: need at least {MIN_LINES}"
        )
    if not (w[0] > 0 and np.all(np.diff(w) > 0)):
        i = int(np.argmax(np.diff(w) <= 0)) + 1 if w[0] > 0 else 0
        raise FitError(
            f"{src}frequencies must be > 0 and strictly increasing, found {w[i] / (2 * np.pi)!r} "
            f"Hz at line {i}"
        )
    zero = np.abs(H) == 0
    if zero.any():
        raise FitError(
            f"{src}the response is 0 at {int(zero.sum())} line(s), first at "
            f"{w[int(np.argmax(zero))] / (2 * np.pi):.4g} Hz: not a measured stage FRF"
        )
    # the quietest tenth of the lines: a stage FRF noisy at its top (a dense linear grid, a
    # weak response above the modes) is still a stage FRF
    rel = float(np.percentile(np.sqrt(np.asarray(variance, float)) / np.abs(H), 10.0))
    if rel > _NOISE_MAX:
        raise FitError(
            f"{src}the FRF looks like noise: its line-to-line scatter is {100 * rel:.0f} % of "
            f"|H| on the quietest tenth of the lines (a measured stage FRF is smooth on its "
            f"line spacing: < {100 * _NOISE_MAX:.0f} %)"
        )
    k = max(2, n // 10)
    drop = _DB * (np.median(np.log(np.abs(H[:k]))) - np.median(np.log(np.abs(H[-k:]))))
    if drop < 6.0:
        raise FitError(
            f"{src}|H| does not fall with frequency: {drop:.1f} dB from the lowest to the "
            "highest tenth of the lines (a force-to-position FRF falls by 40 dB/decade "
            "above its resonances; at least 6 dB expected)"
        )


@dataclass(frozen=True)
class BandError:
    """Model error in one band: RMS and max in dB and degrees, the band's noise, verdict.

    ``noise`` is the median relative std of the band's lines; ``poor`` an RMS error
    above twice what that noise gives (and above 1 dB or 6 deg); ``noisy`` a band
    whose lines are mostly noise (median relative std > 0.3), where no fit is judged.
    """

    lo_hz: float
    hi_hz: float
    n_lines: int
    rms_db: float
    max_db: float
    rms_deg: float
    max_deg: float
    noise: float
    poor: bool
    noisy: bool


@dataclass(frozen=True)
class FitQuality:
    """Per-band errors, the noise they are judged against, and the verdict."""

    bands: tuple[BandError, ...]
    noise: float  # weighted RMS relative std of the data (-)
    rms: float  # weighted RMS complex log error over the whole band (-)
    poor: bool
    unusable: bool

    def summary(self) -> dict:
        """JSON-compatible form."""
        return {
            "noise_relative": self.noise,
            "rms_log_error": self.rms,
            "poor": self.poor,
            "unusable": self.unusable,
            "bands": [dict(b.__dict__) for b in self.bands],
        }


def _edges(f: np.ndarray, min_lines: int = 8) -> list[tuple[int, int]]:
    """Index ranges of about-a-decade bands (edges at powers of 10 Hz), each >= min_lines."""
    dec = np.floor(np.log10(f) + 1e-9)
    cuts = [0] + [int(i) for i in np.flatnonzero(np.diff(dec)) + 1] + [f.size]
    spans = [[a, b] for a, b in itertools.pairwise(cuts)]
    merged: list[list[int]] = []
    for sp in spans:
        if merged and (merged[-1][1] - merged[-1][0] < min_lines or sp[1] - sp[0] < min_lines):
            merged[-1][1] = sp[1]
        else:
            merged.append(sp)
    if len(merged) > 1 and merged[-1][1] - merged[-1][0] < min_lines:
        merged[-2][1] = merged.pop()[1]
    return [(a, b) for a, b in merged]


def fit_quality(omega: np.ndarray, H: np.ndarray, G: np.ndarray, sigma: np.ndarray) -> FitQuality:
    """Per-band error of the model response ``G`` against the data ``H`` (omega in rad/s).

    Parameters
    ----------
    omega, H, G : ndarray
        Lines (rad/s), data and model response.
    sigma : ndarray
        Relative std ``std(H)/|H|`` per line.

    Notes
    -----
    A band is poor when its RMS error (dB or deg) exceeds twice what its noise gives
    (``sigma / sqrt 2`` in each of log-magnitude and phase) and 1 dB (6 deg); the
    model is unusable when the weighted RMS complex log error over the whole band
    (weights of :func:`muarc.ident.modal.line_weights`) exceeds both 0.35 (3 dB and
    20 deg) and three times the noise, and at least half of the bands are that far
    off: an error confined to a band is a poor fit, reported, not a refusal.

    Examples
    --------
    >>> import numpy as np
    >>> w = 2 * np.pi * np.geomspace(1.0, 1000.0, 60)
    >>> q = fit_quality(w, np.ones(60), np.full(60, 1.2), np.full(60, 0.01))
    >>> len(q.bands), round(q.bands[0].rms_db, 2), q.poor, q.unusable
    (3, 1.58, True, False)
    """
    from muarc.ident.select import heldout_error, noise_floor

    w = np.asarray(omega, float)
    sg = np.asarray(sigma, float)
    e = log_error(G, H)
    f = w / (2 * np.pi)
    bands = []
    for a, b in _edges(f):
        db, deg = _DB * e.real[a:b], np.degrees(e.imag[a:b])
        rdb, rdeg = float(np.sqrt(np.mean(db**2))), float(np.sqrt(np.mean(deg**2)))
        mdb, mdeg = float(np.max(np.abs(db))), float(np.max(np.abs(deg)))
        nz = float(np.median(sg[a:b]))
        noisy = nz > _NOISE_MAX
        lim_db = max(1.0, 2.0 * _DB * nz / np.sqrt(2.0))
        lim_deg = max(6.0, 2.0 * np.degrees(nz) / np.sqrt(2.0))
        poor = not noisy and (rdb > lim_db or rdeg > lim_deg)
        bands.append(
            BandError(float(f[a]), float(f[b - 1]), b - a, rdb, mdb, rdeg, mdeg, nz, poor, noisy)
        )
    every = np.ones(w.size, bool)
    rms = heldout_error(w, H, G, every, sg)
    noise = noise_floor(w, sg)
    judged = [b for b in bands if not b.noisy]
    off = [b for b in judged if _log_rms(b) > _UNUSABLE]
    unusable = rms > max(_UNUSABLE, 3.0 * noise) and 2 * len(off) >= max(len(judged), 1)
    return FitQuality(tuple(bands), noise, rms, any(b.poor for b in bands), unusable)


def judge_identification(
    ident, lines: np.ndarray, band_errors: dict, notes: list[str]
) -> tuple[FitQuality, dict]:
    """Per-band quality of an identification's full model on the band ``lines``.

    A modal fit that is unusable is refused; a poor fit adds a line to ``notes``.

    Parameters
    ----------
    ident : DataIdentification
        The fitted identification (its ``frf`` holds the fit's variances).
    lines : ndarray of bool
        The lines of the fitted band.
    band_errors : dict
        The fit's own band errors, kept for non-modal structures.
    notes : list of str
        The identification's notes, appended to.

    Returns
    -------
    quality, band_errors : FitQuality, dict
        ``band_errors`` maps ``(lo, hi)`` (rad/s) to ``(max dB, max deg)``.

    Raises
    ------
    FitError
        A modal structure that misses the data by more than 3 dB / 20 deg RMS in a band.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> w = np.geomspace(10.0, 1000.0, 200)
    >>> H = 1 / (1j * w) ** 2
    >>> frf = SimpleNamespace(omega=w, H=H, variance=(0.01 * np.abs(H)) ** 2)
    >>> ident = SimpleNamespace(frf=frf, response=lambda s: 1 / (1j * s) ** 2, structure="stage")
    >>> q, _ = judge_identification(ident, np.ones(w.size, bool), {}, [])
    >>> q.poor
    False
    """
    w, H, var = ident.frf.omega[lines], ident.frf.H[lines], ident.frf.variance[lines]
    quality = fit_quality(w, H, ident.response(w), np.sqrt(var) / np.abs(H))
    if ident.structure == "modal":
        band_errors = {
            (b.lo_hz * 2 * np.pi, b.hi_hz * 2 * np.pi): (b.max_db, b.max_deg)
            for b in quality.bands
        }
        if quality.unusable:
            raise FitError(_unusable_message(quality, ident.choice))
    if quality.poor:
        notes.append(
            "poor fit in "
            + ", ".join(
                f"{b.lo_hz:.4g}-{b.hi_hz:.4g} Hz ({b.rms_db:.2f} dB, {b.rms_deg:.1f} deg RMS)"
                for b in quality.bands
                if b.poor
            )
        )
    return quality, band_errors


def _log_rms(b: BandError) -> float:
    """RMS complex log error of a band (magnitude in nepers and phase in radians)."""
    return float(np.hypot(b.rms_db / _DB, np.radians(b.rms_deg)))


def _unusable_message(q: FitQuality, choice) -> str:
    judged = [b for b in q.bands if not b.noisy] or list(q.bands)
    off = [b for b in judged if _log_rms(b) > _UNUSABLE]
    worst = max(judged, key=_log_rms)
    what = f"the best structure ('{choice.chosen.label}')" if choice else "the model"
    return (
        f"{what} misses the data by more than 3 dB / 20 deg RMS in {len(off)} of "
        f"{len(judged)} bands (worst {worst.lo_hz:.4g}-{worst.hi_hz:.4g} Hz: "
        f"{worst.rms_db:.1f} dB, {worst.rms_deg:.0f} deg; data noise {100 * q.noise:.1f} %): "
        "no stage model describes this FRF; check the data or use --structure rational"
    )
