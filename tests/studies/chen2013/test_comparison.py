"""The designs compared with the reduced D-K controller: fixed order, real parameters."""

import control as ct
import numpy as np
import pytest

from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.design import analyse_controller
from muarc.studies.chen2013.generalized_plant import paper_generalized_plant
from muarc.studies.chen2013.real_uncertainty import (
    REAL_RANGES,
    analyse_on_real_model,
    uncertain_generalized_plant,
    uncertain_stage,
)
from muarc.uncertain import usubs
from tests.studies.chen2013.conftest import QUICK_REPRODUCE

W = np.array([1.0, 30.0, 285.5, 467.5, 2000.0])  # rad/s: rigid body, both sides of the mode


def _resp(sys, w=W):
    return np.asarray(ct.frequency_response(ct.ss(sys), w).complex)


def test_uncertain_stage_is_eq7_at_nominal_and_moves_each_parameter():
    G = uncertain_stage()
    ref = _resp(paper.G1() * paper.G2()).ravel()
    # the same rational function in another realisation: rounding of a 5-state evaluation
    assert np.allclose(_resp(G.nominal).ravel(), ref, rtol=1e-10, atol=0)
    # each atom at the end of its range is the printed model with that parameter moved
    M_hi = paper.G1_MASS * (1 + REAL_RANGES["M"][1])
    G1_hi = ct.tf([1.0], [M_hi, paper.G1_DAMPING, 0.0])
    got = _resp(usubs(G, {"M": M_hi, "B": paper.G1_DAMPING, "k_bearing": 2.186e5}))
    assert np.allclose(got.ravel(), _resp(G1_hi * paper.G2()).ravel(), rtol=1e-10, atol=0)
    k_lo = 2.186e5 * (1 + REAL_RANGES["k_bearing"][0])
    G2_lo = ct.tf(paper.G2_GAIN * paper.G2_NUM, np.polymul([1.0, 40.0, k_lo], [1.0, 800.0]))
    got = _resp(usubs(G, {"M": paper.G1_MASS, "B": paper.G1_DAMPING, "k_bearing": k_lo}))
    assert np.allclose(got.ravel(), _resp(paper.G1() * G2_lo).ravel(), rtol=1e-10, atol=0)


def test_uncertain_generalized_plant_nominal_is_fig3_without_the_delta_channel():
    P = uncertain_generalized_plant(perf_scale=0.5)
    gp = paper_generalized_plant(perf_scale=0.5).sys  # [w_unc, d, n, u] -> [z_unc, z_e, z_u, y]
    want = _resp(gp)[1:, 1:]
    got = _resp(P.nominal)
    scale = np.max(np.abs(want), axis=2, keepdims=True)  # per channel: weights differ by 1e10
    assert np.max(np.abs(got - want) / np.maximum(scale, 1e-300)) < 1e-9


@pytest.mark.slow
def test_real_model_with_vanishing_ranges_gives_the_complex_rs_margin():
    # robstab on the mixed model and the study's complex check agree when the real
    # parameters cannot move (each range 1e-7 of nominal): the printed K, margin ~0.92
    tiny = {k: (-1e-7, 1e-7) for k in REAL_RANGES}
    P = uncertain_generalized_plant(uncertain_stage(ranges=tiny))
    w = np.geomspace(100.0, 1e4, 7)
    a = analyse_on_real_model(P, paper.K_paper() * 1e-6, w)
    ref = analyse_controller(paper.K_paper(), omega=w)
    assert a.rs_margin == pytest.approx(ref.rs_margin, rel=1e-4)
    assert a.rs_margin_lower <= a.rs_margin * (1 + 1e-9)


@pytest.mark.slow
@QUICK_REPRODUCE
def test_fixed_order_design_meets_the_rs_target_without_reduction(quick_reproduce):
    # the order-9 design of the quick study's comparison step (design_fixed_order on the
    # reduced design of the identified G1 G2), shared with test_reproduce: no design here
    study = quick_reproduce[1].study
    base, d = study.design.design, study.design.comparison.fixed[0]
    assert d.order == 9 and d.status == "ok" and d.meets_target
    assert d.rs_margin >= 1.13
    # the study's own check, again, on the returned controller
    assert study.design.weight == "paper eq. 19"  # the weights the design was made with
    G = study.ident.raw.stage.nominal
    a = analyse_controller(
        d.K, G=G, weights=paper.weights(), omega=base.omega, perf_scale=base.rho
    )
    assert a.rs_margin == pytest.approx(d.rs_margin, rel=1e-9)
    assert a.stable_on_twin and a.stable_on_paper_plant
