"""Uncertain matrices: arithmetic against direct evaluation, repetitions, numpy interop."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.robust.uncertain.errors import (
    AtomConflictError,
    AtomError,
    IllPosedError,
    UncertainDimensionError,
    UncertainTypeError,
)
from muarc.uncertain import UMat, lftdata, umat, ureal, usample, usubs

K = ureal("k", 2.0, percentage=20)
M = ureal("m", 1.0, range=(0.5, 2.0))
C = ureal("c", -0.5, plusminus=(-0.2, 0.4))

ATOMS = {"k": K, "m": M, "c": C}


def fu(Mfull, blk, names, values):
    """F_u of lftdata output at actual atom values (independent of usubs)."""
    atoms = {"k": K.atoms["k"], "m": M.atoms["m"], "c": C.atoms["c"]}
    nz = nw = sum(abs(int(b[0])) for b in blk)
    diag = []
    for b, n in zip(blk, names, strict=True):
        diag += [atoms[n].to_normalized(values[n])] * abs(int(b[0]))
    D = np.diag(diag) if diag else np.zeros((0, 0))
    M11, M12, M21, M22 = Mfull[:nz, :nw], Mfull[:nz, nw:], Mfull[nz:, :nw], Mfull[nz:, nw:]
    if nz == 0:
        return M22
    return M22 + M21 @ D @ np.linalg.solve(np.eye(nz) - M11 @ D, M12)


# random expressions: (uncertain object, python function of values)
def leaf():
    return st.sampled_from(
        [
            (K, lambda v: v["k"]),
            (M, lambda v: v["m"]),
            (C, lambda v: v["c"]),
            (1.5, lambda v: 1.5),
            (-0.7, lambda v: -0.7),
        ]
    )


def extend(children):
    def comb(pair):
        (a, fa), (b, fb), op = pair
        if op == "+":
            return (a + b, lambda v: fa(v) + fb(v))
        if op == "-":
            return (a - b, lambda v: fa(v) - fb(v))
        if op == "*":
            return (a * b, lambda v: fa(v) * fb(v))
        return (a / (b * b + 3.0), lambda v: fa(v) / (fb(v) ** 2 + 3.0))

    return st.tuples(children, children, st.sampled_from("+-*/")).map(comb)


EXPR = st.recursive(leaf(), extend, max_leaves=7)


@settings(max_examples=80, deadline=None)
@given(
    expr=EXPR,
    vk=st.floats(1.6, 2.4),
    vm=st.floats(0.5, 2.0),
    vc=st.floats(-0.7, -0.1),
)
def test_lftdata_round_trip_equals_direct_substitution(expr, vk, vm, vc):
    obj, f = expr
    if not isinstance(obj, UMat):
        return
    values = {"k": vk, "m": vm, "c": vc}
    direct = f(values)
    sub = {n: values[n] for n in obj.atoms}
    got = usubs(obj, sub) if sub else obj.nominal
    assert np.asarray(got).item() == pytest.approx(direct, rel=1e-12, abs=1e-12)
    Mfull, blk, names = lftdata(obj)
    assert fu(Mfull, blk, names, values).item() == pytest.approx(direct, rel=1e-12, abs=1e-12)


def test_repetition_counts_examples():
    # measured minimal repetitions (numbers of δ channels per atom)
    assert (K + K).repetitions == {"k": 1}
    assert (K * K).repetitions == {"k": 2}
    assert (K * K * K + 2 * K).repetitions == {"k": 3}
    assert ((K + 1) / (K + 2)).repetitions == {"k": 1}
    assert (K - K).repetitions == {} and (K - K).nominal.item() == 0.0
    assert (K * np.eye(3)).repetitions == {"k": 3}
    assert (np.ones((3, 3)) * K).repetitions == {"k": 1}  # rank one
    assert (K / M + M * K).repetitions == {"k": 2, "m": 2}
    # a row (1/m)·[-k, -c] keeps m once; the entry-wise build needs it twice
    row_scaled = (1 / M) * umat([[-K, -C]])
    row_entries = umat([[-K / M, -C / M]])
    assert row_scaled.repetitions["m"] == 1
    assert row_entries.repetitions["m"] == 2
    vals = {"k": 2.2, "m": 0.8, "c": -0.3}
    assert np.allclose(usubs(row_scaled, vals), usubs(row_entries, vals), rtol=1e-13)


def test_numpy_interop_and_broadcasting():
    A = np.array([[K, 1.0], [0.0, M]], dtype=object)
    U = umat(A)
    assert U.shape == (2, 2)
    assert np.array_equal(U.nominal, [[2.0, 1.0], [0.0, 1.0]])
    for x in (2.0 * K, K * 2.0, np.float64(2.0) * K, K * np.float64(2.0)):
        assert isinstance(x, UMat) and x.nominal.item() == 4.0
    assert isinstance(np.eye(2) * K, UMat) and (np.eye(2) * K).shape == (2, 2)
    assert isinstance(np.eye(2) @ U, UMat)
    assert np.allclose((U @ U).nominal, U.nominal @ U.nominal)
    assert np.allclose((U * U).nominal, U.nominal * U.nominal)  # element-wise
    assert np.allclose((U + 1).nominal, U.nominal + 1)
    assert np.allclose((U.T).nominal, U.nominal.T)
    assert U[1, 1].atoms.keys() == {"m"}
    assert np.allclose((K**-2).nominal, 0.25) and (K**0).nominal.item() == 1.0
    v = {"k": 1.7, "m": 1.9}
    assert np.allclose(usubs(U.inv(), v), np.linalg.inv(usubs(U, v)), rtol=1e-12)
    # object-array matrix products go through the entries' arithmetic
    P = A @ A
    assert umat(P).nominal[0, 1] == pytest.approx(3.0)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_usample_within_ranges_and_consistent(seed):
    rng = np.random.default_rng(seed)
    e = umat([[K * M, C], [K, M - C]])
    samples, values = usample(e, 5, rng=rng)
    for s, v in zip(samples, values, strict=True):
        assert 1.6 <= v["k"] <= 2.4 and 0.5 <= v["m"] <= 2.0 and -0.7 <= v["c"] <= -0.1
        assert np.allclose(s, [[v["k"] * v["m"], v["c"]], [v["k"], v["m"] - v["c"]]], rtol=1e-12)


def test_usubs_partial_and_normalized():
    e = K * M
    part = usubs(e, {"k": 2.4})
    assert isinstance(part, UMat) and part.atoms.keys() == {"m"}
    assert usubs(part, {"m": 0.5}).item() == pytest.approx(1.2)
    assert usubs(e, {"k": 1.0, "m": -1.0}, normalized=True).item() == pytest.approx(2.4 * 0.5)


BAD = [
    (lambda: umat([[K, 1.0], [1.0]]), UncertainDimensionError, "block row"),
    (lambda: umat("abc"), UncertainTypeError, "expected numbers"),
    (lambda: umat([[K, "x"]]), UncertainTypeError, "expected numbers"),
    (lambda: umat([[1.0, 2.0]]) @ umat([[1.0, 2.0]]), UncertainDimensionError, "not aligned"),
    (
        lambda: umat(np.ones((2, 3))) + umat(np.ones((3, 2))),
        UncertainDimensionError,
        "could not be broadcast",
    ),
    (lambda: K**1.5, UncertainTypeError, "integer exponent"),
    (lambda: 1 / (K - 2.0), IllPosedError, "singular"),
    (
        lambda: K + ureal("k", 1.0, percentage=5),
        AtomConflictError,
        "two different uncertain atoms",
    ),
    (lambda: usubs(K, {"q": 1.0}), AtomConflictError, "name no atom"),
    (lambda: usubs(K, [1.0]), UncertainTypeError, "expected a dict"),
    (lambda: usubs(K, {"k": "a"}), UncertainTypeError, "expected a real number"),
    # the bilinear map of [0.5, 3] around 1 has its asymptote at p = 1 + g/c = -1/3
    (
        lambda: usubs(ureal("t", 1.0, range=(0.5, 3.0)), {"t": 1.0 - 0.8 / 0.6}),
        AtomError,
        "asymptote",
    ),
    (lambda: usample(K, 0), UncertainTypeError, "integer >= 1"),
    (lambda: usample(K, 2, rng=3), UncertainTypeError, "numpy.random.Generator"),
    (lambda: lftdata(np.eye(2)), UncertainTypeError, "expected an uncertain matrix or system"),
    (lambda: umat(np.ones((2, 2))).inv(), IllPosedError, "singular"),
]


@pytest.mark.parametrize(("make", "exc", "msg"), BAD)
def test_bad_inputs(make, exc, msg):
    with pytest.raises(exc) as info:
        make()
    assert msg in str(info.value)
