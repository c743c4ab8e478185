"""One cascade realisation for controllers, fitted factors and model-file entries, any layout."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from muarc.controllers import (
    DiscreteLTI,
    RealizationError,
    SamplingPeriodError,
    UnstableControllerError,
    cascade_realization,
    zpk_realization,
)
from muarc.controllers.realization import delta_sections, discrete_zpk
from muarc.errors import MuarcError
from muarc.export.selfcheck import DOUBLE_TOL, check_signal, reference_output, twin_output
from muarc.studies.chen2013 import paper
from tests.export.motion_controllers import (
    dense,
    lead_lag_notches,
    long_double_output,
    pid_notch_lowpass,
    rel,
)

W = np.geomspace(1.0, 1e5, 200)


def _fr(sys, w=W):
    return np.asarray(ct.frequency_response(sys, w).complex).ravel()


def _solve_terms(ss, w):
    """``C (jwI - A)^-1 B + D`` by a dense solve, and the rounding scale of each value.

    Exact to rounding far into the roll-off, where control.frequency_response of a cascade
    loses digits (1e-7 relative at |G| ~ 1e-16).  The value is a sum of terms that may
    cancel (to 8 digits where a zero sits near jw), so its rounding is eps times the sum
    of the magnitudes of its terms, not eps times the value: with ``x = M^-1 B``,
    ``y = M^-T C^T`` (``M = jwI - A``), first order in a perturbation of the realised
    ``A`` (up to eps ``max|A|`` in any entry: a companion conversion leaves residues like
    1e-14 where the exact entry is 0), of ``M``'s entries, of ``B`` and of the sum:
    ``|y|^T (|M| + max|A| 1 1^T) |x| + |y|^T |B| + sum |C_j x_j| + |D|``.
    """
    n = ss.nstates
    A, B, C, D = ss.A, ss.B[:, 0], ss.C[0], ss.D[0, 0]
    vals, scale = [], []
    for x in w:
        M = 1j * x * np.eye(n) - A
        xv, yv = np.abs(np.linalg.solve(M, B)), np.abs(np.linalg.solve(M.T, C))
        terms = np.append(C * np.linalg.solve(M, B), D)
        vals.append(terms.sum())
        scale.append(yv @ np.abs(M) @ xv + np.abs(A).max() * yv.sum() * xv.sum()
                     + yv @ np.abs(B) + np.abs(terms).sum())  # fmt: skip
    return np.array(vals), np.array(scale)


def _solve(ss, w):
    return _solve_terms(ss, w)[0]


def test_complex_zeros_over_real_poles():
    # regression: a fitted weight with two complex zero pairs over four real poles made the
    # controller realisation fail ("improper section"); real poles now host the extra pairs
    s = ct.tf("s")
    g = (s**2 + 2 * s + 1e4) * (s**2 + s + 4e4) / ((s + 1) * (s + 2) * (s + 300) * (s + 400))
    ss = cascade_realization(g)
    assert ss.nstates == 4
    np.testing.assert_allclose(_fr(ss), _fr(g), rtol=1e-10)
    # the same controller is discretised (it used to raise in DiscreteLTI.from_continuous)
    d = DiscreteLTI.from_continuous(g, 1e-4)
    ref = ct.c2d(ct.ss(g), 1e-4, method="tustin")
    z = np.exp(1j * np.geomspace(1.0, 1e4, 30) * 1e-4)
    np.testing.assert_allclose(d.to_statespace()(z), ref(z), rtol=1e-8)


def test_printed_controller_realisation_unchanged():
    # eq. 20's K (complex pairs over complex pairs): 9 sections' states; zpk and tf entry
    # points agree bit for bit (checked once against the former controller routine: the same
    # matrices bit for bit, so the runs of C1 with the printed K are unchanged)
    k = paper.K_paper()
    ss = cascade_realization(k)
    assert ss.nstates == 9
    np.testing.assert_allclose(_fr(ss, np.logspace(-1, 4.5, 60)), _fr(k, np.logspace(-1, 4.5, 60)),
                               rtol=1e-9)  # fmt: skip
    num, den = np.asarray(k.num[0][0]), np.asarray(k.den[0][0])
    again = zpk_realization(np.roots(num), np.roots(den), num[0] / den[0])
    np.testing.assert_array_equal(again.A, ss.A)
    np.testing.assert_array_equal(again.B, ss.B)


def test_eighth_order_factor_keeps_its_digits():
    g3 = paper.G3()  # expanded coefficients up to ~1e26
    z, p = np.roots(g3.num[0][0]), np.roots(g3.den[0][0])
    ss = zpk_realization(z, p, g3.num[0][0][0] / g3.den[0][0][0])
    np.testing.assert_allclose(_fr(ss), _fr(g3), rtol=1e-9)
    assert ss.nstates == 8


@settings(max_examples=40, deadline=None)
@given(
    n_cz=st.integers(0, 2),
    n_rz=st.integers(0, 3),
    n_cp=st.integers(0, 2),
    n_rp=st.integers(0, 4),
    seed=st.integers(0, 2**32 - 1),
)
def test_any_layout_of_a_proper_system(n_cz, n_rz, n_cp, n_rp, seed):
    # any mix of real and complex roots with no more zeros than poles is realised exactly
    assume(2 * n_cp + n_rp > 0 and 2 * n_cz + n_rz <= 2 * n_cp + n_rp)  # proper, >= 1 pole
    rng = np.random.default_rng(seed)

    def roots(n_c, n_r):
        w = 10 ** rng.uniform(0, 3, n_c)
        zeta = rng.uniform(0.05, 0.9, n_c)
        c = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
        return np.concatenate([c, np.conj(c), -(10 ** rng.uniform(0, 3, n_r))])

    z, p = roots(n_cz, n_rz), roots(n_cp, n_rp)
    ss = zpk_realization(z, p, 3.0)
    assert ss.nstates == p.size
    w = np.geomspace(0.1, 1e4, 40)
    want = 3.0 * np.prod(1j * w[:, None] - z, axis=1) / np.prod(1j * w[:, None] - p, axis=1)
    got, scale = _solve_terms(ss, w)
    # the rounding scale of the evaluation's own terms (_solve_terms), plus the product
    # form `want` (one rounding per factor); 64: margin over the largest ratio seen in
    # 4800 layouts (6)
    eps = np.finfo(float).eps
    tol = 64 * eps * (scale + (z.size + p.size) * np.abs(want))
    err = np.abs(got - want)
    assert np.all(err <= tol), (float(np.max(err / tol)), p.size, z.size)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: zpk_realization([-1.0, -2.0], [-3.0], 1.0), RealizationError,
         r"system must be proper, got 2 zeros > 1 poles"),
        (lambda: zpk_realization([], [-1 + 1j], 1.0), RealizationError,
         r"poles: complex roots without their conjugates"),
        (lambda: cascade_realization(ct.tf([1.0, 0.0, 0.0], [1.0, 1.0])), RealizationError,
         r"must be proper, got num degree 2 > den degree 1"),
        (lambda: cascade_realization(ct.c2d(ct.tf([1.0], [1.0, 1.0]), 1e-3)),
         SamplingPeriodError, "expects a continuous-time system, got dt = 0.001"),
        (lambda: cascade_realization("K"), TypeError, "must be a python-control"),
    ],
)  # fmt: skip
def test_errors(call, error, match):
    with pytest.raises(error, match=match) as exc:
        call()
    assert isinstance(exc.value, MuarcError)
    assert isinstance(exc.value, ValueError | TypeError)
    if error is RealizationError:  # a controller that cannot be realised raises as before
        assert isinstance(exc.value, UnstableControllerError)


def test_zero_system_and_state_space_pass_through():
    assert float(cascade_realization(ct.tf([0.0], [1.0, 1.0])).dcgain()) == 0.0
    g = ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]])
    assert cascade_realization(g) is g


# ---- discrete sections in q = z - 1 (delta_sections, discrete_zpk) ---------------------------


def _mapped_offsets(p, Ts):
    # Tustin of a continuous pole s: z - 1 = s Ts / (1 - s Ts / 2), to relative rounding
    # (no 1 - |p| cancellation), the exact answer the sections must hold
    return p * Ts / (1 - p * Ts / 2)


def test_section_poles_keep_their_distance_to_one():
    # the near-integrator (0.01 rad/s at 20 kHz: 1 - p = 3.1e-6), the 0.3 Hz lag and the
    # 12 Hz disturbance filter (1 - |p| ~ 1e-4 ... 2e-5): forming polynomials moved such a
    # pole from 0.99992551 to 0.99992022; the sections hold 1 - p to ~1e-9 relative
    K = lead_lag_notches()
    secs = delta_sections(K.to_statespace())
    got = secs.pole_offsets.ravel()
    got = got[np.isfinite(got)]
    _, p = discrete_zpk(K.to_statespace())
    np.testing.assert_array_equal(np.sort_complex(got), np.sort_complex(p))
    assert got.size == K.n_states
    near = got[np.abs(got) < 1e-2]  # 0.01 rad/s, 0.3 Hz, the 12 Hz pair
    assert near.size == 4
    # against the continuous poles mapped exactly (the c2d of a cascade realisation rounds
    # A at eps: 1 - p then carries 2.2e-16 / 3e-6 = 7e-11 relative)
    pc = np.array([-2 * np.pi * 1e-2, -2 * np.pi * 0.3])
    for e in _mapped_offsets(pc, K.Ts):
        assert np.min(np.abs(near - e)) <= 1e-9 * abs(e)


def _accurate_tf(K, omega):
    """C (qI - F)^-1 B + D in long double Gaussian elimination (11 more bits on x86)."""
    n = K.n_states
    F = np.asarray(K.A, np.longdouble) - np.eye(n, dtype=np.longdouble)
    out = []
    for w in omega:
        th = np.longdouble(w * K.Ts)
        q = np.clongdouble(-2 * np.sin(th / 2) ** 2) + np.clongdouble(1j) * np.sin(th)
        M = q * np.eye(n, dtype=np.clongdouble) - F
        b = np.asarray(K.B, np.clongdouble)
        for k in range(n):  # partial pivoting
            i = k + int(np.argmax(np.abs(M[k:, k])))
            M[[k, i]], b[[k, i]] = M[[i, k]], b[[i, k]]
            f = M[k + 1 :, k] / M[k, k]
            M[k + 1 :, k:] -= f[:, None] * M[k, k:]
            b[k + 1 :] -= f * b[k]
        x = np.zeros(n, np.clongdouble)
        for k in range(n - 1, -1, -1):
            x[k] = (b[k] - M[k, k + 1 :] @ x[k + 1 :]) / M[k, k]
        out.append(np.asarray(K.C, np.longdouble) @ x + np.longdouble(K.D))
    return np.array(out).astype(complex)


@pytest.mark.parametrize(
    "make",
    [pid_notch_lowpass, lead_lag_notches, lambda: dense(pid_notch_lowpass())],
    ids=["pid_notch_lowpass", "lead_lag_notches", "pid_dense"],
)
def test_sections_reproduce_the_state_space(make):
    K = make()
    secs = delta_sections(K.to_statespace())
    om = np.geomspace(0.1, 0.95 * np.pi / K.Ts, 60)
    err = np.abs(secs.frequency_response(om) / _accurate_tf(K, om) - 1)
    print(f"{K.name}: max relative error of the sections' response {err.max():.1e}")
    # the roots are refined against the exact A - I: what is left is the rounding of the
    # sections' coefficients (~10 eps per section) and of the long-double reference, both
    # through the root condition numbers (3e-14 and 8e-14 for the cascades, 6e-11 in the
    # full basis); the bound is the export tolerance
    assert err.max() <= DOUBLE_TOL


def test_multiple_roots_split_by_rounding():
    # a double integrator (a Jordan block at z = 1) and the double zero at z = -1 that
    # Tustin gives a 2nd-order roll-off: in a full basis rounding splits each into
    # ~ +-1e-8; the clusters are refined together (their sum and product are well defined)
    s = ct.tf("s")
    k = 1e4 * (s + 30) ** 2 / (s**2 * (s / 3000 + 1) ** 2)
    K = dense(DiscreteLTI.from_continuous(k, 1e-4, allow_unstable=True))
    _, p = discrete_zpk(K.to_statespace())
    near1 = np.sort_complex(p[np.abs(p) < 1e-3])
    assert near1.size == 2 and np.all(np.abs(near1) < 1e-7)
    w = check_signal()
    err = rel(twin_output(K, "sos", w), long_double_output(K, w))
    print(f"double integrator + double zero at z = -1, full basis: sections {err:.1e}")
    # 1.7e-10 here: the cluster's basis X is held in double, so its product e1 e2
    # (2.4e-15, what a double pole at z = 1 leaves of the low-frequency gain) carries
    # ~ eps ||A - I|| of absolute error; the bound is the export tolerance
    assert err <= DOUBLE_TOL


def test_strictly_proper_and_delayed_controllers():
    # ZOH gives D = 0 (fewer zeros than poles: the gain is matched on the unit circle);
    # one more sample of delay adds a pole at z = 0 (offset -1)
    s = ct.tf("s")
    Kz = DiscreteLTI.from_continuous(2e5 * (s + 300) / ((s + 3) * (s + 4000)), 1e-4, "zoh")
    n = Kz.n_states
    Kd = DiscreteLTI(np.block([[Kz.A, np.zeros((n, 1))], [Kz.C[None, :], np.zeros((1, 1))]]),
                     np.append(Kz.B, 0.0), np.append(np.zeros(n), 1.0), 0.0, Kz.Ts)  # fmt: skip
    for K, n_zeros in ((Kz, 1), (Kd, 1)):
        z, p = discrete_zpk(K.to_statespace())
        assert z.size == n_zeros and p.size == K.n_states
        secs = delta_sections(K.to_statespace())
        om = np.geomspace(1.0, 0.95 * np.pi / K.Ts, 40)
        err = np.abs(secs.frequency_response(om) / _accurate_tf(K, om) - 1)
        assert err.max() <= 1e-12


def test_static_and_zero_controllers():
    g = delta_sections(ct.ss([], [], [], [[2.5]], 1e-3))
    assert g.coef.tolist() == [[2.5, 0.0, 0.0, 0.0, 0.0]]
    zero = delta_sections(ct.ss([[0.5]], [[1.0]], [[0.0]], [[0.0]], 1e-3))
    assert zero.gain == 0.0 and np.all(zero.coef[:, :3] == 0)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: delta_sections(ct.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])), SamplingPeriodError,
         r"expected a discrete-time system with a numeric dt, got dt = 0"),
        (lambda: discrete_zpk("K"), TypeError,
         "sys must be a python-control TransferFunction or StateSpace, got str"),
    ],
)  # fmt: skip
def test_section_errors(call, error, match):
    with pytest.raises(error, match=match) as exc:
        call()
    assert isinstance(exc.value, MuarcError)


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(float).eps,
                    reason="long double is double here: no more accurate recursion")  # fmt: skip
@settings(max_examples=12, deadline=None)  # ~0.3 s each (long-double loops in numpy)
@example(n_cz=2, n_rz=2, n_cp=1, n_rp=4, seed=2165)  # 120x the first two scales
@given(
    n_cz=st.integers(0, 2),
    n_rz=st.integers(0, 3),
    n_cp=st.integers(0, 2),
    n_rp=st.integers(0, 4),
    seed=st.integers(0, 2**32 - 1),
)
def test_sections_of_any_discrete_layout(n_cz, n_rz, n_cp, n_rp, seed):
    # stable poles and zeros anywhere in the unit disc, many within 1e-5 ... 1e-2 of z = 1
    assume(2 * n_cp + n_rp > 0 and 2 * n_cz + n_rz <= 2 * n_cp + n_rp)
    rng = np.random.default_rng(seed)

    def roots(n_c, n_r):
        c = (1 - 10 ** rng.uniform(-5, -0.3, n_c)) * np.exp(1j * 10 ** rng.uniform(-3, 0.47, n_c))
        return np.concatenate([c, np.conj(c), 1 - 10 ** rng.uniform(-5, 0.25, n_r)])

    ss = zpk_realization(roots(n_cz, n_rz), roots(n_cp, n_rp), 3.0)
    K = DiscreteLTI(ss.A, ss.B, ss.C, float(ss.D[0, 0]), 1e-4)
    w = check_signal(1000)
    ld = long_double_output(K, w)
    secs = delta_sections(K.to_statespace())
    # the sections' coefficients run in long double: what is left is how well they
    # represent the controller.  Its rounding scale has three parts: the controller's own
    # recursion (the float64 state space against the long-double one, the same
    # operations); the coefficients themselves (each moved by one rounding, eps relative,
    # random signs); and the matrices the sections are computed from (A, B, C each moved by
    # one rounding: any method working from them, e.g. their eigenvalues, starts from
    # that, and clustered roots near z = 1 magnify it: hypothesis found a layout whose
    # sections are 120x the first two parts but 0.7x this one).  One random-sign bump is a
    # typical direction, not the worst: a factor 16 (at most 0.7x seen on 40 random layouts)
    # and a few eps; the old polynomial sections were off by 1e-7 ... 1e13 relative
    u_sec = _sections_long_double(secs.coef, w)
    e_coef = rel(u_sec, ld)
    e_ref = rel(reference_output(K, w), ld)
    eps = np.finfo(float).eps

    def bump(m):
        return m * (1 + eps * rng.choice([-1.0, 1.0], np.shape(m)))

    e_round = rel(_sections_long_double(bump(secs.coef), w), u_sec)
    e_mat = rel(long_double_output(DiscreteLTI(bump(K.A), bump(K.B), bump(K.C), K.D, K.Ts), w), ld)
    scale = e_ref + e_round + e_mat
    assert e_coef <= 16 * scale + 64 * eps, (e_coef, e_ref, e_round, e_mat)
    # in double, the cascade adds its own rounding (its noise gain differs from the state
    # space's: up to 3e-11 seen); the export tolerance bounds it
    assert rel(twin_output(K, "sos", w), ld) <= DOUBLE_TOL


def _sections_long_double(coef, w):
    c = np.asarray(coef, np.longdouble)
    st_ = np.zeros((c.shape[0], 2), np.longdouble)
    u = np.empty(len(w), np.longdouble)
    for k, x in enumerate(np.asarray(w, np.longdouble)):
        for i, (d, c1, c2, a1, a2) in enumerate(c):
            s1, s2 = st_[i]
            y = s1 + d * x
            st_[i] = (s1 + ((s2 - a1 * s1) + c1 * x), s2 + (c2 * x - a2 * s1))
            x = y
        u[k] = x
    return u.astype(float)
