"""wcgain: closed-form worst cases, sampling cross-checks, unbounded cases."""

import control as ct
import numpy as np
import pytest

from muarc.robust.norms import hinfnorm
from muarc.uncertain import ultidyn, ureal, usample, uss, wcgain


def test_static_gain_worst_case_at_dc():
    k = ureal("k", 1.0, percentage=20)
    r = wcgain(uss(ct.tf([1.0], [1.0, 1.0])) * k, n_grid=20)  # a monotone roll-off
    assert r.lower == pytest.approx(1.2, rel=1e-9)
    assert r.upper == pytest.approx(1.2, rel=1e-6)
    assert r.worst_perturbation["k"] == pytest.approx(1.2)
    assert r.critical_frequency == pytest.approx(0.0, abs=1e-9)
    assert r.nominal_gain == pytest.approx(1.0)


def test_resonance_peak_closed_form():
    # |1/(s² + c s + k)| peaks at ω² = k − c²/2 with value 1/(c sqrt(k − c²/4)); the
    # worst case over c ∈ [0.2, 0.4] (k = 4) is the smallest damping
    c = ureal("c", 0.3, plusminus=0.1)
    G = uss([[0, 1], [-4, -c]], [[0], [1]], [[1, 0]], [[0]])
    r = wcgain(G, n_grid=20)  # the base grid is refined around the one resonance
    exact = 1.0 / (0.2 * np.sqrt(4.0 - 0.01))
    assert r.lower == pytest.approx(exact, rel=1e-8)
    assert exact * (1 - 1e-8) <= r.upper <= exact * 1.01  # grid rounding ~1e-10
    assert r.critical_frequency == pytest.approx(np.sqrt(3.98), rel=1e-6)
    assert r.worst_perturbation["c"] == pytest.approx(0.2, abs=1e-9)
    g, _ = hinfnorm(r.worst_sample)  # the sample reaches the lower bound
    assert g == pytest.approx(r.lower, rel=1e-9)


def test_unmodelled_dynamics_closed_form():
    # G(1 + W Δ), ‖Δ‖∞ ≤ 0.5: sup_ω |G(jω)| (1 + 0.5) = 1.5 at ω = 0
    D = ultidyn("D", (1, 1), bound=0.5)
    r = wcgain(uss(ct.tf([1.0], [1.0, 1.0])) * (1 + D))
    assert r.lower == pytest.approx(1.5, rel=1e-6)
    assert r.upper == pytest.approx(1.5, rel=1e-3)
    assert r.upper >= r.lower


@pytest.mark.slow
def test_bounds_bracket_random_samples():
    c = ureal("c", 0.5, percentage=40)
    k = ureal("k", 3.0, percentage=30)
    G = uss([[0, 1], [-k, -c]], [[0], [1]], [[1, 0]], [[0]]) * ct.tf([2.0], [1.0, 2.0])
    r = wcgain(G)
    samples, _ = usample(G, 60, rng=np.random.default_rng(5))
    gains = [hinfnorm(s)[0] for s in samples]
    assert max(gains) <= r.upper * (1 + 1e-9)  # the upper bound holds for every sample
    assert max(gains) <= r.lower * (1 + 1e-9)  # and the search found at least as bad a case
    # tightness: brute force over a 41×61 (c, k) grid gives 1.88087048633; measured
    # lower 1.8808704863, upper 1.8808706 (6e-8 apart)
    assert r.upper <= r.lower * 1.001


def test_not_robustly_stable_gives_infinite_gain():
    c = ureal("c", 0.3, plusminus=0.5)  # c = -0.2 is in the range
    G = uss([[0, 1], [-4, -c]], [[0], [1]], [[1, 0]], [[0]])
    r = wcgain(G)
    assert r.lower == np.inf and r.upper == np.inf
    assert "not robustly stable" in r.status
    assert r.robust_stability.upper < 1


def test_matlab_two_mass_no_crash_when_no_certificate_is_feasible():
    # MATLAB's two-mass loop: above ~25 rad/s no γ tried by the cheap bound is certified
    # (its scalings give no finite γ), so tier 1 ran without a certificate to return;
    # the missing certificate was stored and shared with the other frequencies
    # (TypeError: cannot unpack non-iterable NoneType object).  More frequencies than
    # one upgrade batch (4), so a shared certificate is used.  The worst case of the
    # vertices is k = 0.8, m1 = m2 = 1.2 at 7.1 rad/s, peak gain 1.04745.
    from tests.robust.uncertain.analysis.test_robstab import matlab_two_mass

    T = matlab_two_mass()
    om = np.array([24.944, 50.0, 100.0, 300.0, 575.0])
    r = wcgain(T, omega=om)
    assert np.all(np.isfinite(r.gain_upper)) and r.upper < 1.1  # nominal peak 1.018
    # the upper bound covers the analysed frequencies: every sample's gain there
    samples, _ = usample(T, 8, rng=np.random.default_rng(1))
    for s in [*samples, r.worst_sample]:
        g = np.abs(s(1j * om)).ravel()
        assert np.all(g <= r.gain_upper * (1 + 1e-9))
    # the worst vertex peaks at 7.1 rad/s, outside them: reported, not clipped
    assert r.lower > r.upper and "not among them" in r.status
    assert r.lower == pytest.approx(1.047454931818602, rel=1e-9)
    assert r.worst_perturbation == pytest.approx({"k": 0.8, "m1": 1.2, "m2": 1.2})
    assert hinfnorm(r.worst_sample)[0] == pytest.approx(r.lower, rel=1e-9)


def test_peak_first_solved_below_the_worst_case_is_solved_to_its_fixed_point():
    # on a 20-point grid the peak frequency's tier-1 solve starts at 1.5× the nominal
    # gain, below the worst case: its one certificate gives 2.027 (8 % above the true
    # 1.88087), so the peak must be iterated from above to its fixed point
    c = ureal("c", 0.5, percentage=40)
    k = ureal("k", 3.0, percentage=30)
    G = uss([[0, 1], [-k, -c]], [[0], [1]], [[1, 0]], [[0]]) * ct.tf([2.0], [1.0, 2.0])
    r = wcgain(G, n_grid=20)
    assert r.lower == pytest.approx(1.88087048633, rel=1e-9)
    assert r.lower <= r.upper <= r.lower * (1 + 1e-6)
    assert r.status == "worst-case gain bounds"


def test_status_says_when_the_bracket_is_loose():
    from muarc.robust.uncertain.analysis.wcgain import _status

    assert _status(1.88, 1.8801, 2.0, False, 0.01) == "worst-case gain bounds"
    assert "loose: the upper bound is 0.0844 relative above" in _status(
        1.88, 2.0387, 2.0, False, 0.01
    )
    assert "loose" in _status(0.0, 1.0, 2.0, False, 0.01)
