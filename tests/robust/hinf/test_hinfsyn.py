"""Tests of muarc.robust.hinfsyn (gamma-optimal H-infinity synthesis)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
import scipy.optimize as so
from slycot import sb10ad

from muarc.robust.closed_loop import lft
from muarc.robust.errors import (
    HinfAssumptionError,
    HinfInfeasibleError,
    PartitionError,
    RobustError,
)
from muarc.robust.hinf.hinfsyn import hinf_fixed_gamma, hinfsyn
from muarc.robust.hinf.riccati_solver import prepare_problem
from muarc.robust.norms import hinfnorm
from muarc.robust.plant_check import as_generalized_plant
from muarc.studies.chen2013.generalized_plant import paper_generalized_plant
from tests.robust.hinf.test_hinf_certified import norm_bound


def _plant(seed, n=4, nw=2, nz=2, d11=True):
    """Random plant with D12, D21 full rank (single u, single y), D22 = 0."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n))
    b = rng.standard_normal((n, nw + 1))
    c = rng.standard_normal((nz + 1, n))
    d = np.zeros((nz + 1, nw + 1))
    d[:nz, nw] = rng.standard_normal(nz)
    d[nz, :nw] = rng.standard_normal(nw)
    if d11:
        d[:nz, :nw] = 0.5 * rng.standard_normal((nz, nw))
    return ct.ss(a, b, c, d)


def _scalar_plant():
    """x' = x + w1 + u, z = [x; u], y = x + w2 (DGKF 1989 standard problem, scalar)."""
    return ct.ss(
        [[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]], [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]
    )


def _scalar_gamma_opt():
    # DGKF (1989) Thm. 3 on the scalar plant: X = Y = (a + sqrt(a^2 + 1 - g^-2)) / (1 - g^-2)
    # with a = 1; feasibility ends where rho(XY) = X^2 = g^2.
    def xg(g):
        k = 1.0 - g**-2
        return (1.0 + np.sqrt(1.0 + k)) / k - g

    return so.brentq(xg, 1.01, 100.0, xtol=1e-14)


@pytest.mark.parametrize("method", ["riccati", "slycot"])
def test_scalar_dgkf_gamma_opt(method):
    gopt = _scalar_gamma_opt()
    r = hinfsyn(_scalar_plant(), 1, 1, method=method, gamma_tol=1e-6)
    assert r.gamma == pytest.approx(gopt, rel=1e-5)
    assert r.gamma >= gopt * (1 - 1e-9)
    assert hinfnorm(r.closed_loop)[0] <= norm_bound(r)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("d11", [True, False])
def test_riccati_vs_slycot_vs_sb10ad(seed, d11):
    P = _plant(seed, d11=d11)
    r1 = hinfsyn(P, 1, 1, gamma_tol=1e-6)
    r2 = hinfsyn(P, 1, 1, method="slycot", gamma_tol=1e-6)
    g_sb = sb10ad(4, 3, 3, 1, 1, 10 * r1.gamma, P.A, P.B, P.C, P.D, job=1, gtol=1e-8)[0]
    assert r1.gamma == pytest.approx(r2.gamma, rel=1e-5)
    assert r1.gamma == pytest.approx(g_sb, rel=1e-4)
    # closed loop at the default tolerance (1e-3): stable and within the bound
    for m in ("riccati", "slycot"):
        r = hinfsyn(P, 1, 1, method=m)
        assert r.diagnostics["cl_max_real_pole"] < 0
        assert hinfnorm(r.closed_loop)[0] <= norm_bound(r)
        assert r.gamma == pytest.approx(r1.gamma, rel=1e-3)
    # history: every feasible gamma exceeds every infeasible one (monotone test)
    feas = [g for g, ok in r1.history if ok]
    infe = [g for g, ok in r1.history if not ok]
    assert min(feas) > max(infe)


def test_d22_nonzero_handled():
    P = _plant(3)
    d = np.array(P.D)
    d[-1, -1] = 0.7
    P2 = ct.ss(P.A, P.B, P.C, d)
    r0 = hinfsyn(P, 1, 1)
    r = hinfsyn(P2, 1, 1)
    # D22 is a loop transformation: same optimal gamma
    assert r.gamma == pytest.approx(r0.gamma, rel=2e-3)
    assert hinfnorm(r.closed_loop)[0] <= norm_bound(r)


def test_fixed_gamma():
    P = _plant(1)
    g = hinfsyn(P, 1, 1, gamma_tol=1e-5).gamma
    K = hinf_fixed_gamma(P, 1, 1, 1.2 * g)
    nrm = hinfnorm(lft(P, K, 1, 1))[0]
    assert nrm < 1.2 * g
    with pytest.raises(HinfInfeasibleError, match="infeasible") as ei:
        hinf_fixed_gamma(P, 1, 1, 0.95 * g)
    assert ei.value.gamma == pytest.approx(0.95 * g)


def test_gamma_max_infeasible_raises():
    P = _plant(2)
    g = hinfsyn(P, 1, 1).gamma
    with pytest.raises(HinfInfeasibleError, match="gamma_max"):
        hinfsyn(P, 1, 1, gamma_max=0.5 * g)
    r = hinfsyn(P, 1, 1, gamma_max=3 * g)
    assert r.gamma == pytest.approx(g, rel=2e-3)


# ------------------------------------------------------------------ paper problem
def test_paper_plant_units_independent_and_shift():
    r_um = hinfsyn(paper_generalized_plant(units="um"))
    r_m = hinfsyn(paper_generalized_plant(units="m"))
    assert r_um.gamma == pytest.approx(r_m.gamma, rel=1e-6)
    # paper §4.2: the printed weights give a floor of gamma = 100 (|wu(0) wd(0)|)
    assert 100.0 < r_um.gamma < 100.0 * (1 + 1e-3)
    # default: the unshifted plant first (the integrator of G1 is stabilisable and
    # detectable); its bracket closes, so no jw-shifted design is used
    assert r_um.shift == 0.0 and r_um.status == "optimal"
    assert len(r_um.diagnostics["shifted_poles"]) == 0
    # the automatic shift rule of the fallback: the integrator moved by 1e-3 x the
    # smallest nonzero |pole| (wd pole at 20 rad/s)
    pd = as_generalized_plant(paper_generalized_plant(units="um"), None, None)
    pr = prepare_problem(pd.arrays, pd.nmeas, pd.ncont, None, True)
    assert pr.shift == pytest.approx(0.02, rel=1e-6)
    assert len(pr.shifted) == 1
    r0 = hinfsyn(paper_generalized_plant(units="um"), shift=0.02)
    assert r0.shift == pytest.approx(0.02, rel=1e-6)
    assert r0.gamma == pytest.approx(r_um.gamma, rel=1e-3)
    for r in (r_um, r_m, r0):
        assert r.diagnostics["cl_max_real_pole"] < 0
        assert hinfnorm(r.closed_loop)[0] <= norm_bound(r)


@pytest.mark.slow
def test_paper_plant_vs_python_control():
    gp = paper_generalized_plant(units="um")
    g_ct = ct.hinfsyn(gp.sys, 1, 1)[2]
    r = hinfsyn(gp)
    r2 = hinfsyn(gp, method="slycot")
    assert r.gamma == pytest.approx(g_ct, rel=1e-3)
    assert r2.gamma == pytest.approx(g_ct, rel=1e-3)


# ------------------------------------------------------------------ bad inputs
def _with(P, **mods):
    a, b, c, d = (np.array(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    mats = {"A": a, "B": b, "C": c, "D": d}
    for k, (idx, v) in mods.items():
        mats[k][idx] = v
    return ct.ss(mats["A"], mats["B"], mats["C"], mats["D"])


_P = _plant(0)


def _unstabilisable():
    # extra unstable mode not reachable from u (but driven by nothing else either)
    a = np.zeros((5, 5))
    a[:4, :4] = _P.A
    a[4, 4] = 1.0
    b = np.vstack([_P.B, [[1.0, 0.0, 0.0]]])
    c = np.hstack([_P.C, np.ones((3, 1))])
    return ct.ss(a, b, c, _P.D)


def _undetectable():
    a = np.zeros((5, 5))
    a[:4, :4] = _P.A
    a[4, 4] = 1.0
    b = np.vstack([_P.B, np.ones((1, 3))])
    c = np.hstack([_P.C, [[1.0], [0.0], [0.0]]])
    return ct.ss(a, b, c, _P.D)


def _jw_zero_p12():
    # P12 = [1/(s+1) s / (s+1)... ]: z = [x; 0*u] -> replace by z1 = x, z2 = u - u, use
    # z = [x - x_2 ...]; simplest: plant x' = -x + u, z = [s/(s+1) u] has a zero at s = 0
    a = np.array([[-1.0]])
    b = np.array([[1.0, 0.0, 1.0]])
    c = np.array([[-1.0], [0.0], [1.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    # z1 = -x + u = s/(s+1) u (zero at 0), z2 = 0 -> D12 = [1; 0] full rank
    return ct.ss(a, b, c, d)


def _jw_zero_p21():
    # y = -x + w1 with x' = -x + w1 + u: P21 = [s/(s+1), 0] has a zero at s = 0
    a = np.array([[-1.0]])
    b = np.array([[1.0, 0.0, 1.0]])
    c = np.array([[1.0], [0.0], [-1.0]])
    d = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    return ct.ss(a, b, c, d)


def _jw_zero_p12_at_2():
    # z1 = (s^2 + 4)/(s + 1)^2 u: P12 loses rank at w = 2 rad/s
    a = np.array([[0.0, 1.0], [-1.0, -2.0]])
    b = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
    c = np.array([[3.0, -2.0], [0.0, 0.0], [1.0, 0.0]])
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return ct.ss(a, b, c, d)


BAD = [
    (lambda: (_P, 0, 1), PartitionError, "nmeas must satisfy"),
    (lambda: (_P, 3, 1), PartitionError, "nmeas must satisfy"),
    (lambda: (_P, 1, 5), PartitionError, "ncont must satisfy"),
    (lambda: (_P, 1.0, 1), TypeError, "nmeas must be an int"),
    (lambda: (np.eye(2), 1, 1), TypeError, "StateSpace"),
    (lambda: (_with(_P, A=((0, 0), np.nan)), 1, 1), HinfAssumptionError, "NaN"),
    (lambda: (_unstabilisable(), 1, 1), HinfAssumptionError, "stabilisable"),
    (lambda: (_undetectable(), 1, 1), HinfAssumptionError, "detectable"),
]

# singular problems: refused with regularize=False (solved by default, see
# tests/robust/test_hinf_singular.py)
SINGULAR = [
    (lambda: (_with(_P, D=((slice(0, 2), 2), 0.0)), 1, 1), "D12"),
    (lambda: (_with(_P, D=((2, slice(0, 2)), 0.0)), 1, 1), "D21"),
    (lambda: (_jw_zero_p12(), 1, 1), r"P12 .*w = 0 rad/s"),
    (lambda: (_jw_zero_p21(), 1, 1), r"P21 .*w = 0 rad/s"),
    (lambda: (_jw_zero_p12_at_2(), 1, 1), r"P12 .*w = 2 rad/s"),
]


@pytest.mark.parametrize(("make", "exc", "msg"), BAD)
def test_bad_inputs(make, exc, msg):
    P, ny, nu = make()
    with pytest.raises(exc, match=msg):
        hinfsyn(P, ny, nu)


@pytest.mark.parametrize(("make", "msg"), SINGULAR)
def test_singular_refused_without_regularization(make, msg):
    P, ny, nu = make()
    with pytest.raises(HinfAssumptionError, match=msg):
        hinfsyn(P, ny, nu, regularize=False)


def test_error_classes_are_builtin_subclasses():
    assert issubclass(HinfAssumptionError, ValueError)
    assert issubclass(HinfInfeasibleError, ValueError)
    assert issubclass(HinfAssumptionError, RobustError)


def test_assumption_error_carries_tag():
    with pytest.raises(HinfAssumptionError) as ei:
        hinfsyn(_jw_zero_p12(), 1, 1, regularize=False)
    assert ei.value.assumption == "jw_zero_P12"
    assert ei.value.frequency == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        ({"method": "lmj"}, "method must be"),
        ({"gamma_tol": 0.0}, "gamma_tol"),
        ({"shift": -1.0}, "shift must be"),
    ],
)
def test_bad_options(kw, msg):
    P = paper_generalized_plant()
    with pytest.raises(ValueError, match=msg):
        hinfsyn(P, **kw)


def _dk_scaled_paper_plant():
    """Paper plant (rho = 1e-4, integrator) scaled by the order-2 D fitted after 2 D-K steps.

    Before the Riccati/jw-zero tolerance fixes this plant gave "no feasible gamma:
    Y-Riccati: Hamiltonian has imaginary-axis eigenvalues" (riccati) and a false
    "P12 must have no imaginary-axis zeros ... at w = 0" (fast D zero ~6.6e5 rad/s).
    """
    from muarc.robust.blocks import BlockStructure
    from muarc.robust.dk.musyn import musyn
    from muarc.robust.dk.steps import scale_plant

    gp = paper_generalized_plant(perf_scale=1e-4)
    res = musyn(gp, omega=np.geomspace(0.1, 1e5, 121), max_iter=2, d_order=2)
    return scale_plant(gp.sys, BlockStructure.from_matlab(gp.blk()), res.d_fit, 1, 1)


def _slow_d_paper_plant(pole=0.2):
    """Paper plant (rho = 1e-4) with D(s) = 3 (s + 2)/(s + pole) on the uncertainty channel."""
    P = paper_generalized_plant(perf_scale=1e-4).sys
    d = ct.ss(ct.tf([3.0, 6.0], [1.0, pole]))
    di = ct.ss(ct.tf([1.0, pole], [3.0, 6.0]))
    one = ct.ss([], [], [], [[1.0]])
    return ct.series(ct.append(di, one, one, one), P, ct.append(d, one, one, one))


@pytest.mark.parametrize("make", [_dk_scaled_paper_plant, _slow_d_paper_plant])
def test_d_scaled_paper_plant_riccati_matches_slycot(make):
    P = make()
    assert np.min(np.abs(np.linalg.eigvals(P.A))) < 1e-9  # the integrator is there
    res = {
        (m, sh): hinfsyn(P, 1, 1, method=m, shift=sh)
        for m in ("riccati", "slycot")
        for sh in (None, 0.0, 1e-2)
    }
    g_ref = res[("slycot", None)].gamma
    for r in res.values():
        assert r.gamma == pytest.approx(g_ref, rel=1e-3)
        assert r.diagnostics["cl_max_real_pole"] < 0
        # closed loop on the unshifted plant: within the bisection tolerance of gamma
        assert hinfnorm(r.closed_loop)[0] <= r.gamma * (1 + 1e-3)
