"""Metrics of paper §5."""

from types import SimpleNamespace

import numpy as np
import pytest

from muarc.metrics import (
    control_variation,
    l2_norm,
    moving_average,
    moving_std,
    tracking_metrics,
)


def _result():
    t = np.arange(0, 20, 1e-3)
    e = 1e-5 * np.sin(2 * np.pi * t)
    e[t < 1] *= 5  # transient
    vd = np.where((t % 5) < 2, 0.4, 0.0)
    return SimpleNamespace(t=t, e=e, u=np.cos(2 * np.pi * t), vd=vd, ad=np.zeros_like(t))


def test_tracking_metrics_definitions():
    r = _result()
    m = tracking_metrics(r)
    assert m["eM"] == pytest.approx(5e-5, rel=1e-6)
    assert m["eF"] == pytest.approx(1e-5, rel=1e-6)  # last 10 s
    assert m["L2u"] == pytest.approx(1 / np.sqrt(2), rel=1e-9)  # rms of a cosine
    final = r.t >= r.t[-1] - 10
    parked = final & (r.vd == 0) & ((r.t % 5) >= 2.2)
    assert m["eS"] == pytest.approx(np.max(np.abs(r.e[parked])), rel=1e-12)
    assert m["L2e"] == pytest.approx(np.sqrt(np.mean(r.e**2)), rel=1e-12)


def test_control_variation_and_l2():
    assert control_variation(np.ones(10)) == 0.0
    u = np.array([1.0, -1.0] * 50)
    assert control_variation(u) == pytest.approx(2 * np.sqrt(99 / 99) / 1.0, rel=1e-12)
    assert l2_norm([3.0, 4.0]) == pytest.approx(np.sqrt(12.5))
    with pytest.raises(ValueError, match="at least one sample"):
        l2_norm([])


def test_moving_average_and_std_match_brute_force():
    rng = np.random.default_rng(0)
    x = rng.normal(size=300) + 1e3  # offset: the std must not lose precision
    w = 25
    ma, ms = moving_average(x, w), moving_std(x, w)
    for i in (0, 5, 24, 25, 150, 299):
        win = x[max(0, i - w + 1) : i + 1]
        assert ma[i] == pytest.approx(win.mean(), rel=1e-12)
        assert ms[i] == pytest.approx(win.std(), rel=1e-6, abs=1e-9)
    with pytest.raises(ValueError, match="window must be an integer >= 1"):
        moving_average(x, 0)


def test_bad_results():
    with pytest.raises(ValueError, match="equal-length arrays"):
        tracking_metrics(SimpleNamespace(t=np.zeros(3), e=np.zeros(2), u=np.zeros(3)))
    with pytest.raises(ValueError, match="final_window must be > 0"):
        tracking_metrics(_result(), final_window=0.0)
