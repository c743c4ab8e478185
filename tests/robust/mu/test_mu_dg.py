"""The D,G engine of mixed μ (mu_dg, mu_dg_coords): gradient, tightness, certificates."""

import numpy as np
import pytest

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.dg import (
    dg_bound_stack,
    dg_upper_bound,
    fast_relaxation,
    fixed_scaling_bound,
)
from muarc.robust.mu.dg_coords import DGParam
from muarc.robust.mu.dg_gstep import g_step_bound
from muarc.robust.mu.safe import safe_upper
from muarc.robust.mu.sweep import MuProblem
from muarc.robust.uncertain.analysis.destabilize import LoopModel
from muarc.robust.uncertain.models.lft import freqresp
from tests.robust.uncertain.analysis.test_robstab import ee5235_example4, q1q2_loop


@pytest.mark.parametrize("blk", [[[-1, 0], [-2, 0]], [[-2, 0], [1, 1], [2, 0], [-3, 0], [2, 3]]])
def test_smoothed_gradient_matches_central_differences(blk):
    # central differences with step e: truncation O(e² f‴) ~ 1e-12·|f‴|, rounding
    # O(eps·|f|/e) ~ 1e-10·|f|; the gradient entries are O(1–100)
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    rng = np.random.default_rng(3)
    A = rng.standard_normal((2, n, m)) + 1j * rng.standard_normal((2, n, m))
    par = DGParam(bs, True)
    x = 0.3 * rng.standard_normal((2, par.size))
    t = np.array([0.5, 0.3])
    _, _, g = par.value(A, x, t)
    e, eye = 1e-6, np.eye(par.size)
    num = np.stack(
        [
            (par.value(A, x + e * eye[i], t)[0] - par.value(A, x - e * eye[i], t)[0]) / (2 * e)
            for i in range(par.size)
        ],
        axis=1,
    )
    assert np.max(np.abs(g - num)) <= 1e-7 * max(1.0, np.max(np.abs(g)))


def _m11(T, w):
    model = LoopModel(T)
    return freqresp(model.A, model.Bw, model.Cz, model.Dzw, np.atleast_1d(np.asarray(w, float)))


def test_repeated_real_bound_reaches_mu_at_the_crossing():
    # q1, q2 loop at its crossing frequency: μ = 11/3 exactly (a destabiliser of size
    # 3/11 crosses there; the LMI D,G bound is 3.66668).  The complex relaxation gives
    # 56.7 and mussv's mixed bound 5.16 here.
    M = _m11(q1q2_loop(), 2.258317877494469)
    bs = BlockStructure.from_matlab([[-1, 0], [-2, 0]])
    r0 = safe_upper(M, fast_relaxation(bs))
    beta, Dl, Dr, G = dg_upper_bound(M[0], r0.D_left[0], r0.D_right[0], bs)
    assert 11.0 / 3.0 * (1 - 1e-9) <= beta <= 11.0 / 3.0 * 1.002
    # the certificate: Mᴴ X_l M + j(G M − Mᴴ Gᴴ) ≼ β² X_r, checked independently
    H = M[0].conj().T @ Dl.conj().T @ Dl @ M[0] + 1j * (G @ M[0] - M[0].conj().T @ G.conj().T)
    Xr = Dr.conj().T @ Dr
    lam = np.linalg.eigvals(np.linalg.solve(Xr, H)).real.max()
    assert np.sqrt(lam) == pytest.approx(beta, rel=1e-8)


def test_stack_bound_matches_single_and_is_valid():
    T = ee5235_example4(True)
    bs = BlockStructure.from_matlab(T.blk)
    M = _m11(T, [0.0, 0.5, 2.0])
    r0 = safe_upper(M, fast_relaxation(bs))
    b, Dl, Dr, G = dg_bound_stack(M, r0.D_left, r0.D_right, bs)
    assert np.all(b <= r0.upper * (1 + 1e-12))
    assert fixed_scaling_bound(M, Dl, Dr, G) == pytest.approx(b, rel=1e-12)
    # μ(M(0)) = √2 (a real pole crossing s = 0 at δ = (1/√2, −1/√2)): a valid bound
    # is not below it, and the D,G bound is tight there
    assert np.sqrt(2.0) * (1 - 1e-9) <= b[0] <= np.sqrt(2.0) * 1.01


def test_g_step_warm_start_never_loses_and_certifies():
    # a neighbour's certificate as warm start: the result is never above what the warm
    # start certifies, and is its own certificate
    M = _m11(q1q2_loop(), [2.2, 2.258317877494469])
    bs = BlockStructure.from_matlab([[-1, 0], [-2, 0]])
    r0 = safe_upper(M, fast_relaxation(bs))
    _, _, _, G0 = g_step_bound(M[0], r0.D_left[0], r0.D_right[0], bs)
    warm = fixed_scaling_bound(M[1], r0.D_left[1], r0.D_right[1], G0)[0]  # G0 at its D
    b1, Dl1, Dr1, G1 = g_step_bound(M[1], r0.D_left[1], r0.D_right[1], bs, G0=G0)
    assert b1 <= min(warm, r0.upper[1]) * (1 + 1e-12)
    assert fixed_scaling_bound(M[1], Dl1, Dr1, G1)[0] == pytest.approx(b1, rel=1e-12)
    assert 11.0 / 3.0 * (1 - 1e-9) <= b1  # μ = 11/3 at the crossing: no valid bound below


def test_sweep_screening_skips_frequencies_below_the_level():
    # the D,G screening is only run where the complex relaxation is above ``level``,
    # and it ends once the bound is below 0.98·level (the sweep's peak level)
    T = ee5235_example4(True)
    bs = BlockStructure.from_matlab(T.blk)
    M = _m11(T, [0.0, 0.5, 2.0, 50.0])
    pb = MuProblem(bs)
    up_all, _ = pb.cheap(M)
    relax = safe_upper(M, pb.bs0).upper
    level = float(np.sort(relax)[1])  # two frequencies at or below it
    up, sc = pb.cheap(M, level=level)
    skipped = relax <= level
    assert skipped.sum() == 2
    assert np.array_equal(up[skipped], relax[skipped])
    assert all(sc[k][2] is None for k in np.flatnonzero(skipped))
    same = np.isclose(up, up_all, rtol=1e-12, atol=0.0)
    early = ~skipped & ~same
    assert early.sum() == 1 and (same & ~skipped).sum() == 1  # one of each kind here
    # stopped early: below the level, above the full descent (the same iterates, fewer)
    assert np.all(up[early] <= 0.98 * level)
    assert np.all(up[early] >= up_all[early] * (1 - 1e-12))
    for k in np.flatnonzero(~skipped):  # each bound is what its certificate gives
        assert fixed_scaling_bound(M[k], *sc[k])[0] == pytest.approx(up[k], rel=1e-12)
    assert np.all(up_all <= relax * (1 + 1e-12))
