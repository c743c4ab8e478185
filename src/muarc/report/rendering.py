"""How report figures are laid out and drawn: the same pixels for less work.

matplotlib lays a figure out (constrained layout, two passes) and draws it by
asking every axis for its ticks and their label boxes many times over, with
nothing changed in between, and builds tick objects it never draws.  The helpers
here, applied by :func:`muarc.report.figures._save` for the length of one save,
remove that repeated work; ``tests/report/test_rendering.py`` checks that a
figure saved with them has the pixels of one saved without.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []


def _in_view(tick_values):
    """``tick_values`` of a log locator without the decade it adds beyond each end.

    matplotlib makes a tick object (three lines, two texts) for each of those and
    never draws it; the ones dropped lie over 1 % of the view (in decades) outside
    it, far beyond the tolerance of the drawn set, which stays the same.
    """

    def values(vmin, vmax):
        ticks = tick_values(vmin, vmax)
        if not (0.0 < vmin < vmax and np.isfinite(vmax)):
            return ticks
        lo, hi = np.log10(vmin), np.log10(vmax)
        with np.errstate(divide="ignore", invalid="ignore"):
            e = np.log10(np.asarray(ticks, dtype=float))
        return np.asarray(ticks)[(e >= lo - 0.01 * (hi - lo)) & (e <= hi + 0.01 * (hi - lo))]

    values.in_view = True
    return values


def thin_log_minor_ticks(fig) -> None:
    """Minor ticks of every log axis at 2 and 5 times each decade; none beyond the view.

    The default set (2…9 in every decade) makes the layout engine measure eight tick
    objects per decade and axis, about half of a frequency-response figure's drawing
    time, for grid lines that add little to reading it.  A log formatter labels a
    tick from its value and the view alone: without the undrawn ticks (see
    :func:`_in_view`) the labels are the same.
    """
    from matplotlib.ticker import LogFormatter, LogLocator

    for ax in fig.axes:
        for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
            if scale != "log":
                continue
            axis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))
            for loc, fmt in ((axis.major.locator, axis.major.formatter),
                             (axis.minor.locator, axis.minor.formatter)):  # fmt: skip
                ok = isinstance(loc, LogLocator) and isinstance(fmt, LogFormatter)
                if ok and not getattr(loc.tick_values, "in_view", False):
                    loc.tick_values = _in_view(loc.tick_values)


#: the mathtext parser of the first renderer of each type, kept for every later one
_MATHTEXT_PARSERS: dict[type, object] = {}


def share_mathtext_parser(renderer) -> None:
    """Give ``renderer`` the mathtext parser of the first renderer of its type.

    Each Agg renderer makes a parser of its own, whose parse cache therefore starts
    empty for every figure: every log axis' labels (``10^k``) are parsed again, the
    largest single cost of measuring their text.  The cache is keyed by the string,
    the resolution and the font, so a shared one returns the same glyphs.
    """
    parser = getattr(renderer, "mathtext_parser", None)
    if parser is not None:
        renderer.mathtext_parser = _MATHTEXT_PARSERS.setdefault(type(renderer), parser)


#: reuse an axis' tick update and label boxes while their inputs are unchanged
#: (:class:`_TickMemo`); False saves every figure with matplotlib's own methods
MEMO_TICKS = True


class _TickMemo:
    """An axis' tick update and tick-label boxes, redone only when their inputs change.

    matplotlib updates an axis' ticks (locations, labels, tick objects) and measures
    their labels for each box it asks for (the axis', its spines', its label's), three
    to five times per axis in each of the two passes of the constrained layout and
    again in the draw.  The locators and formatters read only the view interval and
    the axis length in points (:meth:`_state`); the label boxes follow from the ticks,
    the transforms and the renderer.  While these are unchanged, the update would set
    every tick to what it already is: the last ticks and boxes are returned.
    """

    def __init__(self, axis) -> None:
        self.axis = axis
        self.update = axis._update_ticks  # the class' methods, bound to this axis
        self.measure = axis._get_ticklabel_bboxes
        self.state = self.ticks = self.boxes_key = self.boxes = None
        axis._update_ticks = self.update_ticks
        axis._get_ticklabel_bboxes = self.ticklabel_bboxes

    def _state(self) -> tuple:
        a = self.axis
        tickers = (a.major.locator, a.major.formatter, a.minor.locator, a.minor.formatter)
        view = tuple(a.get_view_interval())
        return (view, a.axes.bbox.bounds, a.get_figure(root=True).dpi, *map(id, tickers))

    def update_ticks(self, *args, **kwargs) -> list:
        if args or kwargs:  # a matplotlib whose method takes arguments: no memo
            return self.update(*args, **kwargs)
        if self._state() != self.state:
            self.ticks = self.update()
            self.state = self._state()
        return list(self.ticks)

    def ticklabel_bboxes(self, ticks, renderer) -> tuple[list, list]:
        # the ticks as last updated, placed by the current transforms
        key = (self.state, self._state(), renderer, tuple(ticks))
        if key != self.boxes_key:
            self.boxes = self.measure(ticks, renderer)
            self.boxes_key = key
        return tuple([b.frozen() for b in boxes] for boxes in self.boxes)

    def remove(self) -> None:
        del self.axis._update_ticks, self.axis._get_ticklabel_bboxes


def tick_memos(fig) -> list:
    """A :class:`_TickMemo` on every axis of ``fig`` (none if :data:`MEMO_TICKS` is False,
    or if this matplotlib lacks the private methods it stands in for); ``remove()``
    each after the save."""
    if not MEMO_TICKS:
        return []
    axes = [axis for ax in fig.axes for axis in getattr(ax, "_axis_map", {}).values()]
    return [
        _TickMemo(a)
        for a in axes
        if hasattr(a, "_get_ticklabel_bboxes") and hasattr(a, "_update_ticks")
    ]
