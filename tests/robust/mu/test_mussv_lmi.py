"""Cross-checks of the fast upper bounds against the cvxpy LMI reference (muarc[lmi])."""

import sys
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu.mussv import mussv

COMPLEX = [
    [[1, 1], [2, 2]],
    [[1, 1], [1, 1], [1, 1]],
    [[2, 1], [1, 2], [1, 1]],
    [[2, 0], [1, 1]],
]
MIXED = [[[-1, 0], [1, 1]], [[-1, 0], [2, 2]], [[-1, 0], [-1, 0], [1, 1]]]


def crandn(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


@pytest.mark.parametrize("blk", COMPLEX + MIXED)
def test_upper_within_1e4_of_lmi_optimum(blk):
    # two solves bracket the LMI optimum: infeasible 1e-4 below our bound, feasible above
    pytest.importorskip("cvxpy")
    from muarc.robust.mu.lmi import lmi_feasible

    rng = np.random.default_rng(21)
    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    M = crandn(rng, 2, n, m)
    r = mussv(M, blk, lower=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for Mi, up in zip(M, r.upper, strict=True):
            assert not lmi_feasible(Mi, blk, up * (1 - 1e-4))
            assert lmi_feasible(Mi, blk, up * (1 + 1e-4))


def test_bisection_reference_paper_like():
    pytest.importorskip("cvxpy")
    from muarc.robust.mu.lmi import lmi_upper_bound

    rng = np.random.default_rng(22)
    M = crandn(rng, 3, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = lmi_upper_bound(M, [[1, 1], [2, 2]], rtol=1e-7)
    assert mussv(M, [[1, 1], [2, 2]], lower=False).upper == pytest.approx(ref, rel=1e-5)


def test_lmi_import_error_message(monkeypatch):
    from muarc.robust.mu import lmi as mu_lmi

    monkeypatch.setitem(sys.modules, "cvxpy", None)
    with pytest.raises(ImportError, match=r"install muarc\[lmi\]"):
        mu_lmi.lmi_upper_bound(np.eye(2), [[1, 1], [1, 1]])


def test_lmi_bisection_ends_on_a_mu_zero_problem(monkeypatch):
    # issue #11 item 7: with lo = 0 the stopping rule hi - lo > rtol*hi never held and the
    # bisection halved hi until it underflowed (~1000 solves); now an absolute floor
    pytest.importorskip("cvxpy")
    from muarc.robust.mu import lmi as mu_lmi

    calls = []
    feasible = mu_lmi._feasible
    monkeypatch.setattr(mu_lmi, "_feasible", lambda *a: calls.append(a[3]) or feasible(*a))
    rng = np.random.default_rng(1)
    M = crandn(rng, 3, 3)  # no real eigenvalue: μ = 0 for a real repeated scalar δ I_3
    assert np.all(np.abs(np.linalg.eigvals(M).imag) > 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        val = mu_lmi.lmi_upper_bound(M, [[-3, 0]])
    assert 0.0 <= val <= 1e-8 * np.linalg.norm(M, 2)
    assert len(calls) <= 40
    assert mu_lmi.lmi_upper_bound(np.zeros((2, 2)), [[1, 1], [1, 1]]) == 0.0


@pytest.mark.parametrize("scale", [1e-200, 1e8, 1e200])
def test_scaled_repeated_real_scalar_matches_lmi(scale):
    # issue #11 item 7: 1e8·M with a real repeated scalar gave 0.774 where the LMI certifies
    # <= 0.1; the bound of s·M must be s times the LMI optimum of M
    pytest.importorskip("cvxpy")
    from muarc.robust.mu.lmi import lmi_feasible

    rng = np.random.default_rng(23)
    blk = [[-2, 0], [1, 1]]
    M = rng.standard_normal((3, 3))
    up = mussv(scale * M, blk, lower=False).upper / scale
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert not lmi_feasible(M, blk, up * (1 - 1e-4))
        assert lmi_feasible(M, blk, up * (1 + 1e-4))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"M": np.full((2, 2), np.nan)}, "M: expected a finite"),
        ({"M": np.ones(2)}, "M: expected a finite 2-D"),
        ({"rtol": 0.0}, "rtol"),
        ({"atol": -1.0}, "atol"),
    ],
)
def test_lmi_bad_input(kwargs, match):
    pytest.importorskip("cvxpy")
    from muarc.errors import MuarcError
    from muarc.robust.mu.lmi import lmi_upper_bound

    args = {"M": np.eye(2), "blk": [[1, 1], [1, 1]], **kwargs}
    with pytest.raises(MuarcError, match=match) as info:
        lmi_upper_bound(**args)
    assert isinstance(info.value, ValueError)


def _singular_x_cases():
    # random matrices (seed 0, the 5th stack drawn by benchmarks/bench_mussv_mixed_gap.py
    # before it was revised) where the optimal X of the repeated real scalar is singular:
    # a D,G search in the scaled coordinates D M D⁻¹ alone stopped 2.1e-3 (#67) and
    # 1.5e-4 (#84) above the LMI optimum
    rng = np.random.default_rng(0)
    for shape in ((100, 3, 3), (100, 2, 2), (100, 3, 3), (100, 4, 4)):
        rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    M = rng.standard_normal((100, 4, 4)) + 1j * rng.standard_normal((100, 4, 4))
    return M[[67, 84]]


def test_polish_reaches_singular_x_optimum():
    pytest.importorskip("cvxpy")
    from muarc.robust.mu.lmi import lmi_feasible
    from muarc.robust.mu.mixed import mixed_upper_bound

    blk = [[-2, 0], [-1, 0], [1, 1]]
    M = _singular_x_cases()
    M = M / np.linalg.norm(M, 2, axis=(1, 2))[:, None, None]
    bs = BlockStructure.from_matlab(blk)
    r = mussv(M, blk, lower=False)
    descent = mixed_upper_bound(M, bs, polish=False).upper
    assert np.all(r.upper <= descent)  # the LMI finish never loses
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for Mi, up in zip(M, r.upper, strict=True):
            assert not lmi_feasible(Mi, blk, up * (1 - 1e-5))
            assert lmi_feasible(Mi, blk, up * (1 + 1e-5))
    # the returned scalings are nonsingular (a singular X certifies nothing on its null
    # space) although the optimum of case #67 has X of the repeated block singular
    X0 = r.D_left[:, :2, :2].conj().transpose(0, 2, 1) @ r.D_left[:, :2, :2]
    assert np.linalg.cond(X0[0]) > 1e4
    assert np.all(np.linalg.eigvalsh(r.D_left) > 0) and np.all(r.d_scales > 0)


@settings(max_examples=4, deadline=None)  # cvxpy: ~0.5 s per example
@given(st.sampled_from([[[1, 1], [2, 2]], [[2, 1], [1, 2]], [[1, 2], [3, 1]]]),
       st.integers(0, 2**31 - 1), st.floats(-3.0, 3.0))  # fmt: skip
def test_two_block_newton_brackets_the_lmi_optimum_to_1e6(blk, seed, log_tilt):
    # the two-block Newton search (an exact minimum over log d): the LMI is infeasible
    # 1e-6 below its bound and feasible 1e-6 above (the solver's accuracy scale)
    pytest.importorskip("cvxpy")
    from muarc.robust.mu.lmi import lmi_feasible

    bs = BlockStructure.from_matlab(blk)
    n, m = bs.m_shape
    rng = np.random.default_rng(seed)
    M = crandn(rng, n, m)
    M[bs.out_slices[0], :] *= np.exp(log_tilt)
    M /= np.linalg.norm(M, 2)
    r = mussv(M, blk, lower=False)
    assert r.upper_method == "newton"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert not lmi_feasible(M, blk, r.upper * (1 - 1e-6))
        assert lmi_feasible(M, blk, r.upper * (1 + 1e-6))
