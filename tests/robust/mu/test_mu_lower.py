"""The one μ lower bound (mu_lower.lower_bound) and its certificate check (verify_lower)."""

import numpy as np
import pytest

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.lower import lower_bound, power_lower_bound, verify_lower

BS = BlockStructure.from_matlab([[-1, 0], [1, 1]])
M1 = np.array([[[2.0, 0.0], [0.0, 0.5]]], dtype=complex)  # μ = 2: δ_1 = 1/2 alone


@pytest.mark.parametrize(
    "delta, lower, ok",
    [
        ([[0.5, 0.0], [0.0, 0.0]], 2.0, True),  # det(I − MΔ) = 0, ‖Δ‖ = 1/2
        ([[0.5, 0.0], [0.0, 0.0]], 3.0, False),  # claims more than ‖Δ‖ shows
        ([[0.25, 0.0], [0.0, 0.0]], 4.0, False),  # right norm, I − MΔ regular
        ([[0.5j, 0.0], [0.0, 0.0]], 2.0, False),  # complex value on the real block
        ([[0.5, 0.1], [0.0, 0.0]], 2.0, False),  # entry off the block diagonal
        ([[0.0, 0.0], [0.0, 0.0]], 0.0, True),  # lower = 0 needs no Δ
    ],
)
def test_verify_lower_table(delta, lower, ok):
    got = verify_lower(M1, BS, np.array([delta], dtype=complex), np.array([lower]))
    assert got.tolist() == [ok]


@pytest.mark.parametrize("blk", [[[-1, 0], [1, 1]], [[-2, 0], [1, 1]], [[-1, 0], [-1, 0]]])
def test_lower_bound_is_its_own_verified_certificate(blk):
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    rng = np.random.default_rng(5)
    M = rng.standard_normal((6, n, m)) + 1j * rng.standard_normal((6, n, m))
    if bs.all_real:
        M = M.real.astype(complex)  # a complex M has no real destabilising δ
    r = lower_bound(M, bs, np.random.default_rng(0))
    assert np.all(r.lower > 0)
    assert verify_lower(M, bs, r.delta, r.lower).all()
    for Mi, D, lo in zip(M, r.delta, r.lower, strict=True):
        # independently: Δ structured, ‖Δ‖ = 1/lower, I − MΔ singular (rounding scale)
        assert bs.is_member(D)
        assert np.linalg.norm(D, 2) * lo == pytest.approx(1.0, rel=1e-9)
        smin = np.linalg.svd(np.eye(n) - Mi @ D, compute_uv=False)[-1]
        assert smin <= 1e-9 * (1 + np.linalg.norm(Mi @ D, 2))


@pytest.mark.parametrize(
    "blk", [[[1, 1], [2, 2]], [[1, 1], [1, 1], [1, 1]], [[1, 1]] * 4, [[2, 0], [1, 1]]]
)
def test_stop_at_skips_only_restarts_that_cannot_help(blk):
    # with stop_at = the upper bound, the random restarts run only where the iteration
    # from init_b left a gap; elsewhere they could not raise the bound beyond rounding
    from muarc.robust.mu.mussv import _power_start
    from muarc.robust.mu.upper import complex_upper_bound, unit_scale

    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    rng = np.random.default_rng(3)
    _, M = unit_scale(rng.standard_normal((30, n, m)) + 1j * rng.standard_normal((30, n, m)))
    up = complex_upper_bound(M, bs)
    b0 = _power_start(M, up)
    full = power_lower_bound(M, bs, np.random.default_rng(0), init_b=b0)
    fast = power_lower_bound(M, bs, np.random.default_rng(0), init_b=b0, stop_at=up.upper)
    np.testing.assert_allclose(fast.lower, full.lower, rtol=1e-12)
    assert verify_lower(M, bs, fast.delta, fast.lower).all()
    assert np.all(fast.lower <= up.upper * (1 + 1e-12))
    # an infinite stop_at skips nothing: the same random restarts give the same bounds
    inf = np.full(30, np.inf)
    every = power_lower_bound(M, bs, np.random.default_rng(0), init_b=b0, stop_at=inf)
    np.testing.assert_allclose(every.lower, full.lower, rtol=1e-12)
    assert np.all(every.lower >= fast.lower * (1 - 1e-12))
