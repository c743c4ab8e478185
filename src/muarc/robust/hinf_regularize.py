"""Regularisation of singular H-infinity problems (numpy in, numpy out).

A problem is *singular* when D12 lacks full column rank, D21 lacks full row
rank, or P12 / P21 have imaginary-axis zeros (Zhou, Doyle & Glover 1996,
sec. 17.1, assumptions A3/A4; e.g. state-feedback-like problems, noise-free
measurements, integrators in weights).  It is made regular by extra channels
of size epsilon:

- ``z_eps = eps12 u`` (and, if P12 still has a jw zero, ``z_x = epsx x``):
  D12 -> [D12; eps12 I] has full column rank;
- ``y += eps21 w_eps`` (and, if needed, ``x' += epsx w_x``):
  D21 -> [D21, eps21 I] has full row rank.

Extra outputs / inputs can only raise the closed-loop norm, so for any K,
``||Fl(P, K)||_inf <= ||Fl(P_eps, K)||_inf``, and the optimal gamma of
``P_eps`` decreases to the infimum of ``P`` as ``eps -> 0``.  The epsilons are
relative to the size of the channel they regularise (median of
``sigma_max(P12(jw))`` / ``sigma_max(P21(jw))`` over the plant's frequency
range, ``||C||`` / ``||B||`` for the state channels), so they do not depend on
units.  The continuation (eps = 1e-2, 1e-3, ... x scale) stops when gamma
improves by less than ``gamma_tol``; every step's controller is certified on
the original plant by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from muarc.robust.hinf_prep import balance_states
from muarc.robust.hinf_riccati import regularity_defects

__all__ = ["EPS_SCHEDULE", "Regularization", "augment", "freq_scale", "plan_regularization"]

#: relative epsilons of the continuation
EPS_SCHEDULE = tuple(10.0**-k for k in range(2, 10))


@dataclass(frozen=True)
class Regularization:
    """Which channels are added, and their scales (epsilon = rel x scale)."""

    u_rows: bool  # z_eps = eps u
    x_rows: bool  # z_x = eps x
    w_cols: bool  # y += eps w_eps
    x_cols: bool  # x' += eps w_x
    s12: float
    s21: float
    sc: float  # ||C|| for the state rows
    sb: float  # ||B|| for the state columns
    defects: tuple[str, ...]

    def describe(self) -> str:
        parts = []
        if self.u_rows:
            parts.append("z += eps*u (D12)")
        if self.x_rows:
            parts.append("z += eps*x (P12 jw zero)")
        if self.w_cols:
            parts.append("y += eps*w (D21)")
        if self.x_cols:
            parts.append("x' += eps*w (P21 jw zero)")
        return ", ".join(parts)


def freq_scale(a, b, c, d) -> float:
    """Median over the plant's frequency range of sigma_max(C (jwI - A)^-1 B + D)."""
    n = a.shape[0]
    mags = np.abs(np.linalg.eigvals(a)) if n else np.zeros(0)
    mags = mags[mags > 1e-8 * max(1.0, float(np.max(mags, initial=1.0)))]
    lo, hi = (float(mags.min()) / 10, float(mags.max()) * 10) if mags.size else (1e-2, 1e2)
    vals = []
    for w in np.geomspace(lo, hi, 25):
        try:
            g = c @ np.linalg.solve(1j * w * np.eye(n) - a, b) + d if n else d
        except np.linalg.LinAlgError:
            continue
        vals.append(np.linalg.norm(g, 2))
    vals = np.asarray(vals)
    vals = vals[np.isfinite(vals) & (vals > 0)]
    return float(np.median(vals)) if vals.size else 0.0


def augment(arrays, ny: int, nu: int, reg: Regularization, rel: float):
    """Plant with the regularising channels of ``reg`` at relative size ``rel``.

    Channel order: inputs ``[w, w_eps, w_x, u]``, outputs ``[z, z_eps, z_x, y]``.
    """
    a, b, c, d = arrays
    n = a.shape[0]
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    e12, e21 = rel * reg.s12, rel * reg.s21
    ex12, ex21 = rel * reg.sc, rel * reg.sb
    rows_c, rows_d = [c[:nz]], [d[:nz]]
    if reg.u_rows:
        rows_c.append(np.zeros((nu, n)))
        rows_d.append(np.hstack([np.zeros((nu, nw)), e12 * np.eye(nu)]))
    if reg.x_rows:
        rows_c.append(ex12 * np.eye(n))
        rows_d.append(np.zeros((n, nw + nu)))
    rows_c.append(c[nz:])
    rows_d.append(d[nz:])
    c2 = np.vstack(rows_c)
    d2 = np.vstack(rows_d)  # (nz', nw + nu)
    nz2 = c2.shape[0] - ny
    cols_b, cols_d = [b[:, :nw]], [d2[:, :nw]]
    if reg.w_cols:
        cols_b.append(np.zeros((n, ny)))
        cols_d.append(np.vstack([np.zeros((nz2, ny)), e21 * np.eye(ny)]))
    if reg.x_cols:
        cols_b.append(ex21 * np.eye(n))
        cols_d.append(np.zeros((nz2 + ny, n)))
    cols_b.append(b[:, nw:])
    cols_d.append(d2[:, nw:])
    return a, np.hstack(cols_b), c2, np.hstack(cols_d)


def plan_regularization(arrays, ny: int, nu: int, defects) -> tuple[Regularization, tuple]:
    """Regularising channels for ``defects`` and the balanced plant they apply to.

    Returns ``(reg, balanced_arrays)``; ``reg`` adds state channels only when
    the u / w channels alone leave an imaginary-axis zero.
    """
    a, b, c, d = arrays
    a, b, c = balance_states(a, b, c)
    bal = (a, b, c, d)
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    tags = tuple(e.assumption for e in defects)
    need12 = any(t in ("rank_D12", "jw_zero_P12") for t in tags)
    need21 = any(t in ("rank_D21", "jw_zero_P21") for t in tags)
    s12 = freq_scale(a, b[:, nw:], c[:nz], d[:nz, nw:]) or 1.0
    s21 = freq_scale(a, b[:, :nw], c[nz:], d[nz:, :nw]) or 1.0
    sc = float(np.linalg.norm(c, 2)) or 1.0
    sb = float(np.linalg.norm(b, 2)) or 1.0
    reg = Regularization(need12, False, need21, False, s12, s21, sc, sb, tags)
    left = [e.assumption for e in regularity_defects(*augment(bal, ny, nu, reg, 1e-2), ny, nu)]
    if left:
        reg = Regularization(
            need12 or "jw_zero_P12" in left or "rank_D12" in left,
            "jw_zero_P12" in left,
            need21 or "jw_zero_P21" in left or "rank_D21" in left,
            "jw_zero_P21" in left,
            s12,
            s21,
            sc,
            sb,
            tags,
        )
    return reg, bal
