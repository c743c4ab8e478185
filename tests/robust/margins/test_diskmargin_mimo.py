"""Multiloop disk margins: certificates, a peer (SLICOT AB13MD) and MATLAB's example."""

import control as ct
import numpy as np
import pytest

from muarc.robust.margins.diskmargin import diskmargin
from muarc.robust.margins.multiloop import LoopDiskMargins, multiloop_disk_margin

# MathWorks, diskmargin reference page, "Disk Margins of MIMO Feedback Loop": the spinning
# satellite of "MIMO Stability Margins for Spinning Satellite" (a = 10) with C = [1 -2; 0 1]
SAT = ct.ss([[0, 10], [-10, 0]], np.eye(2), [[1, 10], [-10, 1]], np.zeros((2, 2)))
C_SAT = ct.ss([], [], [], [[1.0, -2.0], [0.0, 1.0]])
EPS = np.finfo(float).eps


def _pole_on_axis(cl: ct.StateSpace, w0: float) -> float:
    """Distance of the nearest closed-loop pole to j w0, relative to the pole scale."""
    p = cl.poles()
    return float(np.min(np.abs(p - 1j * w0)) / max(1.0, np.max(np.abs(p))))


@pytest.fixture(scope="module")
def sat_margins():
    """The satellite's margins through the MATLAB front ``diskmargin(P, C)``, computed once:
    the front hands a plant and controller to ``loop_disk_margins`` unchanged."""
    from muarc.robust import diskmargin as front

    return front(SAT, C_SAT)


def test_satellite_multiloop_margin_is_certified_and_matches_ab13md(sat_margins):
    r = sat_margins
    assert isinstance(r, LoopDiskMargins)
    for m in (r.multiloop_input, r.multiloop_output):
        # two complex scalars: the D-scaled upper bound is exact, so the guaranteed margin and
        # the margin reached by the destabilising Delta agree to the bound's tolerance (1e-6)
        assert m.disk_margin == pytest.approx(m.disk_margin_reached, rel=1e-6)
        assert m.singularity_residual <= 1e-12
        assert m.frequency == 0.0
    # python-control's disk_margins (SLICOT AB13MD) on a grid that reaches down to 1e-6 rad/s,
    # where the margin has converged to its omega = 0 value; its own test prints 0.3754 with
    # atol 0.1 on a grid starting at 0.1 rad/s (there: 0.37699)
    peer = ct.disk_margins(SAT * C_SAT, np.r_[1e-6, np.logspace(-3, 3, 400)])[0]
    assert r.multiloop_output.disk_margin == pytest.approx(peer, rel=1e-6)
    # simultaneous variations at inputs and outputs leave less margin than either alone
    assert r.multiloop_io.disk_margin < r.multiloop_input.disk_margin
    assert r.multiloop_io.disk_margin == pytest.approx(0.2261842, rel=1e-5)
    # loop-at-a-time margins are optimistic here (the point of the MathWorks example)
    assert min(x.disk_margin for x in r.input) > 3 * r.multiloop_input.disk_margin


def test_worst_perturbation_destabilises_at_the_critical_frequency(sat_margins):
    m = sat_margins.multiloop_input  # multiloop_disk_margin(SAT, C_SAT, where="input")
    cl = ct.feedback(SAT * m.worst_perturbation, C_SAT)
    assert _pole_on_axis(cl, m.frequency) <= 1e-8
    # each factor lies on the boundary of the disk D(alpha, 0)
    a = b = 0.5
    delta = (m.worst_factors - 1.0) / (a + b * m.worst_factors)
    np.testing.assert_allclose(np.abs(delta), m.disk_margin_reached, rtol=1e-9)


def test_decoupled_loops_give_the_smaller_siso_margin():
    # diag(L1, L2): simultaneous variations cannot interact, the multiloop margin is the
    # smaller loop-at-a-time one
    L1, L2 = ct.ss(ct.tf(25, [1, 10, 10, 10])), ct.ss(ct.tf(4, [1, 2, 0]))
    P = ct.append(L1, L2)
    eye = ct.ss([], [], [], np.eye(2))
    m = multiloop_disk_margin(P, eye)
    siso = min(diskmargin(L1).disk_margin, diskmargin(L2).disk_margin)
    assert m.disk_margin == pytest.approx(siso, rel=1e-6)


def test_siso_input_margin_equals_the_siso_disk_margin_and_skew():
    L = ct.ss(ct.tf(25, [1, 10, 10, 10]))
    one = ct.ss([], [], [], [[1.0]])
    for sigma in (-0.5, 0.0, 1.0):
        m = multiloop_disk_margin(L, one, sigma=sigma)
        assert m.disk_margin == pytest.approx(diskmargin(L, sigma).disk_margin, rel=1e-6)


def test_unstable_loop_has_zero_margin():
    m = multiloop_disk_margin(ct.ss(ct.tf(1, [1, -1])), ct.ss([], [], [], [[0.5]]))
    assert m.disk_margin == 0.0 and not m.stable


def test_front_gives_the_matlab_forms(sat_margins):
    from muarc.robust import diskmargin as front

    Lo = SAT * C_SAT
    mm = front(Lo, multiloop=True)
    assert mm.disk_margin == pytest.approx(0.37615207, rel=1e-6)
    pc = sat_margins  # front(SAT, C_SAT)
    assert pc.multiloop_output.disk_margin == pytest.approx(mm.disk_margin, rel=1e-9)
    # the second positional argument may still be the skew
    assert front(Lo, 0.5)[0].skew == 0.5


@pytest.mark.parametrize(
    ("call", "exc", "msg"),
    [
        (lambda: multiloop_disk_margin(SAT, C_SAT, where="both"), ValueError, "'input', 'output'"),
        (lambda: diskmargin(SAT, "K"), TypeError, "C: expected a control.StateSpace"),
        (lambda: diskmargin(SAT, ct.ss([], [], [], np.ones((1, 2)))), ValueError, "to close"),
        (lambda: diskmargin(SAT, ct.ss(-1, 1, 1, 0, 0.1)), ValueError, "continuous-time"),
        (lambda: diskmargin(SAT, C_SAT, sigma=np.nan), ValueError, "finite real skew"),
    ],
)
def test_bad_input(call, exc, msg):
    with pytest.raises(exc, match=msg):
        call()
