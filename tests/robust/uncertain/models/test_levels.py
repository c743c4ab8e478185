"""at_level: the uncertain model at a scaled normalised uncertainty level."""

import control as ct
import numpy as np
import pytest

from muarc.robust.uncertain.errors import AtomError, UncertainTypeError
from muarc.robust.uncertain.models.levels import scale_atom
from muarc.uncertain import at_level, lftdata, ucomplex, ultidyn, ureal, uss, usubs


def test_real_range_asymmetric_maps_through_the_bilinear_normalisation():
    m = ureal("m", 1.0, range=(0.5, 2.0)).atoms["m"]
    s = scale_atom(m, 0.5)
    # p(αδ) of the original equals the scaled atom's own p(δ) on [-1, 1]
    d = np.linspace(-1.0, 1.0, 9)
    np.testing.assert_allclose(s.from_normalized(d), m.from_normalized(0.5 * d), rtol=1e-14)
    expected = (float(m.from_normalized(-0.5)), 1.0, float(m.from_normalized(0.5)))
    assert (s.lo, s.nominal, s.hi) == expected


def test_complex_and_ltidyn_scale_radius_and_bound():
    c = ucomplex("c", 1.0 + 1.0j, radius=0.5).atoms["c"]
    d = ultidyn("d", (2, 1), bound=0.3).atoms["d"]
    assert scale_atom(c, 3.0).radius == 1.5
    assert scale_atom(d, 2.0).bound == 0.6


def test_system_at_level_substitutes_like_the_original():
    k = ureal("k", 2.0, range=(1.0, 4.0))  # asymmetric: c != 0
    G = uss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]) * k
    G2 = at_level(G, 0.5)
    assert G2.input_labels == G.input_labels and G2.output_labels == G.output_labels
    lo, hi = G2.atoms["k"].lo, G2.atoms["k"].hi
    assert 1.0 < lo < 2.0 < hi < 4.0
    for v in (lo, 2.0, hi, 3.0):
        a = ct.dcgain(usubs(G, {"k": v}))
        b = ct.dcgain(usubs(G2, {"k": v}))
        assert abs(a - b) <= 1e-12 * abs(a)
    # the normalised unit ball of G2 is the 0.5-ball of G
    b2 = ct.dcgain(usubs(G2, {"k": 1.0}, normalized=True))
    b1 = ct.dcgain(usubs(G, {"k": 0.5}, normalized=True))
    assert abs(b2 - b1) <= 1e-12 * abs(b1)
    # lftdata: the w-columns carry the level
    M1, _, _ = lftdata(G)
    M2, _, _ = lftdata(G2)
    np.testing.assert_allclose(np.asarray(M2.D)[:, :1], 0.5 * np.asarray(M1.D)[:, :1], rtol=1e-15)


def test_umat_at_level():
    k = ureal("k", 2.0, plusminus=0.5)
    A = at_level(k * np.eye(2) + 1.0, 2.0)
    assert A.atoms["k"].lo == 1.0 and A.atoms["k"].hi == 3.0
    np.testing.assert_allclose(usubs(A, {"k": 3.0}), 3.0 * np.eye(2) + 1.0, rtol=1e-14)


@pytest.mark.parametrize(
    ("sys", "level", "exc", "msg"),
    [
        ("G", 0.0, AtomError, "level: expected a finite number > 0, found 0.0"),
        ("G", float("inf"), AtomError, "level: expected a finite number > 0, found inf"),
        ("G", "2", UncertainTypeError, "level: expected a real number, found '2'"),
        ("G", True, UncertainTypeError, "level: expected a real number, found True"),
        (np.eye(2), 1.0, UncertainTypeError, "expected an uncertain matrix or system"),
        ("M", 4.0, AtomError, "is unbounded at level 4; expected a level below 1/|c| = 3"),
    ],
)
def test_bad_input(sys, level, exc, msg):
    if isinstance(sys, str) and sys == "G":
        sys = ureal("k", 1.0, percentage=10) * np.eye(1)
    elif isinstance(sys, str):
        sys = ureal("m", 1.0, range=(0.5, 2.0)) * np.eye(1)  # c = -1/3
    with pytest.raises(exc, match=msg.replace("|", r"\|").replace("(", r"\(").replace(")", r"\)")):
        at_level(sys, level)


def test_robstab_level_scales_the_margin():
    """Margin 1.5 of c in [0.1, 0.5] (poles cross at c = 0); at twice the ranges it is 0.75."""
    from muarc.uncertain import robstab

    c = ureal("c", 0.3, plusminus=0.2)
    G = uss([[0, 1], [-4, -c]], [[0], [1]], [[1, 0]], [[0]])
    r = robstab(G, level=2.0)
    assert r.lower == pytest.approx(0.75, rel=1e-6)
    assert r.upper == pytest.approx(0.75, rel=1e-6)
    assert abs(r.destabilizing["c"]) < 1e-6


def test_wcgain_level_widens_the_range():
    """k/(s + 1) with k in [0.8, 1.2]: at level 2 the worst case is k = 1.4 at w = 0."""
    import control as ct

    from muarc.uncertain import wcgain

    k = ureal("k", 1.0, percentage=20)
    r = wcgain(uss(ct.tf([1.0], [1.0, 1.0])) * k, level=2.0)
    assert r.lower == pytest.approx(1.4, rel=1e-9)
    assert r.upper == pytest.approx(1.4, rel=1e-3)
    assert r.worst_perturbation["k"] == pytest.approx(1.4, rel=1e-9)
