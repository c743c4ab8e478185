"""Kernels of the FRF tuning: the sampled loop on lines, its margins, the Nyquist certificate."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from muarc.design.errors import DesignFailedError, WeightSpecError
from muarc.design.frf_tune import (
    FRFCertificateError,
    count_axis_poles,
    hold_and_delay,
    loop_metrics,
    nyquist_certificate,
    refine_frf,
)
from muarc.design.frf_tune_opt import parse_structure, tune_on_frfs
from muarc.design.margins import w_plane_frequency
from muarc.errors import MuarcInputError

TWO_PI = 2.0 * math.pi


def test_hold_and_delay_is_half_a_sample_plus_one():
    fs = 1000.0
    w = TWO_PI * np.array([10.0, 100.0, 400.0])
    h = hold_and_delay(w, fs)
    x = w / fs
    assert np.allclose(np.angle(h * np.exp(1.5j * x)), 0.0, rtol=0, atol=1e-12)
    assert np.allclose(np.abs(h), np.sin(x / 2) / (x / 2), rtol=1e-12, atol=0)


def test_w_plane_frequency_is_tustins_map():
    # Tustin of 1/(s + a) evaluated on the unit circle equals 1/(j nu + a)
    fs, a = 1000.0, 300.0
    w = TWO_PI * np.array([5.0, 50.0, 400.0])
    Kd = ct.sample_system(ct.tf([1.0], [1.0, a]), 1.0 / fs, method="tustin")
    got = np.asarray(ct.frequency_response(Kd, w).complex).ravel()
    want = 1.0 / (1j * w_plane_frequency(w, fs) + a)
    assert np.allclose(got, want, rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    ("H", "n"),
    [
        (lambda s: 1 / (2.0 * s**2 + 5.0 * s), 2),  # mass with viscous friction (pole 2.5)
        (lambda s: 1 / (0.15 * s**2 + 0.1 * s + 3700.0), 0),  # suspended mass (25 Hz)
        (lambda s: 1 / (s * (s + 0.5)), 2),
    ],
)
def test_count_axis_poles(H, n):
    w = np.geomspace(20.0, 2000.0, 200)
    assert count_axis_poles(w, H(1j * w))[0] == n


def test_count_axis_poles_refuses_a_fractional_slope():
    w = np.geomspace(20.0, 2000.0, 200)
    with pytest.raises(FRFCertificateError, match=r"1\.50 decades per decade.*measure lower"):
        count_axis_poles(w, w**-1.5)


def _loop(w, k, unstable=False):
    s = 1j * w
    pole = 1.0 if unstable else -2.0  # the open-loop pole besides the integrator
    return k * (s + 1) / (s * (s - pole) * (1 + s / 100))


@pytest.mark.parametrize(
    ("k", "unstable", "n_enc", "stable"),
    [
        (4.0, True, 1, True),  # s^2 + 3 s + 4 (+ far pole): stable, one open-loop pole in RHP
        (0.5, True, -1, False),  # s^2 - 0.5 s + 0.5: two closed-loop poles in RHP
        (4.0, False, 0, True),
    ],
)
def test_nyquist_count_matches_the_closed_loop_poles(k, unstable, n_enc, stable):
    w = np.geomspace(0.01, 1e3, 600)
    c = nyquist_certificate(w, _loop(w, k, unstable), axis_poles=1, unstable_poles=int(unstable))
    assert (c.encirclements, c.stable) == (n_enc, stable)
    # the truth: closed-loop poles of the same loop
    p = 1.0 if unstable else -2.0
    den = np.polymul(np.polymul([1.0, 0.0], [1.0, -p]), [0.01, 1.0])
    poles = np.roots(np.polyadd(den, [0.0, 0.0, k, k]))
    assert bool(np.all(poles.real < 0)) == stable


def test_nyquist_refuses_sparse_lines_naming_the_band():
    w = np.geomspace(0.01, 1e3, 600)
    L = _loop(w, 4.0)
    sparse = np.r_[0:101, 400:600]  # a gap of 0.07 ... 22 rad/s: 76 deg of phase
    with pytest.raises(
        FRFCertificateError,
        match=r"by 75.9 deg between the lines at 0.01088 ... 3.473 Hz .*more densely",
    ):
        nyquist_certificate(w[sparse], L[sparse], axis_poles=1)


def test_nyquist_refuses_a_band_too_narrow():
    w = np.geomspace(0.01, 1e3, 600)
    L = _loop(w, 4.0)
    with pytest.raises(FRFCertificateError, match=r"at the lowest line .* measure lower"):
        nyquist_certificate(w[300:], L[300:], axis_poles=1)
    with pytest.raises(FRFCertificateError, match=r"at the top line .* Nyquist frequency"):
        nyquist_certificate(w[:300], L[:300], axis_poles=1)


def test_loop_metrics_of_an_integrator():
    w = np.geomspace(0.01, 100.0, 4000)
    m = loop_metrics(w, 1.0 / (1j * w))
    # S = s/(s+1): |S - 1/2| = 1/2 everywhere, -3 dB at 1 rad/s, crossover 1 rad/s
    assert m.disk_margin == pytest.approx(2.0, rel=1e-9)
    assert m.s_bandwidth_hz * TWO_PI == pytest.approx(1.0, rel=1e-4)
    assert m.crossover_hz * TWO_PI == pytest.approx(1.0, rel=1e-4)
    assert m.phase_margin_deg == pytest.approx(90.0, abs=1e-6)


def test_refine_recovers_a_peak_between_lines():
    wn, z = 100.0, 0.005
    w = np.geomspace(50.0, 200.0, 40)  # 3.6 % apart, half-power width 1 %
    H = 1.0 / ((1j * w) ** 2 + 2 * z * wn * 1j * w + wn**2)
    wr, Hr = refine_frf(w, H)
    true = 1.0 / ((1j * wr) ** 2 + 2 * z * wn * 1j * wr + wn**2)
    assert np.max(np.abs(H)) < 0.3 * np.max(np.abs(true))  # the lines miss the peak
    assert np.max(np.abs(Hr)) == pytest.approx(np.max(np.abs(true)), rel=0.01)
    assert np.array_equal(wr[::4], w) and np.array_equal(Hr[::4], H)


@pytest.mark.parametrize(
    ("spec", "msg"),
    [
        ("pid,foo", r"structure 'pid,foo': expected comma-separated blocks .* found 'foo'"),
        ("pid,notch:x", r"found 'notch:x'"),
        ("pid,notch:0", r"found 'notch:0'"),
        ("notch:2,lowpass", r"expected exactly one of pid, pi, gain .* found 0"),
        ("pid,pi", r"expected exactly one of pid, pi, gain .* found 2"),
    ],
)
def test_parse_structure_refuses(spec, msg):
    with pytest.raises(WeightSpecError, match=msg):
        parse_structure(spec)


def _mass_frf(n=300, top=400.0):
    w = TWO_PI * np.geomspace(1.0, top, n)
    return w, 1.0 / (2.0 * (1j * w) ** 2 + 5.0 * 1j * w) * np.exp(-1j * w * 1e-4)


def test_tune_a_mass_is_stable_on_the_sampled_plant():
    fs = 1000.0
    w, H = _mass_frf()
    r = tune_on_frfs([(w, H)], fs, structure="pid,lowpass", n_starts=1)
    assert r.certificates[0].stable and r.metrics[0].disk_margin >= 0.5
    assert r.K_discrete.dt == pytest.approx(1.0 / fs, rel=1e-12)
    # the judge: the plant sampled exactly (ZOH; its 0.1 ms delay Pade-free as 0.1 T plus
    # one sample of computation) in closed loop with K_discrete
    P = ct.tf([1.0], [2.0, 5.0, 0.0])
    Pd = ct.sample_system(P, 1.0 / fs, method="zoh") * ct.tf([1.0], [1.0, 0.0], 1.0 / fs)
    cl = ct.feedback(ct.series(r.K_discrete, Pd), 1)
    assert np.max(np.abs(ct.poles(cl))) < 1.0
    assert r.summary()["per_frf"][0]["nyquist"]["stable"] is True


def test_tune_refuses_a_sample_rate_below_twice_the_top_line():
    w, H = _mass_frf()
    with pytest.raises(MuarcInputError, match=r"top line 400 Hz .* expected a sample rate > 800"):
        tune_on_frfs([(w, H)], 700.0)


def test_tune_says_the_best_margin_when_unreachable():
    w, H = _mass_frf()
    with pytest.raises(DesignFailedError, match=r"disk margin 1\.9 on every FRF.*best reached"):
        tune_on_frfs([(w, H)], 1000.0, structure="pid,lowpass", margin=1.9, n_starts=1)


@pytest.mark.parametrize("s_max", [None, 2.0])
def test_search_constraints_have_their_exact_jacobian(s_max):
    from muarc.design import frf_tune_opt as fo
    from muarc.design.frf_tune import _Constraints

    fs = 1000.0
    w, H = _mass_frf()
    prob = fo._Problem([refine_frf(w, H, 3)], fs, 1.0)
    tun = fo._blocks(fo.parse_structure("pid,notch,lowpass2"), TWO_PI * 20.0, fs, [150.0])
    th = fo._normalised(prob, tun, 20.0) + 0.05 * np.random.default_rng(0).standard_normal(
        tun.nparam
    )
    x = np.append(th, math.log(TWO_PI * 10.0))
    cons = _Constraints(prob, tun, {"axis": [3]}, math.log(1 / 0.525), 0.7, s_max, 3)
    c = cons.values(x).copy()
    J = cons.jacobian(x, np.arange(c.size))
    assert np.all(np.isfinite(c)) and np.any(J[:, -1] != 0)
    h = 1e-6
    for q in range(x.size):
        e = np.zeros_like(x)
        e[q] = h
        fd = (cons.values(x + e) - cons.values(x - e).copy()) / (2 * h)
        # central differences: truncation ~h^2 c''' and rounding ~1e-16 |c| / h; the rows
        # are logs and angles of O(1) with derivatives up to ~1e2: 1e-7 of the largest
        assert np.abs(fd - J[:, q]).max() <= 1e-7 * max(np.abs(J).max(), 1.0), q
