"""Analysis of a given controller: margins (closed forms), disk margin, mu, bounds."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from muarc.design import analyze_controller, loop_margins
from muarc.robust import robust_report
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.generalized_plant import paper_generalized_plant

s = ct.tf("s")


def test_integrator_loop_closed_form():
    """L = 1/s: S - 1/2 = (s - 1)/(2 (s + 1)) is all-pass of gain 1/2, so alpha = 2
    (Seiler, Packard & Gahinet 2020: disk gain margin [0, inf], phase margin 90 deg)."""
    m = loop_margins(1 / s, ct.tf([1.0], [1.0]))
    assert m.disk_alpha == pytest.approx(2.0, rel=1e-6)
    assert m.disk_phase_margin_deg == pytest.approx(90.0, rel=1e-6)
    assert m.disk_gain_margin == (0.0, math.inf)
    assert m.phase_margin_deg == pytest.approx(90.0, abs=0.05)
    assert m.stability_margin == pytest.approx(1.0, rel=1e-6)


def test_second_order_loop_against_python_control_and_grid():
    G, K = 1 / (s * (s + 1)), ct.tf([1.0], [1.0])
    m = loop_margins(G, K)
    _, pm, _, _, wgc, _ = ct.stability_margins(G * K)
    assert m.phase_margin_deg == pytest.approx(pm, rel=1e-4)  # 51.83 deg
    assert m.omega_gain_crossover == pytest.approx(wgc, rel=1e-4)
    assert m.gain_margin == math.inf
    # cross-method: alpha = 1 / max_w |S - 1/2| on a dense grid
    w = np.geomspace(1e-3, 1e3, 20001)
    S = 1 / (1 + 1 / (1j * w * (1j * w + 1)))
    assert m.disk_alpha == pytest.approx(1 / np.max(np.abs(S - 0.5)), rel=1e-6)
    lo, hi = m.disk_gain_margin
    assert lo * hi == pytest.approx(1.0) and hi == pytest.approx(
        (2 + m.disk_alpha) / (2 - m.disk_alpha)
    )


def test_unstable_loop_has_zero_disk_margin():
    m = loop_margins(1 / (s * (s - 1)), ct.tf([0.5], [1.0]))
    assert not m.stable and m.disk_alpha == 0.0


def test_paper_controller_on_the_paper_plant():
    a = analyze_controller(
        paper.K_paper(), paper.G1() * paper.G2(), paper.weights(), full=paper.P(), rho=1.0
    )
    ref = robust_report(
        paper_generalized_plant(), ct.ss(paper.K_paper()) * 1e-6, omega=np.geomspace(0.1, 1e5, 241)
    )
    assert a.mu_rs == pytest.approx(ref.mu_rs, rel=1e-9)
    assert a.mu_np == pytest.approx(ref.mu_np, rel=1e-9)
    assert a.stable and a.margins.stable and a.margins_full.stable
    # the RS bound of the report's figure is exactly the mu_RS peak (one full block)
    peak_rs = a.bounds["RS: T < 1/|wunc|"][2]
    assert peak_rs == pytest.approx(a.report.mu_rs_grid, rel=2e-2)
    assert set(a.curves) == {"S", "T", "KS", "GS"}
    summ = a.summary()
    assert summ["margins_nominal"]["disk_source"].startswith(("fallback", "muarc.robust"))
