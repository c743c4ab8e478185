"""Structured singular value bounds, ``mussv`` (MATLAB-style interface).

``mussv(M, blk)`` returns upper and lower bounds of μ_Δ(M) for a single
matrix, a frequency stack or a python-control FrequencyResponseData.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure, BlockStructureError
from muarc.robust.errors import RobustError
from muarc.robust.mu.lower import lower_bound
from muarc.robust.mu.upper import complex_upper_bound, unit_scale

__all__ = ["BlockStructureError", "MussvInputError", "MussvResult", "MussvTypeError", "mussv"]


class MussvInputError(RobustError, ValueError):
    """An argument of ``mussv`` has an impossible value (M not finite, bad omega, tol ...)."""


class MussvTypeError(RobustError, TypeError):
    """An argument of ``mussv`` has the wrong type (e.g. ``rng`` not a Generator)."""


@dataclass(frozen=True)
class MussvResult:
    """Bounds of the structured singular value and their certificates.

    Attributes
    ----------
    upper, lower : float (2-D M) or ndarray (nw,)
        Bounds lower ≤ μ_Δ(M) ≤ upper.
    d_scales : ndarray (nblocks,) or (nw, nblocks)
        Positive scalars d_i, one per block, normalised so the LAST block has
        d = 1.  For full blocks: with D_l = blockdiag(d_i I_{c_i}) (output side
        of M, rows) and D_r = blockdiag(d_i I_{r_i}) (input side, columns),
        ``upper ≈ σ̄(D_l M D_r⁻¹)`` (complex structures).  For a repeated
        scalar block the optimal D_i is a full k×k matrix; d_i is then
        |det D_i|^{1/k} and the exact scalings are in D_left / D_right.
    D_left, D_right : ndarray (n, n)/(m, m) or (nw, n, n)/(nw, m, m)
        Full block-diagonal scalings (same normalisation) with
        ``upper ≈ σ̄(D_left M D_right⁻¹)`` for complex structures.  For mixed
        structures these are the D of the D,G bound (see ``G``).
    G : ndarray or None
        Mixed structures only: G (shape of Δ, (Σr, Σc), or (nw, Σr, Σc)),
        nonzero on real blocks, such that with X_l = D_leftᴴ D_left,
        X_r = D_rightᴴ D_right: Mᴴ X_l M + j(G M − Mᴴ Gᴴ) ≼ upper² X_r.
    delta : ndarray (Σr, Σc) or (nw, Σr, Σc)
        Structured perturbation with ‖Δ‖ = 1/lower and det(I − M Δ) ≈ 0
        (zero where lower = 0).
    peak_index : int
        Index of the largest upper bound (0 for 2-D M).
    peak_omega : float or None
        Frequency (rad/s) of the peak upper bound when frequencies are known.
    omega : ndarray (nw,) or None
        Frequencies (rad/s) from the FRD or the ``omega`` argument.
    blk : BlockStructure
    upper_method : str
        "sigma_max", "newton" (two blocks; "newton+golden" where a golden-section
        search finished some frequencies), "bfgs_smoothed" or "dg_mixed".
    upper_iterations, lower_iterations : ndarray (nw,) int
    upper_converged, lower_converged : ndarray (nw,) bool
    """

    upper: Any
    lower: Any
    d_scales: np.ndarray
    D_left: np.ndarray
    D_right: np.ndarray
    G: np.ndarray | None
    delta: np.ndarray
    peak_index: int
    peak_omega: float | None
    omega: np.ndarray | None
    blk: BlockStructure
    upper_method: str
    upper_iterations: np.ndarray = field(repr=False)
    lower_iterations: np.ndarray = field(repr=False)
    upper_converged: np.ndarray = field(repr=False)
    lower_converged: np.ndarray = field(repr=False)


def _check_omega(omega: Any, nw: int) -> np.ndarray | None:
    """Frequencies as a finite, nonnegative 1-D float array of length nw (or None)."""
    if omega is None:
        return None
    if isinstance(omega, str | bytes):
        raise MussvInputError(f"omega: expected {nw} frequencies in rad/s, found a string")
    try:
        om = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise MussvInputError(
            f"omega: expected {nw} real frequencies in rad/s, found {type(omega).__name__}"
        ) from None
    if om.ndim == 0:
        om = om[None]
    if om.ndim != 1:
        raise MussvInputError(
            f"omega: expected a 1-D array of {nw} frequencies, found shape {om.shape}"
        )
    if om.size != nw:
        raise MussvInputError(
            f"omega: expected {nw} frequencies (one per matrix), found {om.size}"
        )
    if not np.all(np.isfinite(om)) or np.any(om < 0):
        bad = int(np.flatnonzero(~(np.isfinite(om) & (om >= 0)))[0])
        raise MussvInputError(
            f"omega: expected finite frequencies >= 0 rad/s, found {om[bad]!r} at index {bad}"
        )
    return om


def _as_stack(M: Any, omega: Any) -> tuple[np.ndarray, bool, np.ndarray | None]:
    """(nw, n, m) stack, whether the input was a single matrix, frequencies."""
    if isinstance(M, ct.FrequencyResponseData):
        data = np.asarray(M.frdata if hasattr(M, "frdata") else M.fresp)
        stack = np.asarray(np.moveaxis(data, -1, 0), dtype=complex)
        om = _check_omega(np.asarray(M.omega, dtype=float), stack.shape[0])
        if omega is not None:
            given = _check_omega(omega, stack.shape[0])
            if not np.allclose(given, om, rtol=1e-12, atol=0.0):
                raise MussvInputError(
                    "omega: differs from the frequencies of the FrequencyResponseData M; "
                    "pass omega=None to use those of M"
                )
        single = False
    elif isinstance(M, ct.LTI):
        raise MussvInputError(
            f"M: expected an array or FrequencyResponseData, found {type(M).__name__}; "
            "evaluate it on a frequency grid first (control.frd(sys, omega))"
        )
    else:
        try:
            arr = np.asarray(M, dtype=complex)
        except (TypeError, ValueError):
            raise MussvInputError(
                f"M: expected a complex (n, m) or (nw, n, m) array, found {type(M).__name__}"
            ) from None
        if arr.ndim == 2:
            single, stack = True, arr[None]
        elif arr.ndim == 3:
            single, stack = False, arr
        else:
            raise MussvInputError(
                "M: expected a 2-D (n, m) or 3-D (nw, n, m) array, "
                f"found {arr.ndim}-D shape {arr.shape}"
            )
        if 0 in stack.shape:
            raise MussvInputError(f"M: expected nonempty dimensions, found shape {arr.shape}")
        om = _check_omega(omega, stack.shape[0])
    if not np.all(np.isfinite(stack)):
        raise MussvInputError("M: expected finite entries, found NaN or inf")
    return stack, single, om


def _check_options(tol: Any, lower: Any, restarts: Any, lower_iter: Any, rng: Any) -> None:
    """Validate the scalar options of ``mussv`` (each error names its argument)."""
    if isinstance(tol, bool) or not isinstance(tol, int | float | np.integer | np.floating):
        raise MussvTypeError(f"tol: expected a real number in (0, 1), found {tol!r}")
    if not (0.0 < float(tol) < 1.0):
        raise MussvInputError(f"tol: expected a real number in (0, 1), found {tol!r}")
    if not isinstance(lower, bool | np.bool_):
        raise MussvTypeError(f"lower: expected True or False, found {lower!r}")
    for name, val, least in (("restarts", restarts, 0), ("lower_iter", lower_iter, 1)):
        if isinstance(val, bool) or not isinstance(val, int | np.integer):
            raise MussvTypeError(f"{name}: expected an integer >= {least}, found {val!r}")
        if val < least:
            raise MussvInputError(f"{name}: expected an integer >= {least}, found {val!r}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise MussvTypeError(
            "rng: expected a numpy.random.Generator (numpy.random.default_rng(seed)) or "
            f"None, found {type(rng).__name__}"
        )


def _power_start(Mn: np.ndarray, up: Any) -> np.ndarray:
    """Start of the power iteration: the top right singular vector v of the scaled
    matrix D_l M D_r⁻¹, mapped back (b = D_r⁻¹ v); taken from the upper-bound
    solver where it kept it."""
    b0 = getattr(up, "input_vector", None)
    if b0 is not None and np.all(np.isfinite(b0)):
        return b0
    # (pinv: the polished D,G scalings may be nearly singular, see mu_dg_polish)
    Dri = np.linalg.pinv(up.D_right)
    A = up.D_left @ Mn @ Dri
    _, _, Vh = np.linalg.svd(A)
    fresh = (Dri @ Vh[:, 0, :].conj()[..., None])[..., 0]
    if b0 is None:
        return fresh
    keep = np.all(np.isfinite(b0), axis=1)
    return np.where(keep[:, None], b0, fresh)


def mussv(
    M: Any,
    blk: Any,
    *,
    omega: Any = None,
    tol: float = 1e-6,
    lower: bool = True,
    restarts: int = 4,
    lower_iter: int = 100,
    rng: np.random.Generator | None = None,
) -> MussvResult:
    """Upper and lower bounds of the structured singular value μ_Δ(M).

    Parameters
    ----------
    M : (n, m) complex array, (nw, n, m) stack over frequencies, or
        control.FrequencyResponseData (then the frequencies are taken from it).
    blk : MATLAB-style block list, e.g. ``[[1, 1], [2, 2]]``: ``[r, c]`` complex
        full r×c block, ``[k, 0]`` complex repeated scalar, ``[-k, 0]`` real
        repeated scalar; or a BlockStructure.  M must be (Σc)×(Σr).
    omega : frequencies (rad/s) of a stack, optional: finite, ≥ 0, one per matrix.
    tol : relative tolerance of the upper-bound optimisation, in (0, 1).
    lower : compute the lower bound (power iteration); if False lower = 0.
    restarts : random restarts of the power iteration (≥ 0).
    lower_iter : power iterations per restart (≥ 1).
    rng : random generator for the restarts (default: default_rng(0)).

    Returns
    -------
    MussvResult

    Notes
    -----
    Each matrix is first divided by its largest singular value (μ(cM) = c μ(M)),
    so the bounds do not depend on the units of M: the bounds of s·M are s times
    those of M for any s > 0 representable in float64.
    Complex structures: D-scaled upper bound (exact minimum for two blocks by a
    safeguarded Newton search, smoothed BFGS otherwise, both agreeing with the LMI
    to ~1e-6 relative);
    power-iteration lower bound (Packard & Doyle 1993).  Structures with real
    blocks: D,G upper bound (Fan, Tits & Doyle 1991) of the one D,G engine
    (``mu_dg``, also used by the frequency sweeps of robstab/wcgain): started
    from the D of the complex relaxation, searched in the scaled coordinates
    D M D⁻¹ and finished in the LMI coordinates (X = DᴴD, G) by a Dinkelbach
    iteration that also reaches optima with a singular X (``mu_dg_polish``);
    lower bound from the power iteration plus a scan
    that closes the real loops (see ``mu_lower.mixed_lower_bound``).  Every
    upper bound is certified by its scalings and every lower bound by its Δ.

    Raises
    ------
    BlockStructureError
        blk malformed or not matching the shape of M.
    MussvInputError
        M of the wrong type/dimension or not finite; omega not finite, negative,
        not 1-D or of the wrong length; tol, restarts or lower_iter out of range.
    MussvTypeError
        tol, lower, restarts, lower_iter or rng of the wrong type.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.robust import mussv
    >>> M = np.array([[1.0, 2.0], [0.5, 1.0]])
    >>> r = mussv(M, [[1, 1], [1, 1]])
    >>> round(r.upper, 6), round(r.lower, 6)  # two 1×1 blocks: μ = ρ(M) here
    (2.0, 2.0)
    >>> round(mussv(1e-200 * M, [[-1, 0], [1, 1]]).upper / 1e-200, 6)
    2.0
    """
    _check_options(tol, lower, restarts, lower_iter, rng)
    bs = BlockStructure.from_matlab(blk)
    stack, single, om = _as_stack(M, omega)
    bs.check_matrix_shape(stack.shape)
    if rng is None:
        rng = np.random.default_rng(0)
    scale, Mn = unit_scale(stack)
    if not np.all(np.isfinite(scale)):
        raise MussvInputError("M: entries too large, the largest singular value overflows")
    G = None
    if bs.has_real:
        from muarc.robust.mu.mixed import mixed_upper_bound

        up = mixed_upper_bound(Mn, bs, tol=float(tol))
        G = up.G * scale[:, None, None]  # Mᴴ X M + j(G M − Mᴴ Gᴴ) ≼ β² X is 2-homogeneous
    else:
        up = complex_upper_bound(Mn, bs, tol=float(tol))
    upper = up.upper * scale
    nw = stack.shape[0]
    if lower:
        b0 = _power_start(Mn, up)
        lo = lower_bound(
            Mn, bs, rng, up.upper, restarts=int(restarts), max_iter=int(lower_iter), init_b=b0
        )
        # 1/‖Δ‖ of the verified Δ as found: never clipped to the upper bound (a lower
        # bound above the upper one exposes a bad certificate instead of hiding it)
        lo_val = lo.lower * scale
        pos = scale > 0
        with np.errstate(over="ignore"):
            # det(I − (cM)(Δ/c)) = det(I − MΔ): Δ of s·M is Δ/s
            delta = np.where(
                pos[:, None, None], lo.delta / np.where(pos, scale, 1.0)[:, None, None], 0.0
            )
        lo_it, lo_conv = lo.iterations, lo.converged
    else:
        lo_val = np.zeros(nw)
        delta = np.zeros((nw, *bs.delta_shape), dtype=complex)
        lo_it = np.zeros(nw, dtype=int)
        lo_conv = np.zeros(nw, dtype=bool)
    peak = int(np.argmax(upper))
    peak_om = float(om[peak]) if om is not None else None

    def out(x: np.ndarray) -> Any:
        return x[0] if single else x

    return MussvResult(
        upper=float(upper[0]) if single else np.asarray(upper, dtype=float),
        lower=float(lo_val[0]) if single else np.asarray(lo_val, dtype=float),
        d_scales=out(up.d_scales),
        D_left=out(up.D_left),
        D_right=out(up.D_right),
        G=None if G is None else out(G),
        delta=out(delta),
        peak_index=peak,
        peak_omega=peak_om,
        omega=om,
        blk=bs,
        upper_method=up.method,
        upper_iterations=up.iterations,
        lower_iterations=lo_it,
        upper_converged=up.converged,
        lower_converged=lo_conv,
    )
