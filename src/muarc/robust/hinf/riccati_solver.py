"""Fixed-gamma H-infinity kernels (numpy in, numpy out).

Two-Riccati existence test and central controller of Glover & Doyle (1988) /
Doyle, Glover, Khargonekar & Francis (1989) in the general-D11 form of Zhou,
Doyle & Glover, *Robust and Optimal Control* (1996), Thm. 17.1 / sec. 17.2,
after scaling D12 -> [0; I] and D21 -> [0 I] with orthogonal transformations
of w, z and invertible ones of u, y (undone on K); SLICOT SB10FD as the
alternative fixed-gamma solver.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from muarc.robust.errors import HinfAssumptionError
from muarc.robust.genplant import lft_lower_arrays
from muarc.robust.hinf.prep import balance_states, jw_rank_drop, shift_jw_poles
from muarc.robust.hinf.riccati import ric_stable

__all__ = [
    "HinfProblem",
    "prepare_problem",
    "regularity_defects",
    "riccati_controller",
    "riccati_test",
    "slycot_solve",
]

_RANK_TOL = 1e-10


@dataclass
class HinfProblem:
    """A regular H-inf problem in normalised coordinates (D12 = [0; I], D21 = [0 I])."""

    a: np.ndarray
    b1: np.ndarray
    b2: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    d11: np.ndarray
    nw: int
    nz: int
    nu: int
    ny: int
    ru: np.ndarray  # u = ru @ u~
    ry: np.ndarray  # y~ = ry @ y
    d22: np.ndarray
    parrott: float
    raw: tuple  # balanced + shifted plant (A, B, C, D) in original channel coordinates
    shift: float
    shifted: tuple

    @cached_property
    def hamiltonian_parts(self) -> dict[str, np.ndarray]:
        """The parts of the H_inf / J_inf Hamiltonians (ZDG sec. 17.2) that do not depend
        on gamma, formed on first use: ``H = h0 - h_lhs R^-1 h_rhs`` with
        ``R = r0 - gamma^2 [I 0; 0 0]``, and likewise ``J`` with ``rt0``."""
        a, b1, b2, c1, c2, d11 = self.a, self.b1, self.b2, self.c1, self.c2, self.d11
        nw, nz, nu, ny, n = self.nw, self.nz, self.nu, self.ny, self.a.shape[0]
        b = np.hstack([b1, b2])
        c = np.vstack([c1, c2])
        d12 = np.vstack([np.zeros((nz - nu, nu)), np.eye(nu)])
        d21 = np.hstack([np.zeros((ny, nw - ny)), np.eye(ny)])
        d1_ = np.hstack([d11, d12])
        d_1 = np.vstack([d11, d21])
        return {
            "b": b,
            "c": c,
            "d1_": d1_,
            "d_1": d_1,
            "r0": d1_.T @ d1_,
            "rt0": d_1 @ d_1.T,
            "eye_w": np.eye(nw),
            "eye_z": np.eye(nz),
            "h0": np.block([[a, np.zeros((n, n))], [-c1.T @ c1, -a.T]]),
            "h_lhs": np.vstack([b, -c1.T @ d1_]),
            "h_rhs": np.hstack([d1_.T @ c1, b.T]),
            "j0": np.block([[a.T, np.zeros((n, n))], [-b1 @ b1.T, -a]]),
            "j_lhs": np.vstack([c.T, -b1 @ d_1.T]),
            "j_rhs": np.hstack([d_1 @ b1.T, c]),
        }


def _normalisers(d, nw, nz, nu, ny):
    """SVD-based D12 / D21 normalisation, or the rank defects found."""
    d12, d21 = d[:nz, nw:], d[nz:, :nw]
    defects = []
    u12, s12, vt12 = np.linalg.svd(d12)
    if nz < nu or s12.size < nu or s12.min() <= _RANK_TOL * max(s12.max(), 1e-300):
        defects.append(
            HinfAssumptionError(
                f"D12 ({nz}x{nu}) must have full column rank {nu}; singular values {s12}",
                assumption="rank_D12",
            )
        )
    u21, s21, vt21 = np.linalg.svd(d21)
    if nw < ny or s21.size < ny or s21.min() <= _RANK_TOL * max(s21.max(), 1e-300):
        defects.append(
            HinfAssumptionError(
                f"D21 ({ny}x{nw}) must have full row rank {ny}; singular values {s21}",
                assumption="rank_D21",
            )
        )
    if defects:
        return None, defects
    tz = np.hstack([u12[:, nu:], u12[:, :nu]])
    ru = vt12.T / s12[None, :]
    v21 = vt21.T
    tw = np.hstack([v21[:, ny:], v21[:, :ny]])
    ry = (u21 / s21[None, :]).T
    return (tz, ru, tw, ry), []


def _normalise(a, b, c, d, ny, nu):
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    tr, defects = _normalisers(d, nw, nz, nu, ny)
    if defects:
        return None, defects
    tz, ru, tw, ry = tr
    b1, b2 = b[:, :nw] @ tw, b[:, nw:] @ ru
    c1, c2 = tz.T @ c[:nz], ry @ c[nz:]
    d11 = tz.T @ d[:nz, :nw] @ tw
    return (b1, b2, c1, c2, d11, ru, ry), []


def _jw_zero_defects(a, b1, b2, c1, c2, nw, nz, nu, ny):
    """Imaginary-axis zeros of P12 / P21 of a normalised plant (ZDG sec. 17.1, A3/A4)."""
    defects = []
    lam = jw_rank_drop(a - b2 @ c1[nz - nu :], c1[: nz - nu], "left")
    if lam is not None:
        defects.append(
            HinfAssumptionError(
                "P12 must have no imaginary-axis zeros ([A - jwI, B2; C1, D12] full column "
                f"rank); rank drops at w = {abs(lam.imag):.6g} rad/s",
                assumption="jw_zero_P12",
                frequency=abs(lam.imag),
            )
        )
    lam = jw_rank_drop(a - b1[:, nw - ny :] @ c2, b1[:, : nw - ny], "right")
    if lam is not None:
        defects.append(
            HinfAssumptionError(
                "P21 must have no imaginary-axis zeros ([A - jwI, B1; C2, D21] full row rank);"
                f" rank drops at w = {abs(lam.imag):.6g} rad/s",
                assumption="jw_zero_P21",
                frequency=abs(lam.imag),
            )
        )
    return defects


def regularity_defects(a, b, c, d, ny, nu, balance=True) -> list[HinfAssumptionError]:
    """Every violated regularity assumption (rank D12, rank D21, jw zeros of P12 / P21).

    Parameters
    ----------
    a, b, c, d : ndarray
        State-space matrices of the plant.
    ny, nu : int
        Number of measurements and controls.
    balance : bool
        Balance the states before the imaginary-axis tests.

    Returns
    -------
    list of HinfAssumptionError
        Empty for a regular problem.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import regularity_defects
    >>> P = ss_arrays(ct.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 0], [0, 0]]))
    >>> [e.assumption for e in regularity_defects(*P, 1, 1)]
    ['rank_D12', 'rank_D21']
    """
    if balance:
        a, b, c = balance_states(a, b, c)
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    parts, defects = _normalise(a, b, c, d, ny, nu)
    if defects:
        return defects
    b1, b2, c1, c2 = parts[:4]
    return _jw_zero_defects(a, b1, b2, c1, c2, nw, nz, nu, ny)


def prepare_problem(arrays, ny, nu, shift, balance, check_jw=True) -> HinfProblem:
    """Balanced, jw-shifted, normalised problem; raises the first regularity defect.

    ``check_jw=False`` skips the (tolerance-based) imaginary-axis-zero tests, for
    an attempt on a nearly singular problem.

    Parameters
    ----------
    arrays : tuple of ndarray
        ``(A, B, C, D)`` of a regular plant.
    ny, nu : int
        Number of measurements and controls.
    shift : float or None
        Imaginary-axis pole shift (None: default).
    balance : bool
        Balance the states first.
    check_jw : bool
        Test for imaginary-axis zeros of P12 / P21.

    Returns
    -------
    HinfProblem

    Raises
    ------
    HinfAssumptionError
        The first violated regularity assumption.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import prepare_problem
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> pr = prepare_problem(ss_arrays(P), 1, 1, 0.0, True)
    >>> pr.nw, pr.nz, pr.nu, pr.ny
    (2, 2, 1, 1)
    """
    a, b, c, d = arrays
    nw, nz = b.shape[1] - nu, c.shape[0] - ny
    if balance:
        a, b, c = balance_states(a, b, c)
    parts, defects = _normalise(a, b, c, d, ny, nu)
    if not defects and check_jw:
        # jw zeros of P12 / P21 are a property of the plant: test the unshifted A (on the
        # shifted A an integrator moved to -eps with eps tiny would look like a jw zero)
        defects = _jw_zero_defects(a, *parts[:4], nw, nz, nu, ny)
    if defects:
        raise defects[0]
    b1, b2, c1, c2, d11, ru, ry = parts
    a_s, eps, shifted = shift_jw_poles(a, shift)
    p1 = d11[: nz - nu, :]  # [D1111 D1112]
    p2 = d11[:, : nw - ny]  # [D1111; D1121]
    parrott = max(
        np.linalg.norm(p1, 2) if p1.size else 0.0, np.linalg.norm(p2, 2) if p2.size else 0.0
    )
    raw = (a_s, b, c, d)
    return HinfProblem(
        a_s, b1, b2, c1, c2, d11, nw, nz, nu, ny, ru, ry, d[nz:, nw:].copy(), float(parrott),
        raw, eps, shifted,
    )  # fmt: skip


def riccati_test(pr: HinfProblem, g: float):
    """Glover-Doyle existence test at gamma = g; returns (ok, reason, data).

    Parameters
    ----------
    pr : HinfProblem
        Prepared problem (:func:`prepare_problem`).
    g : float
        Level gamma.

    Returns
    -------
    ok : bool
    reason : str
        Why the test failed ("" if ok).
    data : dict
        Riccati solutions for :func:`riccati_controller`.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import prepare_problem, riccati_test
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> pr = prepare_problem(ss_arrays(P), 1, 1, 0.0, True)
    >>> riccati_test(pr, 3.0)[0], riccati_test(pr, 2.0)[0]  # optimum 1 + sqrt(3)
    (True, False)
    """
    if g <= pr.parrott * (1.0 + 1e-12):
        return False, "gamma <= Parrott bound of D11", None
    fx = pr.hamiltonian_parts
    nw, nz, n = pr.nw, pr.nz, pr.a.shape[0]
    g2 = g * g
    r = fx["r0"].copy()
    r[:nw, :nw] -= g2 * fx["eye_w"]
    rt = fx["rt0"].copy()
    rt[:nz, :nz] -= g2 * fx["eye_z"]
    # ZDG sec. 17.2: H_inf and J_inf Hamiltonians with D11 != 0
    h = fx["h0"] - fx["h_lhs"] @ np.linalg.solve(r, fx["h_rhs"])
    j = fx["j0"] - fx["j_lhs"] @ np.linalg.solve(rt, fx["j_rhs"])
    out = {}
    for name, ham in (("X", h), ("Y", j)):
        rr = ric_stable(ham)
        if not rr.ok:
            return False, f"{name}-Riccati: " + rr.reason, None
        if not rr.psd:
            return False, f"{name} not positive semidefinite (margin {rr.psd_margin:.3g})", None
        out[name] = rr.X
    x, y = out["X"], out["Y"]
    rho = float(np.max(np.abs(np.linalg.eigvals(x @ y)))) if n else 0.0
    if rho >= g2 * (1.0 - 1e-9):
        return False, f"rho(XY) = {rho:.6g} >= gamma^2 = {g2:.6g}", None
    dat = {"x": x, "y": y, "r": r, "rt": rt, "d1_": fx["d1_"], "d_1": fx["d_1"], "rho": rho}
    return True, "", dat


def riccati_controller(pr: HinfProblem, g: float, dat) -> tuple:
    """Central controller (ZDG Thm. 17.1 with Q = 0), original u/y coordinates.

    Parameters
    ----------
    pr : HinfProblem
        Prepared problem (:func:`prepare_problem`).
    g : float
        Level gamma, feasible by :func:`riccati_test`.
    dat : dict
        The data returned by :func:`riccati_test` at ``g``.

    Returns
    -------
    tuple of ndarray
        ``(A, B, C, D)`` of the controller, ``u = K y``.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import (
    ...     prepare_problem, riccati_controller, riccati_test)
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> pr = prepare_problem(ss_arrays(P), 1, 1, 0.0, True)
    >>> ok, why, dat = riccati_test(pr, 3.0)
    >>> [round(float(m[0, 0]), 4) for m in riccati_controller(pr, 3.0, dat)]
    [-14.2655, 12.8912, -2.6712, 0.0]
    """
    a, b1, b2, c1, c2, d11 = pr.a, pr.b1, pr.b2, pr.c1, pr.c2, pr.d11
    nw, nz, nu, ny, n = pr.nw, pr.nz, pr.nu, pr.ny, pr.a.shape[0]
    x, y = dat["x"], dat["y"]
    fx = pr.hamiltonian_parts
    b, c = fx["b"], fx["c"]
    f = -np.linalg.solve(dat["r"], dat["d1_"].T @ c1 + b.T @ x)
    lt = -np.linalg.solve(dat["rt"].T, (b1 @ dat["d_1"].T + y @ c.T).T)  # L^T
    l_ = lt.T
    f12, f2 = f[nw - ny : nw], f[nw:]
    l12, l2 = l_[:, nz - nu : nz], l_[:, nz:]
    d1111 = d11[: nz - nu, : nw - ny]
    d1112 = d11[: nz - nu, nw - ny :]
    d1121 = d11[nz - nu :, : nw - ny]
    d1122 = d11[nz - nu :, nw - ny :]
    g2 = g * g
    if d1111.size:
        dh11 = (
            -d1121 @ d1111.T @ np.linalg.solve(g2 * np.eye(nz - nu) - d1111 @ d1111.T, d1112)
            - d1122
        )
    else:
        dh11 = -d1122
    zm = np.eye(n) - (y @ x) / g2
    zb = np.linalg.solve(zm, np.hstack([l2, b2 + l12]))
    zl2, zb2 = zb[:, :ny], zb[:, ny:]
    bh1 = -zl2 + zb2 @ dh11
    ch1 = f2 - dh11 @ (c2 + f12)
    ah = a + b @ f - bh1 @ (c2 + f12)
    # undo the u/y scaling: u = ru u~, y~ = ry y
    ak, bk, ck, dk = ah, bh1 @ pr.ry, pr.ru @ ch1, pr.ru @ dh11 @ pr.ry
    return undo_d22(ak, bk, ck, dk, pr.d22)


def undo_d22(ak, bk, ck, dk, d22):
    """K = K~ (I + D22 K~)^{-1}: controller for the plant with its D22 restored."""
    if not np.any(d22):
        return ak, bk, ck, dk
    m = np.linalg.inv(np.eye(dk.shape[0]) + dk @ d22)
    return ak - bk @ d22 @ m @ ck, bk - bk @ d22 @ m @ dk, m @ ck, m @ dk


def slycot_solve(pr: HinfProblem, g: float):
    """SLICOT SB10FD controller at gamma = g on the balanced, shifted plant.

    Returns ``(ok, reason, (ak, bk, ck, dk))``; ``ok`` needs the SB10FD
    controller to stabilise the plant it was computed for.

    Parameters
    ----------
    pr : HinfProblem
        Prepared problem (:func:`prepare_problem`).
    g : float
        Level gamma.

    Examples
    --------
    >>> import control as ct
    >>> from muarc.robust.genplant import ss_arrays
    >>> from muarc.robust.hinf.riccati_solver import prepare_problem, slycot_solve
    >>> P = ct.ss([[1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    >>> ok, why, kk = slycot_solve(prepare_problem(ss_arrays(P), 1, 1, 0.0, True), 3.0)
    >>> ok, kk[0].shape
    (True, (1, 1))
    """
    from slycot import sb10fd

    a, b, c, d = pr.raw
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    try:
        ak, bk, ck, dk, _ = sb10fd(n, m, p, pr.nu, pr.ny, g, a, b, c, d)
    except Exception as exc:  # slycot raises SlycotArithmeticError / SlycotParameterError
        return False, f"SB10FD: {str(exc).strip().splitlines()[-1][:120]}", None
    kk = (ak, bk, ck, dk)
    if not all(np.all(np.isfinite(m_)) for m_ in kk):
        return False, "SB10FD returned a non-finite controller", None
    acl = lft_lower_arrays(pr.raw, kk, pr.ny, pr.nu)[0]
    if acl.size and np.max(np.linalg.eigvals(acl).real) >= 0:
        return False, "SB10FD controller does not stabilise", None
    return True, "", kk
