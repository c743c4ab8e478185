"""Data that cannot be a stage FRF are refused with one line; fit quality per band."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.ident.errors import FitError, LengthMismatchError, NonFiniteDataError
from muarc.ident.from_data import identify_from_data
from muarc.ident.quality import check_stage_frf, fit_quality
from muarc.ident.record_data import estimate_frf_variance
from muarc.io import FRFData
from tests.stage_gallery import measured

TWO_PI = 2.0 * np.pi
W = TWO_PI * np.geomspace(1.0, 1000.0, 200)
MASS = 1 / (2.0 * (1j * W) ** 2)


def _noise(n, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.standard_normal(n) + 1j * rng.standard_normal(n)) / np.sqrt(2)


def _case(name):
    w, H = W, MASS.copy()
    if name == "one line":
        return w[:1], H[:1]
    if name == "five lines":
        return w[:5], H[:5]
    if name == "flat noise":
        return w, 1e-6 * _noise(w.size)
    if name == "zero":
        H[7] = 0.0
    if name == "decreasing":
        w = w.copy()
        w[10] = w[9]
    if name == "flat":
        H = np.full(w.size, 1e-6 + 0j) * (1 + 0.01 * _noise(w.size))
    if name == "nan":
        H[3] = np.nan
    return w, H


@pytest.mark.parametrize(
    ("case", "exc", "msg"),
    [
        ("one line", FitError, "1 line(s) (1 ... 1 Hz) cannot identify a stage model: need at "
         "least 12"),
        ("five lines", FitError, "5 line(s) (1 ... 1.149 Hz) cannot identify a stage model"),
        ("flat noise", FitError, "the FRF looks like noise: its line-to-line scatter is"),
        ("zero", FitError, "the response is 0 at 1 line(s), first at 1.275 Hz"),
        ("decreasing", FitError, "frequencies must be > 0 and strictly increasing, found"),
        ("flat", FitError, "|H| does not fall with frequency: 0.0 dB from the lowest to the "
         "highest tenth of the lines"),
        ("nan", NonFiniteDataError, "H must be finite, found 1 NaN/inf sample(s), first at "
         "index 3"),
    ],
)  # fmt: skip
def test_not_a_stage_frf(case, exc, msg):
    w, H = _case(case)
    var = estimate_frf_variance(H) if H.size >= 3 and np.all(np.isfinite(H)) else np.ones(H.size)
    with pytest.raises(exc) as info:
        check_stage_frf(w, H, var, "x.csv")
    text = str(info.value)
    assert msg in text and "\n" not in text
    if exc is FitError:
        assert text.startswith("x.csv: ")


def test_length_mismatch():
    with pytest.raises(LengthMismatchError) as info:
        check_stage_frf(W, MASS[:-1], np.ones(W.size))
    assert str(info.value) == "records must have equal lengths, got omega: 200, H: 199"


def test_identify_refuses_noise_in_one_line():
    w, H = _case("flat noise")
    with pytest.raises(FitError) as info:
        identify_from_data(FRFData(w, H, source="noise.csv"), structure="auto")
    assert str(info.value).startswith("noise.csv: the FRF looks like noise")


def test_fit_quality_per_band():
    _, w, H = measured("belt_drive")
    sigma = np.full(w.size, 0.015)
    # the data against themselves: nothing poor; against a 20 % gain error: every band poor
    good = fit_quality(w, H, H * (1 + 1e-9), sigma)
    assert not good.poor and not good.unusable
    bad = fit_quality(w, H, 1.2 * H, sigma)
    assert bad.poor and all(b.poor for b in bad.bands) and not bad.unusable
    assert [round(b.rms_db, 3) for b in bad.bands] == [1.584] * len(bad.bands)
    # bands of about a decade (edges at powers of 10 Hz) cover every line once
    assert sum(b.n_lines for b in bad.bands) == w.size
    assert bad.bands[0].lo_hz == pytest.approx(w[0] / TWO_PI)
    # a wrong phase everywhere: unusable
    worse = fit_quality(w, H, -H, sigma)
    assert worse.unusable


def test_noisy_band_is_not_judged():
    w = W
    sigma = np.where(w > TWO_PI * 100, 0.8, 0.01)
    q = fit_quality(w, MASS, MASS * np.where(w > TWO_PI * 100, 3.0, 1.0), sigma)
    assert [b.noisy for b in q.bands] == [False, False, True]
    assert not q.poor and not q.unusable
