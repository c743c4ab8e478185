"""Tests of muarc.robust.musyn (D-K iteration)."""

from __future__ import annotations

import itertools

import control as ct
import numpy as np
import pytest

from muarc.robust.blocks import BlockStructureError
from muarc.robust.dk.musyn import MusynInputError, musyn
from muarc.robust.errors import (
    HinfAssumptionError,
    PartitionError,
    RobustInputError,
    RobustTypeError,
)

OMEGA = np.logspace(-3, 3, 61)


def siso_rp_plant(rho: float = 1.0) -> ct.StateSpace:
    """SISO robust-performance problem (Skogestad & Postlethwaite 2005, §7.6.3).

    Input multiplicative uncertainty wI, performance wP on S; inputs
    [w_unc, d, u], outputs [z_unc, z_perf, y], y = -(G (u + w_unc) + d).
    For this loop mu_RP(w) = |wP S| + |wI T| exactly (their eq. 7.85).
    """
    G = ct.ss(ct.tf([4.0], [0.1, 1.1, 1.0]))
    wI = ct.ss(ct.tf([1.0, 0.2], [0.5, 1.0]))
    wP = ct.ss(rho * ct.tf([0.5, 0.5], [1.0, 0.005]))
    G.input_labels, G.output_labels = ["v"], ["yg"]
    wI.input_labels, wI.output_labels = ["u"], ["zu"]
    wP.input_labels, wP.output_labels = ["e"], ["zp"]
    sv = ct.summing_junction(["u", "w"], "v")
    se = ct.summing_junction(["yg", "d"], "e")
    sy = ct.summing_junction(["-e"], "y")
    P = ct.interconnect(
        [G, wI, wP, sv, se, sy], inplist=["w", "d", "u"], outlist=["zu", "zp", "y"]
    )
    return ct.ss(P.A, P.B, P.C, P.D), G, wI, wP


def analytic_mu_rp(K, G, wI, wP, omega):
    L = (G * K)(1j * omega)
    S = 1.0 / (1.0 + L)
    T = L * S
    return np.abs(wP(1j * omega) * S) + np.abs(wI(1j * omega) * T)


BLK = [[1, 1], [1, 1]]


@pytest.fixture(scope="module")
def siso_result():
    P, G, wI, wP = siso_rp_plant()
    records = []
    res = musyn(P, 1, 1, BLK, OMEGA, max_iter=4, d_order=2, progress=records.append)
    return res, records, (G, wI, wP)


def test_mu_peak_matches_analytic_siso_rp(siso_result):
    # source: Skogestad & Postlethwaite (2005) eq. (7.85): mu_RP = |wP S| + |wI T|
    res, _, (G, wI, wP) = siso_result
    mu = analytic_mu_rp(res.K, G, wI, wP, OMEGA)
    assert res.mu_peak == pytest.approx(float(np.max(mu)), rel=1e-4)
    assert np.allclose(res.mu_upper, mu, rtol=1e-4)


def test_best_controller_is_kept_and_history(siso_result):
    res, records, _ = siso_result
    assert res.mu_peak == min(h.mu_peak for h in res.history)
    assert res.history[res.best_iteration - 1].mu_peak == res.mu_peak
    assert list(records) == list(res.history)
    assert res.status in {"converged", "max_iter", "stalled", "kstep_failed"}
    assert res.history[0].d_orders == (0, 0)
    if len(res.history) > 1:
        assert res.history[1].d_orders == (2, 0)
        assert res.history[1].controller_order == res.history[0].controller_order + 4
    for h in res.history:
        assert h.time_k >= 0 and h.time_mu >= 0 and h.time_fit >= 0
    # D-K must improve on the plain H-inf design here
    assert res.mu_peak < res.history[0].mu_peak


def test_fitted_d_are_stable_minimum_phase(siso_result):
    res, _, _ = siso_result
    for f in res.d_fit.fits:
        assert np.all(f.poles.real < 0) and np.all(f.zeros.real < 0)


def test_deterministic():
    P, *_ = siso_rp_plant()
    a = musyn(P, 1, 1, BLK, OMEGA, max_iter=2, d_order=1)
    b = musyn(P, 1, 1, BLK, OMEGA, max_iter=2, d_order=1)
    assert [h.mu_peak for h in a.history] == [h.mu_peak for h in b.history]


def test_never_returns_worse_than_best_with_custom_synthesis():
    # a K-step that gets worse after the first call: the best (first) is kept
    P, *_ = siso_rp_plant()
    calls = []

    def synth(p, ny, nu):
        K, _, g, _ = ct.hinfsyn(p, ny, nu)
        calls.append(1)
        if len(calls) > 1:
            return ct.ss([], [], [], [[0.01]]), 99.0  # poor but stabilising (stable G)
        return K, g

    res = musyn(P, 1, 1, BLK, OMEGA, max_iter=3, d_order=1, synthesis=synth)
    assert res.best_iteration == 1
    assert res.mu_peak == min(h.mu_peak for h in res.history)


def test_auto_order_runs():
    P, *_ = siso_rp_plant()
    res = musyn(P, 1, 1, BLK, OMEGA, max_iter=2, d_order="auto", max_d_order=3)
    assert res.d_fit is not None
    assert 0 <= res.d_fit.orders[0] <= 3


def distillation_plant() -> ct.StateSpace:
    """Generalised plant of the distillation mu-synthesis example.

    Skogestad & Postlethwaite (2005), section 8.12.4: G = G0/(75 s + 1),
    G0 = [[87.8, -86.4], [108.2, -109.6]], wP = 0.5 (10 s + 1)/(10 s + 1e-5),
    wI = (s + 0.2)/(0.5 s + 1); inputs [d_I (2), w (2), u (2)], outputs
    [wI u, wP (G (u + d_I) + w), -G (u + d_I) - w].
    """
    g0 = np.array([[87.8, -86.4], [108.2, -109.6]])
    wp = ct.tf([5.0, 0.5], [10.0, 1e-5])
    wi = ct.tf([1.0, 0.2], [0.5, 1.0])

    def diag2(w):
        return ct.ss(ct.append(ct.ss(w), ct.ss(w)))

    G = ct.ss(-np.eye(2) / 75, g0 / 75, np.eye(2), np.zeros((2, 2)), name="G",
              inputs=["v[0]", "v[1]"], outputs=["g[0]", "g[1]"])  # fmt: skip
    Wp = ct.ss(diag2(wp), name="Wp", inputs=["e[0]", "e[1]"], outputs=["zp[0]", "zp[1]"])
    Wi = ct.ss(diag2(wi), name="Wi", inputs=["u[0]", "u[1]"], outputs=["zi[0]", "zi[1]"])
    P = ct.interconnect(
        [
            G, Wp, Wi,
            ct.summing_junction(["u", "di"], "v", dimension=2),
            ct.summing_junction(["g", "w"], "e", dimension=2),
            ct.summing_junction(["-g", "-w"], "y", dimension=2),
        ],
        inplist=["di[0]", "di[1]", "w[0]", "w[1]", "u[0]", "u[1]"],
        outlist=["zi[0]", "zi[1]", "zp[0]", "zp[1]", "y[0]", "y[1]"],
    )  # fmt: skip
    return ct.ss(P.A, P.B, P.C, P.D)


@pytest.mark.slow
def test_skogestad_distillation_dk():
    # Skogestad & Postlethwaite (2005), section 8.12.4, D-K iteration with 4th-order
    # D-scale fits on 61 frequencies 1e-3..1e3: the authors' companion file
    # Sec8_124.m (2008) prints peak mu 1.1798, 1.0275, 1.0207 for iterations 1-3
    # (iteration 1, D = I, is a 6-state H-inf controller; later ones 22 states).
    P = distillation_plant()
    assert P.nstates == 6
    res = musyn(P, 2, 2, [[1, 1], [1, 1], [2, 2]], OMEGA, max_iter=3, d_order=4, tol=0)
    h = res.history
    assert h[0].controller_order == 6
    assert h[0].mu_peak == pytest.approx(1.1798, rel=2e-3)
    assert h[1].controller_order == 22
    assert h[1].mu_peak == pytest.approx(1.0275, rel=0.01)
    assert res.mu_peak == pytest.approx(1.0207, rel=0.01)


def _plant_nan():
    P, *_ = siso_rp_plant()
    A = P.A.copy()
    A[0, 0] = np.nan
    return ct.ss(A, P.B, P.C, P.D)


def _plant_unstabilisable():
    # unstable mode not reachable from u
    A = np.diag([1.0, -1.0])
    B = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    C = np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 1.0]])
    D = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    return ct.ss(A, B, C, D)


@pytest.mark.parametrize(
    ("plant", "args", "kwargs", "err", "match"),
    [
        ("siso", (0, 1, BLK), {}, PartitionError, "nmeas must satisfy 1 <= nmeas < 3"),
        ("siso", (1, 5, BLK), {}, PartitionError, "ncont must satisfy 1 <= ncont < 3"),
        ("siso", (1, 1, [[1, 1], [2, 2]]), {}, BlockStructureError, "needs 3 error outputs"),
        ("siso", (1, 1, None), {}, BlockStructureError, "blk is required"),
        ("siso", (1, 1, [[-1, 0], [1, 1]]), {}, BlockStructureError, "complex full blocks"),
        ("siso", (1, 1, BLK), {"max_iter": 0}, MusynInputError, "max_iter"),
        ("siso", (1, 1, BLK), {"d_order": "high"}, MusynInputError, "d_order"),
        ("siso", (1, 1, BLK), {"gamma_tol": 0.0}, MusynInputError, "gamma_tol must be in"),
        ("siso", (1, 1, BLK, -OMEGA), {}, RobustInputError, "omega must hold finite"),
        ("nan", (1, 1, BLK), {}, HinfAssumptionError, "non-finite"),
        ("unstab", (1, 1, BLK), {}, HinfAssumptionError, "not stabilisable"),
        ("tf", (1, 1, BLK), {}, RobustTypeError, "P must be a control.StateSpace"),
    ],
)
def test_bad_inputs_raise_quickly(plant, args, kwargs, err, match):
    P = {
        "siso": lambda: siso_rp_plant()[0],
        "nan": _plant_nan,
        "unstab": _plant_unstabilisable,
        "tf": lambda: np.eye(3),
    }[plant]()
    with pytest.raises(err, match=match):
        musyn(P, *args, **kwargs)


# ---------------------------------------------------------------------------
# issue #10 scope 4: musyn on problems it has not seen
# ---------------------------------------------------------------------------
def interconnect_rp_plant():
    """SISO robust-performance problem built with control.interconnect: an integrating
    plant G = 1/(s (s + 1)), input multiplicative uncertainty wI = 0.2 (s + 1)/(0.05 s + 1),
    performance wP = (s/1.5 + 2)/(s + 0.02) on S; inputs [w_unc, d, u], outputs
    [z_unc, z_perf, y], y = -(G (u + w_unc) + d).  main stopped here after 1 iteration
    with status "kstep_failed" at mu = 3.009 (the D-scaled plant's jw-zero test and
    the Riccati tolerances failed)."""
    s = ct.tf("s")
    G = ct.ss(1 / (s * (s + 1)))
    wI = ct.ss(0.2 * (s + 1) / (0.05 * s + 1))
    wP = ct.ss((s / 1.5 + 2) / (s + 0.02))
    G.input_labels, G.output_labels = ["v"], ["yg"]
    wI.input_labels, wI.output_labels = ["u"], ["zi"]
    wP.input_labels, wP.output_labels = ["e"], ["zp"]
    P = ct.interconnect(
        [G, wI, wP, ct.summing_junction(["u", "wi"], "v"), ct.summing_junction(["yg", "d"], "e"),
         ct.summing_junction(["-e"], "y")],
        inplist=["wi", "d", "u"], outlist=["zi", "zp", "y"],
    )  # fmt: skip
    return ct.ss(P.A, P.B, P.C, P.D)


@pytest.mark.slow
def test_interconnect_rp_problem_dk_improves():
    res = musyn(interconnect_rp_plant(), 1, 1, BLK, OMEGA, max_iter=6)
    assert res.status != "kstep_failed"
    h = res.history
    assert len(h) >= 3
    assert res.mu_peak < 1.6  # main: 3.009
    # the corrected K-step never does worse on the grid than the previous controller
    # with the new D: mu_k <= fitted-D peak of iteration k-1
    for prev, cur in itertools.pairwise(h):
        assert cur.mu_peak <= prev.fit_peak * (1 + 1e-6)
    assert res.mu_peak == min(x.mu_peak for x in h)


def test_distillation_optimal_d_scale_gives_published_mu():
    # Skogestad & Postlethwaite (2005), sec. 8.12.4, companion file Sec8_124.m (2008):
    # the optimal D-scale of Lundstrom, D(s) = 2 (0.001 s + 1)(s + 0.25)(s + 0.054) /
    # (((s + 0.67)^2 + 0.56^2)(s + 0.013)) on both uncertainty channels, and one
    # H-inf K-step give mu = 0.9740 (printed) on the 61-point grid
    from muarc.robust.freqresp import closed_loop_response, freqresp_arrays
    from muarc.robust.hinf.hinfsyn import hinfsyn
    from muarc.robust.mu.mussv import mussv

    P = distillation_plant()
    s = ct.tf("s")
    d = 2 * (0.001 * s + 1) * (s + 0.25) * (s + 0.054) / ((s + 0.67) ** 2 + 0.56**2) / (s + 0.013)
    eye = ct.ss([], [], [], np.eye(2))
    left = ct.append(ct.ss(d), ct.ss(d), eye, eye)
    right = ct.append(ct.ss(1 / d), ct.ss(1 / d), eye, eye)
    r = hinfsyn(ct.series(right, P, left), 2, 2)
    p_resp = freqresp_arrays(P.A, P.B, P.C, P.D, OMEGA)
    M = closed_loop_response(p_resp, freqresp_arrays(r.K.A, r.K.B, r.K.C, r.K.D, OMEGA), 2, 2)
    mu = float(np.max(mussv(M, [[1, 1], [1, 1], [2, 2]], lower=False).upper))
    assert mu == pytest.approx(0.9740, abs=5e-4)
    assert mu < 1.0  # robust performance achieved


def test_dk_kstep_fallback_to_lower_d_order(monkeypatch):
    # a K-step that fails on any D-scaled plant with a D of order >= 1: D-K refits
    # the D with lower orders (down to constant) instead of stopping
    import importlib

    M = importlib.import_module("muarc.robust.dk.musyn")
    D = importlib.import_module("muarc.robust.dk.driver")
    real = D._hinf_candidates

    def picky(p, ny, nu, gamma_tol, bound=None):
        return [] if p.nstates > 4 else real(p, ny, nu, gamma_tol, bound)

    monkeypatch.setattr(D, "_hinf_candidates", picky)
    P, *_ = siso_rp_plant()
    res = M.musyn(P, 1, 1, BLK, OMEGA, max_iter=3, d_order=2)
    assert res.status != "kstep_failed"
    assert "D refitted with order 0" in res.message
    assert res.history[1].d_orders == (0, 0)


def test_short_grid_with_default_max_d_order():
    # regression: an 8-point grid allows D orders <= 3; the default max_d_order = 4 was
    # refused ("max_d_order must be an integer in [0, 3], found 4") even with d_order=0
    P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
              [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])  # fmt: skip
    r = musyn(P, 1, 1, [[1, 1], [1, 1]], omega=np.geomspace(0.1, 10.0, 8), max_iter=2)
    assert np.isfinite(r.mu_peak) and r.K.ninputs == 1
    r0 = musyn(P, 1, 1, [[1, 1], [1, 1]], omega=np.geomspace(0.1, 10.0, 8), d_order=0,
               max_iter=2)  # fmt: skip
    assert np.isfinite(r0.mu_peak)


@pytest.mark.parametrize(
    ("bests", "expected"),
    [
        ([1.0, 0.995, 0.995], False),  # fewer than patience + 1 iterations
        ([1.0, 0.999, 0.998, 0.997], True),  # 0.3 % over the last 3: below tol
        ([1.0, 0.98, 0.98, 0.98], False),  # one 2 % step inside the window
        ([1.2, 1.0, 0.999, 0.9985, 0.998], True),  # only the last 3 count
    ],
)
def test_stopping_rule_is_relative_progress_over_patience(bests, expected):
    from muarc.robust.dk.driver import _converged

    assert _converged(bests, 1e-2, 3) is expected


def test_patience_sets_how_many_iterations_confirm_convergence():
    # tol = 0.9: every step is "small"; the run stops after patience + 1 iterations, or
    # earlier at a fixed point (the K-step found nothing better than the previous K)
    P, *_ = siso_rp_plant()
    res = musyn(P, 1, 1, BLK, OMEGA, max_iter=8, d_order=1, tol=0.9, patience=1)
    assert res.status == "converged" and len(res.history) == 2
    res = musyn(P, 1, 1, BLK, OMEGA, max_iter=8, d_order=1, tol=0.9, patience=3)
    h = res.history
    assert res.status == "converged" and 2 <= len(h) <= 4
    assert len(h) == 4 or h[-1].mu_peak == h[-2].mu_peak
    with pytest.raises(MusynInputError, match="patience must be an integer >= 1, found 0"):
        musyn(P, 1, 1, BLK, OMEGA, patience=0)


@pytest.mark.slow  # 8 D-K iterations with the defaults (22-state K-steps, two D fits each)
def test_distillation_full_block_defaults():
    # Skogestad & Postlethwaite (2005), sec. 8.12.4 with a full 2x2 complex input
    # uncertainty block: Lundstrom's mu-optimal D gives mu = 0.974 (test above; the same
    # controller gives 0.9739 for the full block too), the book's D-K with 4th-order fits
    # 1.0207 after 3 iterations.  Classical D-K locks here (each K-step makes the scaled
    # loop flat at the low-frequency plateau with the D it was given, so the next optimal
    # D barely moves: 1.0096 after 10 iterations, mu < 1 only at iteration 31); the
    # over-relaxed D candidate of the D-step reaches mu < 1 with the defaults.  The mu of
    # the returned loop is re-checked by mussv on a fine grid well beyond the D-K grid.
    from muarc.robust.freqresp import closed_loop_response, freqresp_arrays
    from muarc.robust.mu.mussv import mussv

    P = distillation_plant()
    blk = [[2, 2], [2, 2]]
    res = musyn(P, 2, 2, blk)
    fine = np.geomspace(1e-8, 1e3, 2000)
    M = closed_loop_response(freqresp_arrays(P.A, P.B, P.C, P.D, fine),
                             freqresp_arrays(res.K.A, res.K.B, res.K.C, res.K.D, fine),
                             2, 2)  # fmt: skip
    mu = float(np.max(mussv(M, blk, lower=False).upper))
    assert mu == pytest.approx(res.mu_peak, rel=1e-3)
    assert mu < 1.0  # robust performance, within 0.5 % of the mu-optimal 0.974
    assert res.mu_peak == min(h.mu_peak for h in res.history)
