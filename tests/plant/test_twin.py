"""Digital twin (issue: foundation)."""

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from muarc.plant.twin import DigitalTwin
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.twin import default_twin, twin_parameters


def _resp(sys, w):
    return np.asarray(ct.frequency_response(sys, w).complex).ravel()


@pytest.fixture(scope="module")
def twin():
    return default_twin()


def test_small_signal_B_reconciles_the_two_paper_values(twin):
    # paper §3: B = 12.3 (frequency domain, eq. 7) vs B = 0.23 (time domain).
    # The arctan Coulomb term has slope Af*beta at v = 0.
    p = twin.params
    assert p.B == paper.TIME_DOMAIN["B"]
    assert p.Af == paper.TIME_DOMAIN["Af"]
    assert p.B_small_signal == pytest.approx(paper.G1_DAMPING, rel=1e-9)
    # equivalently: the low-frequency asymptote of the linearisation is 1/(B_ss s)
    w = 1e-3
    g = complex(_resp(twin.linearize(), np.array([w]))[0])
    assert 1.0 / abs(g * 1j * w) == pytest.approx(12.3, rel=1e-3)


def test_large_motion_sees_time_domain_friction(twin):
    # at 0.4 m/s, arctan(beta v) is within 2 % of pi/2: friction = B v + Af pi/2
    x = twin.initial_state()
    x[-2] = 0.4  # yc' ; alpha' = 0 -> both guideways at 0.4 m/s
    f = twin.nonlinear_forces(x)
    coulomb = -(f[0] - twin.params.Fdis) - f[1]
    assert coulomb == pytest.approx(0.15 * np.pi / 2, rel=0.02)


def test_linearisation_close_to_paper_P(twin):
    # the twin's linearisation is eq. (7) with the time-domain mass M = 0.61 in G1
    w = np.logspace(1, np.log10(2e4), 400)
    ref = ct.tf([1.0], [0.61, 12.3, 0.0]) * paper.G2() * paper.G3()
    ratio = _resp(twin.linearize(), w) / _resp(ref, w)
    assert np.max(np.abs(20 * np.log10(np.abs(ratio)))) < 0.05
    assert np.max(np.abs(np.angle(ratio, deg=True))) < 0.5


def test_mass_offset_to_paper_P_is_reported_value(twin):
    # eq. (7) prints M = 0.56: above the friction corner the twin is 20 log10(0.56/0.61) dB lower
    w = np.logspace(3, 4, 20)
    err_db = 20 * np.log10(np.abs(_resp(twin.linearize(), w) / _resp(paper.P(), w)))
    np.testing.assert_allclose(err_db, 20 * np.log10(0.56 / 0.61), atol=0.01)


def test_derivative_matches_linear_part_plus_forces(twin):
    rng = np.random.default_rng(1)
    x = rng.normal(size=twin.n_states) * 1e-3
    lin = twin.linear
    expect = lin.A @ x + lin.b_u * 2.0 + lin.E @ twin.nonlinear_forces(x)
    np.testing.assert_allclose(twin.derivative(0.0, x, 2.0), expect)


def test_input_limit(twin):
    assert twin.limit(1e3) == (twin.params.u_max, True)
    assert twin.limit(-1e3) == (-twin.params.u_max, True)
    assert twin.limit(1.0) == (1.0, False)


def test_encoder_quantisation(twin):
    y = np.array([0.0, 0.24e-6, 0.26e-6, -1.26e-6])
    np.testing.assert_allclose(twin.measure(y), [0.0, 0.0, 0.5e-6, -1.5e-6])


def test_noise_needs_rng():
    t = DigitalTwin(twin_parameters(noise_std=1e-7))
    with pytest.raises(ValueError, match="needs an rng"):
        t.measure(0.0)
    a = t.measure(np.zeros(5), rng=np.random.default_rng(3))
    b = t.measure(np.zeros(5), rng=np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)


def test_steady_force_balance(twin):
    # open loop with u = -Fdis + friction at constant velocity: acceleration ~ 0
    x = twin.initial_state()
    x[-2] = 0.5
    fr = 0.23 * 0.5 + 0.15 * np.arctan(twin.params.beta * 0.5)
    u = fr - twin.params.Fdis
    # force-path filters at their steady state for constant u (DC gains are ~1)
    dx = twin.derivative(0.0, x, u)
    assert abs(dx[-2]) < 1.0  # not balanced yet: filter states are zero ...
    # ... integrate a short while from rest with that input and check a steady velocity
    sol = solve_ivp(lambda t, z: twin.derivative(t, z, u), (0, 2.0), x, method="LSODA", rtol=1e-8)
    v_end = twin.velocity(sol.y[:, -1])
    assert v_end == pytest.approx(0.5, rel=0.02)


def test_without_g3_and_lag_is_mechanics_only():
    t = DigitalTwin(twin_parameters(force_path=(), lag_pole=float("inf")))
    assert t.n_states == 4


def test_load_mass_changes_inertia():
    t = DigitalTwin(twin_parameters(load_mass=0.2))
    x = t.initial_state()
    a = t.derivative(0.0, x, 0.0)  # only Fdis acts
    assert a[-2] == pytest.approx(t.params.Fdis / 0.81)


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        ({"M": -0.1}, "M must be > 0"),
        ({"beta": 0.0}, "beta must be > 0"),
        ({"Af": float("nan")}, "Af must be a number"),
        ({"B": -1.0}, "B must be finite and >= 0"),
        ({"split": 1.5}, "split must be in \\[0, 1\\]"),
        ({"Fdis": float("inf")}, "Fdis must be finite"),
        ({"u_max": 0.0}, "u_max must be > 0"),
        ({"force_path": 1}, "force_path must be a tuple of"),
        ({"force_path": (((1.0,), (1.0, -1.0)),)}, r"force_path\[0\] must be stable"),
        ({"force_path": (((1.0, 0.0, 0.0), (1.0, 1.0)),)}, "must be proper"),
        ({"M": "0.6"}, "M must be a number"),
    ],
)
def test_bad_parameters(kw, msg):
    with pytest.raises(ValueError, match=msg):
        twin_parameters(**kw)
