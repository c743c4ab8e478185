"""Multisine design: line sets, phases, crest factor, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.errors import MuarcError
from muarc.ident import (
    LengthMismatchError,
    MultisineDesignError,
    NonFiniteDataError,
    crest_factor,
    line_design,
    multisine,
)
from muarc.ident.errors import IdentTypeError


def test_paper_design_has_4999_lines_at_1hz():
    # paper §3: 1 ... 4999 Hz at fs = 10 kHz (5000 Hz is the Nyquist line)
    ms = multisine()
    assert ms.lines.size == 4999
    assert ms.frequencies_hz[0] == 1.0 and ms.frequencies_hz[-1] == 4999.0
    assert ms.detection_lines.size == 0


def test_spectrum_of_signal_matches_design():
    ms = multisine(n_samples=1000, f_min=10, f_max=400, phases="random",
                   rng=np.random.default_rng(3), amplitude=lambda f: 1 + f / 100)  # fmt: skip
    X = np.fft.rfft(ms.signal) * 2 / ms.n_samples
    np.testing.assert_allclose(np.abs(X[ms.lines]), ms.amplitudes, rtol=1e-10)
    np.testing.assert_allclose(np.angle(X[ms.lines] * np.exp(-1j * ms.phases)), 0, atol=1e-9)
    others = np.setdiff1d(np.arange(X.size), ms.lines)
    assert np.max(np.abs(X[others])) < 1e-12


def test_schroeder_flat_crest_factor_is_low_and_random_is_higher():
    flat = multisine(n_samples=2000, f_max=999)
    rand = multisine(n_samples=2000, f_max=999, phases="random", rng=np.random.default_rng(0))
    assert flat.crest_factor < 1.8
    assert rand.crest_factor > flat.crest_factor


def test_crest_minimisation_reduces_crest_factor_and_keeps_amplitudes():
    ms = multisine(n_samples=2000, f_max=999, phases="random", rng=np.random.default_rng(0),
                   crest_iterations=60)  # fmt: skip
    assert ms.crest_factor < 0.6 * ms.crest_history[0]
    assert ms.crest_factor == pytest.approx(min(ms.crest_history), rel=1e-9)
    X = np.fft.rfft(ms.signal) * 2 / ms.n_samples
    np.testing.assert_allclose(np.abs(X[ms.lines]), ms.amplitudes, rtol=1e-10)


def test_rms_scaling():
    ms = multisine(n_samples=1000, f_max=400, rms=2.5)
    assert ms.rms == pytest.approx(2.5, rel=1e-12)


def test_odd_and_random_odd_designs():
    exc, det = line_design(1000, 1000.0, 1, 300, "odd")
    assert np.all(exc % 2 == 1) and np.all(det % 2 == 0)
    exc, det = line_design(1000, 1000.0, 1, 300, "random-odd", group=3,
                           rng=np.random.default_rng(0))  # fmt: skip
    odd_det = det[det % 2 == 1]
    # one odd detection line per full group of 3 consecutive odd lines
    assert odd_det.size == 150 // 3
    assert np.intersect1d(exc, det).size == 0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"f_max": 5000.0}, "at or above the Nyquist"),
        ({"f_max": 6000.0}, "at or above the Nyquist"),
        ({"f_min": 0.0}, "0 < f_min <= f_max"),
        ({"f_min": 0.2, "f_max": 0.4}, "no DFT line"),
        ({"kind": "even"}, "kind must be"),
        ({"kind": "random-odd"}, "needs an rng"),
        ({"phases": "random"}, "random phases need an rng"),
        ({"phases": "zero"}, "phases must be"),
        ({"amplitude": np.ones(3)}, "one value per excited line"),
        ({"amplitude": -1.0}, "finite, >= 0"),
        ({"clip": 1.5}, "clip must be in"),
        ({"rms": -1.0}, "rms must be > 0"),
    ],
)
def test_bad_designs_raise(kwargs, match):
    with pytest.raises(MultisineDesignError, match=match):
        multisine(**kwargs)


def test_crest_factor_of_zero_signal_raises():
    with pytest.raises(MultisineDesignError, match="all-zero"):
        crest_factor(np.zeros(8))


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(16, 256),
    seed=st.integers(0, 10_000),
    iters=st.integers(0, 5),
)
def test_property_amplitudes_preserved_and_crest_at_least_one(n, seed, iters):
    rng = np.random.default_rng(seed)
    f_max = (n // 2 - 1) * 1.0
    amp = rng.uniform(0.1, 2.0, n // 2 - 1)
    ms = multisine(fs=float(n), n_samples=n, f_min=1.0, f_max=f_max, amplitude=amp,
                   phases="random", crest_iterations=iters, rng=rng)  # fmt: skip
    X = np.fft.rfft(ms.signal) * 2 / n
    np.testing.assert_allclose(np.abs(X[ms.lines]), amp, rtol=1e-8)
    assert ms.crest_factor >= 1.0 - 1e-12


@pytest.mark.parametrize(
    ("call", "exc", "match"),
    [
        (lambda: crest_factor([np.nan, 1.0]), NonFiniteDataError, "x must be finite"),
        (lambda: crest_factor([]), MultisineDesignError, "x: the crest factor needs at least"),
        (lambda: crest_factor(np.ones((2, 2))), LengthMismatchError, "x must be 1-D"),
        (lambda: multisine(n_samples=1000.5, f_max=400.0), MultisineDesignError, "n_samples"),
        (lambda: multisine(n_samples="1000", f_max=400.0), MultisineDesignError, "n_samples"),
        (lambda: multisine(fs=np.nan), MultisineDesignError, "fs must be"),
        (lambda: multisine(f_max=np.inf), MultisineDesignError, "f_max must be"),
        (lambda: multisine(rms=np.inf), MultisineDesignError, "rms must be > 0"),
        (lambda: multisine(crest_iterations=-1), MultisineDesignError, "crest_iterations"),
        (lambda: multisine(kind="random-odd", rng=3), IdentTypeError, "rng must be"),
        (
            lambda: line_design(
                100, 1e3, 1, 400, "random-odd", group=1.5, rng=np.random.default_rng(0)
            ),
            MultisineDesignError,
            "group must be an integer >= 2",
        ),
    ],
)
def test_bad_arguments_name_the_argument(call, exc, match):
    # issue #11 item 9 and its "unclear errors" rows
    with pytest.raises(exc, match=match) as info:
        call()
    assert isinstance(info.value, MuarcError)
    assert isinstance(info.value, TypeError if exc is IdentTypeError else ValueError)


def test_crest_factor_does_not_overflow_and_integral_float_sizes_work():
    x = multisine(n_samples=1000, f_max=400.0).signal
    assert crest_factor(1e300 * x) == pytest.approx(crest_factor(x), rel=1e-12)
    assert crest_factor(1e-300 * x) == pytest.approx(crest_factor(x), rel=1e-12)
    a, b = multisine(n_samples=1000.0, f_max=400.0), multisine(n_samples=1000, f_max=400.0)
    assert a.n_samples == 1000 and np.array_equal(a.signal, b.signal)
