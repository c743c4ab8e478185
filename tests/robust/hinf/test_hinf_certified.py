"""A gamma that is always true (issue #10, scope 1): regression tests of the reported defects.

Every returned gamma is checked here against the returned loop with
``control.linfnorm`` (SLICOT AB13DD through python-control, independent of
muarc's certification) and a closed-loop pole test.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from slycot import sb10fd

from muarc.robust.genplant import lft_lower_arrays
from muarc.robust.hinf.hinfsyn import hinf_fixed_gamma, hinfsyn
from muarc.robust.hinf.riccati import ric_stable

S = ct.tf("s")
EPS = np.finfo(float).eps


def norm_bound(r, rtol=1e-6):
    """Largest H-inf norm an independent evaluation of ``r.closed_loop`` may return.

    muarc certifies with AB13DD (no equilibration) and states how far a second AB13DD
    (equilibrated, as ``control.linfnorm``) and the response at the peak disagree with
    it: ``norm_spread >= |nrm - achieved| / max(nrm, achieved)``, so ``nrm <= achieved /
    (1 - spread) <= gamma / (1 - spread)``.  On a badly conditioned loop the norm is
    only known to that precision; ``rtol`` (AB13DD's 1e-10 and rounding, with margin)
    comes on top.
    """
    return r.gamma * (1 + rtol) / (1 - r.diagnostics["norm_spread"])


def check_certified(r, rtol=1e-6):
    """Stable returned loop whose independent H-inf norm is within :func:`norm_bound`."""
    cl = r.closed_loop
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    nrm = ct.linfnorm(cl)[0]
    assert nrm <= norm_bound(r, rtol)
    spread = r.diagnostics["norm_spread"]
    assert abs(r.achieved - nrm) <= (rtol + spread) * max(r.achieved, nrm)
    assert r.achieved <= r.gamma


def augw_g0():
    """Issue #10: augw mixed sensitivity of G0 = 1/(s^2 + 11 s + 10)."""
    G0 = ct.tf([1], [1, 11, 10])
    return ct.augw(
        ct.ss(G0), ct.tf([0.5, 1], [1, 0.01]), ct.tf([0.1], [1]), ct.tf([1, 1], [0.01, 10])
    )


def stage_like(eps):
    """Stage-like plant 1/(0.61 s^2 + 12.3 s + eps) with an anti-resonance/resonance pair,
    weights W1 = (s/2 + 40 pi)/(s + 0.04 pi), W2 = 0.01, W3 = 0.5 (s + 200)/(0.01 s + 2000)
    (issue #10; the pair here: zeros 200 rad/s zeta 0.05, poles 300 rad/s zeta 0.03)."""
    pair = (S**2 / 200**2 + 2 * 0.05 * S / 200 + 1) / (S**2 / 300**2 + 2 * 0.03 * S / 300 + 1)
    G = pair / (0.61 * S**2 + 12.3 * S + eps)
    W1 = (S / 2 + 40 * np.pi) / (S + 0.04 * np.pi)
    W3 = 0.5 * (S + 200) / (0.01 * S + 2000)
    return ct.augw(ct.ss(G), W1, ct.tf(0.01, 1), W3)


def test_augw_g0_gamma_certified_and_optimal():
    # issue #10: muarc returned gamma = 26.85 while its own loop reached 2.13;
    # SLICOT (method="slycot") 1.349, control.hinfsyn 1.348 (printed in the issue)
    r = hinfsyn(augw_g0(), 1, 1)
    check_certified(r)
    assert r.status == "optimal"
    assert r.gamma == pytest.approx(1.3486, rel=1e-3)
    assert r.gamma == pytest.approx(hinfsyn(augw_g0(), 1, 1, method="slycot").gamma, rel=1e-3)


@pytest.mark.parametrize(
    # reference: control.hinfsyn (SLICOT SB10AD) on these plants, 6.387131 and 6.385114
    ("eps", "g_ref"),
    [(0.01, 6.387131), (1.0, 6.385114)],
)
def test_stage_like_plant(eps, g_ref):
    # issue #10: muarc gave 67.24 (its own loop 9.66) against SLICOT 6.40 on the
    # issue's version; on this version main gave 6.99 for both eps
    r = hinfsyn(stage_like(eps), 1, 1)
    check_certified(r)
    assert g_ref * (1 - 1e-9) <= r.gamma <= g_ref * (1 + 1e-3)


@pytest.mark.parametrize("g", [1.5, 2.0, 10.0, 20.0, 1e3])
def test_feasibility_is_monotone_above_the_optimum(g):
    # issue #10: the PSD test made feasibility non-monotone (1.5 passes, 2 fails,
    # 10 passes, 20 fails); every level above the optimum must give a certified K
    P = augw_g0()
    K = hinf_fixed_gamma(P, 1, 1, g)
    cl = ct.ss(*lft_lower_arrays(_arr(P), _arr(K), 1, 1))
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    assert ct.linfnorm(cl)[0] < g


def _arr(sys):
    return tuple(np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))


@pytest.mark.parametrize("seed", range(5))
def test_riccati_zero_solution_is_psd(seed):
    # H = [[A, R], [0, -A^T]] with A stable: X = 0 is the stabilising solution.  The
    # computed X has rounding-level eigenvalues of either sign (the reported -1.5e-16);
    # a PSD test relative to ||X|| rejected them.
    rng = np.random.default_rng(seed)
    n = 4
    a = rng.standard_normal((n, n)) - 3 * np.eye(n)
    r = rng.standard_normal((n, n))
    h = np.block([[a, -r @ r.T], [np.zeros((n, n)), -a.T]])
    res = ric_stable(h)
    assert res.ok and res.psd
    assert np.max(np.abs(res.X)) < 1e-12


def test_slow_unstable_pole_next_to_fast_one_is_not_a_jw_pole():
    # issue #10: A = diag(1e-3, -1e6) (stabilisable) raised HinfNumericalError: the
    # unstable +1e-3 pole was classed as an imaginary-axis pole (|Re| <= 1e-9 ||A||).
    # control.hinfsyn gives 1.415 (printed in the issue; 1.415214 on this plant)
    P = ct.ss(
        np.diag([1e-3, -1e6]),
        [[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]],
        [[1.0, 1.0], [0.0, 0.0], [1.0, 1.0]],
        [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    )
    r = hinfsyn(P, 1, 1)
    check_certified(r)
    assert r.shift == 0.0
    assert r.gamma == pytest.approx(1.415214, rel=1e-3)


# ---------------------------------------------------------------------------
# seeded random plants from the probe families (no harness in the repo
# before: the generator is here)
# ---------------------------------------------------------------------------
def random_plant(rng, jw=False, n_max=12):
    """Random regular plant: order 2..n_max, 1..3 channels each, nz = nu / nw = ny often."""
    import scipy.linalg as sla

    n = int(rng.integers(2, n_max + 1))
    nw, nz, nu, ny = (int(rng.integers(1, 4)) for _ in range(4))
    nz, nw = max(nz, nu), max(nw, ny)
    if rng.random() < 0.3:
        nz = nu
    if rng.random() < 0.3:
        nw = ny
    a = rng.standard_normal((n, n))
    if jw:
        kind = int(rng.integers(0, 3))
        if kind == 0:
            blocks = [np.zeros((1, 1))]
        elif kind == 1:
            blocks = [np.array([[0.0, 1.0], [0.0, 0.0]])]
        else:
            w = 10 ** rng.uniform(-1, 1)
            blocks = [np.array([[0.0, w], [-w, 0.0]])]
        m = blocks[0].shape[0]
        if m < n:
            blocks.append(rng.standard_normal((n - m, n - m)) - np.eye(n - m))
        t = rng.standard_normal((n, n)) + 2 * np.eye(n)
        a = np.linalg.solve(t, sla.block_diag(*blocks) @ t)
    b = rng.standard_normal((n, nw + nu))
    c = rng.standard_normal((nz + ny, n))
    d = np.zeros((nz + ny, nw + nu))
    d[:nz, nw:] = rng.standard_normal((nz, nu))
    d[nz:, :nw] = rng.standard_normal((ny, nw))
    if rng.random() < 0.5:
        d[:nz, :nw] = 0.3 * rng.standard_normal((nz, nw))
    return (a, b, c, d), ny, nu


def _nth(seed, k, jw):
    rng = np.random.default_rng(seed)
    for _ in range(k + 1):
        out = random_plant(rng, jw)
    return out


@pytest.mark.parametrize(
    # plants on which the jw-shift made main's gamma that of the shifted plant while
    # its loop on the original plant reached more (gamma / loop on main):
    # 15.451 / 15.672, 2.3265 / 2.3317, 8.3395 / 8.3729, 41.870 / 42.756, 3.7516 / 3.7648
    "k",
    [3, 5, 9, 12, 21],
)
def test_jw_shifted_design_certified_on_original_plant(k):
    (a, b, c, d), ny, nu = _nth(12, k, True)
    r = hinfsyn(ct.ss(a, b, c, d), ny, nu)
    check_certified(r)
    assert r.gamma <= _slycot_floor((a, b, c, d), ny, nu, r.gamma) * (1 + 1e-3)


@pytest.mark.parametrize(
    # main's method="slycot": gamma 7.4989 while the returned loop reached 15.727
    ("seed", "k"),
    [(11, 111)],
)
def test_slycot_method_loop_certified(seed, k):
    (a, b, c, d), ny, nu = _nth(seed, k, False)
    r = hinfsyn(ct.ss(a, b, c, d), ny, nu, method="slycot")
    check_certified(r)
    rr = hinfsyn(ct.ss(a, b, c, d), ny, nu)
    assert rr.gamma == pytest.approx(r.gamma, rel=2e-3)


def _slycot_floor(arrays, ny, nu, g):
    """g unless SB10FD certifies a loop at g / (1 + 1e-3) (then that level)."""
    a, b, c, d = arrays
    g1 = g / (1 + 1e-3)
    try:
        kk = sb10fd(a.shape[0], b.shape[1], c.shape[0], nu, ny, g1, a, b, c, d)[:4]
    except Exception:  # SLICOT refuses: no better level from it
        return g
    cl = ct.ss(*lft_lower_arrays(arrays, kk, ny, nu))
    if np.max(np.linalg.eigvals(cl.A).real) < 0 and ct.linfnorm(cl)[0] <= g1:
        return g1
    return g


def test_fast_path_and_slycot_disagreement_is_reported(monkeypatch):
    # a fixed-gamma solver that rejects every level below 2x the optimum: its loop at
    # the bracket reaches less than the rejected levels, so the search is redone with
    # SLICOT SB10FD behind the own test and finds the optimum
    import importlib

    H = importlib.import_module("muarc.robust.hinf.solve")
    P = augw_g0()
    g_opt = hinfsyn(P, 1, 1).gamma
    real = H.solver

    def crippled(pr, method):
        f = real(pr, method)
        if method == "riccati":
            return lambda g: f(g) if g > 2 * g_opt else (False, "crippled", None, None)
        if method == "both":
            ric, sly = crippled(pr, "riccati"), real(pr, "slycot")
            return lambda g: ric(g) if ric(g)[0] else sly(g)
        return f

    monkeypatch.setattr(H, "solver", crippled)
    r = hinfsyn(P, 1, 1)
    check_certified(r)
    assert r.gamma == pytest.approx(g_opt, rel=2e-3)
    # the notes say that the fast path's verdicts were overruled and by what
    assert any("with both solvers" in n for n in r.notes)


@pytest.mark.parametrize("name", ["EB3", "EB4"])
def test_beam_problems_gamma_is_the_loops(name):
    # issue #10: on these COMPleib beam problems (Leibfritz 2004, benchmarks/data) the
    # jw-shifted design returned gamma 1.785 with loop 1.801 (EB3) and gamma 1.763 with
    # loop 3.80 (EB4); with shift=0 both gave a valid 1.79737 (printed in the issue).
    # LMI optimum (muarc.robust.hinf.lmi, CLARABEL): 1.7976 / 1.7973
    from tests.robust.hinf.test_hinf_benchmarks import hinf_problems

    pr = hinf_problems.load_problems([name])[0]
    r = hinfsyn(pr.sys, pr.nmeas, pr.ncont)
    check_certified(r)
    assert r.gamma == pytest.approx(1.79737, rel=1e-3)


def test_refined_evaluation_of_an_ill_conditioned_realisation():
    # G(s) = 1/(s + 1) - 1/(s + 3) realised through T = [[1, 2^24], [0, 1]] (every entry,
    # and T^-1, exact in binary): cond(jwI - A) ~ 2^48, so the plain evaluation is off by
    # ~1e-9 (relative) while the refined one holds the digits of the exact value
    from muarc.robust.hinf.certify import sigma_max_refined

    s = 2.0**24
    a = np.array([[-1.0, -2.0 * s], [0.0, -3.0]])
    b, c, d = np.array([[1.0 + s], [1.0]]), np.array([[1.0, -s - 1.0]]), np.zeros((1, 1))
    for w in (0.0, 1.0, 7.5):
        exact = abs(1 / (1j * w + 1) - 1 / (1j * w + 3))
        assert sigma_max_refined(a, b, c, d, w) == pytest.approx(exact, rel=8 * EPS)


def _ill_conditioned(seed):
    """A stable random loop seen through a similarity of condition ~1e8."""
    rng = np.random.default_rng(seed)
    n, m, p = 12, 2, 3
    a = rng.standard_normal((n, n))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.01) * np.eye(n)
    t = np.eye(n) + 1e3 * np.triu(rng.standard_normal((n, n)), 1)
    b, c = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    return t @ a @ np.linalg.inv(t), t @ b, c @ np.linalg.inv(t), rng.standard_normal((p, m))


@pytest.mark.parametrize("seed", [0, 1])
def test_stacked_evaluations_are_those_of_one_frequency_at_a_time(seed):
    # the certificate's peak search evaluates many frequencies per call: each value must be
    # the one-frequency value, to the last bit, for the search to take the same steps
    from muarc.robust.hinf.certify import sigma_max_refined
    from muarc.robust.norms import sigma_max

    m = _ill_conditioned(seed)
    ws = np.r_[0.0, np.geomspace(1e-3, 1e3, 9)]
    for f in (sigma_max, sigma_max_refined):
        assert f(*m, ws).tolist() == [f(*m, w) for w in ws]


def _compass(f, w, lo, rtol, iters=40):
    """One compass search at a time, one point per call: the reference of _ascend."""
    val, step = f(w), 0.02 * max(w, lo)
    for _ in range(iters):
        if step <= rtol * max(w, lo):
            break
        v, x = max((f(x), x) for x in (w - step, w + step) if x >= 0)
        if v > val:
            val, w = v, x
        else:
            step /= 2
    return val, w


def test_side_by_side_searches_take_the_steps_of_one_at_a_time():
    from muarc.robust.hinf.certify import _ascend, sigma_max_refined

    m = _ill_conditioned(2)
    calls = []

    def batched(ws):
        calls.append(len(ws))
        return sigma_max_refined(*m, ws)

    starts, lo = [0.0, 0.3, 2.0, 2.0, 40.0], 1e-2
    got = _ascend(batched, starts, lo, 1e-6)
    assert got == [_compass(lambda x: sigma_max_refined(*m, x), w, lo, 1e-6) for w in starts]
    assert len(calls) <= 41  # a round per call at most, whatever the guesses


def test_gamma_bounds_a_loop_whose_peak_ab13dd_reads_low():
    # property-test plant (seed 269, an integrator in A): the near-optimal loop is so
    # ill-conditioned (cond(A_cl) ~ 1e13) that AB13DD read its norm as 13775.752 and the
    # equilibrated AB13DD (control.linfnorm) as 13860.6; evaluated in 40-digit arithmetic
    # its peak is 13778.922 at 0.0233 rad/s: the old gamma 13775.752 was not a bound.  The
    # disputed peak is now re-read with the refined evaluation and gamma raised to it
    from muarc.robust.hinf.certify import sigma_max_refined
    from tests.robust.hinf.test_hinf_property import _plant

    arrays, ny, nu = _plant(269, True)
    assert np.min(np.abs(np.linalg.eigvals(arrays[0]))) < 1e-12  # a jw-axis pole
    r = hinfsyn(ct.ss(*arrays), ny, nu)
    cl = r.closed_loop
    m = (cl.A, cl.B, cl.C, cl.D)
    peak = max(sigma_max_refined(*m, w) for w in 0.0233 * (1 + np.linspace(-0.02, 0.02, 9)))
    assert peak > 13778.9  # the refined reading sees the true peak (13778.922 in 40 digits)
    assert r.gamma >= peak * (1 - 1e-9)
    assert r.achieved == r.gamma
    assert any("re-read accurately" in n for n in r.notes)


def test_lower_bound_is_below_gamma_when_the_tests_were_overruled():
    # property-test plant (seed 233, no jw poles): optimal gamma 0 (the loop's terms cancel;
    # gamma 8.4e-16), but the fixed-gamma tests rejected every level below 1.17e-5 and
    # lower_bound reported that rejected level, 1.4e10 x gamma.  Verdicts the returned loop
    # contradicts bound nothing: lower_bound is then the Parrott bound (0 here)
    from tests.robust.hinf.test_hinf_property import _plant

    arrays, ny, nu = _plant(233, False)
    r = hinfsyn(ct.ss(*arrays), ny, nu)
    assert r.gamma < 1e-12
    assert any("the tests rejected gamma" in n for n in r.notes)
    assert r.diagnostics["lower_bound"] == r.diagnostics["parrott_bound"] == 0.0
