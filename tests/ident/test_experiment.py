"""Identification experiments on muarc.sim: exactness and agreement with an ODE solver."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from muarc.ident import LengthMismatchError, pd_controller, simulate_closed_loop
from muarc.sim import plant_discretization
from muarc.sim.trajectory import smooth_back_and_forth


def _small_signal_twin(twin):
    # arctan replaced by its slope: the twin is then linear (B = B_small_signal)
    p = twin.params
    return twin.with_params(Af=0.0, B=p.B_small_signal, Fdis=0.0, encoder_resolution=0.0)


def test_linear_twin_matches_python_control_closed_loop(twin):
    fs, n = 10000.0, 3000
    lin = _small_signal_twin(twin)
    r = np.random.default_rng(0).normal(0, 0.5, n)
    C = pd_controller()
    rec = simulate_closed_loop(lin, n, fs, C, u_added=r)
    Ld = ct.c2d(lin.linearize(), 1 / fs, "zoh")
    Cd = ct.c2d(ct.ss(C), 1 / fs, "tustin")
    y = ct.forced_response(ct.feedback(Ld, Cd), U=r).y[0]
    np.testing.assert_allclose(rec.y, y, atol=1e-12 * np.max(np.abs(y)) + 1e-18)


def test_nonlinear_run_matches_ode_solver_with_held_input(twin):
    # friction, disturbance and force ripple active; open loop (zero controller) for 20 ms
    tw = twin.with_params(ripple_amplitude=0.05, encoder_resolution=0.0)
    fs, n = 10000.0, 200
    u = 2.0 * np.sin(2 * np.pi * 50 * np.arange(n) / fs)
    rec = simulate_closed_loop(tw, n, fs, ct.tf([0.0], [1.0]), u_added=u, n_sub=8)
    x = tw.initial_state(0.0)
    ys = [tw.position(x)]
    for k in range(n - 1):
        sol = solve_ivp(lambda t, z, uk=u[k]: tw.derivative(t, z, uk), (0, 1 / fs), x,
                        rtol=1e-10, atol=1e-14, method="DOP853")  # fmt: skip
        x = sol.y[:, -1]
        ys.append(tw.position(x))
    ys = np.asarray(ys)
    assert np.max(np.abs(rec.y - ys)) < 2e-3 * np.max(np.abs(ys))


def test_zoh_discretisation_composes_exactly(twin):
    # two exact ZOH steps of h equal one of 2h with the same held inputs
    phi, gu, gf, _ = plant_discretization(twin, 1e-4, 1)
    phi2, gu2, gf2, _ = plant_discretization(twin, 2e-4, 1)
    np.testing.assert_allclose(phi @ phi, phi2, atol=1e-12)
    np.testing.assert_allclose(phi @ gu + gu, gu2, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(phi @ gf + gf, gf2, rtol=1e-9, atol=1e-15)


def test_encoder_quantises_and_limit_counts(twin):
    zero = ct.tf([0.0], [1.0])
    rec = simulate_closed_loop(twin, 100, 10000.0, zero, u_added=np.full(100, 80.0))
    q = twin.params.encoder_resolution
    np.testing.assert_allclose(rec.y_meas / q, np.round(rec.y_meas / q), atol=1e-9)
    assert rec.n_limit == 100 and np.all(rec.u == twin.params.u_max)


def test_back_and_forth_profile_is_smooth():
    yd, vd, _ad = smooth_back_and_forth(5000.0, speeds=(0.4, 1.0), travel=0.4)
    assert np.max(np.abs(vd)) == pytest.approx(1.0, rel=1e-3)
    assert np.max(yd) == pytest.approx(0.4, abs=1e-9) and np.min(yd) == pytest.approx(0.0)
    # velocity is the derivative of position (within discretisation error)
    np.testing.assert_allclose(np.gradient(yd) * 5000.0, vd, atol=2e-3)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"u_added": np.zeros(5)}, LengthMismatchError, "n_steps = 10"),
        ({"y_ref": np.zeros(11)}, LengthMismatchError, "n_steps = 10"),
        ({"n_sub": 0}, ValueError, "n_steps and n_sub must be >= 1, got 10 and 0"),
    ],
)
def test_bad_simulation_input(twin, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        simulate_closed_loop(twin, 10, 10000.0, pd_controller(), **kwargs)


def test_noise_needs_rng(twin):
    with pytest.raises(ValueError, match="needs an rng"):
        simulate_closed_loop(twin.with_params(noise_std=1e-7), 10, 1e4, pd_controller())


def test_forces_are_held_over_each_sub_step(twin):
    # exponential Euler: x+ = Phi x + Gu u + GE f(x) per sub-step, f at the sub-step's start
    tw = twin.with_params(ripple_amplitude=0.05, encoder_resolution=0.0)
    fs, n, n_sub = 10000.0, 60, 3
    u = 3.0 * np.sin(2 * np.pi * 80 * np.arange(n) / fs)
    rec = simulate_closed_loop(tw, n, fs, ct.tf([0.0], [1.0]), u_added=u, n_sub=n_sub)
    phi, gu, ge, _ = plant_discretization(tw, 1 / fs, n_sub)
    p, lin = tw.params, tw.linear
    a1, a2 = p.split * p.Af, (1 - p.split) * p.Af
    x, ys = tw.initial_state(0.0), []
    for k in range(n):
        ys.append(lin.c_y @ x)
        for _ in range(n_sub):
            y, v1, v2 = lin.c_y @ x, lin.c_v @ x, lin.c_v2 @ x
            f1 = p.Fdis - a1 * np.arctan(p.beta * v1)
            f1 += p.ripple_amplitude * np.sin(2 * np.pi / p.ripple_period * y)
            x = phi @ x + gu * u[k] + ge @ [f1, -a2 * np.arctan(p.beta * v2)]
    ys = np.asarray(ys)
    # modal coordinates and summation order: rounding of the 13-term products only
    np.testing.assert_allclose(rec.y, ys, rtol=0, atol=1e-12 * np.max(np.abs(ys)))
    assert np.max(np.abs(ys)) > 1e-7  # the force moved the stage
