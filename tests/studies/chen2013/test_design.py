"""Tests of muarc.studies.chen2013.design (paper §4.2, Fig. 3, eqs. 19-20)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.errors import MuarcError
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.design import (
    QUICK_SETTINGS,
    MuDesignInputError,
    analyse_controller,
    design_mu_controller,
    negative_feedback_stable,
)
from muarc.studies.chen2013.twin import default_twin
from tests.studies.chen2013.conftest import QUICK_DESIGN


@pytest.fixture(scope="module")
def design():
    return design_mu_controller()


def test_default_design_meets_margin_order_and_twin(design):
    # paper §4.2: reduced (<= 9 states, eq. 20) controller with RS margin >= 1.13
    assert design.order <= 9
    assert design.rs_margin >= 1.13
    assert design.rs_margin == pytest.approx(1 / design.mu_rs)
    assert design.report.stable
    assert design.stable_on_twin and design.stable_on_paper_plant
    # independent re-check of the metres controller on the twin linearisation
    assert negative_feedback_stable(default_twin().linearize(), design.K)[0]
    # metres and micrometre controllers: K_m = 1e6 K_um
    w = np.array([10.0, 300.0, 3000.0])
    km = design.K(1j * w)
    kum = design.K_um(1j * w)
    np.testing.assert_allclose(np.ravel(km), 1e6 * np.ravel(kum), rtol=1e-9)
    # the chosen rho is the largest feasible one of the search
    feas = [t.rho for t in design.rho_history if t.feasible]
    assert design.rho == max(feas)
    assert all(t.rho > design.rho for t in design.rho_history if not t.feasible)
    # D-K history for plots: mu peaks and gammas per iteration
    assert len(design.musyn_history) >= 1
    assert all(h.gamma > 0 and h.mu_peak > 0 for h in design.musyn_history)
    assert set(design.timings) >= {"rho_search", "reduction", "verification", "total"}
    # the study is the toolbox design plus its explicit checks on the twin and on P (eq. 7)
    assert design.design.stable_variants == {"twin": True, "paper_plant": True}
    assert design.design.structure == "fig3" and design.K_um is design.design.K_design


def test_grid_free_rs_margin_not_above_grid(design):
    # the exact peak ||M11||_inf is at least the grid peak
    assert design.report.mu_rs_exact >= design.report.mu_rs * (1 - 1e-9)


@QUICK_DESIGN
def test_deterministic(quick_design):
    # the same steps (rho search, D-K, reduction) as the default settings, on the quick
    # grid: a second run of the design repeats the first to rounding
    d2 = design_mu_controller(**QUICK_SETTINGS)
    assert d2.rho == quick_design.rho and d2.order == quick_design.order
    assert d2.rs_margin == pytest.approx(quick_design.rs_margin, rel=1e-12)
    np.testing.assert_allclose(d2.K_um.A, quick_design.K_um.A, rtol=1e-12, atol=1e-12)


@QUICK_DESIGN
def test_quick_settings_meet_target(quick_design):
    d = quick_design
    assert d.order <= 9 and d.rs_margin >= 1.13 and d.stable_on_twin
    assert d.omega.size == 61


def test_printed_controller_analysis():
    # printed K (eq. 20) with the printed weights (eq. 19): mu_RS ~ 1.09 near 1330 rad/s
    # (margin ~ 0.92, measured on the printed data; the paper reports 1.13)
    a = analyse_controller(paper.K_paper())
    assert a.mu_rs == pytest.approx(1.09, abs=0.02)
    assert a.omega_rs == pytest.approx(1330, rel=0.01)
    assert a.rs_margin == pytest.approx(0.92, abs=0.01)
    assert a.stable and a.stable_on_twin and a.stable_on_paper_plant


def test_negative_feedback_stable_detects_instability():
    g = ct.tf([1.0], [1.0, 1.0, 0.0])
    assert negative_feedback_stable(g, ct.tf([1.0], [1.0]))[0]
    assert not negative_feedback_stable(g, ct.tf([-1.0], [1.0]))[0]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        # one limit per setting, shared with the config layer (issue 12)
        ({"max_order": -1}, r"max_order must be >= 1 and <= 200 \(an integer\), got -1"),
        ({"max_order": 2.0}, r"max_order must be >= 1 and <= 200 \(an integer\), got 2.0"),
        ({"dk_iterations": 0}, r"dk_iterations must be >= 1 and <= 20 \(an integer\)"),
        ({"d_order": 9}, r"d_order must be >= 0 and <= 8 \(an integer\), got 9"),
        ({"rs_target": -1.0}, r"rs_target must be > 0 and <= 10"),
        ({"rs_target": 1e9}, r"rs_target must be > 0 and <= 10 .*got 1000000000.0"),
        ({"rho_bounds": (1.0, 0.1)}, "rho_bounds must satisfy 0 < lo < hi"),
        ({"n_omega": 1}, r"n_omega must be >= 20 and <= 5000 \(an integer\), got 1"),
        ({"omega": [1.0]}, "omega must be a 1-D grid of >= 2 finite frequencies"),
        ({"omega": [1.0, np.nan]}, "omega must be a 1-D grid of >= 2 finite frequencies"),
    ],
)
def test_bad_inputs(kwargs, match):
    with pytest.raises(MuDesignInputError, match=match) as exc:
        design_mu_controller(**kwargs)
    assert isinstance(exc.value, ValueError | MuarcError)


def test_numpy_integers_are_integers():
    from muarc.studies.chen2013.config import design_setting_problems

    assert design_setting_problems(max_order=np.int64(9), d_order=np.int32(2)) == []
    assert design_setting_problems(rs_target=np.float64(1.13)) == []


def test_config_and_design_share_the_limits():
    # the config layer reports the same message, prefixed with the table name
    from muarc.studies.chen2013.config import ConfigError, load_config

    with pytest.raises(ConfigError) as exc:
        load_config(overrides={"design": {"max_order": 0}})
    assert exc.value.problems == ["design.max_order must be >= 1 and <= 200 (an integer), got 0"]
