"""Tests of ``muarc.robust.mussv``: closed forms, published example, certificates, invariants."""

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.errors import MuarcError
from muarc.robust.blocks import BlockStructure, BlockStructureError
from muarc.robust.mu.mussv import MussvInputError, MussvResult, MussvTypeError, mussv
from tests.robust.mu.test_mussv_certificates import assert_lower_within_upper


def crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def random_unitary(rng, k):
    q, r = np.linalg.qr(crandn(rng, k, k))
    return q * (np.diag(r) / np.abs(np.diag(r)))


# ---------------------------------------------------------------- closed forms
def test_one_full_block_is_sigma_max():
    rng = np.random.default_rng(1)
    M = crandn(rng, 3, 4)
    r = mussv(M, [[4, 3]])
    s = np.linalg.norm(M, 2)
    assert r.upper == pytest.approx(s, rel=1e-12)
    assert r.lower == pytest.approx(s, rel=1e-9)  # μ = σ̄ is attained (rank-one Δ)


def test_rank_one_scalar_blocks_sum_formula():
    # all 1×1 complex blocks, M = a bᴴ: μ = Σ|a_i b_i| (Packard & Doyle 1993, §9.1)
    rng = np.random.default_rng(2)
    for n in (2, 3, 5):
        a, b = crandn(rng, n), crandn(rng, n)
        M = np.outer(a, b.conj())
        r = mussv(M, [[1, 1]] * n)
        exact = float(np.sum(np.abs(a * b)))
        assert r.upper == pytest.approx(exact, rel=1e-5)
        assert r.lower == pytest.approx(exact, rel=1e-6)


def test_repeated_complex_scalar_is_spectral_radius():
    rng = np.random.default_rng(3)
    M = crandn(rng, 3, 3)
    r = mussv(M, [[3, 0]])
    rho = np.max(np.abs(np.linalg.eigvals(M)))
    assert r.upper == pytest.approx(rho, rel=1e-5)
    assert r.lower == pytest.approx(rho, rel=1e-9)


def test_packard_doyle_gap_example():
    # Packard & Doyle (1993), "The complex structured singular value", Automatica
    # 29(1); reproduced in the Xmath Xμ manual (NI 370760B-01, p. 109): four 1×1
    # complex blocks, D-scaled upper bound = 1, printed lower bound 0.864113,
    # "mu is approximately 0.87".
    g, be = 3 + np.sqrt(3), np.sqrt(3) - 1
    a, b, c = -np.sqrt(2 / g), 1 / np.sqrt(g), 1 / np.sqrt(g)
    d, f = -np.sqrt(be / g), (1 + 1j) * np.sqrt(1 / (g * be))
    U = np.array([[a, 0], [b, b], [c, 1j * c], [d, f]])
    v4 = [f * np.exp(-0.5j * np.pi), d * np.exp(1j * np.pi)]
    V = np.array([[0, a], [b, -b], [c, -1j * c], v4])
    scl = np.diag([0.3, 1.2, 0.7, 2.0])
    M = scl @ U @ V.conj().T @ np.linalg.inv(scl)
    assert np.linalg.norm(M, 2) > 2.0  # the crude bound is far off
    r = mussv(M, [[1, 1]] * 4, restarts=10)
    assert r.upper == pytest.approx(1.0, abs=1e-5)
    assert 0.864 <= r.lower <= 0.88


# ---------------------------------------------------------------- certificates
STRUCTURES = [
    [[1, 1], [2, 2]],
    [[2, 1], [1, 3]],
    [[1, 1], [1, 1], [1, 1]],
    [[2, 0], [1, 1]],
    [[1, 2], [2, 0], [1, 1]],
]


@pytest.mark.parametrize("blk", STRUCTURES)
def test_certificates(blk):
    rng = np.random.default_rng(4)
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    M = crandn(rng, 6, n, m)
    r = mussv(M, blk)
    assert isinstance(r, MussvResult)
    assert r.upper.shape == r.lower.shape == (6,)
    smax = np.linalg.norm(M, 2, axis=(1, 2))
    assert_lower_within_upper(M, r)
    assert np.all(r.upper <= smax * (1 + 1e-12))
    assert np.all(r.lower > 0)
    # upper = σ̄(D_l M D_r⁻¹) with the returned scalings
    scaled = r.D_left @ M @ np.linalg.inv(r.D_right)
    np.testing.assert_allclose(np.linalg.norm(scaled, 2, axis=(1, 2)), r.upper, rtol=1e-10)
    assert r.d_scales.shape == (6, bs.nblocks)
    np.testing.assert_allclose(r.d_scales[:, -1], 1.0)
    assert np.all(r.d_scales > 0)
    for i in range(6):
        D = r.delta[i]
        assert bs.is_member(D)
        assert np.linalg.norm(D, 2) == pytest.approx(1 / r.lower[i], rel=1e-9)
        assert abs(np.linalg.det(np.eye(n) - M[i] @ D)) < 1e-9
    assert r.upper_converged.all()


def test_d_scales_reconstruct_upper_for_full_blocks():
    rng = np.random.default_rng(5)
    blk = [[1, 1], [2, 2]]
    M = crandn(rng, 3, 3)
    r = mussv(M, blk)
    d = r.d_scales
    assert d.shape == (2,) and d[1] == 1.0
    Dl = np.diag([d[0], d[1], d[1]])
    assert np.linalg.norm(Dl @ M @ np.linalg.inv(Dl), 2) == pytest.approx(r.upper, rel=1e-12)


def test_stack_equals_individual_and_peak():
    rng = np.random.default_rng(6)
    M = crandn(rng, 5, 3, 3)
    r = mussv(M, [[1, 1], [2, 2]], omega=np.logspace(0, 2, 5))
    for i in range(5):
        ri = mussv(M[i], [[1, 1], [2, 2]])
        assert isinstance(ri.upper, float) and isinstance(ri.lower, float)
        assert ri.upper == pytest.approx(r.upper[i], rel=1e-9)
    assert r.peak_index == int(np.argmax(r.upper))
    assert r.peak_omega == pytest.approx(np.logspace(0, 2, 5)[r.peak_index])


def test_frd_input():
    G = ct.tf2ss(ct.tf([[[1], [2, 1]], [[1, 0], [3]]], [[[1, 1], [1, 2]], [[1, 3], [1, 1]]]))
    w = np.logspace(-1, 2, 30)
    frd = ct.frd(G, w)
    # frequency handling and the upper bound only: no lower bounds
    r = mussv(frd, [[1, 1], [1, 1]], lower=False)
    np.testing.assert_allclose(r.omega, w)
    assert r.peak_omega == pytest.approx(w[np.argmax(r.upper)])
    stack = np.moveaxis(G(1j * w), -1, 0)
    r2 = mussv(stack, [[1, 1], [1, 1]], lower=False)
    np.testing.assert_allclose(r.upper, r2.upper, rtol=1e-9)
    assert r2.omega is None and r2.peak_omega is None


def test_result_is_frozen():
    r = mussv(np.eye(2), [[1, 1], [1, 1]])
    with pytest.raises(AttributeError):
        r.upper = 3.0  # type: ignore[misc]
    assert r.upper == pytest.approx(1.0) and r.lower == pytest.approx(1.0)


def test_zero_matrix():
    r = mussv(np.zeros((3, 3)), [[1, 1], [2, 2]])
    assert r.upper == 0.0 and r.lower == 0.0


# ---------------------------------------------------------------- invariants
@st.composite
def problems(draw):
    blk = draw(st.sampled_from(STRUCTURES))
    seed = draw(st.integers(0, 2**31 - 1))
    return blk, seed


@settings(max_examples=15, deadline=None)
@given(problems(), st.complex_numbers(min_magnitude=0.1, max_magnitude=10, allow_nan=False))
def test_invariants(problem, alpha):
    blk, seed = problem
    rng = np.random.default_rng(seed)
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    M = crandn(rng, n, m)
    r = mussv(M, blk)
    rho = np.max(np.abs(np.linalg.eigvals(M))) if n == m else 0.0
    assert_lower_within_upper(M, r)
    assert r.upper <= np.linalg.norm(M, 2) * (1 + 1e-9)
    if all(b.rows == b.cols for b in bs.blocks):
        assert rho <= r.lower * (1 + 1e-9)
    # homogeneity μ(αM) = |α| μ(M) (of the upper bound: its lower bound is not used)
    ra = mussv(alpha * M, blk, lower=False)
    assert ra.upper == pytest.approx(abs(alpha) * r.upper, rel=1e-5)
    # block-compatible unitary and diagonal transformations
    Ul, Ur = [], []
    for b in bs.blocks:
        if b.is_scalar:
            q = random_unitary(rng, b.rows)
            Ul.append(q)
            Ur.append(q)
        else:
            Ul.append(random_unitary(rng, b.cols))
            Ur.append(random_unitary(rng, b.rows))
    from scipy.linalg import block_diag

    Ml = block_diag(*Ul) @ M @ block_diag(*Ur).conj().T
    d = np.exp(rng.uniform(-2, 2, bs.nblocks))
    Dl = np.diag(np.repeat(d, bs.out_sizes))
    Dr = np.diag(np.repeat(d, bs.in_sizes))
    Md = Dl @ Ml @ np.linalg.inv(Dr)
    rd = mussv(Md, blk)
    assert rd.upper == pytest.approx(r.upper, rel=1e-5)
    # lower bounds are local: compare the certified values against the upper bound
    assert rd.lower <= r.upper * (1 + 1e-5)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("M", "blk", "exc", "match"),
    [
        (np.ones((3, 3)), [[1, 1], [1, 1]], BlockStructureError, r"needs M of shape"),
        (np.ones((2, 3)), [[1, 1], [2, 2]], BlockStructureError, r"\(3, 3\)"),
        (np.ones((2, 2)), [[0, 0]], BlockStructureError, "zero-size"),
        (np.ones((2, 2)), [], BlockStructureError, "empty"),
        (np.ones(3), [[1, 1]], MussvInputError, "1-D"),
        (np.ones((1, 1, 1, 1)), [[1, 1]], MussvInputError, "4-D"),
        (np.full((2, 2), np.nan), [[1, 1], [1, 1]], MussvInputError, "finite"),
        ("abc", [[1, 1]], MussvInputError, "complex"),
        (np.ones((0, 2, 2)), [[1, 1], [1, 1]], MussvInputError, "nonempty"),
        (ct.tf([1], [1, 1]), [[1, 1]], MussvInputError, "FrequencyResponseData"),
    ],
)
def test_bad_input(M, blk, exc, match):
    with pytest.raises(exc, match=match):
        mussv(M, blk)


def test_bad_omega_length():
    with pytest.raises(MussvInputError, match="expected 3 frequencies"):
        mussv(np.ones((3, 2, 2)), [[1, 1], [1, 1]], omega=[1.0, 2.0])


def _frd_with_nan():
    w = np.array([1.0, 2.0])
    data = np.ones((2, 2, 2), dtype=complex)
    data[0, 0, 1] = np.nan
    return ct.frd(data, w)


# issue #11 item 7 and its "unclear errors" rows: every row names the argument
@pytest.mark.parametrize(
    ("M", "kwargs", "exc", "builtin", "match"),
    [
        (np.ones((2, 2, 2)), {"omega": [np.nan, -1.0]}, MussvInputError, ValueError, "omega"),
        (np.ones((2, 2, 2)), {"omega": [1.0, -1.0]}, MussvInputError, ValueError, r"omega.*>= 0"),
        (np.ones((2, 2, 2)), {"omega": [1.0, np.inf]}, MussvInputError, ValueError, "omega"),
        (np.ones((2, 2, 2)), {"omega": "ab"}, MussvInputError, ValueError, "omega.*string"),
        (np.ones((2, 2, 2)), {"omega": [[1.0, 2.0]]}, MussvInputError, ValueError, "omega.*1-D"),
        (np.ones((2, 2, 2)), {"omega": [1.0, 2.0, 3.0]}, MussvInputError, ValueError, "omega"),
        (np.ones((2, 2)), {"tol": 0.0}, MussvInputError, ValueError, "tol"),
        (np.ones((2, 2)), {"tol": -1e-6}, MussvInputError, ValueError, "tol"),
        (np.ones((2, 2)), {"tol": np.nan}, MussvInputError, ValueError, "tol"),
        (np.ones((2, 2)), {"tol": 1.0}, MussvInputError, ValueError, "tol"),
        (np.ones((2, 2)), {"tol": "1e-6"}, MussvTypeError, TypeError, "tol"),
        (np.ones((2, 2)), {"restarts": -1}, MussvInputError, ValueError, "restarts"),
        (np.ones((2, 2)), {"restarts": 1.5}, MussvTypeError, TypeError, "restarts"),
        (np.ones((2, 2)), {"lower_iter": 0}, MussvInputError, ValueError, "lower_iter"),
        (np.ones((2, 2)), {"lower": "yes"}, MussvTypeError, TypeError, "lower"),
        (np.ones((2, 2)), {"rng": 5}, MussvTypeError, TypeError, "rng.*Generator"),
        (np.ones((2, 2)), {"rng": np.random.RandomState(0)}, MussvTypeError, TypeError, "rng"),
        (np.array([[1.0, np.inf], [0, 1]]), {}, MussvInputError, ValueError, "M.*finite"),
        (_frd_with_nan(), {}, MussvInputError, ValueError, "M.*finite"),
        (
            ct.frd(np.ones((2, 2, 2), dtype=complex), [1.0, 2.0]),
            {"omega": [1.0, 3.0]},
            MussvInputError,
            ValueError,
            "omega.*differs",
        ),
        (np.full((2, 2), 1e308 + 1e308j), {}, MussvInputError, ValueError, "M.*overflows"),
    ],
)
def test_bad_arguments(M, kwargs, exc, builtin, match):
    with pytest.raises(exc, match=match) as info:
        mussv(M, [[1, 1], [1, 1]], **kwargs)
    assert isinstance(info.value, MuarcError) and isinstance(info.value, builtin)


def test_valid_omega_forms_accepted():
    rng = np.random.default_rng(7)
    M = crandn(rng, 3, 2, 2)
    r = mussv(M, [[1, 1], [1, 1]], omega=(0.0, 1, np.float32(2.5)))
    np.testing.assert_array_equal(r.omega, [0.0, 1.0, 2.5])
    assert r.peak_omega == r.omega[r.peak_index]
    frd = ct.frd(np.moveaxis(M, 0, -1), [1.0, 2.0, 3.0])
    assert mussv(frd, [[1, 1], [1, 1]], omega=[1.0, 2.0, 3.0]).omega.tolist() == [1, 2, 3]
    rr = mussv(M[0], [[1, 1], [1, 1]], restarts=np.int64(0), rng=np.random.default_rng(1))
    assert 0 < rr.lower
    assert_lower_within_upper(M[0], rr)  # two blocks: μ = upper, equal to rounding


@pytest.mark.parametrize("scale", [1e-200, 1e-8, 1e8, 1e200])
@pytest.mark.parametrize("blk", [[[1, 1], [2, 2]], [[1, 1], [1, 1], [1, 1]], [[2, 0], [1, 1]]])
def test_complex_bounds_scale_invariant(blk, scale):
    # μ(sM) = s μ(M); 1e200·M used to end in "SVD did not converge"
    rng = np.random.default_rng(8)
    bs = BlockStructure.from_matlab(blk)
    M = crandn(rng, 2, *bs.m_shape)
    r, rs = mussv(M, blk), mussv(scale * M, blk)
    np.testing.assert_allclose(rs.upper / scale, r.upper, rtol=1e-9)
    np.testing.assert_allclose(rs.lower / scale, r.lower, rtol=1e-6)
    np.testing.assert_allclose(rs.D_left, r.D_left, rtol=1e-6, atol=1e-9)
    for i in range(2):
        A = rs.D_left[i] @ (scale * M[i]) @ np.linalg.inv(rs.D_right[i])
        assert np.linalg.norm(A / scale, 2) == pytest.approx(rs.upper[i] / scale, rel=1e-9)
        D = rs.delta[i] * scale  # Δ of s·M is Δ/s
        assert np.linalg.norm(D, 2) == pytest.approx(scale / rs.lower[i], rel=1e-9)
        smin = np.linalg.svd(np.eye(bs.m_shape[0]) - (scale * M[i]) @ rs.delta[i])[1][-1]
        assert smin < 1e-9


# ---------------------------------------------------------------- two blocks: Newton search
TWO_BLOCKS = [[[1, 1], [2, 2]], [[1, 1], [1, 1]], [[2, 1], [1, 2]], [[1, 2], [3, 1]]]


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(TWO_BLOCKS), st.integers(0, 2**31 - 1), st.floats(-3.0, 3.0))
def test_two_block_newton_matches_golden_section(blk, seed, log_tilt):
    # the exact minimum over the one free log d, against the golden section it replaced
    # (interval 1e-6 in log d): never above it by more than rounding, below it by at
    # most the golden section's own error (slope ≤ 1 times half its interval)
    from muarc.robust.mu.upper import _golden_two_blocks, complex_upper_bound, osborne_log_scales

    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    rng = np.random.default_rng(seed)
    M = crandn(rng, 8, n, m)
    M[:, bs.out_slices[0], :] *= np.exp(log_tilt)  # badly scaled: Osborne far from optimal
    M /= np.linalg.norm(M, 2, axis=(1, 2))[:, None, None]
    r = complex_upper_bound(M, bs)
    _, ref, _ = _golden_two_blocks(M, bs, osborne_log_scales(M, bs)[:, 0], 1e-6)
    assert r.method == "newton" and r.converged.all()
    assert np.all(r.upper <= ref * (1 + 1e-12))
    assert np.all(r.upper >= ref * (1 - 1e-6))
    # the certificate: σ̄(D_l M D_r⁻¹) at the returned scalings, evaluated independently
    sig = np.linalg.norm(r.D_left @ M @ np.linalg.inv(r.D_right), 2, axis=(1, 2))
    np.testing.assert_allclose(r.upper, sig, rtol=1e-13)
    v = np.linalg.svd(r.D_left @ M @ np.linalg.inv(r.D_right))[2][:, 0].conj()
    b = (np.linalg.inv(r.D_right) @ v[..., None])[..., 0]  # D_r⁻¹ v, up to a phase
    cos = np.abs(np.einsum("wi,wi->w", b.conj(), r.input_vector))
    cos /= np.linalg.norm(b, axis=1) * np.linalg.norm(r.input_vector, axis=1)
    np.testing.assert_allclose(cos, 1.0, atol=1e-6)  # a start vector: no rounding claim


@pytest.mark.parametrize("offset", [-6.0, -1.0, 0.3, 2.0, 9.0])
def test_two_block_newton_finds_a_kink_exactly(offset):
    # σ(D M D⁻¹) = {p d, q/d, r} (unitarily rotated): the minimum √(pq) is a kink where
    # the two top singular values cross; the golden section stops ~1e-7 above it
    from muarc.robust.mu.upper import _newton_two_blocks

    bs = BlockStructure.from_matlab([[1, 1], [2, 2]])
    p, q, r = 3.0, 0.2, 0.5
    M = np.array([[0, p, 0], [q, 0, 0], [0, 0, r]], dtype=complex)
    rng = np.random.default_rng(4)
    ul, ur = np.eye(3, dtype=complex), np.eye(3, dtype=complex)
    ul[1:, 1:], ur[1:, 1:] = random_unitary(rng, 2), random_unitary(rng, 2)
    M = (ul @ M @ ur)[None]
    s0 = np.array([0.5 * np.log(q / p) + offset])
    x, phi, nit, conv, _ = _newton_two_blocks(M, bs, s0, 1e-6)
    assert conv.all() and nit[0] <= 8
    assert x[0] == pytest.approx(0.5 * np.log(q / p), abs=1e-10)
    assert np.exp(phi[0]) == pytest.approx(np.sqrt(p * q), rel=1e-12)
    res = mussv(M[0], [[1, 1], [2, 2]])
    assert res.upper == pytest.approx(np.sqrt(p * q), rel=1e-12)
    assert res.lower == pytest.approx(np.sqrt(p * q), rel=1e-12)


def test_two_block_infimum_at_infinite_d_falls_back_to_golden_section():
    # M block lower triangular: σ̄(D M D⁻¹) decreases to max(|m_11|, σ̄(M_22)) as d → ∞,
    # no minimiser; the Newton search does not converge and the golden section finishes
    rng = np.random.default_rng(5)
    M = crandn(rng, 3, 3)
    M[0, 1:] = 0.0
    r = mussv(M, [[1, 1], [2, 2]])
    assert r.upper_method == "newton+golden"
    limit = max(abs(M[0, 0]), np.linalg.norm(M[1:, 1:], 2))
    assert r.upper == pytest.approx(limit, rel=1e-9)
    A = r.D_left @ M @ np.linalg.inv(r.D_right)
    assert r.upper == pytest.approx(np.linalg.norm(A, 2), rel=1e-13)
    assert_lower_within_upper(M, r)


def test_two_block_default_call_closes_the_gap():
    # two blocks: μ equals the D-scaled bound; the power iteration started from the
    # upper bound's singular vector certifies it (the random restarts then are skipped)
    rng = np.random.default_rng(6)
    M = crandn(rng, 40, 3, 3)
    r = mussv(M, [[1, 1], [2, 2]])
    # (one of the 40 converges slowly: 2.8e-11 below after 100 iterations)
    np.testing.assert_allclose(r.lower, r.upper, rtol=1e-9)
    assert_lower_within_upper(M, r)
