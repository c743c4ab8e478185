"""LMI H-infinity output-feedback synthesis (optional extra ``muarc[lmi]``, cvxpy).

Reference method for the Riccati solver, and the route for *singular* problems
(``D12`` without full column rank, ``D21`` without full row rank), which the
two-Riccati formulas cannot treat.

Step 1 -- optimal level.  Gahinet & Apkarian (1994), "A linear matrix
inequality approach to H-infinity control", Int. J. Robust Nonlinear Control
4:421-448, Thm. 4.3 (projection/elimination lemma, their Lemma 3.1): with
``D22 = 0`` there is a controller of order ``n`` with ``||Fl(P, K)||_inf < g``
iff symmetric ``R, S`` exist with::

    [N12 0]' [A R + R A'  R C1'  B1 ] [N12 0]
    [0   I]  [C1 R        -g I   D11] [0   I]  < 0,    N12 = basis of ker [B2' D12'],
             [B1'         D11'   -g I]

    [N21 0]' [A' S + S A  S B1   C1'] [N21 0]
    [0   I]  [B1' S       -g I   D11'] [0   I]  < 0,   N21 = basis of ker [C2 D21],
             [C1          D11    -g I]

    [R I; I S] >= 0.

All three are affine in ``(R, S, g)``, so ``g`` is minimised directly (one SDP).

Step 2 -- the controller, at ``g1 = g_opt (1 + backoff)`` with backoff tried in
``2e-4, 1e-3, 1e-2, ...`` until a controller is verified.  GA94 sec. 4.2: factor
``I - R S = M N'`` (SVD, balanced factors), so that ``X_cl = [S N; N' *]``
solves ``X_cl Pi1 = Pi2`` with ``Pi1 = [R I; M' 0]``, ``Pi2 = [I S; 0 N']``.
The bounded-real ("basic") LMI of the closed loop, multiplied by
``diag(Pi1, I, I)`` on the right and its transpose on the left::

    [ He(Pi2' Acl Pi1)  Pi2' Bcl   Pi1' Ccl' ]
    [ *                 -g I       Dcl'      ]  < 0,     Pi1' X_cl Pi1 = [R I; I S],
    [ *                 *          -g I      ]

is affine in the linearising variables ``(Ah, Bh, Ch, Dh)`` of Scherer, Gahinet
& Chilali (1997), IEEE TAC 42(7), sec. IV, jointly with ``(R, S)``; ``Omega =
[AK BK; CK DK]`` follows by solves with ``M`` and ``N`` (GA94 eq. (4.3)-(4.6)).

(a) joint solve at ``g1``: smallest ``||(Ah, Bh, Ch, Dh)||`` with
    ``[R I; I S] >= tau I`` (tau = 1e-2, 1e-3, 1e-4); near-optimal controllers of
    singular problems have large gains, this keeps them as small as ``g1`` allows;
(b) fallback: analytic centre of the projected LMIs at ``g1`` (log-det barrier,
    ``R, S`` bounded by 3x the step-1 solution), then ``g`` minimised over the
    controller variables with that ``(R, S)`` fixed (hat variables, then
    ``Omega`` itself).

Every candidate is verified on the scaled plant (closed loop stable, SLICOT
AB13DD norm within ``g (1 + 1e-3)``); the best verified one is returned and its
level is ``gamma_k``.

Scaling (before step 1): states balanced (SLICOT TB01ID), time rescaled by the
geometric mean of the extreme |eigenvalues| of A (``s = w0 s~``),
controls/measurements normalised (columns of ``[B2; D12]``, rows of
``[C2 D21]``), LQG-balanced state coordinates, and ``w``/``z`` scaled by scalars
(the norm scales by their product, undone on ``g``).  When the step-1 ``R``
spans more than four decades, step 1 is solved again in coordinates where
``eig(R)`` is compressed (``x = U |L|^(1/4) x~``), and the better optimum kept;
before step 2, ``z`` is scaled by ``1 / g_opt`` so that the levels are ~1.
Accuracy measured (benchmarks/bench_hinf_suite.py): gamma within 1e-5..5e-4 of
SLICOT on regular plants; wide-band mixed-sensitivity plants can end up to
~0.2 % above (solver accuracy, R and S spanning many decades).  ``D22 != 0`` is removed by the
loop transformation ``y~ = y - D22 u`` and restored on ``K``.  The returned
controller is for the ORIGINAL plant, ``u = K y``.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from muarc.errors import MuarcError, MuarcInputError
from muarc.robust.errors import HinfInfeasibleError, HinfNumericalError
from muarc.robust.hinf.lmi_prep import Scaled, check_plant, null_basis, recoordinate, scale_plant

__all__ = ["LmiHinfSolution", "LmiUnavailableError", "hinf_lmi_synthesis"]

_BACKOFFS = (2e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 1e2, 1e3, 1e4, 1e5, 1e6)  # step 2 tries
_GAMMA_FLOOR = 1e-6  # scaled data are O(1): a smaller optimum is treated as this
_PASSES = 4  # re-coordinated step-1 solves at most
_TAUS = (1e-2, 1e-3, 1e-4)  # coupling margins tried in the joint solve
_HAT_BOUND = 1e4  # ||(Ah, Bh, Ch, Dh)|| <= factor * max(1, ||R||, ||S||) in step 3
_RHO_FACTOR = 3.0  # R, S <= factor * (size of the step-1 solution) in step 2


class LmiUnavailableError(MuarcError, ImportError):
    """cvxpy (the ``muarc[lmi]`` extra) is not installed."""


@dataclass(frozen=True)
class LmiHinfSolution:
    """Result of :func:`hinf_lmi_synthesis`.

    Attributes
    ----------
    gamma : float
        LMI optimum of step 1 (the level the LMI certifies; infimum over all
        controllers of order ``n``, up to the solver tolerance).
    ak, bk, ck, dk : numpy.ndarray
        Controller ``u = K y`` for the original plant (``dk`` is ncont x nmeas).
    status : str
        Worst cvxpy status of the three solves (``"optimal"``,
        ``"optimal_inaccurate"``).
    solver : str
        cvxpy solver used.
    time_s : float
        Wall time of the whole synthesis (s).
    gamma_k : float
        Bound certified by the step-3 LMI for the returned controller
        (``>= gamma``, typically ``gamma (1 + 2e-4)``).
    """

    gamma: float
    ak: np.ndarray
    bk: np.ndarray
    ck: np.ndarray
    dk: np.ndarray
    status: str
    solver: str
    time_s: float
    gamma_k: float = float("nan")


def _cvxpy():
    try:
        import cvxpy as cp
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise LmiUnavailableError(
            'LMI H-infinity synthesis needs cvxpy: pip install "muarc[lmi]"'
        ) from exc
    return cp


# ---------------------------------------------------------------------------
# the three SDPs
# ---------------------------------------------------------------------------
def _sym(cp, e):
    return 0.5 * (e + e.T)


def _rs_lmis(cp, p: Scaled, R, S, g):
    """The two projected LMIs of GA94 Thm. 4.3 as cvxpy expressions (to be <= 0)."""
    n, nw, nz = p.a.shape[0], p.b1.shape[1], p.c1.shape[0]
    n12 = null_basis(np.hstack([p.b2.T, p.d12.T]), n + nz)
    n21 = null_basis(np.hstack([p.c2, p.d21]), n + nw)
    out = []
    if n12.shape[1] or nw:
        m1 = cp.bmat(
            [
                [p.a @ R + R @ p.a.T, R @ p.c1.T, p.b1],
                [p.c1 @ R, -g * np.eye(nz), p.d11],
                [p.b1.T, p.d11.T, -g * np.eye(nw)],
            ]
        )
        w1 = sla.block_diag(n12, np.eye(nw))
        out.append(_sym(cp, w1.T @ m1 @ w1))
    if n21.shape[1] or nz:
        m2 = cp.bmat(
            [
                [p.a.T @ S + S @ p.a, S @ p.b1, p.c1.T],
                [p.b1.T @ S, -g * np.eye(nw), p.d11.T],
                [p.c1, p.d11, -g * np.eye(nz)],
            ]
        )
        w2 = sla.block_diag(n21, np.eye(nz))
        out.append(_sym(cp, w2.T @ m2 @ w2))
    return out


def _solve(cp, prob, solver, tol):
    kw = {}
    if solver == "CLARABEL":
        kw = {"tol_gap_abs": tol, "tol_gap_rel": tol, "tol_feas": tol}
    elif solver == "SCS":
        kw = {"eps": max(tol, 1e-9), "max_iters": 200000}
    try:
        with warnings.catch_warnings():  # "solution may be inaccurate": in the status
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, **kw)
    except cp.error.SolverError as exc:
        raise HinfNumericalError(f"cvxpy solver {solver} failed: {exc}") from exc
    return prob.status


_OK = ("optimal", "optimal_inaccurate")


def _step1(cp, p, solver, tol, gamma_max):
    n = p.a.shape[0]
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    cons = [m << 0 for m in _rs_lmis(cp, p, R, S, g)]
    cons.append(cp.bmat([[R, np.eye(n)], [np.eye(n), S]]) >> 0)
    cons.append(g >= 0)
    if gamma_max is not None:
        cons.append(g <= gamma_max)
    prob = cp.Problem(cp.Minimize(g), cons)
    st = _solve(cp, prob, solver, tol)
    if st not in _OK or g.value is None:
        raise HinfInfeasibleError(
            f"LMI step 1 (minimise gamma) ended with status {st!r}", reason=str(st)
        )
    return float(g.value), R.value, S.value, st


def _step2(cp, p, g1, rho, solver, tol):
    rho_r, rho_s = rho
    """Analytic centre of {LMI1(g1) < 0, LMI2(g1) < 0, [R I; I S] > 0, R, S < rho I}.

    The log-det barrier is invariant under congruence, so the centre is well inside
    every constraint whatever the scale of its entries (a fixed margin is not).
    """
    n = p.a.shape[0]
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    eye = np.eye(n)
    blocks = [-m for m in _rs_lmis(cp, p, R, S, g1)]
    blocks += [
        _sym(cp, cp.bmat([[R, eye], [eye, S]])),
        rho_r * eye - R,
        rho_s * eye - S,
    ]
    prob = cp.Problem(cp.Maximize(sum(cp.log_det(e) for e in blocks)))
    st = _solve(cp, prob, solver, tol)
    if st not in _OK or R.value is None:
        raise HinfNumericalError(
            f"LMI step 2 (centring R, S at gamma = {g1:.6g}) ended with status {st!r}"
        )
    return R.value, S.value, st


def _hat_lmi(cp, p, R, S, ah, bh, ch, dh, g):
    """Basic LMI after the congruence by diag(Pi1, I, I), in the linearising variables.

    ``Dh = DK``, ``Ch = DK C2 R + CK M'``, ``Bh = S B2 DK + N BK``,
    ``Ah = S (A + B2 DK C2) R + S B2 CK M' + N BK C2 R + N AK M'`` (Scherer, Gahinet &
    Chilali 1997, IEEE TAC 42(7), sec. IV; GA94 sec. 4.2): ``Pi2' Acl Pi1`` is
    ``[A R + B2 Ch, A + B2 Dh C2; Ah, S A + Bh C2]``.  Affine in (R, S, hats, g).
    """
    nw, nz = p.b1.shape[1], p.c1.shape[0]
    a, b1, b2, c1, c2 = p.a, p.b1, p.b2, p.c1, p.c2
    top = cp.bmat([[a @ R + b2 @ ch, a + b2 @ dh @ c2], [ah, S @ a + bh @ c2]])
    pb = cp.bmat([[b1 + b2 @ dh @ p.d21], [S @ b1 + bh @ p.d21]])
    cp1 = cp.bmat([[c1 @ R + p.d12 @ ch, c1 + p.d12 @ dh @ c2]])
    dcl = p.d11 + p.d12 @ dh @ p.d21
    blk = cp.bmat(
        [
            [top + top.T, pb, cp1.T],
            [pb.T, -g * np.eye(nw), dcl.T],
            [cp1, dcl, -g * np.eye(nz)],
        ]
    )
    return _sym(cp, blk)


def _hat_vars(cp, p):
    n, nu, ny = p.a.shape[0], p.b2.shape[1], p.c2.shape[0]
    hv = (cp.Variable((n, n)), cp.Variable((n, ny)), cp.Variable((nu, n)), cp.Variable((nu, ny)))
    flat = cp.hstack([cp.vec(v, order="F") for v in hv])
    return hv, flat


def _recover(p, R, S, ah, bh, ch, dh):
    """Omega = [AK BK; CK DK] from the linearising variables (I - R S = M N', SVD)."""
    n = p.a.shape[0]
    u, sv, vt = np.linalg.svd(np.eye(n) - R @ S)
    M = u * np.sqrt(sv)
    N = vt.T * np.sqrt(sv)
    a, b2, c2 = p.a, p.b2, p.c2
    dk = dh
    ck = np.linalg.solve(M, (ch - dk @ c2 @ R).T).T
    bk = np.linalg.solve(N, bh - S @ b2 @ dk)
    rest = ah - S @ (a + b2 @ dk @ c2) @ R - S @ b2 @ ck @ M.T - N @ bk @ c2 @ R
    ak = np.linalg.solve(M, np.linalg.solve(N, rest).T).T
    return ak, bk, ck, dk


def _step_joint(cp, p, g1, tau, solver, tol):
    """(R, S) and the controller together at fixed g1: smallest controller variables
    with ``[R I; I S] >= tau I`` (keeps I - R S, hence M and N, invertible)."""
    n = p.a.shape[0]
    R = cp.Variable((n, n), symmetric=True)
    S = cp.Variable((n, n), symmetric=True)
    (ah, bh, ch, dh), flat = _hat_vars(cp, p)
    t = cp.Variable()
    eye = np.eye(n)
    cons = [
        _hat_lmi(cp, p, R, S, ah, bh, ch, dh, g1) << 0,
        _sym(cp, cp.bmat([[R, eye], [eye, S]])) >> tau * np.eye(2 * n),
        cp.norm(flat, 2) <= t,
    ]
    st = _solve(cp, cp.Problem(cp.Minimize(t), cons), solver, tol)
    if st not in _OK or R.value is None:
        raise HinfNumericalError(f"joint LMI at gamma = {g1:.6g} ended with status {st!r}")
    k = _recover(p, R.value, S.value, ah.value, bh.value, ch.value, dh.value)
    return (*k, g1, st)


def _step3(cp, p, R, S, solver, tol):
    """Controller for fixed (R, S): minimise g in the linearised basic LMI."""
    R, S = 0.5 * (R + R.T), 0.5 * (S + S.T)
    (ah, bh, ch, dh), flat = _hat_vars(cp, p)
    g = cp.Variable()
    bound = _HAT_BOUND * max(1.0, np.linalg.norm(R, 2), np.linalg.norm(S, 2))
    cons = [_hat_lmi(cp, p, R, S, ah, bh, ch, dh, g) << 0, cp.norm(flat, 2) <= bound]
    st = _solve(cp, cp.Problem(cp.Minimize(g), cons), solver, tol)
    if st not in _OK or ah.value is None:
        raise HinfNumericalError(f"LMI step 3 (controller) ended with status {st!r}")
    k = _recover(p, R, S, ah.value, bh.value, ch.value, dh.value)
    return (*k, float(g.value), st)


def _step3_omega(cp, p, R, S, solver, tol):
    """Step 3 with Omega itself as the variable (GA94 eq. (4.3)-(4.6)); the fallback."""
    n, nw, nz = p.a.shape[0], p.b1.shape[1], p.c1.shape[0]
    nu, ny = p.b2.shape[1], p.c2.shape[0]
    R, S = 0.5 * (R + R.T), 0.5 * (S + S.T)
    u, sv, vt = np.linalg.svd(np.eye(n) - R @ S)
    M = u * np.sqrt(sv)
    N = vt.T * np.sqrt(sv)
    pi1 = np.block([[R, np.eye(n)], [M.T, np.zeros((n, n))]])
    pi2 = np.block([[np.eye(n), S], [np.zeros((n, n)), N.T]])
    z = np.zeros
    a0 = sla.block_diag(p.a, z((n, n)))
    b0 = np.block([[z((n, n)), p.b2], [np.eye(n), z((n, nu))]])
    c0 = np.block([[z((n, n)), np.eye(n)], [p.c2, z((ny, n))]])
    b10 = np.vstack([p.b1, z((n, nw))])
    c10 = np.hstack([p.c1, z((nz, n))])
    d120 = np.hstack([z((nz, n)), p.d12])
    d210 = np.vstack([z((n, nw)), p.d21])
    om = cp.Variable((n + nu, n + ny))
    g = cp.Variable()
    acl = a0 + b0 @ om @ c0
    bcl = b10 + b0 @ om @ d210
    ccl = c10 + d120 @ om @ c0
    dcl = p.d11 + d120 @ om @ d210
    top = pi2.T @ acl @ pi1
    blk = cp.bmat(
        [
            [top + top.T, pi2.T @ bcl, (ccl @ pi1).T],
            [(pi2.T @ bcl).T, -g * np.eye(nw), dcl.T],
            [ccl @ pi1, dcl, -g * np.eye(nz)],
        ]
    )
    cons = [_sym(cp, blk) << 0, cp.norm(om, "fro") <= 1e8]
    prob = cp.Problem(cp.Minimize(g), cons)
    st = _solve(cp, prob, solver, tol)
    if st not in _OK or om.value is None:
        raise HinfNumericalError(f"LMI step 3 (controller) ended with status {st!r}")
    o = om.value
    return o[:n, :n], o[:n, n:], o[n:, :n], o[n:, n:], float(g.value), st


def _verify(p: Scaled, k, g3):
    """Closed loop (scaled coordinates) stable with norm <= g3 (1 + 1e-3); else raise."""
    ak, bk, ck, dk = k
    a0 = np.block([[p.a + p.b2 @ dk @ p.c2, p.b2 @ ck], [bk @ p.c2, ak]])
    b0 = np.vstack([p.b1 + p.b2 @ dk @ p.d21, bk @ p.d21])
    c0 = np.hstack([p.c1 + p.d12 @ dk @ p.c2, p.d12 @ ck])
    d0 = p.d11 + p.d12 @ dk @ p.d21
    if not (np.all(np.isfinite(a0)) and np.linalg.eigvals(a0).real.max() < 0):
        raise HinfNumericalError("LMI step 3 controller does not stabilise the loop")
    from slycot import ab13dd

    nx = a0.shape[0]
    gpeak = ab13dd("C", "I", "S", "D", nx, b0.shape[1], c0.shape[0], a0, np.eye(nx), b0, c0, d0)[0]
    nrm = float(gpeak[0]) if np.ndim(gpeak) else float(gpeak)
    if not nrm <= g3 * (1.0 + 1e-3):
        raise HinfNumericalError(f"LMI step 3 controller reaches {nrm:.6g} > {g3:.6g}")
    return max(nrm, g3)


def _pick_solver(cp, solver):
    inst = cp.installed_solvers()
    if solver is None:
        solver = "CLARABEL" if "CLARABEL" in inst else "SCS"
    if not isinstance(solver, str) or solver.upper() not in inst:
        raise MuarcInputError(f"solver must be one of {sorted(inst)} or None, got {solver!r}")
    return solver.upper()


def _worst(*sts):
    return "optimal" if all(s == "optimal" for s in sts) else "optimal_inaccurate"


def hinf_lmi_synthesis(
    a,
    b,
    c,
    d,
    nmeas: int,
    ncont: int,
    *,
    solver: str | None = None,
    tol: float = 1e-7,
    gamma_max: float | None = None,
) -> LmiHinfSolution:
    """Full-order H-infinity controller by LMIs (Gahinet & Apkarian 1994).

    Parameters
    ----------
    a, b, c, d : array_like
        Plant ``P`` with inputs ``[w, u]`` and outputs ``[z, y]`` (u, y last),
        continuous time.  ``D12``/``D21`` may be rank deficient, ``D11`` and
        ``D22`` nonzero.
    nmeas, ncont : int
        Number of measurements y and controls u.
    solver : str, optional
        cvxpy solver name; default CLARABEL if installed, else SCS.
    tol : float
        Relative solver tolerance (gap and feasibility).
    gamma_max : float, optional
        Upper bound imposed on gamma in step 1 (e.g. a known feasible level).

    Returns
    -------
    LmiHinfSolution
        ``gamma`` is the LMI optimum; the controller's own certified level is
        ``gamma_k`` (``gamma (1 + 2e-4)`` on regular plants, larger on singular
        ones whose near-optimal controllers have very large gains).

    Raises
    ------
    LmiUnavailableError
        cvxpy is not installed.
    MuarcInputError
        Bad arrays, partition, solver name, tol or gamma_max.
    HinfInfeasibleError
        Step 1 infeasible (plant not stabilisable/detectable from u/y, or
        ``gamma_max`` too small).
    HinfNumericalError
        A later solve failed.

    Examples
    --------
    >>> import numpy as np
    >>> a, b = np.array([[-1.0]]), np.array([[1.0, 1.0]])
    >>> c = np.array([[1.0], [0.0], [1.0]])  # z = [x; u], y = x + w
    >>> d = np.array([[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    >>> sol = hinf_lmi_synthesis(a, b, c, d, 1, 1)
    >>> round(sol.gamma, 4), sol.dk.shape  # optimum 1/sqrt(2)
    (0.7071, (1, 1))
    """
    t0 = time.perf_counter()
    cp = _cvxpy()
    a, b, c, d = check_plant(a, b, c, d, nmeas, ncont)
    if not (isinstance(tol, int | float) and np.isfinite(tol) and 0 < tol < 1e-2):
        raise MuarcInputError(f"tol must be a float in (0, 1e-2), got {tol!r}")
    solver = _pick_solver(cp, solver)
    nz = c.shape[0] - nmeas
    nw = b.shape[1] - ncont
    d22 = d[nz:, nw:].copy()
    d0 = d.copy()
    d0[nz:, nw:] = 0.0
    p = scale_plant(a, b, c, d0, nmeas, ncont)
    gmax = None
    if gamma_max is not None:
        if not (isinstance(gamma_max, int | float) and np.isfinite(gamma_max) and gamma_max > 0):
            raise MuarcInputError(f"gamma_max must be a finite float > 0, got {gamma_max!r}")
        gmax = float(gamma_max) * p.gscale
    p, g_opt, r1, s1, st1 = _step1_passes(cp, p, solver, tol, gmax)
    # rescale z so that the optimum is ~1: margins and tolerances are then relative
    zs = 1.0 / max(g_opt, _GAMMA_FLOOR)
    p.c1, p.d11, p.d12 = p.c1 * zs, p.d11 * zs, p.d12 * zs
    # (R, S) -> (R / zs, S zs) under this scaling (congruence of the LMIs of Thm. 4.3);
    # step 2 stays within a few times the size of the step-1 solution
    rho = (
        _RHO_FACTOR * max(1.0, np.abs(np.linalg.eigvalsh(r1)).max() / zs),
        _RHO_FACTOR * max(1.0, np.abs(np.linalg.eigvalsh(s1)).max() * zs),
    )
    (ak, bk, ck, dk, g3, st3), st2 = _controller_search(cp, p, rho, solver, tol)
    g3 = g3 / zs
    ak, bk, ck, dk = _unscale(p, (ak, bk, ck, dk), d22, nmeas, ncont)
    return LmiHinfSolution(
        gamma=float(g_opt / p.gscale),
        ak=ak,
        bk=bk,
        ck=ck,
        dk=dk,
        status=_worst(st1, st2, st3),
        solver=solver,
        time_s=time.perf_counter() - t0,
        gamma_k=float(g3 / p.gscale),
    )


def _step1_passes(cp, p, solver, tol, gmax):
    """Step 1 (the optimal gamma), repeated in recoordinated bases; the best pass is kept.

    Returns ``(plant, gamma, R, S, status)`` of the best pass.
    """
    g_opt, r1, s1, st1 = _step1(cp, p, solver, tol, gmax)
    # further passes in coordinates where eig(R) is compressed (wide-band problems: the
    # solve stops early when eig(R) spans many decades); the best optimum is kept
    cur = (p, r1)
    for _ in range(_PASSES):
        q = recoordinate(*cur)
        if q is None:
            break
        try:
            g2, r2_, s2_, st2_ = _step1(cp, q, solver, tol, gmax)
        except (HinfNumericalError, HinfInfeasibleError):
            break
        cur = (q, r2_)
        if g2 < g_opt:
            p, g_opt, r1, s1, st1 = q, g2, r2_, s2_, st2_
    return p, g_opt, r1, s1, st1


def _controller_search(cp, p, rho, solver, tol):
    """Steps 2-3 at backed-off levels: the verified controller of the lowest level found.

    Returns ``((ak, bk, ck, dk, gamma verified, status), status of its (R, S))``.
    """
    best, last = None, None
    for backoff in _BACKOFFS:
        target = (1.0 + backoff) * (1.0 + 1e-3)
        for tau in _TAUS:  # (R, S) and controller together (fast; fails on some plants)
            try:
                k = _step_joint(cp, p, 1.0 + backoff, tau, solver, tol)
                g_ver = _verify(p, k[:4], k[4])
            except HinfNumericalError as exc:
                last = exc
                continue
            if best is None or g_ver < best[0][4]:
                best = ((*k[:4], g_ver, k[5]), k[5])
            break
        if best is not None and best[0][4] <= target:
            break
        try:
            r2, s2, st2 = _step2(cp, p, 1.0 + backoff, rho, solver, tol)
        except HinfNumericalError as exc:
            last = exc
            continue
        for step3 in (_step3, _step3_omega):
            try:
                k = step3(cp, p, r2, s2, solver, tol)
                g_ver = _verify(p, k[:4], k[4])
            except HinfNumericalError as exc:
                last = exc
                continue
            if best is None or g_ver < best[0][4]:
                best = ((*k[:4], g_ver, k[5]), st2)
            if g_ver <= target:
                break
        if best is not None and best[0][4] <= target:
            break
    if best is None:
        raise last
    return best


def _unscale(p, k, d22, nmeas: int, ncont: int):
    """The controller of the original plant: scalings undone, then the D22 loop shift."""
    ak, bk, ck, dk = k
    # undo scalings: u = su u~, y~ = sy y, s = w0 s~  (K(s) = su K~(s/w0) sy)
    ak, bk = ak * p.w0, bk @ p.sy * p.w0
    ck, dk = p.su @ ck, p.su @ dk @ p.sy
    # undo the loop transformation y~ = y - D22 u
    if np.any(d22):
        e = np.eye(ncont) + dk @ d22
        if np.linalg.cond(e) > 1e12:
            raise HinfNumericalError("loop transformation for D22 is singular (I + DK D22)")
        ei = np.linalg.inv(e)
        ak = ak - bk @ d22 @ ei @ ck
        bk = bk @ (np.eye(nmeas) - d22 @ ei @ dk)
        ck, dk = ei @ ck, ei @ dk
    return ak, bk, ck, dk
