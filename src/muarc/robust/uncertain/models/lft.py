"""LFT arithmetic on arrays: the kernel behind uncertain matrices and systems.

An uncertain object is the upper LFT of a realisation ``R`` (a state-space
quadruple with its Δ channels first) with a block-diagonal Δ::

    ẋ = A x + B_w w + B_u u
    z = C_z x + D_zw w + D_zu u          w = Δ z
    y = C_y x + D_yw w + D_yu u

so y = F_u(R, Δ) u (Zhou, Doyle & Glover 1996, §10.1–10.4).  ``nw`` = Σ r_i
(rows of Δ, inputs of R fed by Δ) and ``nz`` = Σ c_i (outputs of R feeding Δ).
Static uncertain matrices have no states.  Every interconnection (series,
parallel, feedback, stacking, named connections) is an :func:`append`
followed by one static :func:`connect`; the Redheffer star product with a
Δ is :func:`close_inputs` (static) or :func:`lower_lft` (dynamic).
:func:`reduce_scalar_channels` removes Δ channels of one repeated scalar that
are uncontrollable or unobservable (a Kalman decomposition with δ in the role
of 1/s; exact because δ I commutes with any change of basis).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.linalg as sla

from muarc.robust.uncertain.errors import (
    IllPosedError,
    UncertainDimensionError,
    UncertainTypeError,
)

__all__ = [
    "Realization",
    "append",
    "close_inputs",
    "connect",
    "ct_realization",
    "freqresp",
    "inverse",
    "lower_lft",
    "permute",
    "reduce_scalar_channels",
    "static_value",
]

_COND_MAX = 1e14
_LOOP_TOL = 1e-9


def _singular_loop(loop_gain: np.ndarray) -> bool:
    """True if I − L is (numerically) singular: an eigenvalue of L at 1.

    The eigenvalue test, unlike a condition number, accepts the large but exactly
    invertible loops of series connections (L nilpotent with large entries).
    """
    if loop_gain.size == 0:
        return False
    lam = np.linalg.eigvals(loop_gain)
    if not np.all(np.isfinite(lam)):
        return True
    return bool(np.any(np.abs(1.0 - lam) <= _LOOP_TOL * np.maximum(1.0, np.abs(lam))))


@dataclass(frozen=True)
class Realization:
    """State-space quadruple with ``nw`` Δ-fed inputs and ``nz`` Δ-feeding outputs first."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    nw: int
    nz: int

    @property
    def nx(self) -> int:
        return self.a.shape[0]

    @property
    def nu(self) -> int:
        return self.b.shape[1] - self.nw

    @property
    def ny(self) -> int:
        return self.c.shape[0] - self.nz

    @property
    def dtype(self):
        return np.result_type(self.a, self.b, self.c, self.d)

    def full(self) -> np.ndarray:
        """[[A, B], [C, D]] as one matrix (rows [x; z; y], columns [x; w; u])."""
        return np.block([[self.a, self.b], [self.c, self.d]])

    @staticmethod
    def from_full(m: np.ndarray, nx: int, nw: int, nz: int) -> Realization:
        m = _tidy(m)
        return Realization(m[:nx, :nx], m[:nx, nx:], m[nx:, :nx], m[nx:, nx:], nw, nz)

    @staticmethod
    def static(d: np.ndarray, nw: int = 0, nz: int = 0) -> Realization:
        d = _tidy(np.atleast_2d(d))
        return Realization(
            np.zeros((0, 0), d.dtype),
            np.zeros((0, d.shape[1]), d.dtype),
            np.zeros((d.shape[0], 0), d.dtype),
            d,
            nw,
            nz,
        )


def _tidy(m: np.ndarray) -> np.ndarray:
    """Drop an imaginary part that is exactly zero (keeps real data real)."""
    m = np.asarray(m)
    if np.iscomplexobj(m) and not np.any(m.imag):
        return np.ascontiguousarray(m.real)
    return m


def append(parts: Sequence[Realization]) -> Realization:
    """Block-diagonal union: states, Δ channels and u/y channels in part order.

    Channel order of the result: inputs [w_1 … w_k, u_1 … u_k], outputs
    [z_1 … z_k, y_1 … y_k].

    Parameters
    ----------
    parts : sequence of Realization
        The parts.

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, append
    >>> r1 = Realization.static(np.array([[0.0, 1.0], [1.0, 2.0]]), nw=1, nz=1)
    >>> r = append([r1, Realization.static(np.array([[3.0]]))])
    >>> (r.nw, r.nz, r.nu, r.ny), r.d.tolist()
    ((1, 1, 2, 2), [[0.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 3.0]])
    """
    dt = np.result_type(*[p.dtype for p in parts])
    a = sla.block_diag(*[p.a for p in parts]).astype(dt) if parts else np.zeros((0, 0))
    nx = [p.nx for p in parts]
    nin = [p.nw for p in parts] + [p.nu for p in parts]
    nout = [p.nz for p in parts] + [p.ny for p in parts]
    k = len(parts)
    ci = np.concatenate([[0], np.cumsum(nin)]).astype(int)
    co = np.concatenate([[0], np.cumsum(nout)]).astype(int)
    cx = np.concatenate([[0], np.cumsum(nx)]).astype(int)
    b = np.zeros((cx[-1], ci[-1]), dt)
    c = np.zeros((co[-1], cx[-1]), dt)
    d = np.zeros((co[-1], ci[-1]), dt)
    for i, p in enumerate(parts):
        xs = slice(cx[i], cx[i + 1])
        ws, us = slice(ci[i], ci[i + 1]), slice(ci[k + i], ci[k + i + 1])
        zs, ys = slice(co[i], co[i + 1]), slice(co[k + i], co[k + i + 1])
        b[xs, ws], b[xs, us] = p.b[:, : p.nw], p.b[:, p.nw :]
        c[zs, xs], c[ys, xs] = p.c[: p.nz], p.c[p.nz :]
        d[zs, ws], d[zs, us] = p.d[: p.nz, : p.nw], p.d[: p.nz, p.nw :]
        d[ys, ws], d[ys, us] = p.d[p.nz :, : p.nw], p.d[p.nz :, p.nw :]
    return Realization(a, b, c, d, sum(p.nw for p in parts), sum(p.nz for p in parts))


def connect(
    r: Realization, Q: np.ndarray, R: np.ndarray, S: np.ndarray, T: np.ndarray
) -> Realization:
    """Close u = Q y + R v and take y_ext = S y + T v (v the new inputs).

    Raises
    ------
    IllPosedError
        If the algebraic loop ``I − Q D_yu`` is singular.

    Parameters
    ----------
    r : Realization
        The realisation.
    Q, R, S, T : ndarray
        Interconnection matrices.

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, connect
    >>> one, zero = np.eye(1), np.zeros((1, 1))
    >>> connect(Realization.static(2.0 * one), zero, one, one, zero).d.tolist()  # u = v, y_ext = y
    [[2.0]]
    """
    nw, nz = r.nw, r.nz
    A = r.a
    Bw, Bu = r.b[:, :nw], r.b[:, nw:]
    Cz, Cy = r.c[:nz], r.c[nz:]
    Dzw, Dzu, Dyw, Dyu = r.d[:nz, :nw], r.d[:nz, nw:], r.d[nz:, :nw], r.d[nz:, nw:]
    nu = Bu.shape[1]
    loop = np.eye(nu) - Q @ Dyu
    if _singular_loop(Q @ Dyu):
        raise IllPosedError("ill-posed interconnection: the algebraic loop I − Q·D is singular")
    F = np.linalg.inv(loop) if nu else np.zeros((0, 0))
    Ux, Uw, Uv = F @ Q @ Cy, F @ Q @ Dyw, F @ R
    a = A + Bu @ Ux
    b = np.hstack([Bw + Bu @ Uw, Bu @ Uv])
    cy = Cy + Dyu @ Ux
    dyw, dyv = Dyw + Dyu @ Uw, Dyu @ Uv
    c = np.vstack([Cz + Dzu @ Ux, S @ cy])
    d = np.block([[Dzw + Dzu @ Uw, Dzu @ Uv], [S @ dyw, S @ dyv + T]])
    return Realization(_tidy(a), _tidy(b), _tidy(c), _tidy(d), nw, nz)


def permute(r: Realization, w_perm: np.ndarray, z_perm: np.ndarray) -> Realization:
    """Reorder the Δ channels: new w_k = old w[w_perm[k]], new z_k = old z[z_perm[k]].

    Parameters
    ----------
    r : Realization
        The realisation.
    w_perm, z_perm : ndarray of int
        Permutations of the Δ inputs and outputs.

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, permute
    >>> r = Realization.static(np.array([[1.0, 2.0], [3.0, 4.0]]), nw=2, nz=2)
    >>> permute(r, np.array([1, 0]), np.array([0, 1])).d.tolist()
    [[2.0, 1.0], [4.0, 3.0]]
    """
    nw, nz = r.nw, r.nz
    cols = np.concatenate([np.asarray(w_perm, int), np.arange(nw, r.b.shape[1])])
    rows = np.concatenate([np.asarray(z_perm, int), np.arange(nz, r.c.shape[0])])
    return Realization(r.a, r.b[:, cols], r.c[rows], r.d[np.ix_(rows, cols)], nw, nz)


def select(r: Realization, rows: np.ndarray, cols: np.ndarray) -> Realization:
    """Keep the outputs ``rows`` and inputs ``cols`` of y = F_u(R, Δ) u."""
    ri = np.concatenate([np.arange(r.nz), r.nz + np.asarray(rows, int)])
    ci = np.concatenate([np.arange(r.nw), r.nw + np.asarray(cols, int)])
    return Realization(r.a, r.b[:, ci], r.c[ri], r.d[np.ix_(ri, ci)], r.nw, r.nz)


def close_inputs(r: Realization, w_idx: np.ndarray, z_idx: np.ndarray, K: np.ndarray):
    """Substitute the static w[w_idx] = K z[z_idx]; the other Δ channels stay open.

    Raises
    ------
    IllPosedError
        If ``I − D_zw[z_idx, w_idx] K`` is singular (the LFT is not defined there).

    Parameters
    ----------
    r : Realization
        The realisation.
    w_idx, z_idx : ndarray of int
        Δ inputs and outputs that are closed.
    K : ndarray
        Static gain (len(w_idx) x len(z_idx)).

    Returns
    -------
    Realization
        With the remaining Δ channels.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, close_inputs
    >>> r = Realization.static(np.array([[0.0, 1.0], [1.0, 2.0]]), nw=1, nz=1)  # z = u, y = w + 2u
    >>> c = close_inputs(r, np.array([0]), np.array([0]), np.array([[0.5]]))
    >>> c.nw, c.d.tolist()
    (0, [[2.5]])
    """
    nw, nz = r.nw, r.nz
    w_idx, z_idx = np.asarray(w_idx, int), np.asarray(z_idx, int)
    wk = np.setdiff1d(np.arange(nw), w_idx)
    zk = np.setdiff1d(np.arange(nz), z_idx)
    ncol, nrow = r.b.shape[1], r.c.shape[0]
    keep_c = np.concatenate([wk, np.arange(nw, ncol)])
    keep_r = np.concatenate([zk, np.arange(nz, nrow)])
    # treat [x; kept outputs] / [x; kept inputs] as a plant and close the selected loop
    m = r.full()
    nx = r.nx
    rows_keep = np.concatenate([np.arange(nx), nx + keep_r])
    cols_keep = np.concatenate([np.arange(nx), nx + keep_c])
    M11 = m[np.ix_(rows_keep, cols_keep)]
    M12 = m[np.ix_(rows_keep, nx + w_idx)]
    M21 = m[np.ix_(nx + z_idx, cols_keep)]
    M22 = m[np.ix_(nx + z_idx, nx + w_idx)]
    K = np.asarray(K)
    loop = np.eye(len(z_idx)) - M22 @ K
    if _singular_loop(M22 @ K):
        raise IllPosedError("ill-posed substitution: I − M·Δ is singular for these values")
    full = M11 + M12 @ K @ np.linalg.solve(loop, M21)
    return Realization.from_full(full, nx, len(wk), len(zk))


def lower_lft(r: Realization, w_idx, z_idx, k: Realization) -> Realization:
    """Close w[w_idx] = K z[z_idx] with a dynamic K (states appended after R's).

    Parameters
    ----------
    r : Realization
        The realisation.
    w_idx, z_idx : sequence of int
        Channels closed by ``k``.
    k : Realization
        The dynamic gain.

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, lower_lft
    >>> r = Realization.static(np.array([[0.0, 1.0], [1.0, 2.0]]), nw=1, nz=1)
    >>> lower_lft(r, [0], [0], Realization.static(np.array([[0.5]]))).d.tolist()
    [[2.5]]
    """
    w_idx, z_idx = np.asarray(w_idx, int), np.asarray(z_idx, int)
    nw, nz = r.nw, r.nz
    wk = np.setdiff1d(np.arange(nw), w_idx)
    zk = np.setdiff1d(np.arange(nz), z_idx)
    # move the closed channels into the u/y part, then connect with K appended
    cols = np.concatenate([wk, np.arange(nw, r.b.shape[1]), w_idx])
    rows = np.concatenate([zk, np.arange(nz, r.c.shape[0]), z_idx])
    rr = Realization(r.a, r.b[:, cols], r.c[rows], r.d[np.ix_(rows, cols)], len(wk), len(zk))
    both = append([rr, Realization(k.a, k.b, k.c, k.d, 0, 0)])
    nu0, ny0 = rr.nu - len(w_idx), rr.ny - len(z_idx)
    kin, kout = k.b.shape[1], k.c.shape[0]
    if (kin, kout) != (len(z_idx), len(w_idx)):
        raise UncertainDimensionError(
            f"substituted system must be {len(w_idx)}x{len(z_idx)}, found {kout}x{kin}"
        )
    nuall, nyall = rr.nu + kin, rr.ny + kout
    Q = np.zeros((nuall, nyall))
    # plant's closed inputs (last len(w_idx) of rr.u) <- K outputs; K inputs <- plant's z_idx
    Q[nu0 : rr.nu, rr.ny :] = np.eye(kout)
    Q[rr.nu :, ny0 : rr.ny] = np.eye(kin)
    R = np.zeros((nuall, nu0))
    R[:nu0] = np.eye(nu0)
    S = np.zeros((ny0, nyall))
    S[:, :ny0] = np.eye(ny0)
    return connect(both, Q, R, S, np.zeros((ny0, nu0)))


def inverse(r: Realization) -> Realization:
    """Realisation of the inverse map u = F_u(R, Δ)⁻¹ y (needs a nonsingular D_yu).

    With D_yu invertible, y = C_y x + D_yw w + D_yu u gives
    u = D_yu⁻¹ (y − C_y x − D_yw w); substitute into the state and z equations.

    Parameters
    ----------
    r : Realization
        The realisation (square u/y part).

    Returns
    -------
    Realization

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, inverse
    >>> inverse(Realization.static(np.array([[4.0]]))).d.tolist()
    [[0.25]]
    """
    nw, nz = r.nw, r.nz
    Bw, Bu = r.b[:, :nw], r.b[:, nw:]
    Cz, Cy = r.c[:nz], r.c[nz:]
    Dzw, Dzu, Dyw, Dyu = r.d[:nz, :nw], r.d[:nz, nw:], r.d[nz:, :nw], r.d[nz:, nw:]
    if Dyu.shape[0] != Dyu.shape[1]:
        raise UncertainDimensionError(f"inverse needs a square object, found {Dyu.shape}")
    if np.linalg.cond(Dyu) > _COND_MAX:
        raise IllPosedError(
            "inverse: the nominal feedthrough is singular (the divisor is 0 at its nominal)"
        )
    Di = np.linalg.inv(Dyu)
    a = r.a - Bu @ Di @ Cy
    b = np.hstack([Bw - Bu @ Di @ Dyw, Bu @ Di])
    c = np.vstack([Cz - Dzu @ Di @ Cy, -Di @ Cy])
    d = np.block([[Dzw - Dzu @ Di @ Dyw, Dzu @ Di], [-Di @ Dyw, Di]])
    return Realization(_tidy(a), _tidy(b), _tidy(c), _tidy(d), nw, nz)


def static_value(r: Realization, delta: np.ndarray) -> np.ndarray:
    """F_u(D, Δ) for a static realisation and a full (nw × nz) Δ matrix.

    Parameters
    ----------
    r : Realization
        Static realisation (no states).
    delta : ndarray
        Δ (nw x nz).

    Returns
    -------
    ndarray

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, static_value
    >>> r = Realization.static(np.array([[0.0, 1.0], [1.0, 2.0]]), nw=1, nz=1)  # z = u, y = w + 2u
    >>> static_value(r, np.array([[0.5]])).tolist()
    [[2.5]]
    """
    d = r.d
    nw, nz = r.nw, r.nz
    if nw == 0 and nz == 0:
        return d
    M11, M12, M21, M22 = d[:nz, :nw], d[:nz, nw:], d[nz:, :nw], d[nz:, nw:]
    loop = np.eye(nz) - M11 @ delta
    if _singular_loop(M11 @ delta):
        raise IllPosedError("ill-posed substitution: I − M·Δ is singular for these values")
    return M22 + M21 @ delta @ np.linalg.solve(loop, M12)


def freqresp(a, b, c, d, omega: np.ndarray) -> np.ndarray:
    """(nw, p, m) complex response C (jωI − A)⁻¹ B + D; ω = inf gives D.

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices.
    omega : ndarray
        Frequencies (rad/s).

    Returns
    -------
    ndarray

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import freqresp
    >>> one = np.eye(1)
    >>> freqresp(-one, one, one, 0 * one, np.array([0.0, 1.0, np.inf])).ravel().tolist()
    [(1+0j), (0.5-0.5j), 0j]
    """
    omega = np.asarray(omega, dtype=float)
    n = a.shape[0]
    out = np.empty((omega.size, c.shape[0], b.shape[1]), dtype=complex)
    if n == 0:
        out[:] = d
        return out
    fin = np.isfinite(omega)
    out[~fin] = d
    if np.any(fin):
        # Hessenberg form once; one shifted solve per frequency
        h, q = sla.hessenberg(a, calc_q=True)
        bq, cq = q.conj().T @ b, c @ q
        for k in np.flatnonzero(fin):
            out[k] = cq @ np.linalg.solve(1j * omega[k] * np.eye(n) - h, bq) + d
    return out


def _orth_krylov(A: np.ndarray, B: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of the smallest A-invariant subspace containing range(B)."""
    n = A.shape[0]
    if B.size == 0 or n == 0:
        return np.zeros((n, 0), A.dtype)
    u, s, _ = np.linalg.svd(B, full_matrices=False)
    V = u[:, s > tol]
    while V.shape[1] < n:
        W = A @ V
        W = W - V @ (V.conj().T @ W)
        W = W - V @ (V.conj().T @ W)
        if W.size == 0:
            break
        u, s, _ = np.linalg.svd(W, full_matrices=False)
        new = u[:, s > tol]
        if new.shape[1] == 0:
            break
        V = np.linalg.qr(np.hstack([V, new]))[0]
    return V


def _unit_columns(B: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """Columns of B scaled to unit norm; columns below 1e-12·ref (round-off) dropped."""
    n = np.linalg.norm(B, axis=0)
    ref = n if ref is None else ref
    keep = (n > 0) & (n > 1e-12 * ref)
    return B[:, keep] / n[keep]


def reduce_scalar_channels(
    r: Realization, w_idx: np.ndarray, z_idx: np.ndarray, rtol: float = 1e-11
) -> tuple[Realization, int]:
    """Remove uncontrollable/unobservable channels of one repeated scalar δ·I_k.

    ``w_idx``/``z_idx`` (same length k) are the channels of the block; the
    block is regarded as a 1-D system in δ with "A" = D[z_idx, w_idx] and all
    other rows/columns of [[A, B], [C, D]] (states and other Δ channels
    included) as its outputs/inputs.  Returns the reduced realisation with the
    block's channels moved to the end of the Δ channels and its new size.

    Examples
    --------
    The second channel of δ·I_2 neither feeds nor sees anything:

    >>> import numpy as np
    >>> from muarc.robust.uncertain.models.lft import Realization, reduce_scalar_channels
    >>> d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    >>> red, removed = reduce_scalar_channels(Realization.static(d, nw=2, nz=2), np.arange(2),
    ...                                       np.arange(2))
    >>> removed, red.nw, red.nz
    (1, 1, 1)
    """
    m = r.full()
    nx = r.nx
    w_idx, z_idx = np.asarray(w_idx, int), np.asarray(z_idx, int)
    k = len(w_idx)
    cb = nx + w_idx
    rb = nx + z_idx
    co = np.setdiff1d(np.arange(m.shape[1]), cb)
    ro = np.setdiff1d(np.arange(m.shape[0]), rb)
    Ab, Bb, Cb, Do = m[np.ix_(rb, cb)], m[np.ix_(rb, co)], m[np.ix_(ro, cb)], m[np.ix_(ro, co)]
    # rank decisions on scaled data: the controllable subspace does not change when
    # the columns of B_b (other inputs) are scaled, nor the observable one with rows of C_b
    tol = rtol * max(1.0, float(np.linalg.norm(Ab, 2)) if Ab.size else 1.0)
    V = _orth_krylov(Ab, _unit_columns(Bb), tol)  # controllable subspace
    A1, B1, C1 = V.conj().T @ Ab @ V, V.conj().T @ Bb, Cb @ V
    # C1 = Cb V may carry round-off where Cb's rows cancel on the subspace: compare
    # each row of C1 with the same row of Cb
    W = _orth_krylov(A1.conj().T, _unit_columns(C1.conj().T, np.linalg.norm(Cb, axis=1)), tol)
    A2, B2, C2 = W.conj().T @ A1 @ W, W.conj().T @ B1, C1 @ W
    k2 = A2.shape[0]
    # reassemble with the block's channels last among the Δ channels
    n_other_w = r.nw - k
    n_other_z = r.nz - k
    # co = [x, other w, u] in original order; ro = [x, other z, y]
    co_x, co_w, co_u = nx, n_other_w, len(co) - nx - n_other_w
    ro_x, ro_z, ro_y = nx, n_other_z, len(ro) - nx - n_other_z
    cols = [slice(0, co_x), slice(co_x, co_x + co_w), slice(co_x + co_w, co_x + co_w + co_u)]
    rows = [slice(0, ro_x), slice(ro_x, ro_x + ro_z), slice(ro_x + ro_z, ro_x + ro_z + ro_y)]

    def blockcols(M_o, M_b):  # columns ordered [x, other w, block w, u]
        return np.hstack([M_o[:, cols[0]], M_o[:, cols[1]], M_b, M_o[:, cols[2]]])

    top_o = Do[rows[0]], C2[rows[0]]
    mid_o = Do[rows[1]], C2[rows[1]]
    bot_o = Do[rows[2]], C2[rows[2]]
    full = np.vstack(
        [
            blockcols(*top_o),
            blockcols(*mid_o),
            blockcols(B2, A2),
            blockcols(*bot_o),
        ]
    )
    return Realization.from_full(full, nx, n_other_w + k2, n_other_z + k2), k2


def ct_realization(sys: ct.StateSpace | ct.TransferFunction) -> Realization:
    """Realisation (no Δ channels) of a continuous-time python-control system.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.uncertain.models.lft import ct_realization
    >>> r = ct_realization(ct.tf([1.0], [1.0, 2.0]))
    >>> r.nx, r.nw, float(r.a[0, 0])
    (1, 0, -2.0)
    """
    if isinstance(sys, ct.TransferFunction):
        sys = ct.tf2ss(sys)
    if not sys.isctime():
        raise UncertainTypeError(
            f"expected a continuous-time system, found sampling time dt={sys.dt}"
        )
    n, m, p = sys.nstates, sys.ninputs, sys.noutputs
    a = np.asarray(sys.A).reshape(n, n)
    b = np.asarray(sys.B).reshape(n, m)
    c = np.asarray(sys.C).reshape(p, n)
    d = np.asarray(sys.D).reshape(p, m)
    return Realization(a, b, c, d, 0, 0)
