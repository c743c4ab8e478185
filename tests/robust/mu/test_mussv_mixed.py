"""Tests of ``mussv`` with real (parametric) blocks: closed forms and certificates."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.dg import fixed_scaling_bound
from muarc.robust.mu.mussv import mussv
from tests.robust.mu.test_mussv_certificates import assert_lower_within_upper

MIXED = [[[-1, 0], [1, 1]], [[-1, 0], [2, 2]], [[-2, 0], [1, 1]], [[-1, 0], [1, 0]]]


def crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def real_spectral_radius(M):
    lam = np.linalg.eigvals(M)
    real = lam[np.abs(lam.imag) <= 1e-9 * np.maximum(np.abs(lam), 1e-300)]
    return float(np.max(np.abs(real.real), initial=0.0))


def test_scalar_real_block_closed_form():
    # 1×1 real block: μ = |m| for real m, 0 for non-real m
    r = mussv(np.array([[-2.5]]), [[-1, 0]])
    assert r.upper == pytest.approx(2.5, rel=1e-6)
    assert r.lower == pytest.approx(2.5, rel=1e-12)
    assert r.delta[0, 0] == pytest.approx(-0.4)
    r = mussv(np.array([[1.0 + 0.5j]]), [[-1, 0]])
    assert r.upper == 0.0 and r.lower == 0.0


def test_repeated_real_scalar_lower_is_real_spectral_radius():
    # Δ = δI real: μ = ρ_R(M), the largest |real eigenvalue|
    rng = np.random.default_rng(11)
    for _ in range(5):
        M = rng.standard_normal((3, 3))
        rho_r = real_spectral_radius(M)
        r = mussv(M, [[-3, 0]])
        assert r.lower == pytest.approx(rho_r, rel=1e-9)
        assert rho_r * (1 - 1e-9) <= r.upper <= np.linalg.norm(M, 2) * (1 + 1e-9)


def test_real_bound_below_complex_bound():
    rng = np.random.default_rng(12)
    M = crandn(rng, 8, 2, 2)
    r_mixed = mussv(M, [[-1, 0], [1, 1]])
    r_cplx = mussv(M, [[1, 1], [1, 1]], lower=False)  # only its upper bound is compared
    assert np.all(r_mixed.upper <= r_cplx.upper * (1 + 1e-7))
    assert_lower_within_upper(M, r_mixed)
    assert r_mixed.upper_method == "dg_mixed"
    assert r_mixed.G is not None and r_mixed.G.shape == (8, 2, 2)


@pytest.mark.parametrize("blk", MIXED)
def test_mixed_certificates(blk):
    rng = np.random.default_rng(13)
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    M = crandn(rng, 6, n, m)
    r = mussv(M, blk)
    assert_lower_within_upper(M, r)
    assert np.all(r.upper <= np.linalg.norm(M, 2, axis=(1, 2)) * (1 + 1e-9))
    assert np.mean(r.lower / r.upper) > 0.8  # the lower bound is informative
    # D,G certificate: Mᴴ X_l M + j(G M − Mᴴ Gᴴ) ≼ upper² X_r
    for i in range(6):
        Xl = r.D_left[i].conj().T @ r.D_left[i]
        Xr = r.D_right[i].conj().T @ r.D_right[i]
        G = r.G[i]
        H = M[i].conj().T @ Xl @ M[i] + 1j * (G @ M[i] - M[i].conj().T @ G.conj().T)
        H = H - r.upper[i] ** 2 * Xr
        lam = np.linalg.eigvalsh(0.5 * (H + H.conj().T))
        assert lam.max() <= 1e-6 * r.upper[i] ** 2 * np.linalg.norm(Xr, 2)
        if r.lower[i] > 0:
            D = r.delta[i]
            assert bs.is_member(D)
            assert np.linalg.norm(D, 2) == pytest.approx(1 / r.lower[i], rel=1e-7)
            assert abs(np.linalg.det(np.eye(n) - M[i] @ D)) < 1e-7


@settings(max_examples=6, deadline=None)
@given(
    st.sampled_from(MIXED),
    st.integers(0, 2**31 - 1),
    st.floats(min_value=0.1, max_value=10.0) | st.floats(min_value=-10.0, max_value=-0.1),
)
def test_mixed_invariants(blk, seed, alpha):
    rng = np.random.default_rng(seed)
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    # With a REPEATED real scalar the former D,G search could stop up to ~5e-3 above
    # the LMI optimum (where the optimal X is singular); the polish in LMI coordinates
    # closes that (test_repeated_real_invariance_is_tight), this keeps the old bound.
    rel = 1e-2 if any(b.is_real and b.rows > 1 for b in bs.blocks) else 1e-4
    M = crandn(rng, n, m)
    r = mussv(M, blk)
    assert_lower_within_upper(M, r)
    assert real_spectral_radius(M) <= r.lower * (1 + 1e-9)  # Δ = δI is admissible
    # real α only: a complex α is not absorbed by real blocks; only the upper bound is used
    ra = mussv(alpha * M, blk, lower=False)
    assert ra.upper == pytest.approx(abs(alpha) * r.upper, rel=rel, abs=1e-9)
    d = np.exp(rng.uniform(-1.5, 1.5, bs.nblocks))
    Dl = np.diag(np.repeat(d, bs.out_sizes))
    Dr = np.diag(np.repeat(d, bs.in_sizes))
    rd = mussv(Dl @ M @ np.linalg.inv(Dr), blk)
    assert rd.upper == pytest.approx(r.upper, rel=rel, abs=1e-9)
    assert rd.lower <= r.upper * (1 + rel)


def test_purely_real_structure_complex_matrix():
    # two real scalars, complex M: μ > 0 needs a real root of det(I − M diag(δ1, δ2))
    rng = np.random.default_rng(14)
    bs = BlockStructure.from_matlab([[-1, 0], [-1, 0]])
    M = crandn(rng, 12, 2, 2)
    r = mussv(M, bs)
    assert_lower_within_upper(M, r)
    found = r.lower > 0
    assert found.sum() >= 4
    for i in np.nonzero(found)[0]:
        D = r.delta[i]
        assert bs.is_member(D) and np.all(np.abs(D.imag) < 1e-12)
        assert np.linalg.norm(D, 2) == pytest.approx(1 / r.lower[i], rel=1e-9)
        assert abs(np.linalg.det(np.eye(2) - M[i] @ D)) < 1e-9


def test_zero_matrices_in_a_mixed_stack():
    # the per-frequency normalisation keeps a zero matrix at bounds 0 (and Δ = 0)
    rng = np.random.default_rng(15)
    M = crandn(rng, 3, 3, 3)
    M[1] = 0.0
    r = mussv(M, [[-2, 0], [1, 1]])
    assert r.upper[1] == 0.0 and r.lower[1] == 0.0 and np.all(r.delta[1] == 0)
    assert np.all(r.upper[[0, 2]] > 0) and np.all(np.isfinite(r.D_left))


@settings(max_examples=3, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(min_value=0.1, max_value=10.0))
def test_repeated_real_invariance_is_tight(seed, alpha):
    # the D,G bound is invariant under M -> αM/|α| and commuting D-scalings; after the
    # polish the repeated-real case holds to 1e-5 (it was 1e-2 before, see above)
    blk = [[-2, 0], [1, 1]]
    rng = np.random.default_rng(seed)
    M = crandn(rng, 3, 3)
    r = mussv(M, blk, lower=False)
    ra = mussv(alpha * M, blk, lower=False)
    assert ra.upper == pytest.approx(alpha * r.upper, rel=1e-5, abs=1e-12)
    D = np.diag(np.repeat(np.exp(rng.uniform(-1.5, 1.5, 2)), [2, 1]))
    rd = mussv(D @ M @ np.linalg.inv(D), blk, lower=False)
    assert rd.upper == pytest.approx(r.upper, rel=1e-5, abs=1e-12)


def test_mixed_upper_bound_kernel_is_scale_invariant():
    # issue #11 item 7 for direct callers of the kernel (D-G-K synthesis): the bound of
    # s·M is s times that of M, D is unchanged and G scales like M
    from muarc.robust.mu.mixed import mixed_upper_bound

    bs = BlockStructure.from_matlab([[-2, 0], [1, 1]])
    M = np.random.default_rng(23).standard_normal((1, 3, 3))
    r = mixed_upper_bound(M, bs)
    assert r.upper[0] == pytest.approx(1.3891371907, rel=1e-8)
    for s in (1e-200, 1e200):
        rs = mixed_upper_bound(s * M, bs)
        assert rs.upper[0] / s == pytest.approx(r.upper[0], rel=1e-9)
        # the optimal scalings are not unique (flat directions: rounding of the
        # normalised M moves them) but D is scale free and G scales like M: the
        # certificate of s·M, with G/s, certifies the bound of M (to rounding)
        assert fixed_scaling_bound(M, rs.D_left, rs.D_right, rs.G / s)[0] == pytest.approx(
            r.upper[0], rel=1e-9
        )


def test_repeated_real_similarity_invariance_former_gap():
    # found by test_repeated_real_invariance_is_tight (seed 73518850): M gave upper 2.37826
    # (lower 2.13629), D M D⁻¹ gave upper 3.22788 when the D,G search started from the
    # Osborne D; started from the complex relaxation's D both agree
    blk = [[-2, 0], [1, 1]]
    rng = np.random.default_rng(73518850)
    M = crandn(rng, 3, 3)
    D = np.diag(np.repeat(np.exp(rng.uniform(-1.5, 1.5, 2)), [2, 1]))
    r = mussv(M, blk, lower=False)
    rd = mussv(D @ M @ np.linalg.inv(D), blk, lower=False)
    assert rd.upper == pytest.approx(r.upper, rel=1e-5)


def test_lower_bound_is_its_own_certificate_not_a_copy_of_the_upper():
    # a repeated real block where the mixed upper bound is loose (5.16 against μ = 11/3
    # for this matrix, the q1, q2 loop at its crossing frequency): the lower bound is
    # 1/‖Δ‖ of a structured Δ with I − MΔ singular, whatever the upper bound says
    from tests.robust.mu.test_mu_dg import _m11
    from tests.robust.uncertain.analysis.test_robstab import q1q2_loop

    M = _m11(q1q2_loop(), 2.258317877494469)[0]
    r = mussv(M, [[-1, 0], [-2, 0]], rng=np.random.default_rng(0))
    D = r.delta
    assert np.allclose(D, np.diag(np.diag(D).real), atol=0.0)  # real, diagonal
    assert D[1, 1] == D[2, 2]  # the repeated scalar
    assert 1.0 / np.linalg.norm(D, 2) == pytest.approx(r.lower, rel=1e-12)
    smin = np.linalg.svd(np.eye(3) - M @ D, compute_uv=False)[-1]
    assert smin <= 1e-9 * np.linalg.norm(M @ D, 2)
    assert r.lower <= 11.0 / 3.0 * (1 + 1e-9) and r.lower <= r.upper
