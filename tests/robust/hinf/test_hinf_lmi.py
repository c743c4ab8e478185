"""Tests of the LMI H-infinity kernel (muarc.robust.hinf.lmi).

Reference values: SLICOT SB10AD (slycot) started from a known feasible level; the
plants are COMPleib examples (Leibfritz 2004, COMPleib.m 1.1) read from the
benchmark set ``benchmarks/data/hinf_problems.json``.  Closed loops are formed
here with numpy and their norm measured with SLICOT AB13DD (control.linfnorm).
Tolerances: LMI gamma within 1e-3 (relative) of SLICOT's on regular problems
(CLARABEL at tol 1e-7; measured differences 1e-5 .. 5e-4); the returned loop
within gamma (1 + 2e-3) (the controller is built at gamma (1 + 2e-4)).
"""

from __future__ import annotations

import functools
import importlib.util
import sys
import warnings
from pathlib import Path

import control as ct
import numpy as np
import pytest

pytest.importorskip("cvxpy")

from muarc.errors import MuarcError
from muarc.robust.errors import HinfInfeasibleError, HinfNumericalError
from muarc.robust.genplant import lft_lower_arrays
from muarc.robust.hinf.lmi import (
    LmiHinfSolution,
    LmiUnavailableError,
    hinf_lmi_synthesis,
)

_BENCH = Path(__file__).resolve().parents[3] / "benchmarks" / "hinf_problems.py"
_spec = importlib.util.spec_from_file_location("hinf_problems", _BENCH)
hinf_problems = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("hinf_problems", hinf_problems)
_spec.loader.exec_module(hinf_problems)


def _problem(name):
    return hinf_problems.load_problems([name])[0]


@functools.cache
def _solution(name):
    """The LMI design of a benchmark plant, solved once for the tests that share it."""
    pr = _problem(name)
    return hinf_lmi_synthesis(*pr.arrays, pr.nmeas, pr.ncont)


def _loop(arrays, sol, nmeas, ncont):
    cl = lft_lower_arrays(arrays, (sol.ak, sol.bk, sol.ck, sol.dk), nmeas, ncont)
    mre = float(np.linalg.eigvals(cl[0]).real.max())
    nrm = float(ct.linfnorm(ct.ss(*cl))[0]) if mre < 0 else np.inf
    return mre, nrm


def _slicot_gamma(a, b, c, d, nmeas, ncont, start):
    """SB10AD's optimal gamma (its own bisection) from a feasible start level."""
    from slycot import sb10ad

    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    out = sb10ad(n, m, p, ncont, nmeas, start, a, b, c, d, job=1, gtol=1e-7)
    return float(out[0])


@pytest.mark.parametrize("name", ["AC4", "NN13", "NN14"])
def test_regular_gamma_matches_slicot_and_loop_is_certified(name):
    pr = _problem(name)
    sol = _solution(name)
    assert isinstance(sol, LmiHinfSolution)
    g_sl = _slicot_gamma(*pr.arrays, pr.nmeas, pr.ncont, 10 * sol.gamma)
    assert sol.gamma == pytest.approx(g_sl, rel=1e-3)
    mre, nrm = _loop(pr.arrays, sol, pr.nmeas, pr.ncont)
    assert mre < 0
    assert nrm <= sol.gamma * (1 + 2e-3)
    assert nrm >= sol.gamma * (1 - 1e-3)  # no controller beats the optimum
    assert sol.dk.shape == (pr.ncont, pr.nmeas)
    assert sol.status in ("optimal", "optimal_inaccurate")
    assert sol.solver == "CLARABEL" and sol.time_s > 0


def test_scalar_plant_known_optimum():
    # x' = -x + w + u, z = [x; u], y = x + w: gamma_opt = 1/sqrt(2) (SB10AD agrees)
    a, b = np.array([[-1.0]]), np.array([[1.0, 1.0]])
    c = np.array([[1.0], [0.0], [1.0]])
    d = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    sol = hinf_lmi_synthesis(a, b, c, d, 1, 1)
    assert sol.gamma == pytest.approx(1 / np.sqrt(2), rel=1e-5)
    mre, nrm = _loop((a, b, c, d), sol, 1, 1)
    assert mre < 0 and nrm <= sol.gamma * (1 + 1e-3)


@pytest.mark.slow
def test_d22_nonzero_is_handled_by_loop_transformation():
    pr = _problem("AC4")
    a, b, c, d = (x.copy() for x in pr.arrays)
    ref = _solution("AC4")  # the D22 = 0 design (shared with the regular-gamma test)
    d[-pr.nmeas :, -pr.ncont :] = [[0.7], [-0.3]]
    sol = hinf_lmi_synthesis(a, b, c, d, pr.nmeas, pr.ncont)
    assert sol.gamma == pytest.approx(ref.gamma, rel=1e-3)  # D22 does not change gamma_opt
    mre, nrm = _loop((a, b, c, d), sol, pr.nmeas, pr.ncont)
    assert mre < 0
    assert nrm <= sol.gamma * (1 + 2e-3)


@pytest.mark.slow
def test_singular_d21_zero_gives_finite_gamma_and_stable_loop():
    # HE2 (COMPleib): noise-free measurements, D21 = 0 (the Riccati formulas do not apply)
    pr = _problem("HE2")
    sol = hinf_lmi_synthesis(*pr.arrays, pr.nmeas, pr.ncont)
    assert np.isfinite(sol.gamma) and sol.gamma > 0
    mre, nrm = _loop(pr.arrays, sol, pr.nmeas, pr.ncont)
    assert mre < 0
    assert nrm <= sol.gamma_k * (1 + 1e-3)
    assert sol.gamma * (1 - 1e-3) <= nrm <= sol.gamma * 1.02  # measured: 1.0100
    # regularised problem (D21 -> [D21, eps I]) is regular; its optimum bounds the infimum
    eps = 1e-3
    a, b, c, d = pr.arrays
    nz, nw = c.shape[0] - pr.nmeas, b.shape[1] - pr.ncont
    b_r = np.hstack([b[:, :nw], np.zeros((a.shape[0], pr.nmeas)), b[:, nw:]])
    d_r = np.hstack(
        [d[:, :nw], np.vstack([np.zeros((nz, pr.nmeas)), eps * np.eye(pr.nmeas)]), d[:, nw:]]
    )
    g_eps = _slicot_gamma(a, b_r, c, d_r, pr.nmeas, pr.ncont, 10 * sol.gamma)
    assert sol.gamma <= g_eps * (1 + 1e-3)


@pytest.mark.slow
def test_singular_d12_rank_deficient_gives_finite_gamma_and_stable_loop():
    # NN17 (COMPleib; Gahinet & Laub 1997): D12 = [0 1; 0 0]
    pr = _problem("NN17")
    sol = hinf_lmi_synthesis(*pr.arrays, pr.nmeas, pr.ncont)
    assert np.isfinite(sol.gamma) and sol.gamma > 0
    mre, nrm = _loop(pr.arrays, sol, pr.nmeas, pr.ncont)
    assert mre < 0
    assert sol.gamma * (1 - 1e-3) <= nrm <= sol.gamma_k * (1 + 1e-3)


def test_singular_jw_poles_and_noise_free_measurement():
    # NN2 (COMPleib; Levine & Athans): undamped oscillator (poles +-j), D21 = 0
    pr = _problem("NN2")
    sol = hinf_lmi_synthesis(*pr.arrays, pr.nmeas, pr.ncont)
    mre, nrm = _loop(pr.arrays, sol, pr.nmeas, pr.ncont)
    assert mre < 0
    assert sol.gamma * (1 - 1e-3) <= nrm <= sol.gamma * (1 + 2e-3)  # measured: 1.0010


def test_gamma_max_below_optimum_is_infeasible():
    pr = _problem("AC4")
    with pytest.raises(HinfInfeasibleError, match="step 1"):
        hinf_lmi_synthesis(*pr.arrays, pr.nmeas, pr.ncont, gamma_max=0.3)


def test_unstabilisable_plant_is_infeasible():
    # unstable mode x2' = x2 not reachable from u
    a = np.diag([-1.0, 1.0])
    b = np.array([[1.0, 1.0], [1.0, 0.0]])
    c = np.array([[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]])
    d = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    # step 1 is infeasible: the solver reports it, or fails to converge on it
    with pytest.raises((HinfInfeasibleError, HinfNumericalError), match=r"step 1|solver"):
        hinf_lmi_synthesis(a, b, c, d, 1, 1)


_A, _B = np.array([[-1.0]]), np.array([[1.0, 1.0]])
_C, _D = np.array([[1.0], [1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"a": "x"}, "a must be a"),
        ({"a": np.array([1.0])}, "a must be a 2-D array"),
        ({"b": np.array([[np.nan, 1.0]])}, "b must be finite"),
        ({"a": np.ones((1, 2))}, "a must be square"),
        ({"c": np.ones((2, 2))}, "c 2 columns|b must have"),
        ({"d": np.ones((3, 2))}, "d must be 2x2"),
        ({"nmeas": 0}, "nmeas must satisfy"),
        ({"nmeas": True}, "nmeas must be an int"),
        ({"ncont": 2}, "ncont must satisfy"),
        ({"ncont": 1.0}, "ncont must be an int"),
        ({"solver": "NOPE"}, "solver must be one of"),
        ({"tol": 0.5}, "tol must be a float"),
        ({"tol": float("nan")}, "tol must be a float"),
        ({"gamma_max": -1.0}, "gamma_max must be a finite float > 0"),
        ({"gamma_max": float("inf")}, "gamma_max must be a finite float > 0"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"a": _A, "b": _B, "c": _C, "d": _D, "nmeas": 1, "ncont": 1}
    args.update(kwargs)
    with pytest.raises(MuarcError, match=match) as ei:
        hinf_lmi_synthesis(**args)
    assert isinstance(ei.value, ValueError)


def test_missing_cvxpy_raises_lmi_unavailable(monkeypatch):
    import builtins

    real = builtins.__import__

    def fake(name, *a, **k):
        if name == "cvxpy":
            raise ImportError("no cvxpy")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(LmiUnavailableError, match=r'pip install "muarc\[lmi\]"') as ei:
        hinf_lmi_synthesis(_A, _B, _C, _D, 1, 1)
    assert isinstance(ei.value, ImportError) and isinstance(ei.value, MuarcError)


def test_scs_solver_option():
    a, b = np.array([[-1.0]]), np.array([[1.0, 1.0]])
    c = np.array([[1.0], [0.0], [1.0]])
    d = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = hinf_lmi_synthesis(a, b, c, d, 1, 1, solver="scs", tol=1e-6)
    assert sol.solver == "SCS"
    assert sol.gamma == pytest.approx(1 / np.sqrt(2), rel=1e-2)
