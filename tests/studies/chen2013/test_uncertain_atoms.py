"""The paper's robust-stability problem expressed with atoms vs the hand-built plant."""

import control as ct
import pytest

from muarc.robust import robust_report
from muarc.studies.chen2013 import paper, paper_generalized_plant
from muarc.uncertain import feedback, lftdata, robstab, ultidyn, uss


def test_mu_rs_with_atoms_equals_hand_built_generalized_plant():
    # Chen, Yao & Wang (2013), §4: input multiplicative uncertainty G (1 + wunc Δ),
    # ‖Δ‖∞ ≤ 1, the printed K of eq. (20); μ_RS ≈ 1.09 near 1330 rad/s
    G = paper.G1() * paper.G2()
    wunc = paper.weights()["wunc"]
    K = ct.ss(paper.K_paper())
    Delta = ultidyn("Delta", 1)
    T = feedback(uss(ct.ss(G)) * (1 + uss(ct.ss(wunc)) * Delta) * K, 1)
    _, blk, names = lftdata(T)
    assert blk.tolist() == [[1, 1]] and names == ("Delta",)
    r = robstab(T)
    rep = robust_report(paper_generalized_plant(), K * 1e-6)  # plant in micrometres
    assert 1.0 / r.lower == pytest.approx(rep.mu_rs, rel=1e-6)
    assert r.upper == pytest.approx(rep.rs_margin, rel=1e-6)
    assert r.critical_frequency == pytest.approx(rep.omega_rs, rel=1e-3)
    # the destabilising Δ is a stable all-pass of gain `upper` that puts a pole on jω
    assert r.destabilizing_pole.real >= 0
    assert abs(r.destabilizing_pole.imag - r.critical_frequency) < 1e-6 * r.critical_frequency
