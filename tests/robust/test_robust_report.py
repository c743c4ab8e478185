"""Tests of muarc.robust.report.robust_report."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.robust.blocks import BlockStructureError
from muarc.robust.report import robust_report
from tests.robust.dk.test_musyn import siso_rp_plant

OMEGA = np.logspace(-3, 3, 121)
BLK = [[1, 1], [1, 1]]


@pytest.fixture(scope="module")
def siso():
    P, G, wI, wP = siso_rp_plant()
    K = ct.ss(ct.tf([2.0, 1.0], [1.0, 0.01]))  # PI-like, stabilises G = 4/((s+1)(0.1s+1))
    return P, K, G, wI, wP, robust_report(P, K, BLK, OMEGA, refine=False)


def test_siso_peaks_are_analytic(siso):
    # Skogestad & Postlethwaite (2005) §7.6: RS <=> |wI T| < 1, NP <=> |wP S| < 1,
    # RP: mu = |wP S| + |wI T| (eq. 7.85)
    _, K, G, wI, wP, r = siso
    L = (G * K)(1j * OMEGA)
    S, T = 1 / (1 + L), L / (1 + L)
    rs = np.abs(wI(1j * OMEGA) * T)
    nps = np.abs(wP(1j * OMEGA) * S)
    assert r.stable
    assert r.mu_rs_grid == pytest.approx(rs.max(), rel=1e-6)
    assert r.mu_np == pytest.approx(nps.max(), rel=1e-6)
    assert r.mu_rp == pytest.approx((rs + nps).max(), rel=1e-4)
    # the reported RS peak is grid-free (one full block: ||wI T||_inf), checked against
    # a 200 001-point grid: every 100th point locates the (single, smooth) peak, then
    # the grid's points within one such step of it are all read
    fine = np.geomspace(OMEGA[0], OMEGA[-1], 200_001)
    GK = G * K

    def rs_at(w):
        Lf = GK(1j * w)
        return np.abs(wI(1j * w) * Lf / (1 + Lf))

    j = 100 * int(np.argmax(rs_at(fine[::100])))
    near = fine[max(j - 100, 0) : j + 101]
    rs_fine = rs_at(near)
    assert r.mu_rs == pytest.approx(rs_fine.max(), rel=1e-6)
    assert r.mu_rs >= r.mu_rs_grid
    assert r.rs_margin == pytest.approx(1 / r.mu_rs, rel=1e-12)
    assert r.omega_rs == pytest.approx(near[np.argmax(rs_fine)], rel=1e-3)
    assert np.allclose(r.rp_lower, rs + nps, rtol=1e-3)
    assert np.all(r.rp_lower <= r.rp_upper * (1 + 1e-9))


def test_destabilizing_perturbation(siso):
    # at the reported peak frequency: ||Delta|| = 1/lower, det(I - M11 Delta) = 0,
    # and (one full block) the lower bound equals the grid-free peak
    _P, K, G, wI, _wP, r = siso
    L = (G * K)(1j * r.omega_rs)
    m11 = -wI(1j * r.omega_rs) * L / (1 + L)
    delta = r.destabilizing_delta
    assert abs(np.linalg.norm(delta, 2) - 1 / r.mu_rs_lower) < 1e-6 / r.mu_rs_lower
    assert abs(1 - m11 * delta[0, 0]) < 1e-6
    assert r.mu_rs_lower == pytest.approx(r.mu_rs, rel=1e-6)


def test_unstable_loop_flagged(siso):
    P, *_ = siso
    r = robust_report(P, ct.ss([], [], [], [[-10.0]]), BLK, OMEGA)
    assert not r.stable


@pytest.mark.parametrize(
    ("K", "blk", "match"),
    [
        (ct.ss([], [], [], [[1.0, 1.0]]), BLK, "needs 2 error outputs"),
        (ct.ss([], [], [], [[1.0]]), [[2, 2]], "at least one uncertainty block"),
        (ct.ss([], [], [], [[1.0]]), [[1, 1], [2, 2]], "needs 3 error outputs"),
    ],
)
def test_bad_inputs(siso, K, blk, match):
    P, *_ = siso
    with pytest.raises(BlockStructureError, match=match):
        robust_report(P, K, blk, OMEGA)


def test_printed_K_rs_peak_grid_free_and_refined():
    # paper §4.2: |wunc T| of the printed K (eq. 20) peaks at ~1.09 near 1330 rad/s.
    # That peak (G3's lightly damped pair) is narrower than the default log grid.
    from muarc.studies.chen2013 import paper, paper_generalized_plant

    gp = paper_generalized_plant()  # micrometres: K_um = 1e-6 K_m
    K = ct.ss(paper.K_paper()) * 1e-6
    coarse = robust_report(gp, K, refine=False)
    fine = robust_report(gp, K)
    for rep in (coarse, fine):
        assert rep.mu_rs == pytest.approx(1.09, abs=0.005)
        assert rep.omega_rs == pytest.approx(1330, rel=0.01)
        assert rep.rs_margin == pytest.approx(1 / rep.mu_rs)
    assert coarse.mu_rs_grid < 1.02  # the plain grid misses the peak ...
    assert fine.mu_rs_grid == pytest.approx(fine.mu_rs_exact, rel=5e-3)  # ... refined does not
    assert len(fine.omega) > len(coarse.omega)
