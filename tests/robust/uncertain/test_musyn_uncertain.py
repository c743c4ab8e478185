"""D-G-K μ-synthesis on uncertain plants (muarc.uncertain.musyn)."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

from muarc.errors import MuarcError
from muarc.robust.blocks import BlockStructure
from muarc.robust.closed_loop import lft
from muarc.robust.dk.dgk_plant import dg_scaled_plant, scaled_response
from muarc.robust.dk.dgk_scaling import (
    DGFit,
    dg_analysis,
    fit_dg,
    fit_odd,
)
from muarc.robust.dk.driver import MusynInputError
from muarc.robust.errors import PartitionError, RobustInputError, RobustTypeError
from muarc.robust.freqresp import closed_loop_response, freqresp_arrays
from muarc.robust.genplant import ss_arrays
from muarc.robust.uncertain.errors import UncertainTypeError
from muarc.uncertain import MusynUncertainError, lftdata, musyn, ureal, uss


def two_mass_stage():
    """Same problem as benchmarks/bench_dgk.py (m ±20 %, k ±30 %, real)."""
    m1 = ureal("m", 1.0, percentage=20)
    k = ureal("k", 400.0, percentage=30)
    im = 1 / m1
    m2, c, wn, wb, Ms, eps, wu = 0.5, 0.4, 1e-3, 30.0, 2.0, 0.5, 0.02
    A = [
        [0, 0, im, 0, 0],
        [0, 0, im, -1, 0],
        [0, -k, -c * im, c, 0],
        [0, k / m2, c / m2 * im, -c / m2, 0],
        [1, -1, 0, 0, -wb * eps],
    ]
    B = [[0, 0, 0], [0, 0, 0], [1, 0, 1], [0, 0, 0], [0, 0, 0]]
    C = [[1 / Ms, -1 / Ms, 0, 0, wb * (1 - eps / Ms)], [0, 0, 0, 0, 0], [1, 0, 0, 0, 0]]
    D = [[0, 0, 0], [0, 0, wu], [0, wn, 0]]
    return uss(A, B, C, D)


OMEGA = np.geomspace(0.3, 3000.0, 40)


@pytest.fixture(scope="module")
def stage():
    return two_mass_stage()


@pytest.fixture(scope="module")
def dk(stage):
    return musyn(stage, 1, 1, omega=OMEGA, max_iter=4, use_g=False, real_as_complex=True)


@pytest.fixture(scope="module")
def dgk(stage):
    return musyn(stage, 1, 1, omega=OMEGA, max_iter=2, refine=False)


@pytest.mark.slow  # ~7 s: 2 iterations, 3 K-step candidates analysed
def test_dgk_clearly_below_complex_dk(dk, dgk):
    # complex D-K on the same grid converges to a flat mu of about 0.645; D-G-K's
    # mixed-mu upper bound of its own closed loop must be clearly (>= 15 %) lower
    assert dk.real_blocks == ()
    assert dgk.real_blocks == ("k", "m")
    assert dgk.mu_peak <= 0.85 * dk.mu_peak
    assert 0.0 < dgk.mu_lower <= dgk.mu_peak * (1 + 1e-6)


@pytest.mark.slow
def test_best_iterate_is_kept_and_history(dgk):
    uppers = [h.mu_upper for h in dgk.history]
    assert dgk.best_iteration == int(np.argmin(uppers)) + 1
    assert dgk.mu_peak == pytest.approx(min(uppers), rel=1e-12)  # refine=False
    assert dgk.history[0].step == "none"
    assert any(s == "dg" for h in dgk.history for s, _ in h.candidates)
    for h in dgk.history:
        assert h.mu_lower <= h.mu_upper * (1 + 1e-6)
    assert dataclasses.is_dataclass(dgk) and dgk.__dataclass_params__.frozen


@pytest.mark.slow
def test_certificate_is_analysis_of_actual_closed_loop(stage, dgk):
    # recompute the mixed-mu bound of F_l(M, K) from scratch: equals the report
    M = lftdata(stage)[0]
    bs = BlockStructure.from_matlab(dgk.blk)
    p = freqresp_arrays(*ss_arrays(M), OMEGA)
    k = freqresp_arrays(*ss_arrays(dgk.K), OMEGA)
    up = dg_analysis(closed_loop_response(p, k, 1, 1), bs).upper
    assert float(np.max(up)) == pytest.approx(dgk.mu_peak, rel=1e-6)
    # and the closed loop is stable
    assert np.max(np.linalg.eigvals(ss_arrays(lft(M, dgk.K, 1, 1))[0]).real) < 0


def test_scaled_plant_realises_formula(stage):
    # the state-space D,G-scaled plant reproduces sigma((A/beta - jH) W^-1) exactly
    M, blk, _ = lftdata(stage)
    bs = BlockStructure.from_matlab(np.vstack([blk, [[2, 2]]]))
    from muarc.robust.hinf.hinfsyn import hinfsyn

    K = hinfsyn(M, 1, 1).K
    p = freqresp_arrays(*ss_arrays(M), OMEGA)
    Mw = closed_loop_response(p, freqresp_arrays(*ss_arrays(K), OMEGA), 1, 1)
    dga = dg_analysis(Mw, bs)
    pk = float(np.max(dga.upper))
    fit = fit_dg(OMEGA, dga.d, dga.g, bs, dga.upper / pk, pk)
    assert isinstance(fit, DGFit) and fit.uses_g
    ps = dg_scaled_plant(M, bs, fit, 1, 1)
    assert np.max(np.linalg.eigvals(ss_arrays(ps)[0]).real) <= 1e-9
    a, b, c, d = ss_arrays(lft(ps, K, 1, 1))
    got = np.linalg.norm(freqresp_arrays(a, b, c, d, OMEGA), 2, axis=(1, 2))
    np.testing.assert_allclose(got, scaled_response(OMEGA, Mw, bs, fit), rtol=1e-8)


def test_odd_fit_recovers_its_own_family():
    w = np.geomspace(0.1, 100, 50)
    h = -2 * 3.0 * 2.0 * w / (w**2 + 4.0) + -2 * (-1.0) * 20.0 * w / (w**2 + 400.0)
    f = fit_odd(w, h, np.ones_like(w), 3)
    assert f.rms_error < 0.05 * np.max(np.abs(h))
    np.testing.assert_allclose(f.h(w), h, atol=0.1 * np.max(np.abs(h)))


def test_stage_atoms_are_single_real_blocks(stage):
    _, blk, names = lftdata(stage)
    assert blk.tolist() == [[-1, 0], [-1, 0]] and names == ("k", "m")


BAD = [
    (lambda P: musyn(ct.ss(-1, 1, 1, 0), 1, 1), UncertainTypeError, "P_uncertain must be"),
    (lambda P: musyn(P, 0, 1), PartitionError, r"nmeas must satisfy 1 <= nmeas < 5 \(P_unc"),
    (lambda P: musyn(P, 1, True), RobustTypeError, r"ncont must be an int \(an integer >= 1\)"),
    (lambda P: musyn(P, 3, 1), MusynUncertainError, "leave no performance channels"),
    (lambda P: musyn(P, 1, 1, max_iter=0), MusynInputError, "max_iter must be an integer >= 1"),
    (lambda P: musyn(P, 1, 1, tol=-1.0), MusynInputError, "tol must be finite and >= 0.0"),
    (lambda P: musyn(P, 1, 1, patience=0), MusynInputError, "patience must be an integer >= 1"),
    (lambda P: musyn(P, 1, 1, gamma_tol=2.0), MusynInputError, r"gamma_tol must be in \(0, 1\)"),
    (lambda P: musyn(P, 1, 1, g_poles=0), MusynInputError, "g_poles must be an integer >= 1"),
    (lambda P: musyn(P, 1, 1, omega=[1.0]), RobustInputError, "omega must be a 1-D grid of >= 2"),
    (lambda P: musyn(P, 1, 1, omega=[-1.0, 2.0]), RobustInputError, "omega must hold finite"),
    (lambda P: musyn(P, 1, 1, rng=3), UncertainTypeError, "rng must be a numpy.random"),
]


@pytest.mark.parametrize(("call", "exc", "msg"), BAD)
def test_bad_input(stage, call, exc, msg):
    with pytest.raises(exc, match=msg) as info:
        call(stage)
    assert isinstance(info.value, MuarcError)


def test_robust_musyn_refuses_an_uncertain_plant():
    # muarc.robust never calls up into muarc.uncertain: an uncertain plant is refused
    # with a message naming the entry that handles it
    import muarc.robust as rb

    k = ureal("k", 2.0, percentage=20)
    P = uss([[-k]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(TypeError, match=r"use muarc\.uncertain\.musyn\(P, nmeas, ncont") as info:
        rb.musyn(P, 1, 1, omega=[1.0, 2.0])
    assert isinstance(info.value, RobustTypeError)
    with pytest.raises(RobustTypeError, match="so blk is not needed"):
        rb.musyn(P, 1, 1, blk=[[1, 1]])
