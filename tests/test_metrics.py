"""Metrics of paper §5."""

from types import SimpleNamespace

import numpy as np
import pytest

from muarc.errors import MuarcError
from muarc.metrics import (
    MetricsInputError,
    MetricsTypeError,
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


def _with(**changes):
    r = _result()
    for k, v in changes.items():
        setattr(r, k, v)
    return r


def _nan_at(i, n=20000):
    e = 1e-5 * np.ones(n)
    e[i] = np.nan
    return e


# issue #11 item 8 and its "unclear errors" rows: error type, built-in, the field named
@pytest.mark.parametrize(
    ("result", "kwargs", "exc", "builtin", "match"),
    [
        (_with(e=_nan_at(7)), {}, MetricsInputError, ValueError, r"e: .*NaN/inf.*index 7"),
        (_with(u=np.r_[np.inf, np.ones(19999)]), {}, MetricsInputError, ValueError, "u: .*finite"),
        (
            _with(t=np.r_[np.nan, np.arange(1, 20000) * 1e-3]),
            {},
            MetricsInputError,
            ValueError,
            "t: .*finite",
        ),
        (
            _with(t=np.arange(0, 20, 1e-3)[::-1].copy()),
            {},
            MetricsInputError,
            ValueError,
            "t: expected strictly increasing",
        ),
        (
            _with(t=np.r_[0.0, np.arange(19999) * 1e-3]),
            {},
            MetricsInputError,
            ValueError,
            r"t: .*t\[1\]",
        ),
        (
            _with(e=1e-5 * (1 + 1j) * np.ones(20000)),
            {},
            MetricsTypeError,
            TypeError,
            "e: expected real samples, found complex",
        ),
        (_with(e="abc"), {}, MetricsTypeError, TypeError, "e: expected a 1-D array"),
        (_with(e=np.zeros((2, 10000))), {}, MetricsInputError, ValueError, "e: expected a 1-D"),
        (_with(vd=np.zeros(5)), {}, MetricsInputError, ValueError, "vd: expected 20000 samples"),
        (_with(ad=np.r_[np.nan, np.zeros(19999)]), {}, MetricsInputError, ValueError, "ad: "),
        (None, {}, MetricsTypeError, TypeError, "result: expected an object with arrays t, e, u"),
        (
            SimpleNamespace(t=np.zeros(3), e=np.zeros(3)),
            {},
            MetricsTypeError,
            TypeError,
            "without u",
        ),
        (_result(), {"final_window": "10"}, MetricsTypeError, TypeError, "final_window"),
        (_result(), {"final_window": np.nan}, MetricsInputError, ValueError, "final_window"),
        (_result(), {"final_window": -1.0}, MetricsInputError, ValueError, "final_window"),
        (_result(), {"settle": -0.1}, MetricsInputError, ValueError, "settle"),
        (_result(), {"settle": None}, MetricsTypeError, TypeError, "settle"),
    ],
)
def test_bad_tracking_input(result, kwargs, exc, builtin, match):
    with pytest.raises(exc, match=match) as info:
        tracking_metrics(result, **kwargs)
    assert isinstance(info.value, MuarcError) and isinstance(info.value, builtin)


def test_nan_error_signal_raises_a_muarc_value_error():
    # interface used by external checks (issue #11): NaN in e -> MuarcError and ValueError
    with pytest.raises(MuarcError) as info:
        tracking_metrics(_with(e=_nan_at(19999)))
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("scale", [1e-300, 1e-150, 1.0, 1e150, 1e300])
def test_norms_do_not_overflow(scale):
    # e at 1e300 gave L2e = inf (squares overflow); tiny signals must not underflow to 0
    r = _result()
    m1 = tracking_metrics(r)
    ms = tracking_metrics(_with(e=r.e * scale, u=r.u * scale))
    for key in ("eM", "eF", "eS", "L2e", "L2u"):
        assert np.isfinite(ms[key]) and ms[key] == pytest.approx(m1[key] * scale, rel=1e-12)
    assert ms["c_u"] == pytest.approx(m1["c_u"], rel=1e-12)
    assert l2_norm([3e300, 4e300]) == pytest.approx(np.sqrt(12.5) * 1e300, rel=1e-15)
    assert control_variation([1e308, -1e308]) == pytest.approx(2.0, rel=1e-15)


@pytest.mark.parametrize(
    ("call", "exc", "match"),
    [
        (lambda: l2_norm([1.0, np.nan]), MetricsInputError, "x: expected finite"),
        (lambda: l2_norm([1 + 1j]), MetricsTypeError, "x: expected real"),
        (lambda: control_variation([1.0]), MetricsInputError, "at least two samples"),
        (lambda: control_variation([1.0, np.inf]), MetricsInputError, "u: expected finite"),
        (lambda: moving_average(np.ones(3), 1.5), MetricsInputError, "window must be"),
        (lambda: moving_std(np.ones(3), True), MetricsInputError, "window must be"),
    ],
)
def test_bad_norm_input(call, exc, match):
    with pytest.raises(exc, match=match) as info:
        call()
    assert isinstance(info.value, MuarcError)


def test_final_window_uses_the_last_seconds_of_increasing_t():
    # reversed t was accepted and eF came from the wrong window: now refused; the window
    # of a valid t is its last final_window seconds
    r = _result()
    m = tracking_metrics(r, final_window=2.0)
    assert m["eF"] == pytest.approx(np.max(np.abs(r.e[r.t >= r.t[-1] - 2.0])), rel=1e-15)
