"""identify_twin acceptance on the digital twin (issue acceptance list, paper §3)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.ident import band_errors
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.identification import friction_gain, identify_twin


def _mode(linearization):
    z, p = linearization.zeros(), linearization.poles()
    war = np.abs(z[np.argmin(np.abs(np.abs(z) - 285.0))])
    wr = np.abs(p[np.argmin(np.abs(np.abs(p) - 467.0))])
    return war, wr


def test_interface_types(ident_full):
    r = ident_full
    assert isinstance(r.frf, ct.FrequencyResponseData)
    assert isinstance(r.P, ct.TransferFunction)
    for g in (r.G1, r.G2, r.G3):
        assert isinstance(g, ct.TransferFunction)
    assert all(isinstance(v, float) for v in (r.M, r.B, r.Af))
    assert r.measurement.omega.size == 4999  # the paper's 1 ... 4999 Hz lines
    assert r.measurement.n_periods == 10
    assert r.timings["total"] > 0


@pytest.mark.parametrize("name", ["ident_full", "ident_quick"])
def test_fitted_P_matches_linearisation_1dB_5deg(name, request, linearization):
    r = request.getfixturevalue(name)
    w = np.geomspace(10, 2000, 400)
    Pfit = np.asarray(ct.frequency_response(r.P, w).complex).reshape(-1)
    (db, deg) = band_errors(w, linearization(1j * w), Pfit, [(10, 2000)])[(10, 2000)]
    assert db < 1.0 and deg < 5.0
    # factor product and TransferFunction agree
    np.testing.assert_allclose(r.stage.response(w), Pfit, rtol=1e-8)


@pytest.mark.parametrize("name", ["ident_full", "ident_quick"])
def test_mode_frequencies_within_2_percent(name, request, linearization):
    r = request.getfixturevalue(name)
    war, wr = _mode(linearization)
    assert r.omega_ar == pytest.approx(war, rel=0.02)
    assert r.omega_r == pytest.approx(wr, rel=0.02)
    # paper §3: 285.5 and 467.5 rad/s (printed 476.5 is a typo)
    assert r.omega_ar == pytest.approx(285.5, rel=0.02)
    assert r.omega_r == pytest.approx(467.5, rel=0.02)


def test_frequency_domain_B_is_friction_slope(ident_full, twin):
    r, p = ident_full, twin.params
    # the paper's observation: B from the FRF >> B from the time domain
    assert r.B_fd > 20 * r.B
    # explanation: arctan slope seen through the describing function of the test level
    assert r.velocity_rms < 0.15
    assert r.B_fd == pytest.approx(p.B + p.Af * p.beta * r.kappa, rel=0.02)
    assert r.M_fd == pytest.approx(p.M, rel=0.02)


def test_larger_excitation_lowers_frequency_domain_B(twin, ident_quick):
    # describing-function effect: beta rms(v) = 0.55 gives kappa = 0.82; measured B_fd drops
    # by less than the Gaussian prediction (the crest-optimised signal is not Gaussian)
    p = twin.params
    big = identify_twin(rng=np.random.default_rng(2), quick=True, velocity_target=0.6)
    assert big.kappa < 0.85
    assert big.B_fd < 0.93 * ident_quick.B_fd
    assert big.B_fd == pytest.approx(p.B + p.Af * p.beta * big.kappa, rel=0.12)


def test_friction_gain_limits():
    assert friction_gain(0.0) == pytest.approx(1.0)
    # E[1/(1+s^2 z^2)] ~ 1 - s^2 for small s
    assert friction_gain(0.05) == pytest.approx(1 - 0.05**2, abs=1e-4)
    assert friction_gain(10.0) < 0.15


@pytest.mark.parametrize("name", ["ident_full", "ident_quick"])
def test_time_domain_within_5_percent(name, request, twin):
    r, p = request.getfixturevalue(name), twin.params
    assert r.M == pytest.approx(p.M, rel=0.05)
    assert r.B == pytest.approx(p.B, rel=0.05)
    assert r.Af == pytest.approx(p.Af, rel=0.05)
    # paper §3 (paper, time domain): M = 0.61, B = 0.23, Af = 0.15
    for k, v in paper.TIME_DOMAIN.items():
        assert getattr(r, k) == pytest.approx(v, rel=0.05)
    # removing the force-path dynamics matters for B
    assert abs(r.rigid_raw.B - p.B) > 3 * abs(r.B - p.B)


@pytest.mark.parametrize("name", ["ident_full", "ident_quick"])
def test_weight_bounds_true_relative_error(name, request, linearization):
    r = request.getfixturevalue(name)
    w = r.weight.omega
    true_rel = np.abs(linearization(1j * w) / r.stage.low(1j * w) - 1)
    assert np.all(r.weight.magnitude(w) >= true_rel)
    assert np.all(r.weight.tf.poles().real < 0) and np.all(r.weight.tf.zeros().real < 0)


def test_fit_quality_reported(ident_full):
    st = ident_full.stage
    assert st.fit_percent > 90
    assert st.band_errors[(10.0, 100.0)][0] < 0.5


def test_model_based_weight_covers_fitted_g3_error(ident_full):
    # counterpart of the paper's 2 (G3 - 1): covers |G3_fit - 1|, tighter than the data weight
    r = ident_full
    w = r.weight_model.omega
    g3 = np.asarray(ct.frequency_response(r.G3, w).complex).reshape(-1)
    assert np.all(r.weight_model.magnitude(w) >= np.abs(g3 - 1) * (1 - 1e-6))
    assert (
        r.weight_model.magnitude(np.array([100.0]))[0] < r.weight.magnitude(np.array([100.0]))[0]
    )


def test_lines_above_nyquist_rejected():
    from muarc.ident import MultisineDesignError

    with pytest.raises(MultisineDesignError, match="at or above the Nyquist frequency 5000"):
        identify_twin(f_max=5000.0)
