"""Time-domain least squares of eq. 1 (filtered regressors)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.ident import FitError, NonFiniteDataError, fit_rigid_body, pd_controller
from muarc.ident.experiment import simulate_closed_loop
from muarc.sim.trajectory import smooth_back_and_forth
from muarc.studies.chen2013 import paper

FS = 5000.0


@pytest.fixture(scope="module")
def tracking(twin):
    yd, _, _ = smooth_back_and_forth(FS, speeds=(0.4, 1.0), travel=0.4)
    return simulate_closed_loop(twin, len(yd), FS, pd_controller(2500.0, 100.0), y_ref=yd, n_sub=2)


def test_rigid_body_without_flexibility_is_recovered_exactly(twin):
    # no force-path dynamics, no encoder: the regression model is exact up to discretisation
    rigid = twin.with_params(force_path=(), lag_pole=float("inf"), encoder_resolution=0.0,
                             K_rot=1e5)  # fmt: skip
    yd, _, _ = smooth_back_and_forth(FS, speeds=(0.4, 1.0), travel=0.4)
    rec = simulate_closed_loop(rigid, len(yd), FS, pd_controller(2500.0, 100.0), y_ref=yd,
                               n_sub=4)  # fmt: skip
    est = fit_rigid_body(rec.u, rec.y_meas, FS, twin.params.beta)
    p = twin.params
    assert est.M == pytest.approx(p.M, rel=1e-4)
    assert est.B == pytest.approx(p.B, rel=1e-4)
    assert est.Af == pytest.approx(p.Af, rel=1e-4)
    assert est.Fdis == pytest.approx(p.Fdis, rel=1e-4)


def test_held_input_mapping_is_half_sample_average():
    from muarc.ident.timedomain import held_to_samples

    np.testing.assert_allclose(held_to_samples(np.array([1.0, 3.0, 5.0])), [1.0, 2.0, 4.0])


def test_twin_parameters_within_5_percent_with_known_force_path(twin, tracking):
    # paper §3 / issue acceptance: M, B, Af within 5 %
    dyn = ct.tf([twin.params.lag_pole], [1, twin.params.lag_pole]) * paper.G3()
    est = fit_rigid_body(tracking.u, tracking.y_meas, FS, twin.params.beta, input_dynamics=dyn)
    assert est.M == pytest.approx(paper.TIME_DOMAIN["M"], rel=0.05)
    assert est.B == pytest.approx(paper.TIME_DOMAIN["B"], rel=0.05)
    assert est.Af == pytest.approx(paper.TIME_DOMAIN["Af"], rel=0.05)
    assert all(v > 0 for v in est.stderr.values())
    assert est.condition < 100


def test_raw_input_biases_viscous_estimate(twin, tracking):
    # the 800 rad/s force lag, read as rigid-body dynamics, lowers B (module docstring)
    raw = fit_rigid_body(tracking.u, tracking.y_meas, FS, twin.params.beta)
    assert raw.B < 0.95 * twin.params.B
    assert raw.M == pytest.approx(twin.params.M, rel=0.01)


@pytest.mark.parametrize(
    ("u", "y", "exc", "match"),
    [
        (np.r_[np.nan, np.ones(999)], np.ones(1000), NonFiniteDataError, "u must be finite"),
        (np.ones(1000), np.ones(999), ValueError, "equal lengths"),
        (np.ones(100), np.ones(100), FitError, "samples after the discard"),
        (np.ones(2000), np.zeros(2000), FitError, "identically zero"),
    ],
)
def test_bad_records(u, y, exc, match):
    with pytest.raises(exc, match=match):
        fit_rigid_body(u, y, FS, 80.5)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"discard": -1.0}, r"discard must be a finite number in \[0, inf\) s, got -1"),
        ({"discard": np.nan}, "discard must be"),
        ({"velocity_cutoff_hz": 1e6}, r"velocity_cutoff_hz must be .* \(0, 2500\) Hz"),
        ({"velocity_cutoff_hz": 0.0}, "velocity_cutoff_hz must be"),
        ({"fs": np.inf}, "fs must be"),
        ({"beta": -1.0}, "beta must be"),
        ({"tau_f": "0.004"}, "tau_f must be"),
    ],
)
def test_bad_options(kwargs, match):
    # issue #11 item 9: discard=-1 silently used the last 1000 of 5000 samples; a cut-off
    # above Nyquist reached scipy ("critical frequencies must be 0 < Wn < 1")
    from muarc.errors import MuarcError

    args = {"fs": FS, "beta": 80.5, **kwargs}
    t = np.arange(5000) / FS
    with pytest.raises(FitError, match=match) as info:
        fit_rigid_body(np.cos(t), 0.01 * np.sin(t) ** 2, **args)
    assert isinstance(info.value, MuarcError) and isinstance(info.value, ValueError)
