"""The save helpers of muarc.report.rendering change how much matplotlib works, not what it draws.

The tick memo stands in for private matplotlib methods (``Axis._update_ticks``,
``Axis._get_ticklabel_bboxes``) during a save; a matplotlib that changes what those
methods read would make it return stale ticks, so each figure kind here is saved
with and without it and the decoded pixels compared.
"""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest

from muarc.report import figures, loopfigures, rendering, timefigures

W = np.logspace(0, 4, 300)  # rad/s
P = 1 / ((1j * W) * (0.5j * W + 12.0))


def _draw_all(folder):
    """One figure of each layout the report uses: log/linear axes, shared axes, legends."""
    f = W / (2 * np.pi)
    t = np.linspace(0.0, 2.0, 4001)
    return [
        figures.plot_bode(folder / "bode.png", W, {"P": P, "2P": 2 * P}),
        figures.plot_mu(
            folder / "mu.png",
            {"RS": (f, 0.8 + 0 * f, 0.7 + 0 * f), "RP": (f, 0.9 + 0 * f, None)},
            target=1.25,
            freq_unit="Hz",
            separate=True,
        ),
        loopfigures.plot_loop(folder / "loop.png", W, {"P": P}, {"K": 30.0 + 0 * W}, plant=P),
        timefigures.plot_tracking(folder / "track.png", t, np.sin(t), {"C1": 1e-6 * np.cos(t)}),
    ]


@pytest.fixture
def both(tmp_path, monkeypatch):
    with_memo, without = tmp_path / "memo", tmp_path / "plain"
    with_memo.mkdir()
    without.mkdir()
    a = _draw_all(with_memo)
    monkeypatch.setattr(rendering, "MEMO_TICKS", False)
    b = _draw_all(without)
    return a, b


def test_a_save_with_the_tick_memo_has_the_pixels_of_a_plain_save(both):
    for pa, pb in zip(*both, strict=True):
        ia, ib = matplotlib.image.imread(pa), matplotlib.image.imread(pb)
        assert ia.shape == ib.shape and np.array_equal(ia, ib), pa.name


def test_the_memo_leaves_no_method_behind(tmp_path):
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(layout="constrained")
    ax.loglog(W, np.abs(P))
    memos = rendering.tick_memos(fig)
    assert memos, "this matplotlib has the methods the memo stands in for"
    for m in memos:
        m.remove()
    # the axis' methods are the class' own again
    assert "_update_ticks" not in vars(ax.xaxis) and "_get_ticklabel_bboxes" not in vars(ax.yaxis)
    plt.close(fig)


def test_undrawn_log_ticks_are_dropped_and_the_drawn_ones_kept():
    from matplotlib.ticker import LogLocator

    loc = LogLocator(base=10.0, subs=(2.0, 5.0))
    full = np.asarray(loc.tick_values(3.0, 7e3))
    kept = rendering._in_view(loc.tick_values)(3.0, 7e3)
    inside = full[(full >= 3.0) & (full <= 7e3)]
    assert set(inside) <= set(kept) and len(kept) < len(full)
    assert np.all(
        (np.log10(kept) > np.log10(3.0) - 0.04) & (np.log10(kept) < np.log10(7e3) + 0.04)
    )
