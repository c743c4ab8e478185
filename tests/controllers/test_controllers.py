"""Discrete controller runtime, PID, C1/C2 (SPEC sections 4-5)."""

import control as ct
import numpy as np
import pytest

from muarc.adaptive import EstimatorSettings
from muarc.controllers import (
    ControllerInputError,
    ControllerTypeError,
    DiscreteLTI,
    LoopController,
    SamplingPeriodError,
    UnstableControllerError,
    cascade_realization,
    pid_controller,
)
from muarc.studies.chen2013 import c1_controller, c2_controller, paper
from muarc.studies.chen2013.twin import default_twin

TS = 1.0 / paper.SAMPLE_RATE_HZ


def test_cascade_realization_matches_printed_k():
    k = paper.K_paper()
    ss = cascade_realization(k)
    assert ss.nstates == 9
    w = np.logspace(-1, 4.5, 60)
    np.testing.assert_allclose(ss(1j * w), k(1j * w), rtol=1e-9)


@pytest.mark.parametrize(
    ("method", "prewarp"), [("tustin", None), ("tustin", 500.0), ("zoh", None)]
)
def test_discretisation_matches_python_control(method, prewarp):
    k = paper.K_paper()
    d = DiscreteLTI.from_continuous(k, TS, method=method, prewarp=prewarp)
    ref = ct.c2d(ct.ss(k), TS, method=method, prewarp_frequency=prewarp)
    z = np.exp(1j * np.logspace(0, np.log10(0.9 * np.pi / TS), 40) * TS)
    np.testing.assert_allclose(d.to_statespace()(z), ref(z), rtol=1e-6)
    if prewarp is not None:  # prewarped Tustin is exact at the prewarp frequency
        zw = np.exp(1j * prewarp * TS)
        assert d.to_statespace()(zw) == pytest.approx(k(1j * prewarp), rel=1e-9)


def test_printed_k_and_pid_stabilise_the_full_twin():
    pd = ct.c2d(default_twin().linearize(), TS, "zoh")  # includes G3
    for c in (c1_controller().feedback, c2_controller().feedback):
        cl = ct.feedback(pd * c.to_statespace(), 1)
        assert np.max(np.abs(cl.poles())) < 1.0


def test_pid_matches_its_difference_equation():
    c = pid_controller(**paper.PID_GAINS, Ts=TS, tau_d=5e-4)
    rng = np.random.default_rng(0)
    w = rng.normal(size=50)
    x, integ, d, w_prev = c.initial_state(), 0.0, 0.0, 0.0
    for wk in w:
        u = c.output(x, wk)
        integ += TS * wk
        d = (5e-4 * d + 120.0 * (wk - w_prev)) / (5e-4 + TS)
        w_prev = wk
        assert u == pytest.approx(15000 * wk + 300000 * integ + d, rel=1e-12, abs=1e-9)
        x = c.update(x, wk)


def test_pid_anti_windup_reduces_integrator():
    c = pid_controller(**paper.PID_GAINS, Ts=TS)
    x = c.update(c.initial_state(), 0.0, excess=-10.0)  # saturation cut the command
    assert c.output(x, 0.0) < 0
    assert c.Baw[0] > 0 and c.Baw[1:].tolist() == [0.0, 0.0]


@pytest.mark.parametrize("Ts", [0.0, -1e-3, float("nan")])
def test_bad_sampling_period(Ts):
    with pytest.raises(SamplingPeriodError, match="Ts must be a finite number > 0"):
        DiscreteLTI.from_continuous(paper.K_paper(), Ts)
    with pytest.raises(SamplingPeriodError, match="Ts must be a finite number > 0"):
        pid_controller(**paper.PID_GAINS, Ts=Ts)


def test_unstable_controllers_are_rejected():
    with pytest.raises(UnstableControllerError, match="right-half-plane poles"):
        DiscreteLTI.from_continuous(ct.tf([1.0], [1.0, -5.0]), TS)
    with pytest.raises(UnstableControllerError, match="spectral radius"):
        DiscreteLTI.from_discrete(ct.ss([[1.01]], [[1.0]], [[1.0]], [[0.0]], TS))
    with pytest.raises(UnstableControllerError, match="must be proper"):
        DiscreteLTI.from_continuous(ct.tf([1.0, 0.0, 0.0], [1.0, 1.0]), TS)
    with pytest.raises(UnstableControllerError, match="non-finite"):
        DiscreteLTI([[np.nan]], [1.0], [1.0], 0.0, TS)
    ok = DiscreteLTI.from_continuous(ct.tf([1.0], [1.0, -5.0]), TS, allow_unstable=True)
    assert ok.spectral_radius > 1


def test_bad_prewarp_and_method():
    with pytest.raises(ValueError, match="prewarp must be in"):
        DiscreteLTI.from_continuous(paper.K_paper(), TS, prewarp=1e5)
    with pytest.raises(ValueError, match="method must be 'tustin' or 'zoh'"):
        DiscreteLTI.from_continuous(paper.K_paper(), TS, method="euler")
    with pytest.raises(SamplingPeriodError, match="numeric dt"):
        DiscreteLTI.from_discrete(ct.ss(paper.K_paper()))


def test_c1_c2_configuration():
    c1, c2 = c1_controller(), c2_controller()
    assert c1.adaptive and not c2.adaptive
    assert c1.feedback.n_states == 9 and c2.feedback.n_states == 3
    assert c1.Ts == c2.Ts == TS
    assert c1.beta == pytest.approx(80.4666, rel=1e-5)


_TWO = EstimatorSettings(theta_min=(0.0, -1.0), theta_max=(1.0, 1.0), alpha=0.0, nu=0.1,
                         rho_M=1e3, gamma0=(1.0, 1.0), theta0=(0.5, 0.0), tau_f=0.004)  # fmt: skip


@pytest.mark.parametrize(
    ("make", "err", "match"),
    [
        (lambda: DiscreteLTI.from_continuous("K", TS), ControllerTypeError,
         "sys must be a python-control TransferFunction or StateSpace, got str"),
        (lambda: DiscreteLTI.from_continuous(ct.ss(-np.eye(2), np.eye(2), np.eye(2),
                                                   np.zeros((2, 2))), TS),
         ControllerInputError, r"sys must be SISO .* got 2 outputs x 2 inputs"),
        (lambda: DiscreteLTI.from_continuous(ct.c2d(ct.tf([1.0], [1.0, 1.0]), TS), TS),
         SamplingPeriodError, r"expected a continuous-time controller \(dt = 0\), got a "
         r"discrete-time one with dt = 0.0002: use DiscreteLTI.from_discrete"),
        (lambda: cascade_realization(ct.c2d(ct.tf([1.0], [1.0, 1.0]), TS)),
         SamplingPeriodError, "expects a continuous-time system"),
        (lambda: DiscreteLTI.from_discrete(ct.ss(-np.eye(2), np.eye(2), np.eye(2),
                                                 np.zeros((2, 2)), TS)),
         ControllerInputError, "sys must be SISO"),
        (lambda: DiscreteLTI(np.eye(2), np.ones(3), np.ones(2), 0.0, TS), ControllerInputError,
         r"must be SISO with n states: .* B \(3,\)"),
        (lambda: DiscreteLTI("A", 1.0, 1.0, 0.0, TS), ControllerTypeError,
         "must be numeric arrays"),
        (lambda: LoopController("K", _TWO, True, 80.0), ControllerTypeError,
         "feedback must be a muarc.controllers.DiscreteLTI, got str"),
        (lambda: LoopController(pid_controller(1.0, 1.0, 1.0, TS), _TWO, True, 80.0),
         ControllerInputError, r"an estimator of 2 parameters needs a regressor_map"),
        (lambda: LoopController(pid_controller(1.0, 1.0, 1.0, TS), _TWO, True, 80.0,
                                regressor_map=np.eye(4)),
         ControllerInputError, r"regressor_map must be finite numbers of shape \(2, 4\)"),
        (lambda: LoopController(pid_controller(1.0, 1.0, 1.0, TS), _TWO, "yes", 80.0,
                                regressor_map=np.eye(4)[:2]),
         ControllerTypeError, "adaptive must be True or False"),
        (lambda: LoopController(pid_controller(1.0, 1.0, 1.0, TS), _TWO, True, float("nan"),
                                regressor_map=np.eye(4)[:2]),
         ControllerInputError, "beta must be finite and > 0"),
    ],
)  # fmt: skip
def test_bad_controller_inputs(make, err, match):
    with pytest.raises(err, match=match):
        make()


def test_discretisation_is_cached_on_content_and_read_only():
    a = DiscreteLTI.from_continuous(paper.K_paper(), TS)
    b = DiscreteLTI.from_continuous(paper.K_paper(), TS)  # a new, equal TransferFunction
    assert a is b
    assert DiscreteLTI.from_continuous(2.0 * paper.K_paper(), TS) is not a
    with pytest.raises(ValueError, match="read-only"):
        a.A[0, 0] = 1.0
