"""Rational fit: exact recovery, structure, constraints, scikit-rf cross-check, bad input."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.ident import (
    FitError,
    LengthMismatchError,
    NonFiniteDataError,
    band_errors,
    fit_percent,
    fit_rational,
    refine_product,
)
from muarc.studies.chen2013 import paper


def _resp(sys, w):
    return np.asarray(ct.frequency_response(sys, w).complex).reshape(-1)


def _sorted(x):
    x = np.asarray(x, complex)
    return x[np.lexsort((x.imag, np.round(np.abs(x), 6)))]


def test_recovers_paper_g1g2_with_fixed_integrator():
    # eq. 7: G1 G2 = 2145.6 (s^2 + 32 s + 8.15e4)
    #                / ((0.56 s^2 + 12.3 s)(s^2 + 40 s + 2.186e5)(s + 800))
    w = np.geomspace(1, 3000, 400)
    H = _resp(paper.G1() * paper.G2(), w)
    fit = fit_rational(w, H, 2, 4, fixed_poles=(0.0,))
    true_p = np.r_[0.0, -12.3 / 0.56, np.roots([1, 40, 2.186e5]), -800.0]
    np.testing.assert_allclose(_sorted(fit.poles), _sorted(true_p), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(_sorted(fit.zeros), _sorted(np.roots([1, 32, 8.15e4])), rtol=1e-6)
    assert fit.fit_percent > 99.999
    assert np.max(np.abs(fit.response / H - 1)) < 1e-6


def test_dc_gain_constraint_and_known_factor():
    w = np.geomspace(500, 20000, 600)
    g12, g3 = paper.G1() * paper.G2(), paper.G3()
    H = _resp(g12 * g3, w)
    fit = fit_rational(w, H, 7, 8, known=_resp(g12, w), dc_gain=1.0)
    assert abs(fit(np.array([0j]))[0] - 1.0) < 1e-9
    assert np.max(np.abs(fit(1j * w) / _resp(g3, w) - 1)) < 1e-3
    assert np.all(fit.poles.real < 0)


def test_stable_poles_enforced_on_noisy_data():
    rng = np.random.default_rng(0)
    w = np.geomspace(10, 5000, 300)
    H = _resp(paper.G2(), w) * (
        1 + 0.05 * (rng.normal(size=w.size) + 1j * rng.normal(size=w.size))
    )
    fit = fit_rational(w, H, 4, 6)
    assert np.all(fit.poles.real < 0)


def test_minimum_phase_option_keeps_zeros_left():
    w = np.geomspace(1, 1000, 200)
    H = _resp(ct.tf([1, -50], [1, 30, 400]), w)  # non-minimum phase truth
    free = fit_rational(w, H, 1, 2)
    mp = fit_rational(w, H, 1, 2, minimum_phase=True)
    assert free.zeros[0].real == pytest.approx(50.0, rel=1e-6)
    assert np.all(mp.zeros.real < 0)


def test_variance_weighting_downweights_noisy_lines():
    rng = np.random.default_rng(1)
    w = np.geomspace(10, 5000, 400)
    H0 = _resp(paper.G2(), w)
    std = np.where(w > 1000, 0.5, 0.002) * np.abs(H0)
    H = H0 + std * (rng.normal(size=w.size) + 1j * rng.normal(size=w.size)) / np.sqrt(2)
    ml = fit_rational(w, H, 2, 3, variance=std**2)
    flat = fit_rational(w, H, 2, 3)
    low = w < 1000
    e_ml = np.max(np.abs(ml(1j * w[low]) / H0[low] - 1))
    e_flat = np.max(np.abs(flat(1j * w[low]) / H0[low] - 1))
    assert e_ml < 0.01 and e_ml < e_flat


def test_two_band_start_then_joint_refinement():
    w = np.geomspace(5, 8000, 800)
    H = _resp(paper.P(), w)
    low = fit_rational(w, H, 2, 4, band=(5, 1000), fixed_poles=(0.0,))
    m = w >= 1000
    high = fit_rational(w[m], H[m], 7, 8, known=low(1j * w[m]), dc_gain=1.0)
    before = np.max(np.abs(low(1j * w) * high(1j * w) / H - 1))
    (lo2, hi2), fitp, status = refine_product(w, H, [low, high])
    after = np.max(np.abs(lo2(1j * w) * hi2(1j * w) / H - 1))
    assert after < 1e-4 < before
    assert fitp > 99.99 and status == "converged"


def test_cross_check_with_scikit_rf_vector_fitting():
    skrf = pytest.importorskip("skrf")
    from skrf.vectorFitting import VectorFitting

    w = np.linspace(20, 6000, 500)
    g = paper.G2() * paper.G3()  # 11 poles: 3 real, 4 complex pairs
    H = _resp(g, w)
    net = skrf.Network(frequency=skrf.Frequency.from_f(w / (2 * np.pi), unit="hz"),
                       s=H.reshape(-1, 1, 1))  # fmt: skip
    vf = VectorFitting(net)
    vf.vector_fit(n_poles_real=3, n_poles_cmplx=4, init_pole_spacing="log", fit_constant=False)
    vf_resp = vf.get_model_response(0, 0, w / (2 * np.pi))
    ours = fit_rational(w, H, 9, 11)
    assert np.max(np.abs(vf_resp / H - 1)) < 1e-3
    assert np.max(np.abs(ours.response / H - 1)) < 1e-3
    # both find the fundamental mode
    vf_poles = np.r_[vf.poles, np.conj(vf.poles[vf.poles.imag != 0])]  # rad/s
    for poles in (vf_poles, ours.poles):
        k = np.argmin(np.abs(poles - (-20 + 467.1j)))
        assert abs(poles[k] - (-20 + 467.1j)) < 1.0


def test_band_errors_and_fit_percent():
    w = np.array([1.0, 10.0, 100.0])
    H = np.array([1.0, 1.0, 1.0 + 0j])
    Hm = np.array([1.0, 10 ** (1 / 20), np.exp(1j * np.pi / 36)])
    be = band_errors(w, H, Hm, [(0.5, 20), (50, 200), (1e3, 1e4)])
    assert be[(0.5, 20)][0] == pytest.approx(1.0)
    assert be[(50, 200)][1] == pytest.approx(5.0)
    assert np.isnan(be[(1e3, 1e4)][0])
    assert fit_percent(H, H) == 100.0


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"n_zeros": -1}, FitError, "orders must be >= 0"),
        ({"n_zeros": 5, "n_poles": 2}, FitError, "improper"),
        ({"band": (1e4, 2e4)}, FitError, "0 lines in the band"),
        ({"omega": np.r_[0.0, np.geomspace(1, 100, 49)]}, FitError, "omega must be > 0"),
        ({"H": np.r_[np.nan, np.ones(49)]}, NonFiniteDataError, "H must be finite"),
        ({"variance": np.ones(3)}, LengthMismatchError, "variance: 3"),
    ],
)
def test_bad_fit_input(kwargs, exc, match):
    args = {"omega": np.geomspace(1, 100, 50), "H": np.ones(50, complex), "n_zeros": 1,
            "n_poles": 2}  # fmt: skip
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        fit_rational(args.pop("omega"), args.pop("H"), args.pop("n_zeros"), args.pop("n_poles"),
                     **args)  # fmt: skip


@settings(max_examples=20, deadline=None)
@given(
    wn=st.floats(50, 2000),
    zeta=st.floats(0.02, 0.9),
    k=st.floats(0.1, 10),
)
def test_property_second_order_recovered(wn, zeta, k):
    w = np.geomspace(wn / 30, wn * 30, 120)
    H = _resp(ct.tf([k * wn**2], [1, 2 * zeta * wn, wn**2]), w)
    fit = fit_rational(w, H, 0, 2)
    assert np.all(fit.poles.real < 0)
    assert np.max(np.abs(fit.response / H - 1)) < 1e-6


def _two_mode_response(w):
    # 1/(s (s + 10)) * 1e4/(s^2 + 10 s + 1e4): 4 poles, no zeros
    s = 1j * w
    return 1 / (s * (s + 10)) * (1e4 / (s**2 + 10 * s + 1e4))


@pytest.mark.parametrize("scale", [1e-300, 1e-100, 1e100, 1e300])
def test_fit_is_scale_invariant(scale):
    # issue #11 item 9: H·1e-300 reported status "converged" at fit 0 %
    w = np.logspace(0, 3, 200)
    H = _two_mode_response(w)
    ref = fit_rational(w, H, 0, 4)
    fit = fit_rational(w, scale * H, 0, 4)
    assert ref.status == fit.status == "converged"
    assert fit.fit_percent == pytest.approx(ref.fit_percent, abs=1e-9)
    assert fit.fit_percent > 99.999
    np.testing.assert_allclose(_sorted(fit.poles), _sorted(ref.poles), rtol=1e-7, atol=1e-6)
    assert fit.gain == pytest.approx(scale * ref.gain, rel=1e-7)
    np.testing.assert_allclose(fit.response, scale * ref.response, rtol=1e-7)
    np.testing.assert_allclose(fit(1j * w[:5]), scale * H[:5], rtol=1e-6)


def test_scale_invariance_with_variance_known_and_dc_gain():
    w = np.geomspace(1, 3000, 300)
    g12 = ct.tf([1.0], [1.0, 10.0, 0.0])
    g3 = ct.tf([1.0, 2.0, 9e4], [1.0, 60.0, 9e4])
    H, kn = _resp(g12 * g3, w), _resp(g12, w)
    var = (1e-3 * np.abs(H)) ** 2
    ref = fit_rational(w, H, 2, 2, known=kn, dc_gain=1.0, variance=var)
    s = 1e-150
    fit = fit_rational(w, s * H, 2, 2, known=kn / s**0.5, dc_gain=s**1.5, variance=var * s**2)
    assert fit.status == "converged" and fit.fit_percent == pytest.approx(ref.fit_percent)
    np.testing.assert_allclose(_sorted(fit.poles), _sorted(ref.poles), rtol=1e-6, atol=1e-6)
    assert fit.spec.dc_gain == s**1.5


def test_high_order_on_few_lines_is_refused_up_front():
    # issue #11 item 9: 150 poles on 200 lines reported status "converged" at fit 0 %
    w = np.logspace(0, 3, 200)
    with pytest.raises(FitError, match=r"200 lines in the band, need >= 302"):
        fit_rational(w, _two_mode_response(w), 0, 150)


def test_failed_fit_is_not_reported_converged(monkeypatch):
    # a model no better than zero must say so (fit <= 0 %)
    from muarc.ident import ratfit

    w = np.logspace(0, 3, 200)
    H = _two_mode_response(w)
    monkeypatch.setattr(
        ratfit,
        "refine_factors",
        lambda om, Hn, facs, **kw: ([facs[0].x0 * 0 - 40.0], (1, 1), "converged"),
    )
    fit = ratfit.fit_rational(w, H, 0, 4)
    assert fit.fit_percent <= 0 and fit.status.startswith("failed: fit")


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"n_poles": 1.5}, FitError, "n_poles must be an integer"),
        ({"n_zeros": True}, FitError, "n_zeros must be an integer"),
        ({"H": np.zeros(50, complex)}, FitError, "H is zero at every line"),
        ({"H": np.r_[0.0, np.ones(49)].astype(complex)}, FitError, "H is zero at 1 line"),
        ({"w0": 0.0}, FitError, "w0 must be"),
        ({"w0": np.nan}, FitError, "w0 must be"),
        ({"variance": np.zeros(50)}, FitError, "variance must be > 0"),
        ({"variance": -np.ones(50)}, FitError, "variance must be > 0"),
        ({"weight": -np.ones(50)}, FitError, "weight must be >= 0"),
        ({"known": np.zeros(50, complex)}, FitError, "known must be nonzero"),
        ({"band": (10.0,)}, FitError, "band must be a pair"),
        ({"band": (10.0, 1.0)}, FitError, r"band\[1\]"),
        ({"dc_gain": 0.0}, FitError, "dc_gain must be nonzero"),
        ({"sk_iterations": 0}, FitError, "sk_iterations"),
        ({"n_poles": 30}, FitError, "50 lines in the band, need >= 64"),
    ],
)
def test_bad_fit_arguments(kwargs, exc, match):
    # issue #11 "unclear errors" (LAPACK "DLASCL parameter number 4" reached the user for
    # H = 0 or w0 = 0): each names the argument; FitError is a MuarcError and a ValueError
    from muarc.errors import MuarcError

    args = {"omega": np.geomspace(1, 100, 50), "H": np.ones(50, complex), "n_zeros": 1,
            "n_poles": 2}  # fmt: skip
    args.update(kwargs)
    with pytest.raises(exc, match=match) as info:
        fit_rational(args.pop("omega"), args.pop("H"), args.pop("n_zeros"), args.pop("n_poles"),
                     **args)  # fmt: skip
    assert isinstance(info.value, MuarcError) and isinstance(info.value, ValueError)
