"""Tests of muarc.robust.dk.dfit (stable, minimum-phase D-scale fitting)."""

from __future__ import annotations

import itertools

import control as ct
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from muarc.robust.dk.dfit import (
    DFitError,
    fit_d_scales,
    fit_d_scales_auto,
    fit_magnitude,
    refit_d_scales,
    scaled_peak,
)

W = np.logspace(-1, 5, 221)


def _known_d() -> ct.TransferFunction:
    return ct.tf([3.0], [1.0]) * ct.tf([1, 10], [1, 100]) * ct.tf([1, 20, 1e4], [1, 5, 2500])


def _is_stable_minphase(f) -> bool:
    return bool(np.all(f.poles.real < 0) and np.all(f.zeros.real < 0))


def test_exact_recovery_of_order_3():
    mag = np.abs(_known_d()(1j * W))
    f = fit_magnitude(W, mag, 3)
    assert f.fit_error < 1e-8
    assert np.allclose(np.sort(np.abs(f.poles)), [50.0, 50.0, 100.0], rtol=1e-6)
    assert np.allclose(np.abs(f.system(1j * W)), mag, rtol=1e-6)


def test_higher_order_never_worse():
    mag = np.abs(_known_d()(1j * W)) * np.exp(0.05 * np.sin(np.log(W) * 3))
    errs = [fit_magnitude(W, mag, n).fit_error for n in range(5)]
    assert all(b <= a * (1 + 1e-6) for a, b in itertools.pairwise(errs))


def test_inverse_and_fast_response_match_state_space():
    mag = np.abs(_known_d()(1j * W))
    f = fit_magnitude(W, mag, 2)
    assert np.allclose(f(W), f.system(1j * W), rtol=1e-9)
    assert np.allclose(f.system(1j * W) * f.inverse(1j * W), 1.0, rtol=1e-9)
    assert np.all(np.linalg.eigvals(f.inverse.A).real < 0)


def test_cross_check_against_slicot_sb10yd():
    # SLICOT SB10YD (stable, minimum phase magnitude fit) as a second method
    slycot = pytest.importorskip("slycot")
    mag = np.abs(_known_d()(1j * W)) * np.exp(0.1 * np.sin(np.log(W) * 2))
    ours = fit_magnitude(W, mag, 2)
    _, a, b, c, d = slycot.sb10yd(0, 1, W.size, mag, np.zeros_like(mag), W, 2, 0)
    ref = np.abs(ct.ss(a, b, c, d)(1j * W))
    ref_err = float(np.sqrt(np.mean((np.log(ref) - np.log(mag)) ** 2)))
    assert ours.fit_error <= 1.05 * ref_err


@settings(max_examples=15, deadline=None)
@given(
    st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6),
    st.integers(0, 4),
)
def test_fits_are_stable_and_minimum_phase(knots, order):
    # random smooth positive magnitude curve (spline through log knots); a flat curve is
    # test_flat_magnitude_fit_keeps_its_order: the fit starts each pole/zero pair as a
    # cancelling pair, and a curve flat to within 0.1 % gives them nothing to move for
    assume(max(knots) - min(knots) > 1e-3)
    xk = np.linspace(np.log(W[0]), np.log(W[-1]), len(knots))
    mag = np.exp(np.interp(np.log(W), xk, knots))
    f = fit_magnitude(W, mag, order)
    assert f.order == order
    assert _is_stable_minphase(f)
    assert f.system.nstates == order
    assert np.all(np.isfinite(f(W)))


@pytest.mark.xfail(
    strict=True,
    reason="source: a flat magnitude gets exactly cancelling pairs (poles = zeros = -0.1) "
    "and a 0-state system, while order (documented as the McMillan degree) stays 1",
)
def test_flat_magnitude_fit_keeps_its_order():
    f = fit_magnitude(W, np.ones_like(W), 1)
    assert f.fit_error == 0.0
    assert f.system.nstates == f.order


def test_per_block_fit_and_scaled_peak():
    rng = np.random.default_rng(1)
    nw = 40
    w = np.logspace(-1, 2, nw)
    M = rng.standard_normal((nw, 3, 3)) + 1j * rng.standard_normal((nw, 3, 3))
    d = np.column_stack([np.abs(_known_d()(1j * w)), np.ones(nw)])
    fit = fit_d_scales(w, d, [[1, 1], [2, 2]], [3], M=M)
    assert fit.orders == (3, 0)
    dl = np.stack([d[:, 0], d[:, 1], d[:, 1]], axis=1)
    direct = np.max(np.linalg.norm(dl[:, :, None] * M / dl[:, None, :], 2, axis=(1, 2)))
    assert fit.scaled_peak == pytest.approx(direct, rel=1e-6)
    assert scaled_peak(M, w, [[1, 1], [2, 2]], fit.fits) == pytest.approx(direct, rel=1e-6)


def test_auto_order_picks_smallest_sufficient():
    nw = 60
    w = np.logspace(-1, 3, nw)
    d0 = np.abs(_known_d()(1j * w))
    M = np.zeros((nw, 2, 2), complex)
    M[:, 0, 1] = 1.0 / d0
    M[:, 1, 0] = d0
    d = np.column_stack([d0, np.ones(nw)])
    # sigma(D M D^-1) = max(d/d0, d0/d): optimum d = d0 (order 3), mu = 1
    fit = fit_d_scales_auto(w, d, [[1, 1], [1, 1]], M, np.ones(nw), tol=0.01, max_order=4)
    assert fit.orders[0] == 3
    assert fit.scaled_peak <= 1.01


@pytest.mark.parametrize(
    ("omega", "mag", "order", "match"),
    [
        (W, -np.ones_like(W), 1, "finite and > 0"),
        (W, np.full_like(W, np.nan), 1, "finite and > 0"),
        (-W, np.ones_like(W), 1, "omega must be finite and > 0"),
        (W, np.ones(3), 1, "equal length"),
        (W[:1], np.ones(1), 1, "at least 2 frequencies"),
        (W, np.ones_like(W), -1, "order must be an integer >= 0"),
        (W, np.ones_like(W), 1.5, "order must be an integer >= 0"),
    ],
)
def test_bad_inputs(omega, mag, order, match):
    with pytest.raises(DFitError, match=match):
        fit_magnitude(omega, mag, order)


def test_bad_block_inputs():
    d = np.ones((W.size, 2))
    with pytest.raises(DFitError, match="shape"):
        fit_d_scales(W, np.ones((W.size, 3)), [[1, 1], [2, 2]], 1)
    with pytest.raises(DFitError, match="needs 1"):
        fit_d_scales(W, d, [[1, 1], [2, 2]], [1, 1, 1])
    with pytest.raises(DFitError, match="weights"):
        fit_magnitude(W, np.ones_like(W), 1, weights=np.zeros_like(W))


def test_order_search_with_tol_equals_the_fit_of_that_order():
    # tol=...: one growth 0 -> order; the fit returned is the fixed-order fit of the
    # first order within tol (the growth is deterministic, so identical numbers)
    mag = np.abs(_known_d()(1j * W))
    wts = np.linspace(0.2, 1.0, W.size)
    errs = [fit_magnitude(W, mag, n, weights=wts).fit_error for n in range(5)]
    tol = 0.5 * (errs[1] + errs[2])  # order 2 is the first within tol
    assert errs[2] <= tol < errs[1]
    got = fit_magnitude(W, mag, 4, weights=wts, tol=tol)
    ref = fit_magnitude(W, mag, 2, weights=wts)
    assert got.order == 2
    np.testing.assert_array_equal(got.system(1j * W), ref.system(1j * W))
    # unreachable tol: the order of smallest error
    best = int(np.argmin(errs[:3]))
    assert fit_magnitude(W, mag, 2, weights=wts, tol=0.0).order == best


def test_auto_fit_is_the_fixed_order_fit_of_its_order():
    # fit_d_scales_auto grows each block's D once for all orders; with a tolerance no
    # order meets it returns the fixed-order fit of the lowest fitted-D peak (identical
    # parameters: the growth is deterministic)
    from muarc.robust.blocks import BlockStructure
    from muarc.robust.mu.upper import complex_upper_bound

    w = np.logspace(-2, 2, 25)
    M = np.stack([np.array([[0.0, 4.0 / (1 + 1j * x)], [1.0 + 1j * x, 0.5]]) for x in w])
    blk = [[1, 1], [1, 1]]
    ub = complex_upper_bound(M, BlockStructure.from_matlab(blk))
    fixed = [fit_d_scales(w, ub.d_scales, blk, n, M=M) for n in range(3)]
    ref = fixed[0]
    for f in fixed[1:]:
        ref = f if f.scaled_peak < ref.scaled_peak * (1 - 1e-9) else ref
    auto = fit_d_scales_auto(w, ub.d_scales, blk, M, ub.upper, tol=-1.0, max_order=2)
    assert auto.orders == ref.orders and auto.scaled_peak == ref.scaled_peak
    assert auto.fits[0]._sections == ref.fits[0]._sections
    # a tolerance met: the lowest order within it
    tol = 0.5 * (fixed[0].scaled_peak + fixed[1].scaled_peak) / float(ub.upper.max()) - 1.0
    assert fixed[1].scaled_peak <= (1 + tol) * ub.upper.max() < fixed[0].scaled_peak
    loose = fit_d_scales_auto(w, ub.d_scales, blk, M, ub.upper, tol=tol, max_order=2)
    assert loose.orders == (1, 0) and loose.scaled_peak == fixed[1].scaled_peak


def test_refit_keeps_the_orders_and_moves_to_the_new_data():
    # refit_d_scales: one local solve from the previous fit, same orders, fits new data
    mag = np.abs(_known_d()(1j * W))
    blk = [[1, 1], [1, 1]]
    start = fit_d_scales(W, np.c_[mag, np.ones_like(W)], blk, 3)
    new = mag * np.sqrt(1 + (W / 30.0) ** 2) / np.sqrt(1 + (W / 33.0) ** 2)  # a 3 % nudge
    got = refit_d_scales(W, np.c_[new, np.ones_like(W)], blk, start)
    ref = fit_d_scales(W, np.c_[new, np.ones_like(W)], blk, 3)
    assert got.orders == (3, 0)
    # the local solve reaches the optimum of the full order-3 fit (least-squares tolerance)
    assert got.fit_errors[0] == pytest.approx(ref.fit_errors[0], rel=1e-6)
    assert np.max(np.abs(np.log(np.abs(got.fits[0](W)) / new))) < 0.02  # optimum: 0.016
    with pytest.raises(DFitError, match="start has 2 D-scales, blk has 3 blocks"):
        refit_d_scales(W, np.ones((W.size, 3)), [[1, 1], [1, 1], [1, 1]], start)
