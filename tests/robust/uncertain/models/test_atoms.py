"""Uncertain atoms: normalisation maps and input validation."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc import MuarcError
from muarc.robust.uncertain.errors import AtomError, UncertainTypeError
from muarc.uncertain import ucomplex, ultidyn, ureal


def test_percentage_plusminus_range_are_the_same_interval():
    a = ureal("k", 2.0, percentage=20).atoms["k"]
    b = ureal("k", 2.0, plusminus=0.4).atoms["k"]
    c = ureal("k", 2.0, range=(1.6, 2.4)).atoms["k"]
    for x in (a, b, c):
        assert (x.lo, x.hi) == pytest.approx((1.6, 2.4), abs=1e-15)
        assert x.c == pytest.approx(0.0, abs=1e-15)  # symmetric: affine map


def test_negative_nominal_percentage_keeps_order():
    a = ureal("k", -2.0, percentage=(-10, 30)).atoms["k"]
    assert (a.lo, a.hi) == pytest.approx((-2.2, -1.4))


def test_asymmetric_range_maps_unit_interval_onto_the_range():
    a = ureal("m", 1.0, range=(0.5, 2.0)).atoms["m"]
    d = np.linspace(-1, 1, 201)
    p = a.from_normalized(d)
    assert p[0] == pytest.approx(0.5, abs=1e-14)
    assert p[-1] == pytest.approx(2.0, abs=1e-14)
    assert a.from_normalized(0.0) == pytest.approx(1.0)
    assert np.all(np.diff(p) > 0)  # monotone, no pole inside [-1, 1]
    assert abs(a.c) < 1


@settings(max_examples=60, deadline=None)
@given(
    nom=st.floats(-10, 10),
    lo_off=st.floats(0.01, 5),
    hi_off=st.floats(0.01, 5),
    d=st.floats(-1, 1),
)
def test_normalisation_round_trip(nom, lo_off, hi_off, d):
    a = ureal("p", nom, range=(nom - lo_off, nom + hi_off)).atoms["p"]
    v = float(a.from_normalized(d))
    assert nom - lo_off - 1e-9 <= v <= nom + hi_off + 1e-9
    assert a.to_normalized(v) == pytest.approx(d, abs=1e-9)
    # the LFT matrix reproduces the map: F_u(N, δ) = N22 + N21 δ (1 - N11 δ)^-1 N12
    N = a.lft_matrix()
    assert N[1, 1] + N[1, 0] * d / (1 - N[0, 0] * d) * N[0, 1] == pytest.approx(v, abs=1e-9)


def test_ucomplex_and_ultidyn_lft():
    a = ucomplex("a", 1 + 2j, radius=0.5)
    assert a.nominal[0, 0] == 1 + 2j
    assert a.blk.tolist() == [[1, 0]]
    assert ucomplex("b", 2.0, percentage=10).atoms["b"].radius == pytest.approx(0.2)
    D = ultidyn("D", (2, 3), bound=0.5)
    assert D.shape == (2, 3)
    assert D.blk.tolist() == [[2, 3]]  # MATLAB: [ny, nu] full block
    assert np.all(D.nominal == 0)
    assert ultidyn("E", 2).shape == (2, 2)


BAD = [
    (lambda: ureal("2k", 1.0, percentage=10), AtomError, "Python identifier"),
    (lambda: ureal(3, 1.0, percentage=10), UncertainTypeError, "expected a str"),
    (lambda: ureal("k", 1.0), AtomError, "exactly one of percentage=, plusminus=, range="),
    (lambda: ureal("k", 1.0, percentage=5, plusminus=1), AtomError, "found percentage, plusminus"),
    (lambda: ureal("k", 0.0, percentage=10), AtomError, "percentage of a nominal 0"),
    (lambda: ureal("k", 1.0, percentage=-5), AtomError, "expected a value > 0"),
    (lambda: ureal("k", 1.0, percentage=0), AtomError, "expected a value > 0"),
    (lambda: ureal("k", 1.0, plusminus=(0.1, 0.2)), AtomError, "(-low, +high)"),
    (lambda: ureal("k", 1.0, range=(2.0, 1.0)), AtomError, "non-empty range"),
    (lambda: ureal("k", 1.0, range=(1.0, 1.0)), AtomError, "non-empty range"),
    (lambda: ureal("k", 3.0, range=(1.0, 2.0)), AtomError, "strictly inside (1.0, 2.0)"),
    (lambda: ureal("k", 1.0, range=(1.0, 2.0)), AtomError, "strictly inside"),
    (lambda: ureal("k", 1.0, range=(0, 1, 2)), AtomError, "pair (low, high)"),
    (lambda: ureal("k", float("nan"), plusminus=1), AtomError, "finite"),
    (lambda: ureal("k", "1", plusminus=1), UncertainTypeError, "expected a real number"),
    (lambda: ureal("k", True, plusminus=1), UncertainTypeError, "expected a real number"),
    (lambda: ucomplex("a", 1.0), AtomError, "exactly one of radius=, percentage="),
    (lambda: ucomplex("a", 1.0, radius=0), AtomError, "radius > 0"),
    (lambda: ucomplex("a", 0.0, percentage=5), AtomError, "nominal 0"),
    (lambda: ucomplex("a", "x", radius=1), UncertainTypeError, "complex number"),
    (lambda: ultidyn("D", (0, 1)), AtomError, "sizes >= 1"),
    (lambda: ultidyn("D", (1.5, 1)), AtomError, "(ny, nu) integers"),
    (lambda: ultidyn("D", "ab"), AtomError, "(ny, nu) integers"),
    (lambda: ultidyn("D", (1, 1), bound=-1), AtomError, "bound: expected a value > 0"),
]


@pytest.mark.parametrize(("make", "exc", "msg"), BAD)
def test_bad_atoms(make, exc, msg):
    with pytest.raises(exc, match=None) as info:
        make()
    assert msg in str(info.value)
    assert isinstance(info.value, MuarcError)
