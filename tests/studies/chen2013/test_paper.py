"""Paper data (paper §§3, 4.2, 5): every check names its equation."""

import control as ct
import numpy as np
import pytest

from muarc.studies.chen2013 import paper


@pytest.fixture(scope="module")
def tfs():
    return paper.transfer_functions()


def test_interface_keys_and_types(tfs):
    assert set(tfs) == {"G1", "G2", "G3", "P", "K"}
    for sys in tfs.values():
        assert isinstance(sys, ct.TransferFunction)
        assert sys.dt == 0  # continuous time


@pytest.mark.parametrize("name", ["G2", "G3"])
def test_dc_gain_is_one(tfs, name):
    # eq. (7): G2 and G3 carry no static gain (1.000 to 1e-4)
    assert abs(ct.dcgain(tfs[name]) - 1.0) < 1e-3


def test_g2_resonances(tfs):
    # paper §3: omega_ar = 285.5, omega_r = 467.5 rad/s (paper prints 476.5, a typo)
    zeros = ct.zeros(tfs["G2"])
    poles = ct.poles(tfs["G2"])
    w_ar = np.abs(zeros[np.abs(zeros.imag) > 0][0])
    w_r = np.abs(poles[np.abs(poles.imag) > 0][0])
    assert w_ar == pytest.approx(285.5, abs=0.05)
    assert w_r == pytest.approx(467.5, abs=0.05)
    assert paper.OMEGA_AR == pytest.approx(285.5, abs=0.05)
    assert paper.OMEGA_R == pytest.approx(467.5, abs=0.05)


def test_g2_lag_pole(tfs):
    assert np.min(np.abs(ct.poles(tfs["G2"]) + 800.0)) < 1e-6


def test_K_is_ninth_order_strictly_proper(tfs):
    K = tfs["K"]
    num, den = np.trim_zeros(K.num[0][0], "f"), np.trim_zeros(K.den[0][0], "f")
    assert len(den) - 1 == 9
    assert len(num) - 1 < len(den) - 1
    assert ct.ss(K).nstates == 9


@pytest.mark.parametrize("plant", ["G12", "P"])
def test_printed_K_stabilises(tfs, plant):
    G = tfs["G1"] * tfs["G2"] if plant == "G12" else tfs["P"]
    cl = ct.feedback(ct.ss(tfs["K"]) * ct.ss(G), 1)
    poles = ct.poles(cl)
    assert np.max(poles.real) < 0
    # paper §4.2: slowest closed-loop pole about -23
    assert np.max(poles.real) == pytest.approx(-23.2, abs=0.2)


def test_printed_K_phase_margin(tfs):
    # paper §4.2 (measured on the printed data): PM ~ 23 deg at ~215 rad/s
    _, pm, _, wc = ct.margin(tfs["K"] * tfs["G1"] * tfs["G2"])
    assert pm == pytest.approx(23.0, abs=0.5)
    assert wc == pytest.approx(215.0, abs=2.0)


def test_weights_eq19():
    w = paper.weights()
    assert set(w) == {"wunc", "wd", "wn", "wu", "we"}
    assert ct.dcgain(w["wd"]) == pytest.approx(100.0)
    assert ct.dcgain(w["wn"]) == pytest.approx(0.5e-6 * 100 / 500)
    assert ct.dcgain(w["wu"]) == pytest.approx(1.0)
    assert ct.dcgain(w["we"]) == pytest.approx(1e4)
    # wunc = 2 (G3 - 1): tiny at DC, ~2 |G3 - 1| at high frequency
    g3 = paper.G3()
    for om in (10.0, 1330.0, 1e4):
        a = complex(w["wunc"](1j * om))
        b = 2 * (complex(g3(1j * om)) - 1)
        assert abs(a - b) < 1e-6 * max(1.0, abs(b))


def test_rs_mu_of_printed_K_is_about_1_09():
    # paper §4.2: SISO robust-stability mu |wunc T| peaks ~1.09 near 1330 rad/s
    tfs = paper.transfer_functions()
    L = tfs["K"] * tfs["G1"] * tfs["G2"]
    T = ct.feedback(L, 1)
    w = np.logspace(2, 4, 4000)
    mag = np.abs(ct.frequency_response(paper.weights()["wunc"] * T, w).complex).ravel()
    assert mag.max() == pytest.approx(1.09, abs=0.01)
    assert w[mag.argmax()] == pytest.approx(1330, rel=0.05)


def test_section5_settings():
    s = paper.C1_SETTINGS
    assert s.theta_min == (0.5, 0.08, 0.05, -1.0)
    assert s.theta_max == (0.7, 0.45, 0.35, 1.0)
    assert (s.alpha, s.nu, s.rho_M, s.tau_f) == (0.02, 0.1, 1000.0, 0.004)
    assert s.gamma0 == (1.0, 10.0, 100.0, 100.0)
    assert all(lo <= t <= hi for lo, t, hi in zip(s.theta_min, s.theta0, s.theta_max, strict=True))
    assert paper.PID_GAINS == {"kp": 15000.0, "ki": 300000.0, "kd": 120.0}
    assert paper.SAMPLE_RATE_HZ == 5000.0
    assert paper.ENCODER_RESOLUTION_M == 0.5e-6
    assert paper.TIME_DOMAIN == {"M": 0.61, "B": 0.23, "Af": 0.15}
