"""Fixed-structure H-inf synthesis (muarc.robust.hinfstruct) and its parametrisations."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from muarc.robust import hinfstruct, hinfsyn, lft
from muarc.robust.errors import PartitionError, RobustInputError, RobustTypeError
from muarc.robust.tuning.hinfstruct import HinfstructError
from muarc.robust.tuning.nonsmooth import min_norm_hull
from muarc.robust.tuning.objective import HinfObjective, _refine_peak
from muarc.robust.tuning.structures import (
    PI,
    PID,
    FixedOrder,
    Gain,
    LeadLag,
    LowPass1,
    LowPass2,
    Notch,
    Param,
    StaticGain,
    Tunable,
)


def first_order(a=-1.0, b=1.0, rho=1.0):
    """``x' = a x + w + b u``, ``z = [x; rho u]``, ``y = x``."""
    return ct.ss([[a]], [[1.0, b]], [[1.0], [0.0], [1.0]], [[0, 0], [0, rho], [0, 0]])


def norm_first_order(k, a=-1.0, b=1.0, rho=1.0):
    """Closed form: pole ``a + b k`` < 0, peak at w = 0: ``sqrt(1 + rho^2 k^2) / -(a + b k)``."""
    p = a + b * k
    return np.sqrt(1.0 + (rho * k) ** 2) / -p if p < 0 else np.inf


def two_state_plant():
    a = np.array([[0.0, 1.0], [-2.0, -0.3]])
    b1, b2 = np.array([[0.0], [1.0]]), np.array([[0.0], [1.0]])
    c1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    c2 = np.array([[1.0, 0.2]])
    d = np.array([[0.0, 0.0], [0.0, 0.5], [0.1, 0.0]])
    return ct.ss(a, np.hstack([b1, b2]), np.vstack([c1, c2]), d)


# --------------------------------------------------------------------------
# known optima
# --------------------------------------------------------------------------
@pytest.mark.parametrize(("a", "rho"), [(-1.0, 1.0), (-2.0, 0.5)])
def test_static_siso_known_optimum(a, rho):
    # d/dm [sqrt(1 + rho^2 m^2) / (m - a)] = 0 at m = -k = -1 / (rho^2 a)
    k_opt = 1.0 / (rho**2 * a)
    res = hinfstruct(
        first_order(a, 1.0, rho), 1, 1, order=0, rng=np.random.default_rng(1), starts=2
    )
    # the optimiser stops on a relative decrease of 1e-9: gamma (quadratic near the
    # smooth minimum) within 1e-8, k within 1e-4
    assert res.gamma == pytest.approx(norm_first_order(k_opt, a, 1.0, rho), rel=1e-8)
    assert float(res.K.D[0, 0]) == pytest.approx(k_opt, rel=1e-4)
    assert res.K.nstates == 0 and res.local_optimum


def test_multi_model_worst_case_is_the_kink():
    # plant 1 wants k = -1, plant 2 (control gain of the other sign) wants k > 0: the
    # worst case is minimal where the two norms cross, a nonsmooth point
    p1, p2 = (-1.0, 1.0, 1.0), (-1.0, -0.5, 1.0)

    def worst(k):
        return max(norm_first_order(k, *p1), norm_first_order(k, *p2))

    ref = minimize_scalar(worst, bounds=(-1.9, 1.9), method="bounded", options={"xatol": 1e-12})
    res = hinfstruct(
        [first_order(*p1), first_order(*p2)], 1, 1, rng=np.random.default_rng(0), starts=2
    )
    k = float(res.K.D[0, 0])
    assert res.gamma == pytest.approx(ref.fun, rel=1e-7)
    assert k == pytest.approx(ref.x, abs=1e-5)
    assert res.gammas == pytest.approx(
        [norm_first_order(k, *p1), norm_first_order(k, *p2)], rel=1e-9
    )
    # Clarke stationarity at the kink: 0 is in the hull of the two models' peak gradients
    obj = HinfObjective(
        [
            (tuple(np.asarray(m, float) for m in (P.A, P.B, P.C, P.D)), 1, 1)
            for P in (first_order(*p1), first_order(*p2))
        ],
        StaticGain(1, 1),
    )
    bundle = obj.subgradients(res.theta)
    assert bundle.shape[0] >= 2 and bundle.min() < 0 < bundle.max()
    assert np.linalg.norm(min_norm_hull(bundle)) < 1e-6 * np.abs(bundle).max()
    # worst case strictly better than either single-model design on the pair
    single = hinfstruct(first_order(*p1), 1, 1, rng=np.random.default_rng(0), starts=1)
    assert worst(float(single.K.D[0, 0])) > 1.05 * res.gamma


def test_full_order_reaches_hinfsyn():
    P = two_state_plant()
    ref = hinfsyn(P, 1, 1, gamma_tol=1e-6)
    res = hinfstruct(P, 1, 1, order=2, rng=np.random.default_rng(0), starts=1)
    assert res.K.nstates == 2 and res.local_optimum
    # hinfsyn's gamma is the feasible end of a bisection bracket of relative width 1e-6:
    # the optimum lies in [gamma / (1 + 1e-6), gamma] and no controller goes below it;
    # the full-order local optimum reaches it to the optimiser's stall tolerance (1e-5)
    assert res.gamma >= ref.gamma / (1 + 1e-6) * (1 - 1e-9)
    assert res.gamma <= ref.gamma * (1 + 1e-5)


def test_gamma_is_the_verified_norm_of_the_returned_loop():
    P = two_state_plant()
    res = hinfstruct(P, 1, 1, order=1, rng=np.random.default_rng(0), starts=1)
    cl = lft(P, res.K, 1, 1)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    # AB13DD's tolerance is 1e-10 relative; python-control's linfnorm equilibrates first
    assert float(ct.linfnorm(cl)[0]) == pytest.approx(res.gamma, rel=1e-7)
    assert res.closed_loops[0].nstates == 3


# --------------------------------------------------------------------------
# gradients against finite differences
# --------------------------------------------------------------------------
def _fd(fun, theta, h=1e-6):
    g = np.empty_like(theta)
    for i in range(theta.size):
        e = np.zeros_like(theta)
        e[i] = h * max(1.0, abs(theta[i]))
        g[i] = (fun(theta + e) - fun(theta - e)) / (2 * e[i])
    return g


@pytest.mark.parametrize(
    "structure",
    [FixedOrder(2, 1, 1), Tunable(PID(1.0, 0.5, 0.2, 0.05) * LowPass1(20.0)), StaticGain(1, 1)],
    ids=["fixed_order", "pid_lowpass", "static"],
)
def test_gradient_matches_finite_differences(structure):
    P = two_state_plant()
    a, b, c, d = (np.asarray(m, float) for m in (P.A, P.B, P.C, P.D))
    obj = HinfObjective([((a, b, c, d), 1, 1)], structure)
    rng = np.random.default_rng(7)
    for _ in range(50):  # a random point with a stable loop
        if isinstance(structure, Tunable):
            theta = structure.theta0() + 0.2 * rng.standard_normal(structure.nparam)
            theta[:1] = structure.params[0].to_theta(-1.0)  # negative kp: stabilising
        elif isinstance(structure, FixedOrder):
            theta = structure.initial(rng, 0.3, 2.0)
        else:
            theta = np.array([-1.0])
        if np.isfinite(obj(theta)[0]):
            break
    f, g = obj(theta)
    assert np.isfinite(f)
    g_fd = _fd(lambda t: obj(t)[0], theta)
    # central differences, h = 1e-6: truncation ~h^2 f''' and rounding ~1e-16 f / h,
    # both below 1e-8 relative; the value is refined to rounding at the peak
    assert g == pytest.approx(g_fd, rel=1e-6, abs=1e-7 * np.abs(g).max())
    _, gh = obj.constraint(theta)
    gh_fd = _fd(lambda t: obj.constraint(t)[0], theta)
    assert gh == pytest.approx(gh_fd, rel=1e-6, abs=1e-7 * np.abs(gh).max())


def test_refined_peak_is_the_local_maximum():
    a = np.array([[0.0, 1.0], [-1.0, -0.02]])
    b, c, d = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))
    zeta = 0.01
    s, w = _refine_peak(a, b, c, d, 0.999)
    # |G| = 1 / |1 - w^2 + 2 j zeta w| peaks at w = sqrt(1 - 2 zeta^2)
    assert w == pytest.approx(np.sqrt(1 - 2 * zeta**2), rel=1e-7)
    assert s == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta**2)), rel=1e-12)


# --------------------------------------------------------------------------
# structures, bounds and constraints
# --------------------------------------------------------------------------
def test_bounds_are_honoured():
    # unconstrained optimum k = -1 (first test); the bound -0.5 < k < 0 is active
    blk = Gain(-0.25, lower=-0.5, upper=0.0)
    res = hinfstruct(first_order(), 1, 1, structure=blk, rng=np.random.default_rng(0), starts=2)
    k = res.params["gain.k"]
    assert -0.5 < k < 0.0
    assert k == pytest.approx(-0.5, abs=1e-3)
    assert res.gamma == pytest.approx(norm_first_order(k), rel=1e-12)


def test_tunable_blocks_realise_their_transfer_functions():
    s = ct.tf("s")
    cases = [
        (PID(2.0, 3.0, 0.5, 0.1), 2.0 + 3.0 / s + 0.5 * s / (0.1 * s + 1)),
        (PI(1.5, 0.7), 1.5 + 0.7 / s),
        (LeadLag(2.0, 20.0), (s / 2.0 + 1) / (s / 20.0 + 1)),
        (Notch(5.0, 0.1, 0.3), (s**2 + 2 * 0.03 * 5 * s + 25) / (s**2 + 2 * 0.3 * 5 * s + 25)),
        (LowPass1(10.0), 10.0 / (s + 10.0)),
        (LowPass2(10.0, 0.5), 100.0 / (s**2 + 10.0 * s + 100.0)),
        (LowPass1(10.0) * LeadLag(2.0, 20.0), 10.0 / (s + 10.0) * (s / 2.0 + 1) / (s / 20.0 + 1)),
        (Gain(3.0) + PI(1.0, 1.0), 4.0 + 1.0 / s),
    ]
    w = np.array([0.3, 1.0, 4.9, 30.0])
    for blk, tf in cases:
        st = Tunable(blk)
        K = st.controller(st.theta0())
        got = ct.frequency_response(K, w).complex.ravel()
        want = ct.frequency_response(tf, w).complex.ravel()
        # realisation and transfer function evaluate the same rational function
        assert got == pytest.approx(want, rel=1e-12), blk.name


def test_constraints_alpha_damping_stable_controller():
    P = two_state_plant()
    res = hinfstruct(
        P,
        1,
        1,
        order=1,
        rng=np.random.default_rng(0),
        starts=2,
        alpha=0.5,
        min_damping=0.3,
        stable_controller=True,
    )
    lam = np.linalg.eigvals(res.closed_loops[0].A)
    assert np.all(lam.real <= -0.5)
    assert np.all(-lam.real / np.abs(lam) >= 0.3)
    assert np.all(np.linalg.eigvals(res.K.A).real < 0)


@pytest.mark.filterwarnings("ignore:connect\\(\\) is deprecated:FutureWarning")
def test_a_static_fixed_order_structure_is_the_static_gain():
    # FixedOrder(0, ...) has no K poles to mirror: the same optimum as order=0
    # (the first_order plant's k_opt = 1 / (rho^2 a), here -1)
    P = first_order(-1.0, 1.0, 1.0)
    res = hinfstruct(
        P, 1, 1, structure=FixedOrder(0, 1, 1), starts=1, rng=np.random.default_rng(0)
    )
    assert res.K.nstates == 0 and float(res.K.D[0, 0]) == pytest.approx(-1.0, rel=1e-4)
    assert res.gamma == pytest.approx(norm_first_order(-1.0, -1.0, 1.0, 1.0), rel=1e-8)


def test_a_k_pole_right_of_the_axis_is_mirrored():
    # the weight 1/(s + 1e-5) asks for integral action: the optimal order-1 K has its pole
    # at the axis, where an unconstrained search may leave it at +9.5e-7 rad/s (this K,
    # gamma 0.32423); the default of hinfstruct mirrors it to -9.5e-7 at the same norm
    from muarc.robust.tuning.hinfstruct import _mirrored
    from muarc.robust.tuning.nonsmooth import NonsmoothResult

    s = ct.tf("s")
    P = ct.augw(ct.ss(1 / (s + 1)), ct.ss(1 / (s + 1e-5)), ct.ss(ct.tf(0.1, 1)))
    st = FixedOrder(1, 1, 1)
    obj = HinfObjective([(tuple(np.asarray(m, float) for m in (P.A, P.B, P.C, P.D)), 1, 1)], st)
    theta = st.from_matrix(np.array([[9.5e-7, -0.00197726], [-1639.78, 3.24229]]))
    f, _ = obj(theta)
    best = NonsmoothResult(theta, f, 1, 1, 0.0, 0.0, "stalled")
    out = _mirrored(st, obj, best)
    a = st.matrix(out.x)[0, 0]
    # shifted by 2 Re + 1e-9 (1 + |lambda|): the mirror image, off the axis if Re was 0
    assert np.isfinite(f) and a == pytest.approx(-9.5e-7 - 1e-9 * (1 + 9.5e-7), rel=1e-9)
    # kept only if no worse than 1e-6 relative; moving the pole by 1.9e-6 rad/s against the
    # weight's 1e-5 moves the low-frequency gain, and the norm, by a few 1e-6
    assert out.f <= f * (1 + 1e-6) and out.f == pytest.approx(f, rel=1e-5)
    assert obj(out.x)[0] == out.f
    # a stable K is returned untouched
    assert _mirrored(st, obj, out) is out


def test_result_records_starts():
    res = hinfstruct(first_order(), 1, 1, rng=np.random.default_rng(0), starts=3)
    assert len(res.starts) == 3
    assert all(r.stabilized and r.iterations > 0 and r.time_s > 0 for r in res.starts)
    assert res.iterations == sum(r.iterations for r in res.starts)
    assert min(r.value for r in res.starts) == pytest.approx(res.gamma, rel=1e-9)


def test_unreachable_constraint_raises():
    # pole a + k with |k| <= 1 cannot reach Re <= -5
    with pytest.raises(HinfstructError, match="no start of 2 reached a stabilising controller"):
        hinfstruct(
            first_order(),
            1,
            1,
            structure=Gain(0.0, -1.0, 1.0),
            alpha=5.0,
            rng=np.random.default_rng(0),
            starts=2,
            max_iter=30,
        )


BAD = [
    (dict(order=-1), RobustInputError, "order must be >= 0, got -1"),
    (dict(order=1.5), RobustTypeError, "order must be an int, got float"),
    (dict(order=True), RobustTypeError, "order must be an int, got bool"),
    (dict(starts=0), RobustInputError, "starts must be >= 1, got 0"),
    (dict(rng=0), RobustTypeError, "rng must be a numpy.random.Generator, got int"),
    (dict(alpha=-1.0), RobustInputError, r"alpha must be in \[0.0, inf\), got -1.0"),
    (dict(min_damping=1.0), RobustInputError, r"min_damping must be in \[0.0, 1.0\), got 1.0"),
    (
        dict(stable_controller=1),
        RobustTypeError,
        "stable_controller must be a bool or None, got 1$",
    ),
    (
        dict(structure=StaticGain(2, 1)),
        PartitionError,
        r"structure is 1x2 \(ncont x nmeas\), the plant needs 1x1",
    ),
    (
        dict(structure="pid"),
        RobustTypeError,
        "structure must be a muarc.robust.tuning.structures Structure or Block, got str",
    ),
    (
        dict(structure=PID(), order=0),
        RobustInputError,
        "order = 0 differs from the structure's 2 states",
    ),
    (dict(time_limit=0.0), RobustInputError, r"time_limit must be in \(0.0, inf\), got 0.0"),
    (dict(time_limit="1"), RobustTypeError, "time_limit must be a real number, got str"),
    (dict(max_iter=0), RobustInputError, "max_iter must be >= 1, got 0"),
]


@pytest.mark.parametrize(
    ("kw", "exc", "msg"),
    BAD,
    ids=[f"{i}-{','.join(sorted(k))}" for i, (k, _, _) in enumerate(BAD)],
)
def test_bad_inputs(kw, exc, msg):
    with pytest.raises(exc, match=msg):
        hinfstruct(first_order(), 1, 1, **kw)


def test_bad_plants():
    with pytest.raises(RobustInputError, match="non-empty list of plants, got an empty list"):
        hinfstruct([], 1, 1)
    with pytest.raises(RobustTypeError, match=r"P must be a control\.StateSpace"):
        hinfstruct("plant", 1, 1)
    with pytest.raises(PartitionError, match="needs nmeas and ncont"):
        hinfstruct(first_order())
    two = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0], [1.0]], np.zeros((3, 2)))
    with pytest.raises(
        PartitionError, match=r"structure is 1x1 \(ncont x nmeas\), the plant needs 1x2"
    ):
        hinfstruct(two, 2, 1, structure=PID())


BAD_PARAMS = [
    (
        ("k", 2.0, 0.0, 1.0),
        {},
        RobustInputError,
        r"init must lie strictly inside \(0.0, 1.0\), got 2.0",
    ),
    (("k", 1.0, 1.0, 1.0), {}, RobustInputError, "bounds must satisfy lower < upper"),
    (("w", 1.0, -1.0, 5.0), {"log": True}, RobustInputError, "log=True needs lower >= 0"),
    (("k", "1", 0.0, 2.0), {}, RobustTypeError, "init must be a real number, got '1'"),
]


@pytest.mark.parametrize(("args", "kw", "exc", "msg"), BAD_PARAMS)
def test_bad_params(args, kw, exc, msg):
    with pytest.raises(exc, match=msg):
        Param(*args, **kw)


def test_param_maps_stay_inside_bounds():
    for p in (
        Param("a", 0.3, 0.1, 0.5),
        Param("b", 3.0, 1.0, np.inf, log=True),
        Param("c", -2.0, -np.inf, 0.0),
        Param("d", 0.2, 0.0, 1.0, log=True),
    ):
        for t in (-30.0, -3.0, 0.0, 3.0):
            v = float(p.value(t))
            assert p.lower <= v <= p.upper, (p.name, t, v)
        assert float(p.value(p.to_theta(p.init))) == pytest.approx(p.init, rel=1e-13)


# --------------------------------------------------------------------------
# published COMPleib values (slow: AC15 two starts, ~3 s, its zero-gain start stops at
# 16.6; HE4 (24 gains, ~3000 BFGS iterations) one start, ~7 s of CPU)
# --------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(("name", "bound", "starts"), [("AC15", 15.30, 2), ("HE4", 22.85, 1)])
def test_compleib_static_published(name, bound, starts):
    # what no fast test checks: on real plants the optimiser reaches the published HIFOO
    # static output-feedback values (Burke et al. 2006: AC15 15.2919, HE4 22.8382, printed
    # to 4 decimals; the bounds are the acceptance levels), loops stable, norms verified
    from tests.robust.hinf.test_hinf_benchmarks import (
        hinf_problems,  # the benchmark set, loaded once
    )

    p = hinf_problems.load_problems([name])[0]
    res = hinfstruct(p.sys, p.nmeas, p.ncont, order=0, rng=np.random.default_rng(0), starts=starts)
    assert res.max_real_pole < 0
    assert res.gamma <= bound
    assert float(ct.linfnorm(lft(p.sys, res.K, p.nmeas, p.ncont))[0]) == pytest.approx(
        res.gamma, rel=1e-6
    )


@pytest.mark.filterwarnings("ignore:connect\\(\\) is deprecated:FutureWarning")
def test_pid_with_bounds_on_a_mixed_sensitivity_plant():
    s = ct.tf("s")
    P = ct.augw(ct.ss(1 / (s + 1) ** 2), ct.ss(1 / (s + 0.1)), ct.ss(ct.tf(0.1, 1)))
    bounds = {"kp": (0.0, 10.0), "ki": (0.0, 10.0), "kd": (0.0, 5.0), "tf": (1e-3, 1.0)}
    blk = PID(1.0, 0.5, 0.1, 0.05, bounds=bounds)
    st = Tunable(blk)
    arrays = tuple(np.asarray(m, float) for m in (P.A, P.B, P.C, P.D))
    start, _ = HinfObjective([(arrays, 1, 1)], st)(st.theta0())
    res = hinfstruct(P, 1, 1, structure=blk, rng=np.random.default_rng(0), starts=1, max_iter=100)
    assert res.K.nstates == 2 and res.max_real_pole < 0
    for name, (lo, hi) in bounds.items():
        assert lo < res.params[f"pid.{name}"] < hi
    # the tuned PID is the realisation of its own parameters, and it improves on the start
    v = [res.params[f"pid.{n}"] for n in ("kp", "ki", "kd", "tf")]
    want = v[0] + v[1] / s + v[2] * s / (v[3] * s + 1)
    w = np.array([0.1, 1.0, 10.0])
    got = ct.frequency_response(res.K, w).complex.ravel()
    assert got == pytest.approx(ct.frequency_response(want, w).complex.ravel(), rel=1e-10)
    assert res.gamma < 0.9 * start
    assert st.nparam == 4
