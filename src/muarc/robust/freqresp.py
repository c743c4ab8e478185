"""Frequency responses of state-space arrays and of the closed loop Fl(P, K), and the default grid.

Numpy kernels shared by D-K iteration, the closed-loop analysis and the ρ search.
"""

from __future__ import annotations

import control as ct
import numpy as np

from muarc.robust.genplant import ss_arrays

__all__ = ["closed_loop_response", "default_omega", "freqresp_arrays", "pole_band"]


# ----------------------------------------------------------------------------
# helpers (numpy kernels)
# ----------------------------------------------------------------------------
def freqresp_arrays(a, b, c, d, omega: np.ndarray) -> np.ndarray:
    """Frequency response C (jωI − A)⁻¹ B + D, shape (nw, ny, nu).

    Parameters
    ----------
    a, b, c, d : array_like
        State-space matrices.
    omega : ndarray
        Frequencies (rad/s), shape (nw,).

    Returns
    -------
    ndarray
        Complex response (nw, ny, nu).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.freqresp import freqresp_arrays
    >>> one = np.ones((1, 1))
    >>> freqresp_arrays(-one, one, one, 0 * one, np.array([0.0, 1.0])).ravel().tolist()
    [(1+0j), (0.5-0.5j)]
    """
    omega = np.asarray(omega, dtype=float)
    n = a.shape[0]
    if n == 0:
        return np.broadcast_to(d.astype(complex), (omega.size, *d.shape)).copy()
    # Hessenberg-free batched solve; n is small (tens of states)
    lhs = 1j * omega[:, None, None] * np.eye(n) - a[None]
    x = np.linalg.solve(lhs, np.broadcast_to(b.astype(complex), (omega.size, *b.shape)))
    return c[None] @ x + d[None]


def closed_loop_response(
    p_resp: np.ndarray, k_resp: np.ndarray, nmeas: int, ncont: int
) -> np.ndarray:
    """Fl(P, K)(jω) = P11 + P12 K (I − P22 K)⁻¹ P21 from frequency responses.

    Parameters
    ----------
    p_resp : ndarray
        Plant response (nw, ny_p, nu_p).
    k_resp : ndarray
        Controller response (nw, ncont, nmeas).
    nmeas, ncont : int
        Number of measurements and controls.

    Returns
    -------
    ndarray
        Closed-loop response (nw, ny_p - nmeas, nu_p - ncont).

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust.freqresp import closed_loop_response
    >>> p = np.array([[[0.0, 1.0], [1.0, 1.0]]])  # z = u, y = w + u
    >>> closed_loop_response(p, np.array([[[-0.5]]]), 1, 1).round(4).tolist()  # u = -y / 2
    [[[-0.3333]]]
    """
    nz = p_resp.shape[1] - nmeas
    nwi = p_resp.shape[2] - ncont
    p11 = p_resp[:, :nz, :nwi]
    p12 = p_resp[:, :nz, nwi:]
    p21 = p_resp[:, nz:, :nwi]
    p22 = p_resp[:, nz:, nwi:]
    eye = np.eye(nmeas)
    # K (I − P22 K)⁻¹ = (I − K P22)⁻¹ K;  solve with the (nmeas × nmeas) loop
    loop = eye[None] - p22 @ k_resp
    x = np.linalg.solve(np.swapaxes(loop, 1, 2), np.swapaxes(k_resp, 1, 2))
    return p11 + p12 @ np.swapaxes(x, 1, 2) @ p21


def default_omega(
    sys: ct.StateSpace | np.ndarray,
    n: int = 150,
    *,
    zero: bool = False,
    zeta_max: float | None = None,
) -> np.ndarray:
    """Frequency grid (rad/s): log-spaced over the poles of ``sys`` widened by a decade.

    The one default grid of muarc: D-K iteration, the closed-loop reports and the
    disk margins use the log grid; the μ sweeps (robstab, wcgain) add ω = 0 and
    the resonance points (``zero=True, zeta_max=0.3``).

    Parameters
    ----------
    sys : control.StateSpace or ndarray
        The plant, or its state matrix A.
    n : int
        Number of log-spaced points (over :func:`pole_band`).
    zero : bool
        Add ω = 0 (a real parameter can move a real pole through s = 0).
    zeta_max : float, optional
        Every pole with damping ≤ ``zeta_max`` adds 9 points at ω_d + k·|Re p|,
        k = −4…4 (its half-power band is about 2|Re p| wide); None: none.

    Returns
    -------
    ndarray
        Frequencies (rad/s), increasing.

    Examples
    --------
    >>> import control as ct
    >>> import numpy as np
    >>> from muarc.robust.freqresp import default_omega
    >>> default_omega(ct.ss(ct.tf([1], [1, 1])), n=5).round(3).tolist()
    [0.1, 0.316, 1.0, 3.162, 10.0]
    >>> default_omega(np.array([[-1.0]]), n=5, zero=True, zeta_max=0.3).round(3).tolist()
    [0.0, 0.1, 0.316, 1.0, 3.162, 10.0]
    """
    a = sys if isinstance(sys, np.ndarray) else ss_arrays(sys)[0]
    lo, hi = pole_band(a)
    log_grid = np.geomspace(lo, hi, n)
    if not zero and zeta_max is None:
        return log_grid
    grid = [log_grid, [0.0]] if zero else [log_grid]
    if zeta_max is not None:
        ev = np.linalg.eigvals(a) if a.size else np.zeros(0, complex)
        p = ev[(ev.imag > 0) & (np.abs(ev.real) <= zeta_max * np.abs(ev))]
        if p.size:
            k = np.arange(-4, 5)
            extra = (p.imag[:, None] + np.abs(p.real)[:, None] * k[None, :]).ravel()
            grid.append(extra[extra > 0])
    return np.unique(np.concatenate(grid))


def pole_band(a: np.ndarray) -> tuple[float, float]:
    """(lo, hi) in rad/s: the nonzero pole magnitudes of ``a`` widened by a decade each way.

    At least two decades wide (around the geometric centre); (0.01, 100) without
    nonzero poles.  The band of every default grid in muarc.

    Parameters
    ----------
    a : ndarray
        State matrix.

    Returns
    -------
    (float, float)

    Examples
    --------
    >>> import numpy as np
    >>> pole_band(np.diag([-1.0, -1e3]))
    (0.1, 10000.0)
    >>> pole_band(np.zeros((1, 1)))
    (0.01, 100.0)
    """
    a = np.asarray(a)
    mags = np.abs(np.linalg.eigvals(a)) if a.size else np.zeros(0)
    mags = mags[mags > 1e-8 * max(1.0, float(np.max(mags, initial=1.0)))]
    if mags.size == 0:
        lo, hi = 1e-2, 1e2
    else:
        lo, hi = float(mags.min()) / 10.0, float(mags.max()) * 10.0
    if hi / lo < 1e2:
        c = np.sqrt(lo * hi)
        lo, hi = c / 10.0, c * 10.0
    return lo, hi
