"""ucover: the multiplicative cover contains every given response."""

import control as ct
import numpy as np
import pytest

from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.uncertain import lftdata, ucover

P = ct.tf([1.0], [1.0, 1.0])
SAMPLES = [ct.tf([k], [1.0, a]) for k, a in ((1.1, 1.2), (0.9, 0.8), (1.0, 1.3), (1.2, 1.0))]


def _weight_magnitude(U, w):
    # U = P (1 + W Δ): the Δ loop is z = W u (into Δ), y = P u + P w, so |M21 M12| = |P W|
    M, _, _ = lftdata(U)
    H = np.asarray(ct.frequency_response(M, w).complex)  # (outputs, inputs, nw)
    p = np.asarray(ct.frequency_response(P, w).complex).reshape(-1)
    return np.abs(H[1, 0] * H[0, 1]) / np.abs(p)


@pytest.mark.parametrize("as_frd", [False, True])
def test_cover_contains_every_sample(as_frd):
    w = np.logspace(-2, 2, 80)
    samples = [ct.frd(h, w) for h in SAMPLES] if as_frd else SAMPLES
    U = ucover(samples, P, order=2, omega=None if as_frd else w)
    assert U.ninputs == U.noutputs == 1 and list(U.atoms) == ["Delta"]
    np.testing.assert_allclose(
        np.asarray(ct.frequency_response(U.nominal, w).complex).reshape(-1),
        np.asarray(ct.frequency_response(P, w).complex).reshape(-1),
        rtol=1e-12,
    )
    Wm = _weight_magnitude(U, w)
    p = np.asarray(ct.frequency_response(P, w).complex).reshape(-1)
    for h in SAMPLES:
        rel = np.abs(np.asarray(ct.frequency_response(h, w).complex).reshape(-1) / p - 1.0)
        assert np.all(Wm >= rel * (1 - 1e-9))


@pytest.mark.parametrize(
    ("samples", "nominal", "exc", "msg"),
    [
        ([], P, UncertainDimensionError, "samples: expected at least one response, found none"),
        (
            [np.eye(1)],
            P,
            UncertainTypeError,
            "samples.0.: expected a control.StateSpace, "
            "TransferFunction or FrequencyResponseData, found ndarray",
        ),
        (
            SAMPLES,
            np.eye(1),
            UncertainTypeError,
            "nominal: expected a control.StateSpace or TransferFunction, found ndarray",
        ),
        (
            [ct.ss(-np.eye(2), np.eye(2), np.eye(2), 0 * np.eye(2))],
            P,
            UncertainDimensionError,
            "samples.0.: expected a 1x1 response .the nominal's size., found 2x2",
        ),
    ],
)
def test_bad_input(samples, nominal, exc, msg):
    with pytest.raises(exc, match=msg):
        ucover(samples, nominal, order=1)
