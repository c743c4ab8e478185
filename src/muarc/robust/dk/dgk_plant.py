"""The D,G-scaled plant of a D-G-K step and its response on the grid.

The scaled bound σ̄((A/β − jH)(I + HᴴH)^(-1/2)) ≤ 1 as a state-space H∞ problem:
jh realised as Ĝ(s) − Ĝ(−s) with a stable all-pass on the real rows (Young 1996,
"Controller design for mixed uncertainties").
"""

from __future__ import annotations

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.dk.dgk_scaling import DGFit, OddFit

__all__ = ["dg_scaled_plant", "scaled_response"]


def _allpass(poles: np.ndarray) -> ct.StateSpace:
    """B(s) = Π (p − s)/(p + s) = Π (−1 + 2p/(s + p)), stable."""
    sys = ct.ss([], [], [], [[1.0]])
    for p in poles:
        sys = ct.series(sys, ct.ss([[-p]], [[1.0]], [[2.0 * p]], [[-1.0]]))
    return sys


def _ghat(of: OddFit) -> ct.StateSpace:
    p = of.poles
    return ct.ss(np.diag(-p), np.ones((p.size, 1)), (of.coef * p)[None, :], [[0.0]])


def _mirror_times_allpass(of: OddFit) -> ct.StateSpace:
    """X(s) = B(s) Ĝ(−s): simple stable poles −p_k, residues Ĝ(p_k)·2p_k Π (p_j+p_k)/(p_j−p_k)."""
    p, c = of.poles, of.coef
    ghat_at = lambda s: float(np.sum(c * p / (s + p)))  # noqa: E731
    res = np.empty(p.size)
    for k in range(p.size):
        others = np.delete(p, k)
        res[k] = ghat_at(p[k]) * 2.0 * p[k] * np.prod((others + p[k]) / (others - p[k]))
    return ct.ss(np.diag(-p), np.ones((p.size, 1)), res[None, :], [[0.0]])


def _diag(parts: list[ct.StateSpace]) -> ct.StateSpace:
    return ct.append(*parts) if len(parts) > 1 else parts[0]


def dg_scaled_plant(
    P: ct.StateSpace, bs: BlockStructure, fit: DGFit, nmeas: int, ncont: int
) -> ct.StateSpace:
    """Scaled plant P_s of the module docstring (D only when ``fit`` has no G).


    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, uncertainty and performance channels first.
    bs : BlockStructure
        Block structure, performance block last.
    fit : DGFit
        Fitted scalings (:func:`fit_dg`).
    nmeas, ncont : int
        Number of measurements and controls (last outputs / inputs).

    Returns
    -------
    control.StateSpace
        The scaled plant, same channel counts as ``P``.

    Examples
    --------
    Constant scalings D = (2, 1) and no G on a 1-state plant:

    >>> import numpy as np, control as ct
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dk.dfit import fit_magnitude
    >>> from muarc.robust.dk.dgk_scaling import DGFit
    >>> P = ct.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0.5, 0], [0.5, 0, 1.0], [0, 1.0, 0]])
    >>> d = tuple(fit_magnitude(np.logspace(-1, 1, 5), np.full(5, v), 0) for v in (2.0, 1.0))
    >>> fit = DGFit(d, (None, None), (None, None), beta=1.0)
    >>> dg_scaled_plant(P, BlockStructure.from_matlab([[-1, 0], [1, 1]]), fit, 1, 1).D.tolist()
    [[0.0, 1.0, 0.0], [0.25, 0.0, 1.0], [0.0, 1.0, 0.0]]
    """
    one = ct.ss([], [], [], [[1.0]])
    nz, nw = bs.m_shape
    left, right, corr = [], [], []
    inv_beta = 1.0 / fit.beta
    for i, b in enumerate(bs.blocks):
        df, wf, gf = fit.d_fits[i], fit.w_fits[i], fit.g_fits[i]
        for _ in range(b.cols):  # output (row) side channels of block i
            if gf is None:
                left.append(df.system * inv_beta)
            else:
                left.append(ct.series(df.system * inv_beta, _allpass(gf.poles)))
        for _ in range(b.rows):
            if gf is None:
                right.append(df.inverse)
            else:
                right.append(ct.series(wf.inverse, df.inverse))
    left += [one] * nmeas
    right += [one] * ncont
    ps = ct.series(_diag(right), P, _diag(left))
    if not fit.uses_g:
        return ps
    # correction −B Γ W⁻¹ = −B (Ĝ − Ĝ~) W⁻¹ = (−B Ĝ + X) W⁻¹ on each real channel
    nin, nout = P.ninputs, P.noutputs
    rows, cols, blocks = [], [], []
    for i, b in enumerate(bs.blocks):
        gf = fit.g_fits[i]
        if gf is None:
            continue
        term = ct.series(
            fit.w_fits[i].inverse,
            ct.parallel(-ct.series(_ghat(gf), _allpass(gf.poles)), _mirror_times_allpass(gf)),
        )
        for j in range(b.rows):
            rows.append(bs.out_slices[i].start + j)
            cols.append(bs.in_slices[i].start + j)
            blocks.append(term)
    corr = _diag(blocks)
    # embed: inputs w (col) → outputs z (row), zero elsewhere
    sel_in = np.zeros((len(cols), nin))
    sel_in[np.arange(len(cols)), cols] = 1.0
    sel_out = np.zeros((nout, len(rows)))
    sel_out[rows, np.arange(len(rows))] = 1.0
    a, bb, c, dd = corr.A, corr.B, corr.C, corr.D
    emb = ct.ss(a, bb @ sel_in, sel_out @ c, sel_out @ dd @ sel_in)
    del nz, nw
    return ct.parallel(ps, emb)


def scaled_response(
    omega: np.ndarray, M: np.ndarray, bs: BlockStructure, fit: DGFit
) -> np.ndarray:
    """Peak over ω of the left side of (1) with the fitted scalings (a diagnostic).


    Parameters
    ----------
    omega : ndarray
        Frequencies (rad/s), shape (nw,).
    M : ndarray
        Frequency response stack (nw, n, m).
    bs : BlockStructure
        Block structure.
    fit : DGFit
        Fitted scalings.

    Returns
    -------
    ndarray
        One value per frequency, shape (nw,).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.blocks import BlockStructure
    >>> from muarc.robust.dk.dgk_scaling import dg_analysis, fit_dg
    >>> from muarc.robust.freqresp import freqresp_arrays
    >>> w = np.logspace(-1, 1, 20)
    >>> a, b, c = -np.eye(1), np.array([[1.0, 0.0]]), np.array([[1.0], [0.0]])
    >>> M = freqresp_arrays(a, b, c, np.array([[0, 2.0], [0.5, 0]]), w)
    >>> bs = BlockStructure.from_matlab([[-1, 0], [1, 1]])
    >>> an = dg_analysis(M, bs)
    >>> fit = fit_dg(w, an.d, an.g, bs, np.ones(w.size), float(an.upper.max()))
    >>> r = scaled_response(w, M, bs, fit)
    >>> r.shape, round(float(r.max()), 4)
    ((20,), 1.0028)
    """
    d = np.stack([f(omega) for f in fit.d_fits], axis=1)
    dl, dr = d[:, bs.out_index], d[:, bs.in_index]
    A = dl[:, :, None] * M / dr[:, None, :] / fit.beta
    nw = omega.size
    H = np.zeros((nw, *bs.m_shape), dtype=complex)
    Wd = np.ones((nw, bs.m_shape[1]), dtype=complex)
    for i, b in enumerate(bs.blocks):
        gf = fit.g_fits[i]
        if gf is None:
            continue
        hv = gf.h(omega)
        wv = fit.w_fits[i](omega)
        for j in range(b.rows):
            H[:, bs.out_slices[i].start + j, bs.in_slices[i].start + j] = hv
            Wd[:, bs.in_slices[i].start + j] = wv
    X = (A - 1j * H) / Wd[:, None, :]
    return np.linalg.norm(X, 2, axis=(1, 2))
