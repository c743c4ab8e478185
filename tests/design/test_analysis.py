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


def test_crossings_are_those_of_the_exact_response():
    # a finite gain margin: the crossings refined on the loop's own response match
    # python-control's polynomial method to its root-finding accuracy
    G, K = 1 / (s + 1) ** 3, ct.tf([4.0], [1.0])
    m = loop_margins(G, K)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(G * K, method="poly")
    assert (m.gain_margin, m.omega_phase_crossover) == pytest.approx((gm, wpc), rel=1e-9)
    assert (m.phase_margin_deg, m.omega_gain_crossover) == pytest.approx((pm, wgc), rel=1e-9)
    # an unstable loop keeps the closest approach of L to -1 (no H-inf norm of S): at or
    # just below the smallest |1 + L| of a dense grid
    u = loop_margins(G, ct.tf([12.0], [1.0]))
    w = np.geomspace(1e-3, 1e3, 200001)
    dense = float(np.min(np.abs(1 + 12 / (1j * w + 1) ** 3)))
    assert not u.stable and dense * (1 - 1e-6) <= u.stability_margin <= dense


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


# --- the design's own loop: recorded weights and design plant -----------------------------


def _stage_file():
    from muarc.io import ModelFile

    G = ct.ss(1 / (2.0 * s**2 + 8.0 * s))
    data = {"identification": {"stage": {"delay_s": 1e-4, "modes": []}}}
    return ModelFile("plant", "demo", {"nominal": G}, data=data)


def test_loop_plants_rebuild_the_w_plane_design_model():
    from muarc.design.analysis import loop_plants
    from muarc.design.default_weights import default_weights, stage_model_from_file
    from muarc.io import ModelFileError

    mf = _stage_file()
    dw = default_weights(stage_model_from_file(mf), 2000.0)
    facts = {"kind": "w_plane", "delay_s": 1e-4, "computation_delay_samples": 1}
    lp = loop_plants(mf, facts, design_plant=dw.G_design, sample_rate_hz=2000.0)
    # the same computation as the design: equal matrices
    for a, b in ((lp.G, dw.G_design), (lp.sampled, dw.G_sampled)):
        for m in ("A", "B", "C", "D"):
            assert np.array_equal(getattr(a, m), getattr(b, m)), m
    assert lp.sampled.dt == 1 / 2000.0 and "100 us delay" in lp.description
    with pytest.raises(ModelFileError, match=r"does not fit the model: the responses differ "
                       r"by up to 0\.00498 \(relative; expected <= 1e-06\)"):  # fmt: skip
        loop_plants(mf, facts, design_plant=1.01 * dw.G_design, sample_rate_hz=2000.0)
    with pytest.raises(ModelFileError, match="a w-plane design needs its sampling rate"):
        loop_plants(mf, facts)


def test_analysis_of_the_sampled_loop_is_loop_summary():
    from muarc.design import loop_summary

    G = ct.ss(1 / (s * (s + 1)))
    K = ct.ss(ct.tf([2.0, 1.0], [0.05, 1.0]))
    Kd = ct.ss(ct.c2d(K, 0.01, method="tustin"))
    Gd = ct.ss(ct.c2d(G, 0.01, method="zoh"))
    w = {"W1": ct.tf([0.5, 5.0], [1.0, 0.05]), "W2": ct.tf([0.01], [1.0])}
    a = analyze_controller(K, G, w, structure="mixsyn", units="m", K_discrete=Kd, G_sampled=Gd,
                           omega=np.geomspace(0.01, 100.0, 40))  # fmt: skip
    assert a.loop == loop_summary(G, K, Kd, Gd) and a.loop["loop"] == "sampled at 100 Hz"
    assert a.summary()["loop"] == a.loop
    # without the sampled pair: the continuous loop
    assert (
        analyze_controller(
            K, G, w, structure="mixsyn", units="m", omega=np.geomspace(0.01, 100.0, 40)
        ).loop["loop"]
        == "continuous"
    )


def test_controller_file_records_and_reads_back_the_design(tmp_path):
    from muarc.design import DesignOptions, design_controller
    from muarc.design.controller_file import controller_model_file, read_design_record
    from muarc.io import load_model, save_model

    G = 1 / (s * (0.5 * s + 2.0))
    w = {"W1": ct.tf([0.5, 50.0], [1.0, 0.05]), "W2": ct.tf([1e-3, 1e-2], [1e-5, 1.0])}
    d = design_controller(G, w, structure="mixsyn", options=DesignOptions(
        rs_target=1.0, max_order=4, units="m", rho_iterations=1, n_omega=31,
        sample_rate_hz=1000.0))  # fmt: skip
    mf = controller_model_file(d, weight_systems=w, design_plant=G,
                               design_plant_facts={"kind": "model", "full": False})  # fmt: skip
    save_model(tmp_path / "K.json", mf)
    rec = read_design_record(load_model(tmp_path / "K.json"))
    assert (rec.structure, rec.rho, rec.units, rec.sample_rate_hz) == ("mixsyn", d.rho, "m",
                                                                       1000.0)  # fmt: skip
    assert np.array_equal(rec.omega, d.omega) and rec.facts == {"kind": "model", "full": False}
    om = np.geomspace(0.1, 1e4, 50)
    for k in ("W1", "W2"):
        a = ct.frequency_response(rec.weights[k], om).complex
        b = ct.frequency_response(w[k], om).complex
        # realising a tf with coefficients 1e-5 ... 1 in state space: conditioning ~1e5
        assert np.allclose(a, b, rtol=1e5 * np.finfo(float).eps, atol=0), k
