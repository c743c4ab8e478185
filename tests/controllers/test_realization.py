"""One cascade realisation for controllers, fitted factors and model-file entries, any layout."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from muarc.controllers import (
    DiscreteLTI,
    RealizationError,
    SamplingPeriodError,
    UnstableControllerError,
    cascade_realization,
    zpk_realization,
)
from muarc.errors import MuarcError
from muarc.studies.chen2013 import paper

W = np.geomspace(1.0, 1e5, 200)


def _fr(sys, w=W):
    return np.asarray(ct.frequency_response(sys, w).complex).ravel()


def _solve(ss, w):
    # C (jwI - A)^-1 B + D by a dense solve: exact to rounding far into the roll-off, where
    # control.frequency_response of a cascade loses digits (1e-7 relative at |G| ~ 1e-16)
    eye = np.eye(ss.nstates)
    return (
        np.array([(ss.C @ np.linalg.solve(1j * x * eye - ss.A, ss.B))[0, 0] for x in w])
        + ss.D[0, 0]
    )


def test_complex_zeros_over_real_poles():
    # regression: a fitted weight with two complex zero pairs over four real poles made the
    # controller realisation fail ("improper section"); real poles now host the extra pairs
    s = ct.tf("s")
    g = (s**2 + 2 * s + 1e4) * (s**2 + s + 4e4) / ((s + 1) * (s + 2) * (s + 300) * (s + 400))
    ss = cascade_realization(g)
    assert ss.nstates == 4
    np.testing.assert_allclose(_fr(ss), _fr(g), rtol=1e-10)
    # the same controller is discretised (it used to raise in DiscreteLTI.from_continuous)
    d = DiscreteLTI.from_continuous(g, 1e-4)
    ref = ct.c2d(ct.ss(g), 1e-4, method="tustin")
    z = np.exp(1j * np.geomspace(1.0, 1e4, 30) * 1e-4)
    np.testing.assert_allclose(d.to_statespace()(z), ref(z), rtol=1e-8)


def test_printed_controller_realisation_unchanged():
    # eq. 20's K (complex pairs over complex pairs): 9 sections' states; zpk and tf entry
    # points agree bit for bit (checked once against the former controller routine: the same
    # matrices bit for bit, so the runs of C1 with the printed K are unchanged)
    k = paper.K_paper()
    ss = cascade_realization(k)
    assert ss.nstates == 9
    np.testing.assert_allclose(_fr(ss, np.logspace(-1, 4.5, 60)), _fr(k, np.logspace(-1, 4.5, 60)),
                               rtol=1e-9)  # fmt: skip
    num, den = np.asarray(k.num[0][0]), np.asarray(k.den[0][0])
    again = zpk_realization(np.roots(num), np.roots(den), num[0] / den[0])
    np.testing.assert_array_equal(again.A, ss.A)
    np.testing.assert_array_equal(again.B, ss.B)


def test_eighth_order_factor_keeps_its_digits():
    g3 = paper.G3()  # expanded coefficients up to ~1e26
    z, p = np.roots(g3.num[0][0]), np.roots(g3.den[0][0])
    ss = zpk_realization(z, p, g3.num[0][0][0] / g3.den[0][0][0])
    np.testing.assert_allclose(_fr(ss), _fr(g3), rtol=1e-9)
    assert ss.nstates == 8


@settings(max_examples=40, deadline=None)
@given(
    n_cz=st.integers(0, 2),
    n_rz=st.integers(0, 3),
    n_cp=st.integers(0, 2),
    n_rp=st.integers(0, 4),
    seed=st.integers(0, 2**32 - 1),
)
def test_any_layout_of_a_proper_system(n_cz, n_rz, n_cp, n_rp, seed):
    # any mix of real and complex roots with no more zeros than poles is realised exactly
    assume(2 * n_cp + n_rp > 0 and 2 * n_cz + n_rz <= 2 * n_cp + n_rp)  # proper, >= 1 pole
    rng = np.random.default_rng(seed)

    def roots(n_c, n_r):
        w = 10 ** rng.uniform(0, 3, n_c)
        zeta = rng.uniform(0.05, 0.9, n_c)
        c = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
        return np.concatenate([c, np.conj(c), -(10 ** rng.uniform(0, 3, n_r))])

    z, p = roots(n_cz, n_rz), roots(n_cp, n_rp)
    ss = zpk_realization(z, p, 3.0)
    assert ss.nstates == p.size
    w = np.geomspace(0.1, 1e4, 40)
    want = 3.0 * np.prod(1j * w[:, None] - z, axis=1) / np.prod(1j * w[:, None] - p, axis=1)
    np.testing.assert_allclose(_solve(ss, w), want, rtol=1e-8)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: zpk_realization([-1.0, -2.0], [-3.0], 1.0), RealizationError,
         r"system must be proper, got 2 zeros > 1 poles"),
        (lambda: zpk_realization([], [-1 + 1j], 1.0), RealizationError,
         r"poles: complex roots without their conjugates"),
        (lambda: cascade_realization(ct.tf([1.0, 0.0, 0.0], [1.0, 1.0])), RealizationError,
         r"must be proper, got num degree 2 > den degree 1"),
        (lambda: cascade_realization(ct.c2d(ct.tf([1.0], [1.0, 1.0]), 1e-3)),
         SamplingPeriodError, "expects a continuous-time system, got dt = 0.001"),
        (lambda: cascade_realization("K"), TypeError, "must be a python-control"),
    ],
)  # fmt: skip
def test_errors(call, error, match):
    with pytest.raises(error, match=match) as exc:
        call()
    assert isinstance(exc.value, MuarcError)
    assert isinstance(exc.value, ValueError | TypeError)
    if error is RealizationError:  # a controller that cannot be realised raises as before
        assert isinstance(exc.value, UnstableControllerError)


def test_zero_system_and_state_space_pass_through():
    assert float(cascade_realization(ct.tf([0.0], [1.0, 1.0])).dcgain()) == 0.0
    g = ct.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]])
    assert cascade_realization(g) is g
