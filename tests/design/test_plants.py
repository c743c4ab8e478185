"""The toolbox generalised plants: Fig. 3 equals the study's, mixsyn equals control.augw."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.design import WeightSpecError, fig3_generalized_plant, mixsyn_generalized_plant
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.generalized_plant import paper_generalized_plant

W = np.geomspace(0.1, 1e5, 40)


def _fr(sys):
    return np.asarray(ct.frequency_response(sys, W).complex)


@pytest.mark.parametrize("units", ["um", "m"])
def test_fig3_is_the_papers_plant(units):
    a = fig3_generalized_plant(paper.G1() * paper.G2(), paper.weights(), units, 0.3)
    b = paper_generalized_plant(units=units, perf_scale=0.3)
    np.testing.assert_allclose(_fr(a.sys), _fr(b.sys), rtol=1e-10, atol=1e-300)
    assert a.blk().tolist() == [[1, 1], [2, 2]]


def test_mixsyn_matches_augw():
    s = ct.tf("s")
    G = 1 / (s * (0.5 * s + 2.0))
    W1, W2, W3 = 0.5 / (s + 0.01), ct.tf([0.1], [1.0]), (s / 50 + 0.01) / (s / 1e4 + 1)
    gp = mixsyn_generalized_plant(G, {"W1": W1, "W2": W2, "W3": W3}, "m", 1.0)
    aug = _fr(ct.augw(G, W1, W2, W3))  # outputs [z1, z2, z3, y], inputs [r, u]
    ours = _fr(gp.sys)[[1, 2, 0, 3]][:, [1, 2]]
    np.testing.assert_allclose(ours, aug, rtol=1e-10, atol=1e-14)
    # w_unc enters like an output disturbance: to z_1 as -W1, to y as -1
    np.testing.assert_allclose(_fr(gp.sys)[1, 0], -np.ravel(_fr(W1)), rtol=1e-10)


def test_missing_and_improper_weights():
    s = ct.tf("s")
    with pytest.raises(WeightSpecError, match=r"needs weight\(s\) \['wu', 'we'\]"):
        fig3_generalized_plant(1 / s**2, {"wunc": 1.0, "wd": 1.0, "wn": 1.0})
    with pytest.raises(WeightSpecError, match="improper"):
        mixsyn_generalized_plant(1 / s**2, {"W1": 1.0, "W2": 1.0, "W3": s + 1})
    with pytest.raises(WeightSpecError, match="units must be one of"):
        mixsyn_generalized_plant(1 / s**2, {"W1": 1.0, "W2": 1.0}, units="nm")
