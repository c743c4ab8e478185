"""wcdiskmargin: worst-case disk margin, checked against a brute-force grid."""

import control as ct
import numpy as np
import pytest

from muarc.robust import diskmargin
from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.uncertain import ureal, uss, usubs, wcdiskmargin


def test_third_order_loop_against_a_gain_grid():
    # L = k/(s+1)^3, k ∈ [1, 3]: brute force over a dense grid of k
    L = uss(ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])) * ureal("k", 2.0, plusminus=1.0)
    r = wcdiskmargin(L, n_grid=30)  # a smooth loop: the refined base grid finds its peak
    grid = [diskmargin(usubs(L, {"k": k})).disk_margin for k in np.linspace(1.0, 3.0, 41)]
    brute = min(grid)
    assert r.lower <= brute * (1 + 1e-6)
    assert r.upper >= r.lower and r.upper <= r.lower * (1 + 1e-3)
    # the worst perturbation is verified by substitution
    dm = diskmargin(usubs(L, r.worst_perturbation)).disk_margin
    assert abs(dm - r.worst_disk_margin) <= 1e-9 * dm and dm <= r.upper * (1 + 1e-6)
    assert r.lower < r.nominal_disk_margin
    assert r.gain_margin[0] < 1 < r.gain_margin[1] and 0 < r.phase_margin < 90


def test_plant_and_controller_form_equals_the_loop():
    k = ureal("k", 2.0, plusminus=1.0)
    P = uss(ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])) * k
    r1 = wcdiskmargin(P, ct.tf([1.0], [1.0]), rtol=1e-2, n_grid=30)
    assert 0.55 * (1 - 2e-2) <= r1.lower <= r1.upper <= 0.553 * (1 + 2e-2)


def test_output_loop_is_plant_times_controller():
    # MIMO with a coupled plant and controller: C P and P C differ, and each form
    # breaks the loop where it says (the robstab work is the same code as above)
    from muarc.robust.uncertain.analysis.wcdiskmargin import _loop

    k = ureal("k", 2.0, plusminus=0.5)
    A = np.diag([-1.0, -2.0])
    P = uss(A, np.eye(2), [[k, 0.8], [0.5, 1.0]], np.zeros((2, 2)))
    Kc = np.array([[1.0, -0.6], [0.3, 2.0]])
    C = ct.ss(np.zeros((2, 2)), 0.5 * np.eye(2), Kc, Kc)
    w = np.array([0.3, 3.0])
    Pn = P.nominal
    for at, ref in (("input", C * Pn), ("output", Pn * C)):
        got = ct.frequency_response(_loop(P, C, at).nominal, w).complex
        want = ct.frequency_response(ref, w).complex
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14)
    cp = ct.frequency_response(C * Pn, w).complex
    assert np.max(np.abs(cp - ct.frequency_response(Pn * C, w).complex)) > 0.1


def test_bad_loop_point():
    with pytest.raises(UncertainTypeError, match="at: expected 'input' or 'output', found 'both'"):
        wcdiskmargin(ct.tf([1.0], [1.0, 1.0]), ct.tf([1.0], [1.0]), at="both")


@pytest.mark.parametrize(
    ("L", "sigma", "exc", "msg"),
    [
        (
            np.eye(1),
            0.0,
            UncertainTypeError,
            "L: expected an uncertain system .USS. or "
            "control.StateSpace/TransferFunction, found ndarray",
        ),
        (
            ct.ss([], [], [], np.ones((1, 2))),
            0.0,
            UncertainDimensionError,
            "L: expected a square loop transfer, found 1 outputs and 2 inputs",
        ),
        (
            ct.tf([1.0], [1.0, 1.0]),
            float("nan"),
            UncertainTypeError,
            "sigma: expected a finite real number, found nan",
        ),
    ],
)
def test_bad_input(L, sigma, exc, msg):
    with pytest.raises(exc, match=msg):
        wcdiskmargin(L, sigma=sigma)
