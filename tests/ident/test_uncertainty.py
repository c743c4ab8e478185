"""Data-driven uncertainty weight: cover, stability, minimum phase, order choice, bad input."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.ident import FitError, error_bound, fit_uncertainty_weight
from muarc.studies.chen2013 import paper


def _resp(sys, w):
    return np.asarray(ct.frequency_response(sys, w).complex).reshape(-1)


def test_model_based_cover_of_paper_g3():
    # the paper's error of the nominal G1 G2 is |G3 - 1| (eq. 19 doubles it by hand)
    w = np.geomspace(10, 2e4, 600)
    g12 = paper.G1() * paper.G2()
    bound = error_bound(_resp(g12 * paper.G3(), w), _resp(g12, w))
    np.testing.assert_allclose(bound, np.abs(_resp(paper.G3(), w) - 1), rtol=1e-6)
    W = fit_uncertainty_weight(w, bound, max_order=4)
    assert np.all(W.magnitude(w) >= bound)
    assert W.margin_db >= 0
    assert np.all(W.tf.poles().real < 0) and np.all(W.tf.zeros().real < 0)
    assert 1 <= W.order <= 4 and len(W.history) == 4
    # tighter than the paper's hand-made 2 (G3 - 1) on average
    paper_excess = np.mean(20 * np.log10(np.abs(_resp(paper.weights()["wunc"], w)) / bound))
    assert W.mean_excess_db < paper_excess


def test_noise_margin_and_kinds():
    H = np.array([1.1, 2.0 + 0j])
    nom = np.array([1.0, 1.0 + 0j])
    var = np.array([0.01, 0.04])
    np.testing.assert_allclose(error_bound(H, nom), [0.1, 1.0])
    np.testing.assert_allclose(error_bound(H, nom, variance=var, k_sigma=2), [0.3, 1.4])
    np.testing.assert_allclose(error_bound(H, 2 * nom, kind="additive"), [0.9, 0.0])
    np.testing.assert_allclose(
        error_bound(H, nom, kind="input"), error_bound(H, nom, kind="output")
    )


@pytest.mark.parametrize(
    ("call", "exc", "match"),
    [
        (lambda: error_bound(np.ones(2), np.ones(2), kind="inverse"), FitError, "kind must be"),
        (lambda: error_bound(np.ones(2), np.ones(3)), ValueError, "equal lengths"),
        (
            lambda: fit_uncertainty_weight(np.ones(3), np.array([1, 0, 1.0])),
            FitError,
            "bound must be > 0",
        ),
        (
            lambda: fit_uncertainty_weight(np.array([0, 1, 2.0]), np.ones(3)),
            FitError,
            "omega must be > 0",
        ),
        (
            lambda: fit_uncertainty_weight(np.ones(3), np.r_[1, np.inf, 1]),
            ValueError,
            "bound must be finite",
        ),
    ],
)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    order=st.integers(0, 3),
)
def test_property_weight_always_covers(seed, order):
    rng = np.random.default_rng(seed)
    w = np.geomspace(1, 1e4, 200)
    bound = np.exp(rng.normal(size=200).cumsum() * 0.2) * rng.uniform(0.01, 10)
    W = fit_uncertainty_weight(w, bound, order=order)
    assert np.all(W.magnitude(w) >= bound * (1 - 1e-9))
    if order:
        assert np.all(W.tf.poles().real < 0) and np.all(W.tf.zeros().real < 0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: error_bound(np.ones(3), np.r_[1.0, 0.0, 1.0]), "nominal is zero at 1 line"),
        (lambda: error_bound(np.ones(3), np.zeros(3)), "nominal is zero at 3 line"),
        (lambda: error_bound(np.ones(2), np.ones(2), variance=[1.0, -1.0]), "variance must be"),
        (lambda: error_bound(np.ones(2), np.ones(2), k_sigma=np.nan), "k_sigma must be"),
        (lambda: error_bound(np.ones(2), np.ones(2), k_sigma=-1.0), "k_sigma must be"),
        (lambda: fit_uncertainty_weight(np.ones(3), np.ones(3), max_order=0), "max_order"),
        (lambda: fit_uncertainty_weight(np.ones(3), np.ones(3), order=1.5), "order must be"),
        (lambda: fit_uncertainty_weight(np.ones(3), np.ones(3), n_bins=0), "n_bins"),
        (lambda: fit_uncertainty_weight(np.ones(3), np.ones(3), penalty=0.0), "penalty"),
        (lambda: fit_uncertainty_weight(np.ones(3), np.ones(3), hold_below=0.5), "hold_below"),
    ],
)
def test_bad_arguments_name_the_argument(call, match):
    # issue #11 item 9: a zero nominal returned NaN; each row names the argument
    from muarc.errors import MuarcError

    with pytest.raises(FitError, match=match) as info:
        call()
    assert isinstance(info.value, MuarcError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(("order", "rises_unheld"), [(2, True), (3, True), (4, False)])
def test_weight_is_held_below_the_lowest_line(order, rises_unheld):
    # a noisy bound, flat over the low lines, rising above 2 kHz: fitted on the grid
    # alone, orders 2 and 3 rise 20-30x towards 0 rad/s where no line was measured
    rng = np.random.default_rng(0)
    w = np.geomspace(12.0, 1.1e4, 300)
    b = 0.1 * np.sqrt(1 + (w / 2000) ** 2) * (1 + 0.15 * rng.standard_normal(w.size) ** 2)
    held = fit_uncertainty_weight(w, b, order=order)
    low = float(np.max(b[w < 2 * w[0]]))
    assert abs(held.tf(0j)) <= 1.5 * low
    assert np.all(np.abs(_resp(held.tf, w)) >= b * (1 - 1e-9))
    grid_only = fit_uncertainty_weight(w, b, order=order, hold_below=1.0)
    assert (abs(grid_only.tf(0j)) > 3 * low) == rises_unheld


def test_zero_nominal_is_fine_for_the_additive_bound():
    b = error_bound(np.array([1.0, 2.0]), np.zeros(2), kind="additive", variance=[0.0, 1.0])
    np.testing.assert_allclose(b, [1.0, 6.0])
