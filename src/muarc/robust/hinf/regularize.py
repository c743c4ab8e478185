"""Regularisation of singular H-infinity problems (numpy in, numpy out).

A problem is *singular* when D12 lacks full column rank, D21 lacks full row
rank, or P12 / P21 have imaginary-axis zeros (Zhou, Doyle & Glover 1996,
sec. 17.1, assumptions A3/A4; e.g. state-feedback-like problems, noise-free
measurements, integrators in weights).  It is made regular by extra channels
of size epsilon:

- ``z_eps = eps12 u`` (and, if P12 still has a jw zero, ``z_x = epsx V^T x``
  along the modes that cause it): D12 -> [D12; eps12 I] has full column rank;
- ``y += eps21 w_eps`` (and, if needed, ``x' += epsx W w_x``):
  D21 -> [D21, eps21 I] has full row rank.

Extra outputs / inputs can only raise the closed-loop norm, so for any K,
``||Fl(P, K)||_inf <= ||Fl(P_eps, K)||_inf``, and the optimal gamma of
``P_eps`` decreases to the infimum of ``P`` as ``eps -> 0``.  The epsilons are
relative to the size of the channel they regularise (median of
``sigma_max(P12(jw))`` / ``sigma_max(P21(jw))`` over the plant's frequency
range, ``||C||`` / ``||B||`` for the state channels), so they do not depend on
units.  The continuation (eps = 1e-2, 1e-3, ... x scale;
:func:`muarc.robust.hinf.solve.regularized_solve`) goes on while the
certified gamma falls by more than ``gamma_tol``; every step's controller is
certified on the original plant by the caller, and a walk cut by a limit
(no certified controller, a loop whose norm is not known to 1e-4, the end of
the schedule) is reported as such.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from muarc.robust.hinf.prep import balance_states
from muarc.robust.hinf.riccati_solver import _normalise, regularity_defects

__all__ = ["EPS_SCHEDULE", "Regularization", "augment", "freq_scale", "plan_regularization"]

#: relative epsilons of the continuation
EPS_SCHEDULE = tuple(10.0**-k for k in range(2, 10))


@dataclass(frozen=True)
class Regularization:
    """Which channels are added, and their scales (epsilon = rel x scale)."""

    u_rows: bool  # z_eps = eps u
    x_rows: np.ndarray | None  # z_x = eps V^T x  (V: n x k directions)
    w_cols: bool  # y += eps w_eps
    x_cols: np.ndarray | None  # x' += eps W w_x  (W: n x k directions)
    s12: float
    s21: float
    sc: float  # ||C|| for the state rows
    sb: float  # ||B|| for the state columns
    defects: tuple[str, ...]

    def describe(self) -> str:
        parts = []
        if self.u_rows:
            parts.append("z += eps*u (D12)")
        if self.x_rows is not None:
            parts.append(f"z += eps*V'x ({self.x_rows.shape[1]} jw-zero mode(s) of P12)")
        if self.w_cols:
            parts.append("y += eps*w (D21)")
        if self.x_cols is not None:
            parts.append(f"x' += eps*W w ({self.x_cols.shape[1]} jw-zero mode(s) of P21)")
        return ", ".join(parts)


def freq_scale(a, b, c, d) -> float:
    """Median over the plant's frequency range of sigma_max(C (jwI - A)^-1 B + D).

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices.

    Returns
    -------
    float
        The median gain (output units per input unit).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.hinf.regularize import freq_scale
    >>> round(freq_scale(-np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))), 6)  # 1/(s+1)
    0.707107
    """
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

    Parameters
    ----------
    arrays : tuple of ndarray
        ``(A, B, C, D)`` of the (balanced) plant.
    ny, nu : int
        Number of measurements and controls.
    reg : Regularization
        Channels to add (:func:`plan_regularization`).
    rel : float
        Relative size ``epsilon / scale``.

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)`` with the added channels.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.regularize import augment, plan_regularization
    >>> from muarc.robust.hinf.riccati_solver import regularity_defects
    >>> P = ss_arrays(ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 0], [0, 0]]))
    >>> reg, bal = plan_regularization(P, 1, 1, regularity_defects(*P, 1, 1))
    >>> [m.shape for m in augment(bal, 1, 1, reg, 1e-2)]  # one more z and one more w
    [(1, 1), (1, 3), (3, 1), (3, 3)]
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
    if reg.x_rows is not None:
        k = reg.x_rows.shape[1]
        rows_c.append(ex12 * reg.x_rows.T)
        rows_d.append(np.zeros((k, nw + nu)))
    rows_c.append(c[nz:])
    rows_d.append(d[nz:])
    c2 = np.vstack(rows_c)
    d2 = np.vstack(rows_d)  # (nz', nw + nu)
    nz2 = c2.shape[0] - ny
    cols_b, cols_d = [b[:, :nw]], [d2[:, :nw]]
    if reg.w_cols:
        cols_b.append(np.zeros((n, ny)))
        cols_d.append(np.vstack([np.zeros((nz2, ny)), e21 * np.eye(ny)]))
    if reg.x_cols is not None:
        k = reg.x_cols.shape[1]
        cols_b.append(ex21 * reg.x_cols)
        cols_d.append(np.zeros((nz2 + ny, k)))
    cols_b.append(b[:, nw:])
    cols_d.append(d2[:, nw:])
    return a, np.hstack(cols_b), c2, np.hstack(cols_d)


def _jw_mode_directions(a, b, c, d, ny, nu, side) -> np.ndarray | None:
    """Orthonormal real basis of the imaginary-axis modes behind a jw zero of P12
    (``side='left'``: right eigenvectors of A - B2 C1 unobservable from C1_perp)
    or P21 (``'right'``: left eigenvectors of A - B1 C2 unreachable from B1_perp),
    in a plant whose D12 / D21 already have full rank; None if none is found."""
    parts, defects = _normalise(a, b, c, d, ny, nu)
    if defects:
        return None
    b1, b2, c1, c2 = parts[:4]
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    if side == "left":
        at, m = a - b2 @ c1[nz - nu :], c1[: nz - nu]
    else:
        at, m = a - b1[:, nw - ny :] @ c2, b1[:, : nw - ny]
    ev, wl, vr = sla.eig(at, left=True, right=True)
    an = np.linalg.norm(at, 1) + 1e-300
    mn = np.linalg.norm(m, 2) if m.size else 0.0
    cols = []
    for k, lam in enumerate(ev):
        if abs(lam.real) > 1e-7 * abs(lam) + 1e-12 * an:
            continue
        if side == "left":
            v = vr[:, k] / np.linalg.norm(vr[:, k])
            weak = mn == 0.0 or np.linalg.norm(m @ v) <= 1e-4 * mn
        else:
            v = wl[:, k] / np.linalg.norm(wl[:, k])
            weak = mn == 0.0 or np.linalg.norm(v.conj() @ m) <= 1e-4 * mn
        if weak:
            cols += [v.real, v.imag] if abs(lam.imag) > 0 else [v.real]
    if not cols:
        return None
    q, r = np.linalg.qr(np.column_stack(cols))
    keep = np.abs(np.diag(r)) > 1e-8 * max(np.abs(np.diag(r)).max(), 1e-300)
    return q[:, keep] if keep.any() else None


def plan_regularization(arrays, ny: int, nu: int, defects) -> tuple[Regularization, tuple]:
    """Regularising channels for ``defects`` and the balanced plant they apply to.

    Returns ``(reg, balanced_arrays)``.  State channels are added only when the
    u / w channels alone leave an imaginary-axis zero, and only along the modes
    that cause it (an identity would also disturb the well-posed modes, e.g. a
    slow pole, and make gamma_eps scale like 1 / eps).

    Parameters
    ----------
    arrays : tuple of ndarray
        ``(A, B, C, D)`` of the plant.
    ny, nu : int
        Number of measurements and controls.
    defects : sequence of HinfAssumptionError
        Violated assumptions (:func:`muarc.robust.hinf.riccati_solver.regularity_defects`).

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.regularize import plan_regularization
    >>> from muarc.robust.hinf.riccati_solver import regularity_defects
    >>> P = ss_arrays(ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 0], [0, 0]]))
    >>> reg, bal = plan_regularization(P, 1, 1, regularity_defects(*P, 1, 1))
    >>> reg.describe()
    'z += eps*u (D12), y += eps*w (D21)'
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
    sc = float(np.linalg.norm(c[:nz], 2)) or float(np.linalg.norm(c, 2)) or 1.0
    sb = float(np.linalg.norm(b[:, :nw], 2)) or float(np.linalg.norm(b, 2)) or 1.0
    reg = Regularization(need12, None, need21, None, s12, s21, sc, sb, tags)
    aug = augment(bal, ny, nu, reg, 1e-2)
    left = [e.assumption for e in regularity_defects(*aug, ny, nu)]
    if left:
        n = a.shape[0]
        rows = cols = None
        if "jw_zero_P12" in left:
            rows = _jw_mode_directions(*aug, ny, nu, "left")
            rows = np.eye(n) if rows is None else rows
        if "jw_zero_P21" in left:
            cols = _jw_mode_directions(*aug, ny, nu, "right")
            cols = np.eye(n) if cols is None else cols
        reg = Regularization(
            need12 or rows is not None or "rank_D12" in left, rows,
            need21 or cols is not None or "rank_D21" in left, cols,
            s12, s21, sc, sb, tags,
        )  # fmt: skip
    return reg, bal
