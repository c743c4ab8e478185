"""Tests of muarc.robust.dk.driver helpers (candidate pruning of the D-K loop)."""

from __future__ import annotations

import numpy as np

from muarc.robust.dk.driver import _contenders
from muarc.robust.dk.steps import DKAnalysis


def _scored(*pairs):
    """(analysis, M, label, ...) rows sorted by peak, as the driver's _score returns."""
    rows = [(DKAnalysis(np.array([v]), None), None, lb) for lb, v in pairs]
    return sorted(rows, key=lambda r: r[0].peak)


def test_clear_losers_are_dropped_and_stay_dropped():
    first = _scored(("dg", 0.38), ("dg*", 0.49), ("d", 0.64))
    kept = _contenders(first, 1.25, None)
    assert kept == frozenset({"dg"})  # 0.49 > 1.25 * 0.38
    # a single candidate next time: nothing to compare, the set is kept
    assert _contenders(_scored(("dg", 0.57)), 1.25, kept) == kept
    close = _scored(("dg", 0.40), ("dg*", 0.45), ("d", 0.70))
    assert _contenders(close, 1.25, None) == frozenset({"dg", "dg*"})
    # a label dropped earlier does not come back
    assert _contenders(close, 1.25, frozenset({"dg"})) == frozenset({"dg"})


def test_no_pruning_without_a_ratio_or_a_contest():
    three = _scored(("dg", 0.38), ("dg*", 0.96), ("d", 0.64))
    assert _contenders(three, None, None) is None
    assert _contenders(_scored(("none", 2.9)), 1.25, None) is None


def _spied_step(w, monkeypatch):
    """A complex-D step on ``w``; ``seen`` records the D magnitudes each candidate is
    fitted to (classical ``"d"``, then the over-relaxed ``"d+"``)."""
    import muarc.robust.dk.steps as steps
    from muarc.robust.blocks import BlockStructure

    step = steps.ComplexDStep(BlockStructure.from_matlab([[1, 1], [1, 1]]), w, 0, 0, 0.0)
    seen = []
    fit, refit = step._fit, steps.refit_d_scales

    def ratio(d):
        d = np.asarray(d, dtype=float)
        return d[:, 0] / d[:, 1]

    def spy_fit(d, an, M):
        seen.append(ratio(d))
        return fit(d, an, M)

    def spy_refit(omega, d, *args, **kwargs):
        seen.append(ratio(d))
        return refit(omega, d, *args, **kwargs)

    step._fit = spy_fit
    monkeypatch.setattr(steps, "refit_d_scales", spy_refit)
    return step, seen


def test_over_relaxed_candidate_steps_alpha_times_the_d_step_near_the_peak(monkeypatch):
    from muarc.robust.dk.dfit import fit_d_scales

    w = np.array([0.1, 1.0, 10.0])
    g = np.array([1.0, 1.0, 0.5])  # mu = 2, 2, 1: the last frequency is far below the peak
    M = g[:, None, None] * np.array([[0.0, 4.0], [1.0, 0.0]])
    step, seen = _spied_step(w, monkeypatch)
    an = step.analyse(M)
    assert np.allclose(an.upper, 2.0 * g, rtol=1e-9)
    used = fit_d_scales(w, np.ones((3, 2)), [[1, 1], [1, 1]], 0)  # this K was designed at D = 1
    cands = step.fit(an, M, used=used, label="d")
    assert [lb for lb, _ in cands] == ["d", "d+"] and step.alpha == 2.0
    # "d": the optimal 1/2; "d+": 1/2 (1/2 / 1)^(alpha - 1) = 1/4 where mu is at its peak,
    # the plain D-step where mu is below the peak by more than relax_band
    assert np.allclose(seen[0], 0.5, rtol=1e-9)
    assert np.allclose(seen[1], [0.25, 0.25, 0.5], rtol=1e-9)
    assert cands[1][1].orders == cands[0][1].orders == (0, 0)
    # a "d+" win doubles alpha (1/2 (1/2)^3 = 1/16), a "d" win halves it, down to alpha0
    step.fit(an, M, used=used, label="d+")
    assert step.alpha == 4.0 and np.allclose(seen[3][:2], 1.0 / 16.0, rtol=1e-9)
    step.fit(an, M, used=used, label="d")
    assert step.alpha == 2.0
    step.fit(an, M, used=used, label="d")
    assert step.alpha == step.alpha0 == 2.0
    # no D yet (the unscaled first K-step): the classical candidate only
    assert [lb for lb, _ in step.fit(an, M)] == ["d"]
