"""Uncertain systems: construction, interconnection with python-control, substitution."""

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.robust import mussv
from muarc.robust.uncertain.errors import (
    AtomConflictError,
    IllPosedError,
    UncertainDimensionError,
    UncertainTypeError,
)
from muarc.uncertain import (
    USS,
    feedback,
    interconnect,
    lftdata,
    ucomplex,
    ultidyn,
    ureal,
    usample,
    uss,
    usubs,
)

K = ureal("k", 4.0, percentage=25)
C = ureal("c", 0.4, percentage=50)
MASS = ureal("m", 1.0, range=(0.7, 1.5))


def msd():
    """m x'' + c x' + k x = u, y = x (k, c, m uncertain)."""
    return uss([[0, 1], [-K / MASS, -C / MASS]], [[0], [1 / MASS]], [[1, 0]], [[0]])


def tf_equal(a, b, w=(0.1, 0.7, 2.0, 5.0, 30.0)):
    for x in w:
        ga = np.atleast_2d(a(1j * x))
        gb = np.atleast_2d(b(1j * x))
        np.testing.assert_allclose(ga, gb, rtol=1e-9, atol=1e-12)


def direct_msd(k, c, m):
    return ct.ss([[0, 1], [-k / m, -c / m]], [[0], [1 / m]], [[1, 0]], [[0]])


def test_uss_nominal_and_substitution():
    G = msd()
    assert G.nstates == 2
    tf_equal(G.nominal, direct_msd(4.0, 0.4, 1.0))
    tf_equal(usubs(G, {"k": 4.7, "c": 0.25, "m": 1.3}), direct_msd(4.7, 0.25, 1.3))


def test_series_both_sides_parallel_feedback_with_python_control():
    G = msd()
    H = ct.tf([2.0], [1.0, 3.0])
    Hs = ct.ss(H)
    vals = {"k": 3.5, "c": 0.5, "m": 0.9}
    Gd = direct_msd(3.5, 0.5, 0.9)
    for expr, ref in [
        (G * H, Gd * H),
        (H * G, H * Gd),
        (G * Hs, Gd * Hs),
        (Hs * G, Hs * Gd),
        (G + H, Gd + H),
        (H - G, H - Gd),
        (2.0 * G, 2.0 * Gd),
        (G * np.array([[3.0]]), Gd * 3.0),
        (feedback(G, H), ct.feedback(Gd, H)),
        (G.feedback(H, sign=1), ct.feedback(Gd, H, sign=1)),
        (feedback(H, G), ct.feedback(H, Gd)),
        (K * H, 3.5 * H),
        (H * K, H * 3.5),
    ]:
        assert isinstance(expr, USS)
        tf_equal(usubs(expr, {n: vals[n] for n in expr.atoms}), ref)


def test_mimo_and_indexing():
    G = msd()
    P = uss([[-1.0, K], [0.0, -2.0]], np.eye(2), np.eye(2), np.zeros((2, 2)))
    assert P.shape == (2, 2)
    assert P[0, 1].shape == (1, 1)
    tf_equal(
        usubs(P[0, 1], {"k": 4.0}), ct.ss([[-1.0, 4.0], [0, -2.0]], np.eye(2), np.eye(2), 0)[0, 1]
    )
    Q = P * G  # SISO G promoted to diag(G, G)
    assert Q.shape == (2, 2)
    assert (P + 1.0).shape == (2, 2)


def test_interconnect_named_signals_matches_feedback():
    G = msd().with_labels(inputs="u", outputs="y")
    Kc = uss(ct.tf([5.0, 1.0], [0.1, 1.0])).with_labels(inputs="e", outputs="u")
    err = ct.summing_junction(inputs=["r", "-y"], output="e")
    T = interconnect([G, Kc, err], inplist=["r"], outlist=["y"])
    T2 = feedback(G * Kc, 1)
    vals = {"k": 3.2, "c": 0.3, "m": 1.4}
    tf_equal(usubs(T, vals), usubs(T2, vals))
    # explicit connections give the same loop
    T3 = interconnect(
        [G, Kc, err],
        inplist=["r"],
        outlist=["y"],
        connections=[["y", "y"], ["e", "e"], ["u", "u"]],
    )
    tf_equal(usubs(T3, vals), usubs(T2, vals))


@settings(max_examples=25, deadline=None)
@given(vk=st.floats(3.0, 5.0), vc=st.floats(0.2, 0.6), vm=st.floats(0.7, 1.5))
def test_lftdata_round_trip_system(vk, vc, vm):
    T = feedback(msd() * ct.tf([3.0, 1.0], [0.05, 1.0]), 1)
    M, blk, names = lftdata(T)
    atoms = T.atoms
    d = []
    for b, n in zip(blk, names, strict=True):
        d += [atoms[n].to_normalized({"k": vk, "c": vc, "m": vm}[n])] * abs(int(b[0]))
    D = np.diag(d)
    nw = nz = len(d)
    a, bb, cc, dd = M.A, M.B, M.C, M.D
    # close w = D z on the state-space data
    L = np.linalg.solve(np.eye(nz) - dd[:nz, :nw] @ D, np.hstack([cc[:nz], dd[:nz, nw:]]))
    Acl = a + bb[:, :nw] @ D @ L[:, : a.shape[0]]
    Bcl = bb[:, nw:] + bb[:, :nw] @ D @ L[:, a.shape[0] :]
    Ccl = cc[nz:] + dd[nz:, :nw] @ D @ L[:, : a.shape[0]]
    Dcl = dd[nz:, nw:] + dd[nz:, :nw] @ D @ L[:, a.shape[0] :]
    ref = ct.feedback(direct_msd(vk, vc, vm) * ct.tf([3.0, 1.0], [0.05, 1.0]), 1)
    for w in (0.3, 1.0, 3.0, 20.0):
        got = Ccl @ np.linalg.solve(1j * w * np.eye(Acl.shape[0]) - Acl, Bcl) + Dcl
        assert got.item() == pytest.approx(complex(ref(1j * w)), rel=1e-10)


def test_lftdata_feeds_mussv_directly():
    # 1/(s^2 + c s + 4): μ of M11 at ω = 2 is 1/margin = 0.2/0.4 (c = 0 at δ = -2)
    c = ureal("c", 0.4, plusminus=0.2)
    G = uss([[0, 1], [-4, -c]], [[0], [1]], [[1, 0]], [[0]])
    M, blk, names = lftdata(G)
    assert blk.tolist() == [[-1, 0]] and names == ("c",)
    nz = nw = 1
    m11 = ct.ss(M.A, M.B[:, :nw], M.C[:nz], M.D[:nz, :nw])
    r = mussv(np.atleast_2d(m11(2j)), blk)
    assert r.upper == pytest.approx(0.5, rel=1e-6)
    assert r.lower == pytest.approx(0.5, rel=1e-6)


def test_ultidyn_substitution_and_samples():
    D = ultidyn("D", (1, 1), bound=0.5)
    G = uss(ct.tf([1.0], [1.0, 1.0]))
    W = G * (1 + D)
    assert W.blk.tolist() == [[1, 1]]
    Dv = ct.tf([0.3], [1.0, 2.0])
    tf_equal(usubs(W, {"D": Dv}), ct.tf([1.0], [1.0, 1.0]) * (1 + Dv))
    samples, values = usample(W, 6, rng=np.random.default_rng(3))
    for s, v in zip(samples, values, strict=True):
        dv = v["D"]
        peak = (
            max(abs(complex(np.squeeze(dv(1j * w)))) for w in np.geomspace(1e-3, 1e3, 200))
            if isinstance(dv, ct.StateSpace)
            else abs(float(np.squeeze(dv)))
        )
        assert peak <= 0.5 + 1e-9
        tf_equal(s, ct.tf([1.0], [1.0, 1.0]) * (1 + dv))


def test_ucomplex_in_a_system():
    a = ucomplex("a", -1.0, radius=0.5)
    G = uss([[a]], [[1.0]], [[1.0]], [[0.0]])
    assert G.blk.tolist() == [[1, 0]]
    r = G.realization
    assert r.nw == 1


BAD = [
    (lambda: uss([[1.0, 2.0]], [[1.0]], [[1.0]]), UncertainDimensionError, "A must be square"),
    (lambda: uss([[1.0]], [[1.0], [2.0]], [[1.0]]), UncertainDimensionError, "B must have 1 rows"),
    (lambda: uss([[1.0]], [[1.0]], [[1.0, 2.0]]), UncertainDimensionError, "C must have 1 col"),
    (lambda: uss([[1.0]], [[1.0]], [[1.0]], [[1.0, 0.0]]), UncertainDimensionError, "D must be"),
    (lambda: uss([[1.0]], [[1.0]]), UncertainTypeError, "give A, B and C"),
    (lambda: uss("sys"), UncertainTypeError, "expected (A, B, C, D)"),
    (lambda: uss(ct.ss(-1, 1, 1, 0, 0.1)), UncertainTypeError, "continuous-time"),
    (lambda: uss(np.ones((2, 2))) * uss(np.ones((3, 1))), UncertainDimensionError, "series"),
    (lambda: feedback(msd(), ct.tf(1, [1, 1]), sign=2), UncertainTypeError, "sign"),
    (lambda: feedback(uss(np.array([[1.0]])), 1.0, sign=1), IllPosedError, "ill-posed"),
    (lambda: feedback(msd(), "K"), UncertainTypeError, "feedback: sys2"),
    (lambda: msd() + uss(ureal("k", 1.0, percentage=5)), AtomConflictError, "named 'k'"),
    (lambda: interconnect([msd()], ["r"], ["y[0]"]), UncertainDimensionError, "no system input"),
    (
        lambda: interconnect([msd().with_labels("u", "y")], ["u"], ["z"]),
        UncertainDimensionError,
        "no system output is named 'z'",
    ),
    (
        lambda: interconnect(
            [msd().with_labels("u", "y"), uss(2.0).with_labels("e", "v")], ["u"], ["y"]
        ),
        UncertainDimensionError,
        "have no source",
    ),
    (lambda: usubs(msd(), {"k": ct.tf(1, [1, 1])}), UncertainTypeError, "expected a real number"),
    (
        lambda: usubs(msd() * (1 + ultidyn("D", 1)), {"D": np.ones((2, 2))}),
        UncertainDimensionError,
        "expected shape (1, 1)",
    ),
    (lambda: msd().with_labels(inputs=["a", "b"]), UncertainDimensionError, "expected 1 names"),
]


@pytest.mark.parametrize(("make", "exc", "msg"), BAD)
def test_bad_inputs(make, exc, msg):
    with pytest.raises(exc) as info:
        make()
    assert msg in str(info.value)
