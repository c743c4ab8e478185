"""Identification from a user's data: FRF objects, n modes, estimated variances, split, beta."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.errors import MuarcTypeError
from muarc.ident import FitError
from muarc.ident.from_data import identify_from_data
from muarc.ident.record_data import estimate_beta, estimate_frf_variance, frf_from_record
from muarc.ident.stage_path import auto_split
from muarc.ident.stagefit import fit_stage_model
from muarc.io import FRFData, TimeRecord
from muarc.studies.chen2013 import paper
from tests.own_stage_data import frf_without_variance, twin_data
from tests.stage_gallery import measured

W = np.geomspace(2 * np.pi * 1.0, 2 * np.pi * 4999.0, 600)


def test_stage_fit_from_frequency_response_data():
    """Issue 13: fit_stage_model(frd) raised AttributeError; the paper's eq. 7 comes back."""
    m = fit_stage_model(ct.frd(paper.P(), W))
    # eq. 7 printed values: M = 0.56, B = 12.3, sqrt(8.15e4) = 285.48, sqrt(2.186e5) = 467.55,
    # lag 800 rad/s; the printed G2 and G3 have DC gains 0.99992 and 1.00011 (rounded
    # coefficients), the fit puts them into G1 (G2(0) = G3(0) = 1)
    dc = float(paper.G2().dcgain() * paper.G3().dcgain())
    assert (m.M_fd, m.B_fd) == pytest.approx((0.56 / dc, 12.3 / dc), rel=1e-6)
    assert (m.omega_ar, m.omega_r) == pytest.approx((np.sqrt(8.15e4), np.sqrt(2.186e5)), rel=1e-6)
    assert m.lag_pole == pytest.approx(800.0, rel=1e-6)
    assert m.fit_percent > 99.99
    assert len(m.modes) == 1 and m.modes[0].omega_r == m.omega_r


def test_two_modes_and_no_lag():
    s = ct.tf("s")
    modes = ((250.0, 0.05, 400.0, 0.03), (1500.0, 0.02, 1900.0, 0.01))
    G2 = 1
    for war, zar, wr, zr in modes:
        G2 = (
            G2
            * (wr / war) ** 2
            * (s**2 + 2 * zar * war * s + war**2)
            / (s**2 + 2 * zr * wr * s + wr**2)
        )
    P = 1 / (0.8 * s**2 + 4.0 * s) * G2
    w = np.geomspace(5, 5000, 800)
    m = fit_stage_model(
        ct.frd(P, w), n_modes=2, lag=False, g3_orders=None, omega_min=5, omega_max=5000
    )
    assert (m.M_fd, m.B_fd) == pytest.approx((0.8, 4.0), rel=1e-6)
    got = [(md.omega_ar, md.zeta_ar, md.omega_r, md.zeta_r) for md in m.modes]
    np.testing.assert_allclose(got, modes, rtol=1e-5)
    assert np.isnan(m.lag_pole)


def test_wrong_structure_and_types():
    with pytest.raises(MuarcTypeError, match=r"frf must be a control\.FrequencyResponseData"):
        fit_stage_model([1, 2, 3])
    with pytest.raises(FitError, match="n_modes must be >= 0"):
        fit_stage_model(ct.frd(paper.P(), W), n_modes=-1)


@settings(max_examples=10, deadline=None)
@given(st.floats(1e-4, 1e-1), st.integers(0, 2**31))
def test_variance_estimate_of_white_noise(sigma, seed):
    rng = np.random.default_rng(seed)
    n = 3000
    H = np.exp(-1j * np.linspace(0, 3, n)) + sigma * (rng.normal(size=n) + 1j * rng.normal(size=n))
    est = estimate_frf_variance(H)
    # true variance of the circular complex noise: 2 sigma^2; the median estimate within 15 %
    assert np.median(est) == pytest.approx(2 * sigma**2, rel=0.15)


def test_variance_estimate_on_the_twin():
    d = twin_data()
    ratio = estimate_frf_variance(d.frf.H) / d.frf.variance
    # the roughness estimate against the period-to-period sample variance
    assert 0.8 < np.median(ratio) < 1.5


def test_auto_split_on_the_paper_model():
    split, peaks = auto_split(W, ct.frd(paper.P(), W).frdata[0, 0])
    assert peaks[0] == pytest.approx(467.5, rel=0.01)  # the resonance of eq. 7
    assert split == pytest.approx(2 * peaks[0])
    with pytest.raises(FitError, match="found 0 resonance"):
        s = ct.tf("s")
        auto_split(W, ct.frd(1 / (s * (s + 10)), W).frdata[0, 0])


@pytest.fixture(scope="module")
def twin_without_variances():
    """The twin's FRF without its variances identified with the defaults and the record."""
    d = twin_data()
    return identify_from_data(frf_without_variance(d), record=d.tracking)


def test_identify_twin_data_without_variances(twin_without_variances):
    res = twin_without_variances
    assert res.variance_estimated
    assert res.fit_percent > 95.0
    st_ = res.stage
    # the twin's mode (derived from the paper's G2) and its small-signal damping B + Af beta
    assert (st_.omega_ar, st_.omega_r) == pytest.approx((285.5, 467.5), rel=0.01)
    assert st_.M_fd == pytest.approx(0.61, rel=0.01)
    assert st_.B_fd == pytest.approx(12.3, rel=0.05)
    assert res.weight.margin_db >= 0
    # time-domain LS of eq. 1 with beta estimated: the twin's M, B, Af, Fdis and beta
    r = res.rigid
    assert (r.M, r.B, r.Af, r.Fdis) == pytest.approx((0.61, 0.23, 0.15, 0.1), rel=0.02)
    assert res.beta == pytest.approx((12.3 - 0.23) / 0.15, rel=0.02)
    s = res.summary()
    assert s["time_domain"]["beta_estimated"] and s["stage"]["modes"][0]["omega_r_rad_s"] > 0


def test_estimated_variances_fit_as_well_as_measured_ones(twin_without_variances):
    a = identify_from_data(twin_data().frf, weight=False)
    # the weight and the record come after the fit: its fit is that of weight=False
    b = twin_without_variances
    assert abs(a.fit_percent - b.fit_percent) < 1.0
    assert b.stage.omega_r == pytest.approx(a.stage.omega_r, rel=2e-3)


def test_frf_from_multisine_record_equals_the_measurement():
    d = twin_data()
    frf, note = frf_from_record(d.multisine_record)
    assert note == ""
    np.testing.assert_allclose(frf.omega, d.frf.omega, rtol=1e-12)
    np.testing.assert_allclose(frf.H, d.frf.H, rtol=1e-9)
    np.testing.assert_allclose(frf.variance, d.frf.variance, rtol=1e-6)


def test_rational_structure():
    s = ct.tf("s")
    P = 3.0 * (s + 20) / ((s + 2) * (s**2 + 8 * s + 400))
    # exact data of three poles and a zero: 20 lines a decade determine them
    w = np.geomspace(0.5, 500, 60)
    res = identify_from_data(ct.frd(P, w), structure="rational", orders=(1, 3), weight=True)
    assert res.fit_percent > 99.99
    assert res.nominal.nstates == 3
    np.testing.assert_allclose(np.sort(np.abs(res.rational.poles)), [2.0, 20.0, 20.0], rtol=1e-6)


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        (
            {"structure": "magic"},
            "structure must be one of ('auto', 'modal', 'rigid', 'suspended', 'stage', "
            "'rational'), got 'magic'",
        ),
        ({"band": (1e5, 1e6)}, "only 0 line(s) of the data lie in the band"),
        ({"band": (10.0, 5.0)}, "band must satisfy 0 < lo < hi"),
        ({"split": 1e4, "band": (10.0, 5000.0)}, "the split frequency 1e+04 rad/s must lie"),
    ],
)
def test_bad_options(kw, msg):
    with pytest.raises(FitError) as exc:
        identify_from_data(ct.frd(paper.P(), W), weight=False, **kw)
    assert msg in str(exc.value)


def test_record_errors():
    rec = TimeRecord(np.ones(100), np.zeros(100), 1000.0)
    with pytest.raises(FitError, match="needs the excitation column 'r'"):
        frf_from_record(rec)
    rec = TimeRecord(np.ones(100), np.zeros(100), 1000.0, r=np.sin(np.arange(100.0)))
    with pytest.raises(ValueError, match="excitation period is unknown"):
        frf_from_record(rec)


def test_estimate_beta_finds_the_twin_value():
    d = twin_data()
    lag = ct.tf([800.0], [1.0, 800.0]) * paper.G3()
    beta, est = estimate_beta(d.tracking, input_dynamics=lag)
    assert beta == pytest.approx((12.3 - 0.23) / 0.15, rel=0.01)
    assert est.M == pytest.approx(0.61, rel=0.005)
    with pytest.raises(FitError, match="beta bounds"):
        estimate_beta(d.tracking, bounds=(10.0, 1.0))


def test_frfdata_through_identify():
    res = identify_from_data(FRFData(W, ct.frd(paper.P(), W).frdata[0, 0]), weight=False)
    dc = float(paper.G2().dcgain() * paper.G3().dcgain())
    assert res.stage.M_fd == pytest.approx(0.56 / dc, rel=1e-5)


def test_modal_structure_with_a_chosen_pade_order():
    stage, w, H = measured("gantry")
    kw = {"structure": "rigid", "n_modes": 2, "lag": False, "delay": True, "weight": False}
    auto = identify_from_data(FRFData(w, H), **kw)
    four = identify_from_data(FRFData(w, H), pade=4, **kw)
    assert auto.pade_order == 2 and four.pade_order == 4
    assert (auto.nominal.nstates, four.nominal.nstates) == (8, 10)
    assert four.modal.delay == pytest.approx(stage.delay_s, rel=0.05)
    # the design model's phase against the exact delay: within 1 deg (order 2) over the band
    ph = np.angle(auto.nominal_response(w) / auto.response(w), deg=True)
    assert np.max(np.abs(ph)) <= 1.0
    assert auto.plant_summary()["first_mode_hz"] == pytest.approx(stage.first_mode_hz, rel=0.03)


def test_spread_of_several_machines_is_covered_by_the_weight():
    # a second belt drive with an 8 % heavier carriage and a 5 % stiffer belt (physics): the
    # weight fitted with --spread must cover its deviation from the model on every line (a
    # cover, up to the fit's own noise margin), the weight of one file cannot
    from dataclasses import replace

    from tests.stage_gallery import NOISE, physics

    ph = physics()
    st1 = ph.stages()["belt_drive"]
    m1, m2, kb, cb, b1 = 0.8, 2.5 * 1.08, 4.0e5 * 1.05, 30.0, 5.0
    A = [[0, 1, 0, 0], [-kb / m1, -(cb + b1) / m1, kb / m1, cb / m1], [0, 0, 0, 1],
         [kb / m2, cb / m2, -kb / m2, -cb / m2]]  # fmt: skip
    st2 = replace(st1, plant=ct.ss(A, [[0], [1 / m1], [0], [0]], [[1, 0, 0, 0]], [[0]]))
    f1, H1 = ph.measured_frf(st1, np.random.default_rng(1), noise=NOISE)
    f2, H2 = ph.measured_frf(st2, np.random.default_rng(2), noise=NOISE)
    frd1, frd2 = ct.frd(H1, 2 * np.pi * f1), ct.frd(H2, 2 * np.pi * f2)
    # the spread enters only the weight: the structure is given, the one the search picks for
    # this FRF (rigid body + 1 mode + delay), which gives the same fit without the search
    kw = {"structure": "rigid", "n_modes": 1}
    one = identify_from_data(frd1, **kw)
    two = identify_from_data(frd1, spread=(frd2,), **kw)
    w = 2 * np.pi * f1
    dev = np.abs(H2 / two.nominal_response(w) - 1)
    W1 = np.abs(ct.frequency_response(one.weight.tf, w).complex.ravel())
    W2 = np.abs(ct.frequency_response(two.weight.tf, w).complex.ravel())
    assert np.max(dev - W1) > 0.1  # one file's weight does not cover the second machine
    assert np.all(W2 >= dev * (1 - 0.05))  # the spread weight does (fit margin 5 %)


def test_spread_outside_the_band_is_refused():
    st1 = measured("belt_drive")
    _, w, H = st1
    far = ct.frd(H, w * 1e4)
    # the spread is checked by the weight, after any fit: a fixed structure (the belt drive's
    # rigid body + 1 mode) instead of the structure search
    with pytest.raises(FitError, match="do not overlap the fit band"):
        identify_from_data(ct.frd(H, w), structure="rigid", n_modes=1, spread=(far,))


@pytest.mark.parametrize(
    ("options", "exc", "msg"),
    [
        ({"k_sigma": -1.0}, FitError, r"k_sigma must be a finite number in \[0, inf\), got -1.0"),
        ({"k_sigma": float("nan")}, FitError, "k_sigma must be a finite number"),
        ({"weight_max_order": 0}, FitError, "max_order must be an integer >= 1, got 0"),
        (
            {"structure": "rational", "orders": (5, 2)},
            FitError,
            r"improper factor: 5 zeros > 2 poles \+ 1",
        ),
    ],
)
def test_bad_options_are_refused(options, exc, msg):
    # the options of the fit and the weight are checked at the boundary, with the data
    w = np.logspace(0, 3, 50)
    frf = ct.frd(1.0 / (2.0 * (1j * w) ** 2 + 0.5j * w), w)
    with pytest.raises(exc, match=msg):
        identify_from_data(frf, **options)
