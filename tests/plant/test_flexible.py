"""Two-DOF flexible stage model (paper §2)."""

import math

import control as ct
import numpy as np
import pytest

from muarc.plant import flexible as fl
from muarc.studies.chen2013 import paper


def _resp(sys, w):
    return np.asarray(ct.frequency_response(sys, w).complex).ravel()


def test_closed_form_equals_state_space_when_B1l1_eq_B2l2():
    # paper §2: under B1 l1 = B2 l2 (and no rotational damping) y/u = G1 G2
    p = fl.StageParameters(M=0.6, J=4e-3, l1=0.08, l2=0.12, B1=3.0, B2=2.0, c_alpha=0.0)
    assert p.B1 * p.l1 == pytest.approx(p.B2 * p.l2)
    w = np.logspace(0, 4, 200)
    a, b = _resp(fl.state_space(p), w), _resp(fl.closed_form_tf(p), w)
    np.testing.assert_allclose(a, b, rtol=1e-9)


def test_general_model_differs_without_the_simplification():
    p = fl.StageParameters(B1=5.0, B2=1.0)
    with pytest.raises(ValueError, match="B1\\*l1 == B2\\*l2"):
        fl.closed_form_tf(p)


def test_resonance_formulas_hold():
    p = fl.StageParameters(M=0.6, J=4e-3, l1=0.08, l2=0.12, B1=0.0, B2=0.0)
    w_ar, w_r = fl.resonances(p)
    assert w_ar == pytest.approx(math.sqrt(p.K / (p.J + p.M * p.l1**2)))
    assert w_r == pytest.approx(math.sqrt(p.K / p.J))
    # undamped model: zeros at +-j w_ar, nonzero poles at +-j w_r
    z = ct.zeros(fl.state_space(p))
    poles = ct.poles(fl.state_space(p))
    assert np.sort(np.abs(z))[-1] == pytest.approx(w_ar, rel=1e-9)
    assert np.sort(np.abs(poles))[-1] == pytest.approx(w_r, rel=1e-9)


def test_stiffness_from_bearing_pressure():
    p = fl.StageParameters(kf=3e6, b1=0.04, b2=0.06)
    assert p.K == pytest.approx(2 / 3 * 3e6 * (0.04**3 + 0.06**3))


def test_derive_parameters_reproduces_paper_G2():
    G12 = ct.tf([1.0], [0.61, 12.3, 0.0]) * paper.G2()
    p = fl.derive_parameters(G12, M=0.61)
    w_ar, w_r = fl.resonances(p)
    # the undamped formulas land within 0.1 % of eq. (7)'s 285.5 and 467.5 rad/s
    assert w_ar == pytest.approx(285.5, rel=1e-3)
    assert w_r == pytest.approx(467.5, rel=1e-3)
    w = np.logspace(0, np.log10(2000), 100)
    model = _resp(fl.state_space(p) * ct.tf([800.0], [1.0, 800.0]), w)
    err_db = 20 * np.log10(np.abs(model / _resp(G12, w)))
    assert np.max(np.abs(err_db)) < 0.05


def test_derive_parameters_with_fixed_J():
    G12 = ct.tf([1.0], [0.61, 12.3, 0.0]) * paper.G2()
    p = fl.derive_parameters(G12, J=5e-3, l1=0.12, l2=0.08)
    assert p.J == 5e-3
    _, w_r = fl.resonances(p)
    assert w_r == pytest.approx(467.5, rel=0.01)


@pytest.mark.parametrize(
    ("kw", "msg"),
    [
        ({"M": -1.0}, "M must be > 0"),
        ({"J": 0.0}, "J must be > 0"),
        ({"B1": -0.1}, "B1 must be >= 0"),
        ({"kf": float("nan")}, "kf must be a finite number"),
        ({"l2": float("inf")}, "l2 must be a finite number"),
    ],
)
def test_bad_parameters(kw, msg):
    with pytest.raises(ValueError, match=msg):
        fl.StageParameters(**kw)
