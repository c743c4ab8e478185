"""robgain: robust performance margin for a gain level, cross-checked with wcgain."""

import control as ct
import numpy as np
import pytest

from muarc.robust import hinfnorm
from muarc.robust.uncertain.errors import AtomError, UncertainTypeError
from muarc.uncertain import (
    at_level,
    feedback,
    robgain,
    ultidyn,
    ureal,
    uss,
    usubs,
    wcgain,
    wcgain_curve,
)


def _closed_loop():
    """S = 1/(1 + G C), G = 18/(s² + 1.8 s + k)·(1 + 0.5 δ), PID C (a MATLAB-style loop)."""
    k = ureal("k", 10.0, percentage=40)
    delta = ultidyn("delta", (1, 1))
    G = uss([[0, 1], [-k, -1.8]], [[0], [1]], [[18, 0]], [[0]]) * (1 + 0.5 * delta)
    s = ct.tf("s")
    C = 2.3 + 3 / s + 0.38 * s / (0.001 * s + 1)
    return feedback(1, G * C)


def test_first_order_margin_is_analytic():
    # gain k/(s+1) peaks at ω = 0 with value k = 1 + 0.2 δ: level 1.1 at δ = 0.5
    G = uss(ct.tf([1.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    r = robgain(G, 1.1)
    assert r.lower <= 0.5 <= r.upper and r.upper <= r.lower * (1 + 1e-3)
    assert abs(r.destabilizing["k"] - 1.1) <= 1e-3
    assert abs(r.critical_frequency) <= 1e-3


def test_closed_loop_margin_destabilizer_and_wcgain_cross_check():
    # five robstab runs and one wcgain run, each on a 20-point base grid that its
    # sweep refines around the peak
    S = _closed_loop()
    r = robgain(S, 1.5, rtol=1e-3, n_grid=20)
    assert 0 < r.lower <= r.upper <= r.lower * (1 + 1e-3)
    assert r.nominal_gain < 1.5
    # verified by substitution: the perturbation reaches the level ...
    g = hinfnorm(usubs(S, r.destabilizing))[0]
    assert g >= 1.5 * (1 - 1e-6)
    assert abs(g - r.destabilizing_gain) <= 1e-6 * g
    # ... and lies in the upper-ball: |δ_k| and ‖Δ‖∞ ≤ upper (normalised)
    assert abs(S.atoms["k"].to_normalized(r.destabilizing["k"])) <= r.upper * (1 + 1e-9)
    assert hinfnorm(r.destabilizing["delta"])[0] <= r.upper * (1 + 1e-6)
    # the worst-case gain at the margin's level is the level
    w_up = wcgain(at_level(S, r.upper), n_grid=20)
    assert w_up.lower >= 1.5 * (1 - 1e-6)
    # the curve at the critical frequency brackets the level at the margin
    c = wcgain_curve(at_level(S, r.upper), [r.critical_frequency])
    assert c.lower[0] <= c.upper[0] and c.upper[0] >= 1.5 * (1 - 1e-6)


def test_destabilizer_a_rounding_above_the_margin_counts():
    # level 1.2 = the gain at k = 1.2, δ = 1: at α = α* = 1 robstab's destabiliser has
    # m_up a rounding above 1 (bracketed from above) and reaches the level: upper ≈ 1
    G = uss(ct.tf([1.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    r = robgain(G, 1.2, max_iter=1)
    assert 1.0 < r.history[0][2] <= 1.0 + 1e-9
    assert r.upper == r.history[0][2] and r.destabilizing_gain >= 1.2
    assert abs(r.destabilizing["k"] - 1.2) <= 1e-9


def test_nominal_above_level_and_no_uncertainty():
    G = uss(ct.tf([2.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    r = robgain(G, 1.5)
    assert (r.lower, r.upper) == (0.0, 0.0) and r.nominal_gain > 1.5
    r = robgain(ct.tf([1.0], [1.0, 1.0]), 1.5)
    assert (r.lower, r.upper) == (np.inf, np.inf)


@pytest.mark.parametrize(
    ("sys", "level", "exc", "msg"),
    [
        (
            np.eye(1),
            1.0,
            UncertainTypeError,
            "sys: expected an uncertain system .USS. or control.StateSpace, found ndarray",
        ),
        ("G", 0.0, AtomError, "level: expected a finite gain level > 0, found 0.0"),
        ("G", "1", UncertainTypeError, "level: expected a real number, found '1'"),
    ],
)
def test_bad_input(sys, level, exc, msg):
    if isinstance(sys, str):
        sys = uss(ct.tf([1.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    with pytest.raises(exc, match=msg):
        robgain(sys, level)


def test_curve_matches_the_analytic_worst_case():
    # |1/(k − ω² + j c ω)| is largest at c = 0.3 and k nearest ω² in [2, 6]
    k = ureal("k", 4.0, plusminus=2.0)
    c = ureal("c", 0.5, plusminus=0.2)
    G = uss([[0, 1], [-k, -c]], [[0], [1]], [[1, 0]], [[0]])
    w = np.array([0.5, 1.8, 2.5, 6.0])
    cur = wcgain_curve(G, w, rtol=1e-3)
    exact = 1.0 / np.abs(np.clip(w**2, 2.0, 6.0) - w**2 + 0.3j * w)
    assert np.all(cur.lower <= exact * (1 + 1e-12))
    assert np.all(cur.lower >= exact * (1 - 1e-6))  # the search finds the worst case
    assert np.all(cur.upper >= exact * (1 - 1e-9))
    assert np.all(cur.upper <= exact * (1 + 2e-3))


def test_curve_bad_omega():
    G = uss(ct.tf([1.0], [1.0, 1.0])) * ureal("k", 1.0, percentage=20)
    with pytest.raises(
        ValueError, match="omega: expected a non-empty 1-D array of finite frequencies >= 0, found"
    ):
        wcgain_curve(G, [-1.0])


def test_curve_bad_system():
    with pytest.raises(
        UncertainTypeError,
        match=r"sys: expected an uncertain system \(USS\) or control\.StateSpace, found list",
    ):
        wcgain_curve([[1.0]], [1.0])
