"""The modal stage model: its fit, its structure chosen on held-out lines, on the gallery."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.ident.errors import FitError
from muarc.ident.modal import (
    ModalStructure,
    _Layout,
    fit_modal,
    line_weights,
)
from muarc.ident.resonances import detect_resonances
from muarc.ident.select import heldout_error, heldout_mask, noise_floor, select_structure
from muarc.robust.delay import pade_order
from tests.stage_gallery import KINDS, NOISE, measured

TWO_PI = 2.0 * np.pi


@pytest.mark.parametrize("name", sorted(KINDS))
def test_gallery_stage_identified_from_a_noisy_frf(name):
    # 1.5 % noise, structure and order chosen from the data (no option given)
    st, w, H = measured(name)
    ch = select_structure(w, H)
    m = ch.model
    kinds, suspended = KINDS[name]
    assert m.modes[0].f_hz == pytest.approx(st.first_mode_hz, rel=0.03)
    assert m.mass == pytest.approx(st.mass_kg, rel=0.05)
    assert tuple(md.collocated for md in m.modes) == kinds
    assert ch.chosen.structure.suspended is suspended
    if suspended:
        assert m.stiffness == pytest.approx(st.stiffness_n_per_m, rel=0.05)
    # the delay: within 5 % (the fit is noise-limited at 0.2 % on these stages)
    assert m.delay == pytest.approx(st.delay_s, rel=0.05)
    # the lag only where the physics has one (the 3 kHz current loop of 'multimode')
    assert ch.chosen.structure.lag is (name == "multimode")
    # the chosen model predicts the held-out lines to the noise (1.5 %) within 10 %
    assert ch.chosen.heldout < 1.1 * NOISE


def test_exact_data_recovered_to_rounding():
    # suspended mass + a non-collocated mode + lag + delay, noise-free: every parameter
    w = np.geomspace(5.0, 2e4, 500)
    s = 1j * w
    m0, k0, b0 = 0.2, 2e3, 0.5
    G = 1 / (m0 * s**2 + b0 * s + k0) - 1.0 / (s**2 + 2 * 0.02 * 3000 * s + 3000**2)
    H = G * 8000 / (s + 8000) * np.exp(-s * 40e-6)
    m = fit_modal(w, H, ModalStructure(1, suspended=True, lag=True, delay=True))
    got = (m.mass, m.stiffness, m.damping, m.modes[0].omega, m.modes[0].zeta, m.lag_pole, m.delay)
    assert got == pytest.approx((m0, k0, b0, 3000.0, 0.02, 8000.0, 40e-6), rel=1e-6)
    assert m.modes[0].residue == pytest.approx(-1.0, rel=1e-6)
    assert not m.modes[0].collocated
    # |r| m = 0.2 < 1: the anti-resonance is real, above the resonance, in the left half plane
    assert m.modes[0].omega_ar == pytest.approx(3000 / np.sqrt(1 - 0.2), rel=1e-3)
    assert not m.modes[0].rhp_zero


def test_rhp_zero_when_the_residue_exceeds_the_rigid_line():
    w = np.geomspace(5.0, 2e4, 400)
    s = 1j * w
    H = 1 / (2.0 * s**2) - 1.0 / (s**2 + 2 * 0.02 * 1000 * s + 1000**2)  # |r| m = 2 > 1
    m = fit_modal(w, H, ModalStructure(1, suspended=False, lag=False, delay=False))
    assert m.modes[0].rhp_zero and not m.modes[0].collocated


def test_analytic_jacobian_matches_finite_differences():
    lay = _Layout(ModalStructure(2, suspended=True, lag=True, delay=True), 10.0, 1e4)
    th = np.array([0.3, 1.0, 3.5, 6.0, -3.0, 0.2, 0.05, 7.0, -4.0, -0.1, 0.02, 8.5, 1.0])
    s = 1j * np.geomspace(10.0, 1e4, 50)
    J = lay.dlog(th, s)
    h = 1e-7
    for i in range(th.size):
        dth = np.zeros_like(th)
        dth[i] = h
        fd = (np.log(lay.response(th + dth, s)) - np.log(lay.response(th - dth, s))) / (2 * h)
        # central differences: error ~ h^2 |f'''| + eps |f| / h, both below 1e-6 here
        np.testing.assert_allclose(fd, J[:, i], rtol=0, atol=1e-6 * np.max(np.abs(J[:, i])))


def test_state_space_is_the_model_and_pade_covers_the_delay(gallery):
    st, w, H = measured("flexure_voice_coil")
    m = fit_modal(w, H, ModalStructure(2, suspended=True, lag=False, delay=True))
    G0 = np.asarray(ct.frequency_response(m.system(), w).complex).ravel()
    np.testing.assert_allclose(G0, m.response(w, delay=False), rtol=1e-10)
    n = pade_order(m.delay, w[-1])
    Gp = np.asarray(ct.frequency_response(m.system(pade=n), w).complex).ravel()
    # Pade: magnitude exact (all-pass), phase within the 1 deg asked of pade_order
    ratio = Gp / m.response(w)
    np.testing.assert_allclose(np.abs(ratio), 1.0, rtol=1e-9)
    assert np.max(np.abs(np.angle(ratio, deg=True))) <= 1.0
    # and the design model against the physics (true delay, no noise): 2 % / 1.5 deg
    true = gallery.true_frf(st, w / TWO_PI)
    assert np.max(np.abs(np.log(np.abs(Gp / true)))) < 0.02
    assert np.max(np.abs(np.angle(Gp / true, deg=True))) < 1.5
    # the blocks are scaled by their frequency: entries O(omega), not O(omega^2)
    assert np.max(np.abs(m.system().A)) < 2.0 * m.modes[-1].omega


def test_pade_order():
    assert pade_order(0.0, 1e4) == 0
    orders = [pade_order(tau, 2 * np.pi * 5000.0) for tau in (10e-6, 100e-6, 400e-6)]
    assert orders == sorted(orders) and orders[0] == 1 and orders[-1] > orders[0]


def test_resonances_robust_to_noise_and_no_spurious_peak():
    _, w, H = measured("multimode")
    r = detect_resonances(w, H)
    assert [round(p / TWO_PI / 10) * 10 for p in r.peaks] == [180, 620]
    # pure mass plus 2 % noise: nothing found
    rng = np.random.default_rng(3)
    noise = (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.sqrt(2)
    r = detect_resonances(w, 1 / (4.0 * (1j * w) ** 2) * (1 + 0.02 * noise))
    assert r.peaks == () and r.dips == ()


def test_overrides_fix_the_structure():
    _, w, H = measured("gantry")
    ch = select_structure(w, H, n_modes=1, lag=False, delay=True)
    assert ch.chosen.label == "rigid body + 1 mode + delay" and len(ch.candidates) == 2
    # the suspended family alone (one candidate per option set)
    ch = select_structure(w, H, n_modes=2, suspended=True, lag=False, delay=True)
    assert ch.chosen.label == "suspended mass + 2 modes + delay"
    assert "held-out error" in ch.reason and "fewest parameters" in ch.reason


def test_too_few_lines_for_the_choice():
    w = np.geomspace(1.0, 100.0, 7)
    with pytest.raises(FitError) as exc:
        select_structure(w, 1 / (1j * w) ** 2)
    assert str(exc.value) == (
        "7 line(s) are too few to choose a structure on held-out lines (need >= 8)"
    )


def test_weights_and_scores():
    w = np.geomspace(1.0, 100.0, 9)
    sig = np.full(9, 0.01)
    # equal relative std: the weights are the log-density ones, normalised
    np.testing.assert_allclose(line_weights(w, sig), line_weights(w), rtol=1e-12)
    assert noise_floor(w, sig) == pytest.approx(0.01, rel=1e-12)
    # a line drowned in noise does not move the score
    G = np.ones(9)
    H = np.ones(9, complex)
    H[4] = 3.0
    big = sig.copy()
    big[4] = 10.0
    every = np.ones(9, bool)
    assert heldout_error(w, H, G, every, big) < 0.02 < heldout_error(w, H, G, every)
    assert heldout_mask(12).nonzero()[0].tolist() == [2, 6, 10]
