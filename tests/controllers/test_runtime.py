"""The per-sample Python runtime equals the simulator's controller, sample by sample."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.controllers import DiscreteLTI
from muarc.controllers.runtime import LoopRuntime
from muarc.errors import MuarcInputError
from muarc.sim import simulate
from muarc.studies.chen2013 import c1_controller, default_twin, paper_trajectory


def test_runtime_replays_the_simulators_controller():
    c = c1_controller()
    traj = paper_trajectory("low", duration=1.6)
    r = simulate(c, traj, twin=default_twin())  # C kernel if a compiler is present
    rt = LoopRuntime(c.feedback, c.estimator, adaptive=True, beta=c.beta, u_max=50.0, y0=r.yd[0])
    u, theta = [], []
    for x in zip(r.y_meas, r.yd, r.vd, r.ad, strict=True):
        theta.append(rt.theta.copy())  # the estimate used at this sample, as SimResult
        u.append(rt.step(*x))
    assert np.max(np.abs(np.array(u) - r.u)) <= 1e-11 * np.max(np.abs(r.u))
    # C kernel against numpy: a few 1e-12 on theta (rounding through Gamma), none systematic
    np.testing.assert_allclose(np.array(theta), r.theta_hat, rtol=0, atol=1e-10)


def test_feedback_only_and_limit():
    fb = DiscreteLTI(A=[[0.5]], B=[1.0], C=[1.0], D=2.0, Ts=1e-3)
    rt = LoopRuntime(fb, u_max=1.0)
    assert rt.step(1.0, 0.0, 0.0, 0.0) == -1.0  # u_cmd = -2 limited to -1
    assert rt.u_cmd == -2.0 and rt.u_ff == 0.0
    with pytest.raises(MuarcInputError, match="feedback must be a DiscreteLTI"):
        LoopRuntime("K")
    with pytest.raises(MuarcInputError, match="beta must be finite and > 0"):
        LoopRuntime(fb, c1_controller().estimator, beta=0.0)
