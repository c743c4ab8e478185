"""Tests of muarc.studies.chen2013.generalized_plant (paper §4.2, Fig. 3, eqs. 19-20)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.robust.closed_loop import lft
from muarc.robust.norms import hinfnorm
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.generalized_plant import (
    controller_from_metres,
    controller_to_metres,
    paper_blk,
    paper_generalized_plant,
)


def _f(sys, w):
    return np.asarray(ct.ss(sys)(1j * w, squeeze=False)).reshape(sys.noutputs, sys.ninputs)


def test_partition_and_blk():
    gp = paper_generalized_plant()
    assert gp.input_names == ("w_unc", "d", "n", "u")
    assert gp.output_names == ("z_unc", "z_e", "z_u", "y")
    assert (gp.n_unc_in, gp.n_perf_in, gp.nmeas, gp.ncont) == (1, 2, 1, 1)
    assert paper_blk().tolist() == [[1, 1], [2, 2]] == gp.blk().tolist()


@pytest.mark.parametrize("units", ["um", "m"])
def test_channels_match_fig3(units):
    gp = paper_generalized_plant(units=units)
    w = paper.weights()
    G = paper.G1() * paper.G2()
    se = 1e6 if units == "um" else 1.0
    for om in (3.0, 300.0, 3000.0):
        m = _f(gp.sys, om)
        g, wd, wn, wu, we, wunc = (
            _f(x, om)[0, 0] for x in (G, w["wd"], w["wn"], w["wu"], w["we"], w["wunc"])
        )
        ref = np.array(
            [
                [0, 0, 0, wunc],
                [we * g, we * g * wd, 0, we * g],
                [0, 0, 0, wu],
                [-se * g, -se * g * wd, -se * wn, -se * g],
            ]
        )
        np.testing.assert_allclose(m, ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("units", ["um", "m"])
def test_printed_controller_stabilises(units):
    # paper §4.2: the printed K stabilises G1*G2 (slowest closed-loop pole ~ -23)
    gp = paper_generalized_plant(units=units)
    K = controller_from_metres(paper.K_paper(), units)
    cl = lft(gp, K)
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    # |wunc T| peak ~ 1.09 near 1330 rad/s (paper §4.2): z_unc <- w_unc channel
    mu_rs, w_pk = hinfnorm(cl[0, 0])
    assert mu_rs == pytest.approx(1.09, abs=0.01)
    assert w_pk == pytest.approx(1330, rel=0.05)


def test_controller_unit_roundtrip():
    K = paper.K_paper()
    k2 = controller_to_metres(controller_from_metres(K, "um"), "um")
    np.testing.assert_allclose(_f(k2, 10.0), _f(K, 10.0), rtol=1e-12)
    with pytest.raises(ValueError, match="units must be"):
        paper_generalized_plant(units="mm")
    with pytest.raises(ValueError, match="unknown weight"):
        paper_generalized_plant(weights={"wx": 1.0})


def test_perf_scale():
    g1 = paper_generalized_plant(perf_scale=0.5)
    g0 = paper_generalized_plant()
    np.testing.assert_allclose(_f(g1.sys, 50.0)[1:3], 0.5 * _f(g0.sys, 50.0)[1:3])
