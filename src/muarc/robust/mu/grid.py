"""Frequency sets of the μ sweeps: local peaks and the sub-grids around them.

The initial grid is :func:`muarc.robust.freqresp.default_omega` (``zero=True,
zeta_max=0.3``), the one default grid of muarc.
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []  # the default grid itself: muarc.robust.freqresp.default_omega


def _local_peaks(up: np.ndarray, level: float, max_peaks: int = 4) -> np.ndarray:
    """Indices of local maxima of ``up`` (in frequency order) at or above ``level``."""
    n = up.size
    left = np.r_[-np.inf, up[:-1]]
    right = np.r_[up[1:], -np.inf]
    idx = np.flatnonzero((up >= left) & (up >= right) & (up >= level))
    return idx[np.argsort(-up[idx])[:max_peaks]] if n else idx


def _subgrid(om: np.ndarray, near: np.ndarray, npts: int) -> np.ndarray:
    """Points between each frequency in ``near`` and its finite neighbours."""
    fin = om[np.isfinite(om)]
    out = []
    for i in near:
        w = om[i]
        if not np.isfinite(w):
            continue
        j = int(np.searchsorted(fin, w))
        left = fin[j - 1] if j > 0 else 0.0
        right = fin[j + 1] if j + 1 < fin.size else 2.0 * max(w, 1e-3)
        for a, b in ((left, w), (w, right)):
            if b > a:
                pts = np.geomspace(a, b, npts + 2) if a > 0 else np.linspace(a, b, npts + 2)
                out.append(pts[1:-1])
    return np.unique(np.concatenate(out)) if out else np.zeros(0)
