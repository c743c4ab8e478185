"""Cascade realisation of transfer functions, including root layouts the controller one rejects."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.controllers import UnstableControllerError, cascade_realization
from muarc.io import ModelFileError
from muarc.io.realization import tf_realization, zpk_realization
from muarc.studies.chen2013 import paper

W = np.geomspace(1.0, 1e5, 200)


def _fr(sys):
    return np.asarray(ct.frequency_response(sys, W).complex).ravel()


def test_complex_zeros_over_real_poles():
    s = ct.tf("s")
    g = (s**2 + 2 * s + 1e4) * (s**2 + s + 4e4) / ((s + 1) * (s + 2) * (s + 300) * (s + 400))
    with pytest.raises(UnstableControllerError, match="improper section"):
        cascade_realization(g)  # the limitation that made `muarc identify` fail once
    np.testing.assert_allclose(_fr(tf_realization(g)), _fr(g), rtol=1e-10)


def test_eighth_order_factor_keeps_its_digits():
    g3 = paper.G3()  # expanded coefficients up to ~1e26
    z, p = np.roots(g3.num[0][0]), np.roots(g3.den[0][0])
    ss = zpk_realization(z, p, g3.num[0][0][0] / g3.den[0][0][0])
    np.testing.assert_allclose(_fr(ss), _fr(g3), rtol=1e-9)
    assert ss.nstates == 8


def test_errors():
    with pytest.raises(ModelFileError, match="improper system"):
        zpk_realization([-1.0, -2.0], [-3.0], 1.0)
    with pytest.raises(ModelFileError, match="without their conjugates"):
        zpk_realization([], [-1 + 1j], 1.0)
    assert float(tf_realization(ct.tf([0.0], [1.0, 1.0])).dcgain()) == 0.0
