"""ucover on MIMO responses: every sample is a member of the returned model.

The samples are a two-axis stage built here from physics (two masses on
springs and dampers with a cross-coupling term, each axis's mass and stiffness
varied), not from muarc's models.  Membership is checked on the returned
model itself: from its LFT U = M22 + M21 Δ M12 (Δ enters linearly), the Δ_i
that reproduces sample i is solved for and must have σ̄(Δ_i) ≤ 1.
"""

import control as ct
import numpy as np
import pytest

from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.uncertain import lftdata, ucover

W_GRID = np.logspace(0, 3, 60)  # rad/s


def two_axis(m1: float, m2: float, k1: float, k2: float, coupling: float) -> ct.StateSpace:
    """x'' = M^-1 (F - C x' - K x): axes 1, 2 with coupling stiffness between them."""
    M = np.diag([m1, m2])
    K = np.array([[k1 + coupling, -coupling], [-coupling, k2 + coupling]])
    Cd = np.diag([0.02 * np.sqrt(k1 * m1), 0.02 * np.sqrt(k2 * m2)]) * 2
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Mi @ K, -Mi @ Cd]])
    B = np.vstack([np.zeros((2, 2)), Mi])
    C = np.hstack([np.eye(2), np.zeros((2, 2))])
    return ct.ss(A, B, C, np.zeros((2, 2)))


NOMINAL = two_axis(1.0, 2.0, 400.0, 900.0, 50.0)
# axis 1 varies by a few %, axis 2 by up to 25 %: the axes' errors differ
SAMPLES = [
    two_axis(1.0 * (1 + a), 2.0 * (1 + b), 400.0 * (1 - a), 900.0 * (1 + b), 50.0)
    for a, b in ((0.02, 0.2), (-0.03, -0.25), (0.01, 0.1), (-0.01, 0.25))
]


def _frf(sys, w):
    h = np.asarray(ct.frequency_response(sys, w).complex)
    return np.moveaxis(h.reshape(sys.noutputs, sys.ninputs, w.size), -1, 0)


def _member_delta(U, H, w):
    """Δ(jω) with U(Δ) = H on the grid, from the model's own LFT, and its σ̄."""
    M, _, _ = lftdata(U)
    m = _frf(M, w)
    ny, nu = H.shape[1:]
    nz = M.noutputs - ny
    nv = M.ninputs - nu
    M11, M12 = m[:, :nz, :nv], m[:, :nz, nv:]
    M21, M22 = m[:, nz:, :nv], m[:, nz:, nv:]
    assert np.max(np.abs(M11)) <= 1e-9 * (1 + np.max(np.abs(m)))  # Δ enters linearly
    D = np.linalg.pinv(M21) @ (H - M22) @ np.linalg.pinv(M12)
    rebuilt = M22 + M21 @ D @ M12
    scale = np.max(np.abs(H), axis=(1, 2))
    assert np.all(np.max(np.abs(rebuilt - H), axis=(1, 2)) <= 1e-7 * scale)
    return np.linalg.norm(D, 2, axis=(1, 2))


@pytest.mark.parametrize("kind", ["input", "output", "additive"])
@pytest.mark.parametrize("diagonal", [False, True])
def test_every_sample_is_a_member(kind, diagonal):
    U = ucover(SAMPLES, NOMINAL, order=2, kind=kind, diagonal=diagonal, omega=W_GRID)
    assert (U.noutputs, U.ninputs) == (2, 2)
    np.testing.assert_allclose(_frf(U.nominal, W_GRID), _frf(NOMINAL, W_GRID), rtol=1e-10)
    for h in SAMPLES:
        sigma = _member_delta(U, _frf(h, W_GRID), W_GRID)
        assert np.max(sigma) <= 1.0 + 1e-7


def _weights(U, w):
    """|W| per channel of an output-multiplicative cover: (I + W Δ) P, so M21 = W."""
    M, _, _ = lftdata(U)
    m = _frf(M, w)
    return np.abs(np.diagonal(m[:, 2:, :2], axis1=1, axis2=2))


def test_diagonal_weight_follows_each_axis():
    Us = ucover(SAMPLES, NOMINAL, order=2, kind="output", omega=W_GRID)
    Ud = ucover(SAMPLES, NOMINAL, order=2, kind="output", diagonal=True, omega=W_GRID)
    ws, wd = _weights(Us, W_GRID), _weights(Ud, W_GRID)
    np.testing.assert_allclose(ws[:, 0], ws[:, 1], rtol=1e-10)  # scalar: one weight
    # axis 1 errs by ~3 %, axis 2 by ~25 %: its own weight is far below the scalar one
    # at low frequency, where each axis's static error is its own
    lo = W_GRID < 5.0
    assert np.max(wd[lo, 0] / ws[lo, 0]) < 0.5


def test_matlab_kind_names_give_the_same_model():
    a = ucover(SAMPLES[:2], NOMINAL, order=1, kind="InputMult", omega=W_GRID)
    b = ucover(SAMPLES[:2], NOMINAL, order=1, kind="input", omega=W_GRID)
    np.testing.assert_allclose(_frf(lftdata(a)[0], W_GRID), _frf(lftdata(b)[0], W_GRID))


TALL = ct.ss(-np.eye(2), np.eye(2)[:, :1], np.eye(2), np.zeros((2, 1)))
SINGULAR = ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)))


@pytest.mark.parametrize(
    ("samples", "nominal", "kwargs", "exc", "msg"),
    [
        (
            SAMPLES,
            NOMINAL,
            {"kind": "inverse"},
            UncertainDimensionError,
            "kind: expected 'input', 'output' or 'additive', found 'inverse'",
        ),
        (
            SAMPLES,
            NOMINAL,
            {"kind": 3},
            UncertainDimensionError,
            "kind: expected 'input', 'output' or 'additive', found 3",
        ),
        (
            [TALL],
            TALL,
            {},
            UncertainDimensionError,
            "nominal: expected a square model for kind='input', found 2x1; use kind='additive'",
        ),
        (
            [SINGULAR],
            SINGULAR,
            {"kind": "output"},
            UncertainDimensionError,
            "nominal: expected an invertible response for kind='output', found condition number",
        ),
        (
            [TALL],
            NOMINAL,
            {},
            UncertainDimensionError,
            r"samples\[0\]: expected a 2x2 response \(the nominal's size\), found 2x1",
        ),
        (
            [np.eye(2)],
            NOMINAL,
            {},
            UncertainTypeError,
            r"samples\[0\]: expected a control.StateSpace, TransferFunction or "
            "FrequencyResponseData, found ndarray",
        ),
    ],
)
def test_bad_input(samples, nominal, kwargs, exc, msg):
    with pytest.raises(exc, match=msg):
        ucover(samples, nominal, order=1, omega=W_GRID, **kwargs)


def test_additive_cover_of_a_tall_plant():
    H = [ct.ss(-np.eye(2) * f, np.eye(2)[:, :1], np.eye(2), np.zeros((2, 1))) for f in (0.9, 1.1)]
    U = ucover(H, TALL, order=1, kind="additive", omega=W_GRID)
    assert U.atoms["Delta"].shape == (2, 1)
    for h in H:
        assert np.max(_member_delta(U, _frf(h, W_GRID), W_GRID)) <= 1.0 + 1e-7
