"""Riccati kernels: stabilising solution from the Hamiltonian's stable subspace.

``X = Ric(H)`` for a Hamiltonian ``H = [[A, R], [Q, -A^T]]`` is the symmetric
``X`` with ``A + R X`` stable, ``X = U21 U11^{-1}`` where ``[U11; U21]`` spans the
stable invariant subspace (Zhou-Doyle-Glover, *Robust and Optimal Control*,
1996, ch. 13).  Numpy in, numpy out.

Positive semidefiniteness is judged on a quantity that cannot vanish.  With
an orthonormal basis ``[V1; V2]`` of the stable subspace, ``V1^T V2`` is
symmetric (the subspace is Lagrangian) and congruent to ``X`` when ``V1`` is
invertible (``V1^T V2 = V1^T X V1``), and ``||V1^T V2|| <= 1/2``.  Its smallest
eigenvalue is computed to an absolute accuracy of about the subspace error,
whatever the size of ``X``: a solution ``X ~ 0`` with rounding-level negative
eigenvalues (-1.5e-16) is accepted, where a test relative to ``||X||`` rejects
it.  The basis is taken in symplectically scaled coordinates
``diag(d, 1/d)`` (``d`` from diagonal balancing of ``H``), a congruence of
``X`` that keeps its inertia, so the test does not depend on state units.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["RicResult", "ric_stable"]

_EPS = np.finfo(float).eps


class RicResult:
    """Outcome of :func:`ric_stable` (plain object, internal kernel).

    Attributes
    ----------
    X : ndarray or None
        Stabilising solution (None if ``H`` is not in dom(Ric)).
    ok : bool
    reason : str
    min_abs_real : float
        Smallest ``|Re|`` of the Hamiltonian's eigenvalues.
    psd_margin : float
        Smallest eigenvalue of ``sym(V1^T V2)`` (scaled basis, see module doc).
    psd_tol : float
        Accuracy of ``psd_margin`` (subspace error estimate).
    """

    __slots__ = ("X", "min_abs_real", "ok", "psd_margin", "psd_tol", "reason")

    def __init__(self, X, ok, reason, min_abs_real, psd_margin=np.nan, psd_tol=np.nan):
        self.X = X
        self.ok = ok
        self.reason = reason
        self.min_abs_real = min_abs_real
        self.psd_margin = psd_margin
        self.psd_tol = psd_tol

    @property
    def psd(self) -> bool:
        """X positive semidefinite to the accuracy of its computation."""
        return bool(self.ok and self.psd_margin >= -self.psd_tol)


def ric_stable(H: np.ndarray, jw_tol: float = 1e-9, cond_max: float = 1e12) -> RicResult:
    """Stabilising Riccati solution from a Hamiltonian via ordered real Schur form.

    Parameters
    ----------
    H : (2n, 2n) ndarray
        Hamiltonian matrix.
    jw_tol : float
        An eigenvalue ``lam`` of ``Hb`` counts as an imaginary-axis one when
        ``|Re lam| <= jw_tol * |lam| + 20 eps ||Hb||_1``: relative to the
        eigenvalue itself, with a floor at the rounding error of a computed
        eigenvalue (a floor like ``1e-13 ||Hb||`` classes the slow modes of a
        stiff plant, e.g. 0.01 rad/s next to a D-scale zero at 4e5 rad/s, as
        imaginary-axis ones); ``Hb`` is ``H`` balanced by a diagonal similarity.
        A truly imaginary-axis pair computed further off the axis gives a
        solution that fails the later PSD / closed-loop checks.
    cond_max : float
        Largest accepted condition number of ``V1``.

    Returns
    -------
    RicResult
        ``ok`` False with ``reason`` when ``H`` is not in dom(Ric).

    Examples
    --------
    >>> import numpy as np
    >>> r = ric_stable(np.array([[-1.0, -1.0], [-1.0, 1.0]]))  # X^2 + 2X - 1 = 0
    >>> round(float(r.X[0, 0]), 6), r.psd
    (0.414214, True)
    """
    n2 = H.shape[0]
    n = n2 // 2
    if n == 0:
        return RicResult(np.zeros((0, 0)), True, "", np.inf, np.inf, 0.0)
    if not np.all(np.isfinite(H)):
        return RicResult(None, False, "Hamiltonian not finite", 0.0)
    # Diagonal similarity balancing Hb = S^-1 H S (no permutation): plants mixing
    # um and N scales give ||H|| ~ 1e10 while their eigenvalues are O(1e5).
    hb, sc = _balance(H)
    hn = np.abs(hb).sum(axis=0).max()  # ||Hb||_1
    try:
        T, U, sdim = _schur_lhp(hb)
    except (np.linalg.LinAlgError, ValueError):  # reordering failed: eigenvalues near jw axis
        return RicResult(None, False, "Hamiltonian has imaginary-axis eigenvalues", 0.0)
    ev = _quasi_tri_eigs(T)
    are = np.abs(ev.real)
    mar = float(np.min(are))
    if np.any(are <= jw_tol * np.abs(ev) + 20.0 * _EPS * hn) or sdim != n:
        return RicResult(None, False, "Hamiltonian has imaginary-axis eigenvalues", mar)
    # basis of the stable subspace of H, re-orthonormalised after unscaling
    q, _ = np.linalg.qr(sc[:, None] * U[:, :n])
    u11, u21 = q[:n], q[n:]
    if _cond2(u11) > cond_max:
        return RicResult(None, False, "stable subspace not complementary (U11 singular)", mar)
    X = np.linalg.solve(u11.T, u21.T).T
    X = 0.5 * (X + X.T)
    # PSD test in symplectically scaled coordinates diag(d, 1/d), d = sqrt(s1 / s2):
    # V1^T V2 = V1^T X' V1 with X' = D X D (a congruence: same inertia as X)
    d = np.sqrt(sc[:n] / sc[n:])
    qs, _ = np.linalg.qr((sc / np.concatenate((d, 1.0 / d)))[:, None] * U[:, :n])
    m = qs[:n].T @ qs[n:]
    asym = float(np.linalg.svd(m - m.T, compute_uv=False)[0])  # ||m - m^T||_2
    psd_margin = float(np.linalg.eigvalsh(0.5 * (m + m.T))[0])
    # accuracy of the basis: observed loss of the Lagrangian property, and the
    # first-order subspace perturbation bound eps ||Hb|| / gap
    psd_tol = min(1e-6, max(1e-10, 10.0 * asym, 10.0 * _EPS * hn / max(mar, 1e-300)))
    return RicResult(X, True, "", mar, psd_margin, psd_tol)


def _balance(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sla.matrix_balance(h, permute=False, separate=True)`` of a finite real ``h``:
    the same LAPACK call (xGEBAL, scaling only), without the wrapper's checks."""
    if h.dtype != np.float64:
        hb, (sc, _) = sla.matrix_balance(h, permute=False, separate=True)
        return hb, sc
    hb, lo, hi, ps, info = _GEBAL(h, scale=True, permute=False, overwrite_a=False)
    if info < 0:
        raise ValueError(f"xGEBAL: illegal value in argument {-info}")
    sc = np.ones_like(ps, dtype=float)
    sc[lo : hi + 1] = ps[lo : hi + 1]
    return hb, sc


def _schur_lhp(hb: np.ndarray):
    """``sla.schur(hb, output="real", sort="lhp")`` of a real ``hb``: the same LAPACK
    call (xGEES with its optimal workspace, which depends on the order only, so it is
    asked once per order)."""
    n = hb.shape[0]
    if hb.dtype != np.float64 or not np.isfinite(hb).all():
        return sla.schur(hb, output="real", sort="lhp")
    lwork = _GEES_LWORK.get(n)
    if lwork is None:
        lwork = _GEES_LWORK[n] = _GEES(lambda x: None, hb, lwork=-1)[-2][0].real.astype(np.int_)
    t, sdim, _, _, z, _, info = _GEES(_lhp, hb, lwork=lwork, overwrite_a=False, sort_t=1)
    if info < 0:
        raise ValueError(f"xGEES: illegal value in argument {-info}")
    if info > 0:
        raise np.linalg.LinAlgError(f"xGEES failed (info = {info})")
    return t, z, sdim


def _cond2(m: np.ndarray):
    """``np.linalg.cond(m)`` (2-norm) of a square ``m``, by the same SVD."""
    s = np.linalg.svd(m, compute_uv=False)
    with np.errstate(all="ignore"):
        kappa = s[0] / s[-1]
    if np.isnan(kappa) and not np.isnan(m).any():
        kappa = np.inf  # 0 / 0: a zero matrix, as np.linalg.cond reads it
    return kappa


def _lhp(x, y=None):
    return x.real < 0.0


_GEBAL, _GEES = sla.get_lapack_funcs(("gebal", "gees"), (np.zeros((1, 1)),))
_GEES_LWORK: dict[int, np.integer] = {}


def _quasi_tri_eigs(T: np.ndarray) -> np.ndarray:
    """Eigenvalues of a real quasi-upper-triangular (Schur) matrix."""
    n = T.shape[0]
    out = np.empty(n, dtype=complex)
    i = 0
    while i < n:
        if i + 1 < n and T[i + 1, i] != 0.0:
            a, b, c, d = T[i, i], T[i, i + 1], T[i + 1, i], T[i + 1, i + 1]
            tr, det = 0.5 * (a + d), a * d - b * c
            disc = np.sqrt(complex(tr * tr - det))
            out[i], out[i + 1] = tr + disc, tr - disc
            i += 2
        else:
            out[i] = T[i, i]
            i += 1
    return out
