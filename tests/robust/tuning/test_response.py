"""Frequency responses of tunable block chains and their exact parameter derivatives."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from muarc.robust.tuning.response import block_response, series_response
from muarc.robust.tuning.structures import (
    PI,
    PID,
    Gain,
    LeadLag,
    LowPass1,
    LowPass2,
    Notch,
    Tunable,
)

BLOCKS = [PID(1.0, 0.5, 0.1, 0.01), Notch(50.0, 0.1, 0.3), LowPass2(200.0), LeadLag(3.0, 30.0)]


def _theta(blocks, rng):
    t = np.concatenate([[p.to_theta(p.init) for p in b.params] for b in blocks])
    return t + 0.1 * rng.standard_normal(t.size)


def test_series_response_is_the_realisation():
    rng = np.random.default_rng(0)
    th = _theta(BLOCKS, rng)
    w = np.geomspace(0.1, 1e3, 40)
    K, _ = series_response(BLOCKS, th, 1j * w, grad=False)
    tun = Tunable(BLOCKS[0] * BLOCKS[1] * BLOCKS[2] * BLOCKS[3])
    want = ct.frequency_response(tun.controller(th), w).complex.ravel()
    # the same rational function evaluated two ways: rounding of a product of 4 blocks
    assert K == pytest.approx(want, rel=1e-11)


@pytest.mark.parametrize(
    "blocks",
    [BLOCKS, [PI(2.0, 1.0), LowPass1(20.0)], [Gain(3.0), Notch(5.0, 0.2, 0.5)]],
    ids=["pid_notch_lowpass2_leadlag", "pi_lowpass1", "gain_notch"],
)
def test_series_gradient_matches_central_differences(blocks):
    rng = np.random.default_rng(1)
    th = _theta(blocks, rng)
    s = 1j * np.geomspace(0.1, 1e3, 60)
    _, dK = series_response(blocks, th, s)
    h = 1e-6
    for q in range(th.size):
        e = np.zeros_like(th)
        e[q] = h
        fd = (series_response(blocks, th + e, s, False)[0]
              - series_response(blocks, th - e, s, False)[0]) / (2 * h)  # fmt: skip
        # complex-step matrices are exact; the difference quotient errs by ~h^2 |K'''|
        # (truncation) and ~1e-16 |K| / h (rounding): both below 1e-7 of the largest term
        scale = np.abs(dK[q]).max()
        assert np.abs(fd - dK[q]).max() <= 1e-7 * scale, q


def test_block_without_gradient():
    r, dr = block_response(LowPass1(10.0), [np.log(10.0)], np.array([10j]), grad=False)
    assert dr is None and r[0] == pytest.approx(0.5 - 0.5j, rel=1e-15)
