"""robstab: closed forms (Routh–Hurwitz), MATLAB's printed example, dense sampling."""

import importlib.util
from pathlib import Path

import control as ct
import numpy as np
import pytest

import muarc.uncertain as unc
from muarc.robust.uncertain.analysis.destabilize import LoopModel
from muarc.robust.uncertain.errors import UncertainTypeError
from muarc.uncertain import feedback, robstab, ureal, uss

# the published problems, one copy shared with benchmarks/bench_robstab.py
_SPEC = importlib.util.spec_from_file_location(
    "robstab_problems", Path(__file__).resolve().parents[4] / "benchmarks" / "robstab_problems.py"
)
robstab_problems = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(robstab_problems)


def matlab_two_mass():
    """MATLAB doc "Robust Stability and Worst-Case Gain of Uncertain System"."""
    return robstab_problems.two_mass(unc)


def ee5235_example4(wide: bool):
    """Seiler, EE5235 notes "Robust stability margin", Example 4 (wide or narrow ranges)."""
    return robstab_problems.ee5235(unc, wide)


def q1q2_loop():
    """MATLAB Robust Control Toolbox tutorial's q1, q2 loop in unit feedback."""
    return robstab_problems.q1q2(unc)


def second_order(c, k):
    return uss([[0, 1], [-k, -c]], [[0], [1]], [[1, 0]], [[0]])


def check_destabilizer(r):
    """The returned perturbation has size `upper` and is verified unstable."""
    assert r.destabilizing_pole.real >= 0
    s = r.destabilizing_sample
    assert s is not None
    assert np.max(s.poles().real) >= -1e-9 * max(1.0, abs(r.destabilizing_pole))
    sizes = [abs(v) for v in r.destabilizing_normalized.values()]
    assert max(sizes) == pytest.approx(r.upper, rel=1e-9)


def test_damping_crossing_routh_hurwitz():
    # s^2 + c s + k: stable iff c > 0 and k > 0 (Routh–Hurwitz).  c = 0.4 ± 0.2 loses
    # stability at δ_c = -2, k = 4 ± 1 at δ_k = -4: margin min(2, 4) = 2, crossing at
    # ω = sqrt(k) of the destabilising k.
    c = ureal("c", 0.4, plusminus=0.2)
    k = ureal("k", 4.0, plusminus=1.0)
    r = robstab(second_order(c, k), n_grid=20)  # the base grid is refined at the peak
    # lower: a μ upper bound on a refined grid, pruned at 1 % (prune_rtol)
    assert 2.0 * 0.99 <= r.lower <= 2.0 * (1 + 1e-9)
    assert r.upper == pytest.approx(2.0, rel=1e-6)
    check_destabilizer(r)
    assert r.destabilizing["c"] == pytest.approx(0.0, abs=1e-6)
    kd = r.destabilizing["k"]
    assert 2.0 - 1e-6 <= kd <= 6.0 + 1e-6
    assert r.critical_frequency == pytest.approx(np.sqrt(kd), rel=1e-6)
    assert "robustly stable" in r.status


def test_stiffness_crossing_at_zero_frequency():
    # k = 1 ± 0.8 reaches k = 0 at δ_k = -1.25 before c does (δ_c = -2): a real pole
    # crosses at s = 0 (det(I - M(0)Δ) = 0)
    c = ureal("c", 0.4, plusminus=0.2)
    k = ureal("k", 1.0, plusminus=0.8)
    r = robstab(second_order(c, k))
    assert r.upper == pytest.approx(1.25, rel=1e-6)
    assert 1.25 * 0.99 <= r.lower <= 1.25 * (1 + 1e-9)
    assert r.critical_frequency == pytest.approx(0.0, abs=1e-6)
    assert r.destabilizing["k"] == pytest.approx(0.0, abs=1e-6)
    check_destabilizer(r)


def test_third_order_routh_closed_form_not_robustly_stable():
    # s^3 + a2 s^2 + a1 s + a0, a2 = 2 ± 0.5, a1 = 3 ± 1, a0 = 4 ± 1 (companion form,
    # each atom once).  Routh–Hurwitz: stable iff a2, a0 > 0 and a2 a1 > a0; the worst
    # corner (a2, a1 low, a0 high) gives 0.5 α² − 4.5 α + 2 = 0, α = 4.5 − sqrt(16.25),
    # the poles ±j sqrt(a1) at a1 = 3 − α.
    a2 = ureal("a2", 2.0, plusminus=0.5)
    a1 = ureal("a1", 3.0, plusminus=1.0)
    a0 = ureal("a0", 4.0, plusminus=1.0)
    G = uss([[0, 1, 0], [0, 0, 1], [-a0, -a1, -a2]], [[0], [0], [1]], [[1, 0, 0]], [[0]])
    alpha = 4.5 - np.sqrt(16.25)
    r = robstab(G, n_grid=20)  # one crossing: the base grid is refined at the peak
    assert r.upper == pytest.approx(alpha, rel=1e-6)
    assert alpha * (1 - 2e-2) <= r.lower <= alpha * (1 + 1e-9)
    assert r.critical_frequency == pytest.approx(np.sqrt(3.0 - alpha), rel=1e-5)
    assert r.destabilizing["a2"] == pytest.approx(2.0 - 0.5 * alpha, rel=1e-6)
    assert r.destabilizing["a0"] == pytest.approx(4.0 + alpha, rel=1e-6)
    assert "not robustly stable" in r.status
    check_destabilizer(r)


def check_independent(r, exact, rtol=0.01):
    """lower: a μ certificate (1/sup of the sweep's bound), upper: a verified destabiliser.

    Neither is a copy of the other: the sweep's own peak reaches the destabiliser's
    μ (1/upper) at the critical frequency, and lower is 1/that peak as computed.
    """
    assert "inconsistent" not in r.status
    assert r.lower == pytest.approx(1.0 / np.max(r.mu_upper), rel=2e-8)
    assert exact * (1 - rtol) <= r.lower <= exact * (1 + 1e-9)
    assert exact * (1 - 1e-9) <= r.upper <= exact * (1 + 1e-6)
    check_destabilizer(r)


def test_matlab_robstab_example():
    # MATLAB prints LowerBound 2.8826, UpperBound 2.8864, CriticalFrequency 575.0339,
    # wcus.k = 1.5773 (4 decimals); the lightly damped 575 rad/s peak must be reached by
    # the sweep itself (no lower bound copied from the upper one)
    T = matlab_two_mass()
    assert T.repetitions == {"k": 1, "m1": 1, "m2": 1}
    r = robstab(T)
    assert r.upper == pytest.approx(2.8864, abs=1e-4)
    assert r.critical_frequency == pytest.approx(575.0339, abs=1e-3)
    assert r.destabilizing["k"] == pytest.approx(1.5773, abs=1e-4)
    assert 2.8826 <= r.lower <= r.upper  # at least MATLAB's lower bound
    check_independent(r, r.upper, rtol=1e-3)


@pytest.mark.parametrize(("wide", "exact"), [(True, 2**-0.5), (False, 2**0.5)])
def test_ee5235_example4_repeated_parameters(wide, exact):
    # normalised δ_a = a − 2, δ_b = (b − 4)/0.5 (wide): c2 = (1 + δ_a)(1 + δ_b) + δ_a δ_b,
    # at δ = (t, −t) c2 = 1 − 2t², zero at t = 1/√2 (a real pole at s = 0; c1 = 3 > 0
    # there); the narrow ranges halve both: 1 − t²/2, t = √2.  a enters 3 times, b twice.
    T = ee5235_example4(wide)
    assert T.repetitions == {"a": 3, "b": 2}
    r = robstab(T)
    check_independent(r, exact)
    assert r.critical_frequency == pytest.approx(0.0, abs=1e-6)
    da = r.destabilizing_normalized["a"]
    assert abs(da) == pytest.approx(exact, rel=1e-6)
    assert r.destabilizing_normalized["b"] == pytest.approx(-da, rel=1e-6)


def test_q1q2_loop_hurwitz_crossing():
    # closed loop s³ + (S+1)s² + (S+3)s + 6S + 2P + 1.01 (S = q1 + q2, P = q1 q2) with
    # q1 = 1.4 − 1.1α at its lower edge: Routh–Hurwitz (S+1)(S+3) = 6S + 2P + 1.01 first
    # holds at α = 3/11, q2 = 0.85 + 0.85·δ2 inside its range (MATLAB prints
    # LowerBound 0.2722, and an UpperBound 1.2389 that is not a margin)
    T = q1q2_loop()
    r = robstab(T)
    check_independent(r, 3.0 / 11.0)
    q1 = r.destabilizing["q1"]
    assert q1 == pytest.approx(1.4 - 1.1 * 3.0 / 11.0, rel=1e-6)
    w2 = 1.0 + 3.0 + q1 + r.destabilizing["q2"]  # crossing at ω² = a1 = S + 3
    assert r.critical_frequency == pytest.approx(np.sqrt(w2 - 1.0), rel=1e-5)


def dense_sampled_margin(sys, n_dir=80):
    """Smallest destabilising scale over rays through a dense set of box directions.

    80 rays 4.5° apart, both negative axes among them; in the loops below every ray
    with δ_m = −1 after scaling to the box (a quarter of them) meets m = 0 at 10/3.
    """
    model = LoopModel(sys)
    idx = model.real_idx
    assert len(idx) == 2
    best = np.inf
    for th in np.linspace(0, 2 * np.pi, n_dir, endpoint=False):
        d = np.array([np.cos(th), np.sin(th)])
        d /= np.max(np.abs(d))
        v = model.zero()
        v[idx[0]], v[idx[1]] = float(d[0]), float(d[1])
        found = model.boundary(v, 6.0, n_scan=30)
        if found is not None:
            best = min(best, found[0])
    return best


def msd_pd(row_form: bool):
    """Mass-spring-damper (uncertain mass and stiffness) under PD control with a filter.

    ``row_form``: x'' = (1/m)(u − k x − 0.05 x') keeps m once; the entry-wise form
    (−k/m, −0.05/m, 1/m) carries it twice.
    """
    m = ureal("m", 1.0, percentage=30)
    k = ureal("k", 2.0, percentage=40)
    if row_form:
        from muarc.uncertain import umat

        A = umat([[0, 1], [0, 0]]) + umat([[0], [1]]) @ ((1 / m) * umat([[-k, -0.05]]))
        G = uss(A, [[0], [1 / m]], [[1, 0]], [[0]])
    else:
        G = uss([[0, 1], [-k / m, -0.05 / m]], [[0], [1 / m]], [[1, 0]], [[0]])
    return feedback(G * ct.tf([8.0, 3.0], [0.2, 1.0]), 1)


def test_bounds_bracket_dense_sampling_of_the_box():
    T = msd_pd(row_form=True)
    assert T.repetitions == {"k": 1, "m": 1}
    r = robstab(T)
    sampled = dense_sampled_margin(T)
    # m → 0 (δ_m = −1/0.3) makes the loop ill-posed first: margin 10/3
    assert sampled == pytest.approx(10.0 / 3.0, rel=1e-6)
    assert r.lower <= sampled * (1 + 1e-9)  # no destabilising sample below `lower`
    assert r.upper <= sampled * (1 + 1e-6)
    assert r.lower >= 0.99 * sampled


def test_bounds_bracket_dense_sampling_repeated_mass():
    # the same loop with m repeated twice (a [-2, 0] block): the D,G bound is looser
    T = msd_pd(row_form=False)
    assert T.repetitions == {"k": 1, "m": 2}
    r = robstab(T)
    sampled = dense_sampled_margin(T)
    assert sampled == pytest.approx(10.0 / 3.0, rel=1e-6)  # m → 0 first, as above
    assert r.lower <= sampled * (1 + 1e-9)
    assert r.upper <= sampled * (1 + 1e-6)
    assert r.lower >= 0.95 * sampled  # measured gap ≈ 1–3 % (reported)


def test_nominally_unstable_and_no_uncertainty():
    k = ureal("k", -1.0, plusminus=0.5)
    r = robstab(second_order(0.4, k))
    assert r.lower == 0.0 and r.upper == 0.0 and not r.nominal_stable
    r2 = robstab(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))
    assert r2.lower == np.inf and r2.upper == np.inf and r2.nominal_stable


def test_fixed_frequencies_only():
    c = ureal("c", 0.4, plusminus=0.2)
    k = ureal("k", 4.0, plusminus=1.0)
    r = robstab(second_order(c, k), omega=[0.5, 1.0, 5.0])
    assert set(r.omega) == {0.5, 1.0, 5.0}
    assert r.lower >= 2.0  # grid-only: the crossing frequencies are not analysed


def test_mixed_check_reuses_the_engine_and_keeps_both_certificates():
    # the re-check of the peak with mussv's mixed bound (the same D,G engine from a
    # fresh start); c alone: margin 1.5 at ω = 2 (the doctest's system)
    c = ureal("c", 0.3, plusminus=0.2)
    r = robstab(second_order(c, 4.0), mixed_check=True)
    assert any(stage == "μ upper bound sweep" for stage, *_ in r.history)
    # lower: the pruned sweep (prune_rtol 0.003); upper: bisected to 1e-9 relative
    assert 1.5 * 0.997 <= r.lower <= 1.5 * (1 + 1e-9)
    assert r.upper == pytest.approx(1.5, rel=1e-8)
    check_destabilizer(r)


BAD = [
    (lambda: robstab(np.eye(2)), UncertainTypeError, "expected an uncertain system"),
    (
        lambda: robstab(second_order(0.4, ureal("k", 1.0, plusminus=0.5)), rng=1),
        UncertainTypeError,
        "numpy.random.Generator",
    ),
    (
        lambda: robstab(second_order(0.4, ureal("k", 1.0, plusminus=0.5)), omega=[-1.0]),
        UncertainTypeError,
        "expected non-negative frequencies (rad/s), found [-1.]",
    ),
]


@pytest.mark.parametrize(("make", "exc", "msg"), BAD)
def test_bad_inputs(make, exc, msg):
    with pytest.raises(exc) as info:
        make()
    assert msg in str(info.value)


def test_boundary_root_finder_few_evaluations():
    # s² + c s + 4, c = 0.3 + 0.2δ: unstable exactly for δ < −1.5; along δ = −1 the
    # bracket [stable, unstable] closes to 1e-9 relative by regula falsi (Illinois)
    # in far fewer stability checks than bisection's ~30 after the scan
    c = ureal("c", 0.3, plusminus=0.2)
    model = LoopModel(second_order(c, 4.0))
    model.n_eval = 0
    t, pole = model.boundary([-1.0], 3.0)
    # unstable means Re p > 1e-10·|p| = 2e-10, i.e. t > 1.5 + 2e-9; bracket 1e-9·t
    t_star = 1.5 + 2e-9
    assert t_star <= t <= t_star * (1 + 1e-9) + 1e-15
    assert model.unstable([-t]) and not model.unstable([-1.5 * (1 - 1e-9)])
    assert pole.real >= 0 and abs(pole.imag) == pytest.approx(2.0, rel=1e-6)
    assert model.n_eval <= 12 + 12  # scan (12 points, one batched call) + shrink
    # stable along the whole ray: None, the scan only
    model.n_eval = 0
    assert model.boundary([1.0], 3.0) is None
    assert model.n_eval == 12


def test_boundary_repeated_call_reuses_the_first_result():
    # with one real parameter every random box point is a vertex ±1: the box search
    # asks the same question many times; only the first call evaluates
    c = ureal("c", 0.3, plusminus=0.2)
    model = LoopModel(second_order(c, 4.0))
    first = model.boundary([-1.0], 3.0)
    model.n_eval = 0
    assert model.boundary([-1.0], 3.0) == first and model.n_eval == 0
    assert model.boundary([1.0], 3.0) is None and model.n_eval == 12
    assert model.boundary([1.0], 3.0) is None and model.n_eval == 12
    # another scan range, another direction type: evaluated afresh
    assert model.boundary([-1.0], 2.0)[0] == pytest.approx(first[0], rel=1e-9)
    assert model.n_eval > 12
    n = model.n_eval
    assert model.boundary([-1.0 + 0j], 3.0)[0] == pytest.approx(first[0], rel=1e-9)
    assert model.n_eval > n


def test_mu_sweep_default_grid_is_the_log_grid_plus_zero_and_resonances():
    # one default grid (muarc.robust.freqresp.default_omega): the μ sweeps' options
    # add ω = 0 and ω_d + k|σ|, k = −4…4, for every pole with damping ≤ 0.3
    from muarc.robust.freqresp import default_omega, pole_band

    a = np.array([[0.0, 1.0, 0.0], [-100.0, -1.0, 0.0], [0.0, 0.0, -2.0]])  # ζ = 0.05, 2
    lo, hi = pole_band(a)
    assert (lo, hi) == pytest.approx((0.2, 100.0), rel=1e-12)
    sigma, wd = 0.5, np.sqrt(100.0 - 0.25)
    want = np.unique(np.r_[np.geomspace(lo, hi, 7), 0.0, wd + sigma * np.arange(-4, 5)])
    got = default_omega(a, 7, zero=True, zeta_max=0.3)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)
    # the plain log grid of D-K iteration and the reports, unchanged
    np.testing.assert_allclose(default_omega(a, 7), np.geomspace(lo, hi, 7), rtol=1e-15)
