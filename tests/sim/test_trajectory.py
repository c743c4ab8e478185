"""Jerk-limited back-and-forth trajectories (paper §5)."""

import numpy as np
import pytest

from muarc.sim import (
    DEFAULT_AMAX,
    DEFAULT_JMAX,
    PointToPoint,
    SumOfCosines,
    TrajectoryLimitError,
    back_and_forth,
)
from muarc.sim.trajectory import check_profile
from muarc.studies.chen2013 import paper_trajectory

DT = 1e-5


@pytest.mark.parametrize(("d", "vmax"), [(0.4, 0.4), (0.4, 1.0), (-0.4, 1.0), (0.001, 1.0)])
def test_point_to_point_limits_and_exact_derivatives(d, vmax):
    m = PointToPoint(d, vmax)
    t = np.arange(-0.01, m.duration + 0.01, DT)
    p, v, a = m.evaluate(t)
    assert p[0] == 0.0 and p[-1] == d
    assert np.max(np.abs(v)) <= vmax * (1 + 1e-12)
    assert np.max(np.abs(a)) <= DEFAULT_AMAX * (1 + 1e-12)
    assert np.max(np.abs(np.diff(a))) / DT <= DEFAULT_JMAX * (1 + 1e-9)  # a continuous
    # v and a are the exact derivatives (central differences, O(DT^2))
    np.testing.assert_allclose(np.gradient(p, DT)[1:-1], v[1:-1], atol=1e-6)
    np.testing.assert_allclose(
        np.gradient(v, DT)[1:-1], a[1:-1], atol=DEFAULT_JMAX * DT
    )  # jerk corners


def test_peak_velocity_reached_or_reduced():
    assert PointToPoint(0.4, 0.4).peak_velocity == pytest.approx(0.4)
    assert PointToPoint(0.4, 1.0).peak_velocity == pytest.approx(1.0)
    short = PointToPoint(0.001, 1.0)
    assert 0 < short.peak_velocity < 1.0
    # low-speed move: 0.4 m / 0.4 m/s + vmax/amax + amax/jmax
    assert PointToPoint(0.4, 0.4).duration == pytest.approx(1.0 + 0.04 + 0.02)


def test_back_and_forth_returns_and_parks():
    tr = paper_trajectory("low")
    t = np.arange(0, tr.duration, 2e-4)
    p, v, a = tr.evaluate(t)
    assert p.min() == 0.0 and p.max() == pytest.approx(0.4)
    assert len(tr.move_starts) >= 8
    assert np.max(np.abs(np.diff(p))) <= 0.4 * 2e-4 * (1 + 1e-9)
    parked = tr.parked(t, settle=0.1)
    assert np.all(v[parked] == 0) and np.all(a[parked] == 0)
    assert np.all(p[parked] % 0.4 < 1e-12) or np.allclose(np.unique(np.round(p[parked], 9)),
                                                         [0.0, 0.4])  # fmt: skip


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"vmax": 0.0}, "vmax must be a finite number > 0"),
        ({"amax": float("nan")}, "amax must be a finite number > 0"),
        ({"jmax": -1.0}, "jmax must be a finite number > 0"),
        ({"travel": 0.0}, "distance must be finite and nonzero"),
        ({"duration": 0.5}, "duration 0.5 s is shorter than start_dwell"),
        ({"dwell": -1.0}, "dwell must be finite and >= 0"),
    ],
)
def test_bad_trajectory(kw, match):
    with pytest.raises(TrajectoryLimitError, match=match):
        back_and_forth(**kw)


def test_check_limits_detects_violation():
    tr = back_and_forth(vmax=0.4)
    tr.check_limits(np.arange(0, 3, 1e-3))
    with pytest.raises(TrajectoryLimitError, match=r"velocity 0\.5 exceeds its limit 0\.4"):
        check_profile(np.array([0.1, 0.5]), np.zeros(2), vmax=0.4, amax=10.0)
    with pytest.raises(TrajectoryLimitError, match="acceleration 12 exceeds its limit 10"):
        check_profile(np.zeros(2), np.array([-12.0, 0.0]), vmax=0.4, amax=10.0)
    bad = SumOfCosines((0.1,), (10.0,))
    assert bad.limits == pytest.approx((1.0, 10.0))
    with pytest.raises(TrajectoryLimitError, match="frequency must be a finite number > 0"):
        SumOfCosines((0.1,), (0.0,))
    with pytest.raises(ValueError, match="speed must be 'low' or 'high'"):
        paper_trajectory("medium")
