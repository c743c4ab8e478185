"""Tests of muarc.robust.genplant (generalised plant, LFTs)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.robust.closed_loop import lft
from muarc.robust.errors import PartitionError
from muarc.robust.genplant import GeneralizedPlant, build_generalized_plant, upper_lft


def _freq(sys, w):
    return np.asarray(ct.ss(sys)(1j * w, squeeze=False)).reshape(sys.noutputs, sys.ninputs)


def _siso_loop():
    # P = [[P11, P12], [P21, P22]] from a single state: check Fl against the formula
    G = ct.tf([1.0], [1.0, 2.0])
    blocks = [
        ct.ss(
            ct.tf2ss(G).A, ct.tf2ss(G).B, ct.tf2ss(G).C, ct.tf2ss(G).D, inputs="up", outputs="yg"
        ),
        ct.summing_junction(["w", "u"], "up"),
        ct.ss([], [], [], [[1.0, 0.0], [0.0, 1.0]], inputs=["yg", "u"], outputs=["z", "zu"]),
        ct.ss([], [], [], [[-1.0]], inputs="yg", outputs="y"),
    ]
    return G, build_generalized_plant(
        blocks,
        unc_inputs=[],
        perf_inputs=["w"],
        control_inputs=["u"],
        unc_outputs=[],
        perf_outputs=["z", "zu"],
        measurements=["y"],
    )


def test_lower_lft_matches_transfer_formula():
    G, gp = _siso_loop()
    K = ct.tf([3.0, 1.0], [1.0, 5.0])
    cl = lft(gp, K)
    for w in (0.1, 1.0, 7.0):
        s = 1j * w
        g, k = _freq(G, w)[0, 0], _freq(K, w)[0, 0]
        # u = K y = -K G (w + u)  =>  u = -K G w / (1 + K G)
        u = -k * g / (1 + k * g)
        z = g * (1 + u)
        np.testing.assert_allclose(_freq(cl, w)[:, 0], [z, u], rtol=1e-10)
        del s


def test_upper_lft_closes_first_channels():
    rng = np.random.default_rng(0)
    sysd = ct.ss(
        -np.eye(2) * 3 + 0.1 * rng.standard_normal((2, 2)),
        rng.standard_normal((2, 3)),
        rng.standard_normal((3, 2)),
        rng.standard_normal((3, 3)),
    )
    delta = 0.3
    fu = upper_lft(sysd, delta, 1, 1)
    for w in (0.0, 2.0):
        m = _freq(sysd, w)
        ref = m[1:, 1:] + m[1:, :1] * delta / (1 - m[0, 0] * delta) @ m[:1, 1:]
        np.testing.assert_allclose(_freq(fu, w), ref, rtol=1e-10)


def test_scale_performance_multiplies_only_zperf():
    from muarc.studies.chen2013.generalized_plant import paper_generalized_plant

    gp = paper_generalized_plant()
    g2 = gp.scale_performance(0.25)
    m1, m2 = _freq(gp.sys, 100.0), _freq(g2.sys, 100.0)
    np.testing.assert_allclose(m2[1:3], 0.25 * m1[1:3])
    np.testing.assert_allclose(m2[[0, 3]], m1[[0, 3]])
    assert g2.blk().tolist() == [[1, 1], [2, 2]]
    with pytest.raises(PartitionError, match="rho must be"):
        gp.scale_performance(-1.0)


def test_select_performance_only():
    from muarc.studies.chen2013.generalized_plant import paper_generalized_plant

    gp = paper_generalized_plant()
    perf = gp.select(uncertainty=False)
    assert (perf.n_unc_in, perf.nw, perf.nz) == (0, 2, 2)
    assert perf.input_names == ("d", "n", "u")


@pytest.mark.parametrize(
    ("counts", "msg"),
    [
        ((1, 1, 1, 1, 1, 2), "partition expects"),
        ((1, 1, 1, 1, 0, 1), "nmeas >= 1"),
        ((-1, 1, 1, 1, 1, 1), ">= 0"),
    ],
)
def test_bad_partition(counts, msg):
    sys = ct.ss(-np.eye(1), np.ones((1, 3)), np.ones((3, 1)), np.zeros((3, 3)))
    with pytest.raises(PartitionError, match=msg):
        GeneralizedPlant(sys, *counts)


def test_lft_needs_partition_for_statespace():
    sys = ct.ss(-np.eye(1), np.ones((1, 2)), np.ones((2, 1)), np.zeros((2, 2)))
    with pytest.raises(PartitionError, match="needs nmeas and ncont"):
        lft(sys, 1.0)
    with pytest.raises(PartitionError, match="controller must be"):
        lft(sys, np.ones((2, 2)), 1, 1)
