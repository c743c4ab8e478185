"""Generic simulate: any stage model, controller and estimator of the documented protocols."""

import os
import subprocess
import sys
from dataclasses import dataclass

import control as ct
import numpy as np
import pytest

from muarc._jit import njit, numba_available, pure
from muarc.adaptive import EstimatorSettings, projection_ls_step
from muarc.controllers import DiscreteLTI, LoopController, pid_controller
from muarc.errors import MuarcInputError, MuarcTypeError
from muarc.sim import StageModel, SumOfCosines, simulate
from muarc.sim.loop_kernel import row_band

TS = 1e-3
M, FDIS = 1.5, 0.2
# a rigid mass with a constant disturbance: u = M a - Fdis, i.e. u = -phi' theta with
# phi = [-a, 1] and theta = [M, Fdis] (eq. 8 without the friction terms)
RIGID = StageModel(A=[[0.0, 1.0], [0.0, 0.0]], b_u=[0.0, 1 / M], E=[[0.0, 0.0], [1 / M, 0.0]],
                   c_y=[1.0, 0.0], c_v=[0.0, 1.0], c_v2=[0.0, 1.0], rest_state=[1.0, 0.0],
                   mass=M, viscous=0.0, fdis=FDIS, u_max=1e3)  # fmt: skip
TWO = EstimatorSettings(theta_min=(0.5, -1.0), theta_max=(3.0, 1.0), alpha=0.0, nu=0.1,
                        rho_M=1e4, gamma0=(10.0, 10.0), theta0=(1.0, 0.0),
                        tau_f=0.004)  # fmt: skip
R_TWO = ((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
MOTION = SumOfCosines((0.05, 0.01), (3.0, 17.0), duration=6.0)


def _loop(adaptive=True, estimator=TWO, regmap=R_TWO):
    return LoopController(pid_controller(3e4, 3e5, 300.0, TS), estimator, adaptive, beta=50.0,
                          name="PID+ARC", regressor_map=regmap)  # fmt: skip


def test_two_parameter_estimator_converges_on_a_rigid_mass():
    """p = 2 (mass and disturbance, via regressor_map) on a plant of exactly that form."""
    res = simulate(_loop(), MOTION, twin=RIGID)
    assert res.theta_hat.shape == (res.t.size, 2)
    np.testing.assert_allclose(res.theta_hat[-1], [M, FDIS], rtol=0.02)
    static = simulate(_loop(adaptive=False), MOTION, twin=RIGID)
    late = res.t > 3.0
    assert np.max(np.abs(res.e[late])) < 0.2 * np.max(np.abs(static.e[late]))  # ARC helps


def test_linear_stage_model_equals_python_control():
    """No friction, static feedforward off (theta0 = 0): y is the discrete closed loop's."""
    est = EstimatorSettings(theta_min=(-1.0,) * 4, theta_max=(1.0,) * 4, alpha=0.0, nu=0.0,
                            rho_M=1.0, gamma0=(0.1,) * 4, theta0=(0.0,) * 4,
                            tau_f=0.004)  # fmt: skip
    stage = StageModel(A=RIGID.A, b_u=RIGID.b_u, E=RIGID.E, c_y=RIGID.c_y, c_v=RIGID.c_v,
                       c_v2=RIGID.c_v2, rest_state=RIGID.rest_state, mass=M,
                       viscous=0.0)  # fmt: skip
    fb = pid_controller(3e4, 3e5, 300.0, TS)
    res = simulate(LoopController(fb, est, False, 50.0), MOTION, twin=stage, duration=2.0)
    pd = ct.c2d(ct.ss(stage.A, stage.b_u[:, None], stage.c_y[None, :], [[0.0]]), TS, "zoh")
    ref = ct.forced_response(ct.feedback(pd * fb.to_statespace(), 1), res.t, res.yd).outputs
    assert np.max(np.abs(res.y - ref)) < 1e-9 * np.max(np.abs(ref))


@njit
def _gradient_step(theta, state, phi, uf, Ts, params):
    """A normalised-gradient estimator of the step protocol: theta += Ts g phi eps/(1+|phi|^2)."""
    p = theta.shape[0]
    eps = -uf
    nrm = 1.0
    for i in range(p):
        eps -= phi[i] * theta[i]
        nrm += phi[i] * phi[i]
    for i in range(p):
        theta[i] += Ts * params[0] * phi[i] * eps / nrm
    state[0, 0] += 1.0  # counts the steps
    return eps


@dataclass(frozen=True)
class GradientEstimator:
    """An estimator of the protocol of muarc.sim.protocols, not muarc's own."""

    theta0: tuple = (1.0, 0.0)
    tau_f: float = 0.004
    gain: float = 200.0

    def initial_state(self):
        return np.zeros((1, 1))

    @property
    def kernel_params(self):
        return np.array([self.gain])

    @property
    def kernel_step(self):
        return _gradient_step


@dataclass(frozen=True)
class ProtocolController:
    """A controller of the protocol that is not a LoopController."""

    feedback: DiscreteLTI
    estimator: object
    adaptive: bool = True
    beta: float = 50.0
    name: str = "custom"
    regressor_map: tuple = R_TWO

    @property
    def Ts(self):
        return self.feedback.Ts


def test_any_estimator_of_the_step_protocol():
    ctrl = ProtocolController(pid_controller(3e4, 3e5, 300.0, TS), GradientEstimator())
    kernels = ("numba", "python") if numba_available() else ("python",)
    runs = [simulate(ctrl, MOTION, twin=RIGID, duration=3.0, kernel=k) for k in kernels]
    th = runs[0].theta_hat
    assert np.all(np.isfinite(th)) and abs(th[-1, 0] - M) < abs(th[0, 0] - M)  # it learns
    # the compiled loop fuses multiply-adds (muarc._jit.FAST_FP): the two executions agree
    # to rounding accumulated over the N samples of the integral theta_hat is (see
    # tests/sim/test_loop.py::test_numba_kernel_equals_python_kernel)
    tol = 1e-12 * np.max(np.abs(th)) * np.sqrt(th.shape[0])
    for r in runs[1:]:
        assert np.max(np.abs(r.theta_hat - th)) <= tol


def test_python_version_of_a_kernel_runs_no_compiled_code():
    f = pure(projection_ls_step)
    assert not hasattr(f, "py_func")
    th, st = np.array([0.5, 0.0]), np.vstack([np.eye(2), np.zeros((2, 2))])
    params = np.array([0.0, 0.1, 1e3, 0.0, -1.0, 1.0, 1.0])
    th2, st2 = th.copy(), st.copy()
    assert f(th, st, np.ones(2), -0.7, 1e-3, params) == projection_ls_step(
        th2, st2, np.ones(2), -0.7, 1e-3, params
    )
    np.testing.assert_array_equal(th, th2)
    np.testing.assert_array_equal(st, st2)


def test_row_band_skips_leading_and_trailing_zeros():
    m = np.array([[0.0, 2.0, 3.0, 0.0], [0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 4.0]])
    np.testing.assert_array_equal(row_band(m), [[1, 3], [4, 4], [0, 4]])  # [4, 4): empty


# slow: MUARC_KERNEL is read once, at import: only a fresh interpreter sees it
def test_python_kernel_warns_once_and_info_says_so():
    """MUARC_KERNEL=python: one warning on stderr for two runs; `muarc info` names the kernel."""
    code = (
        "from tests.sim.test_generic import _loop, RIGID, MOTION\n"
        "from muarc.sim import simulate\n"
        "for _ in range(2):\n"
        "    r = simulate(_loop(), MOTION, twin=RIGID, duration=0.05)\n"
        "print(r.kernel)\n"
        "from muarc.cli import main\n"
        "main(['info'])\n"
    )
    env = dict(os.environ, MUARC_KERNEL="python")
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env["PYTHONPATH"] = os.pathsep.join([os.path.join(root, "src"), root])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=300, cwd=root)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0] == "python"
    assert "simulator kernel: python (slow: disabled by MUARC_KERNEL=python)" in out.stdout
    assert out.stderr.count("SlowKernelWarning") == 1, out.stderr


_OK = {"A": RIGID.A, "b_u": RIGID.b_u, "E": RIGID.E, "c_y": RIGID.c_y, "c_v": RIGID.c_v,
       "c_v2": RIGID.c_v2, "rest_state": RIGID.rest_state, "mass": 1.0,
       "viscous": 0.0}  # fmt: skip


@pytest.mark.parametrize(
    ("change", "err", "match"),
    [
        ({"A": np.ones((2, 3))}, MuarcInputError, r"StageModel.A must be square"),
        ({"A": "A"}, MuarcTypeError, r"StageModel.A must be a numeric \(n, n\) array"),
        ({"b_u": np.ones(3)}, MuarcInputError, r"StageModel.b_u must have shape \(2,\)"),
        ({"E": np.ones(2)}, MuarcInputError, r"StageModel.E must have shape \(2, 2\)"),
        ({"c_y": [np.nan, 0.0]}, MuarcInputError, "StageModel.c_y has non-finite entries"),
        ({"mass": float("nan")}, MuarcInputError, "StageModel.mass must be finite"),
        ({"a1": -0.1}, MuarcInputError, "StageModel.a1 must be >= 0"),
        ({"u_max": "50"}, MuarcTypeError, "StageModel.u_max must be a number"),
        ({"u_max": 0.0}, MuarcInputError, "StageModel.u_max must be > 0"),
        ({"noise_std": True}, MuarcTypeError, "StageModel.noise_std must be a number"),
    ],
)
def test_stage_model_bad_inputs(change, err, match):
    with pytest.raises(err, match=match):
        StageModel(**(_OK | change))
