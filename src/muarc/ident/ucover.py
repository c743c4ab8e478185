"""Cover a set of responses by an uncertain model (MATLAB ``ucover``).

Given responses H_i (systems or measured FRDs) and a nominal model P, the
returned model is one of (Zhou, Doyle & Glover 1996, sec. 8.2, Table 8.1)

- input multiplicative   P (I + W Δ),
- output multiplicative  (I + W Δ) P,
- additive               P + W Δ,

with Δ an ``ultidyn`` (‖Δ‖∞ ≤ 1) and W a stable, minimum-phase weight, scalar
(W = w I) or diagonal (one weight per channel).  At every grid frequency the
error E_i of each response (P⁻¹(H_i − P), (H_i − P)P⁻¹ or H_i − P) satisfies
E_i E_iᴴ ⪯ W Wᴴ, i.e. E_i = W Δ_i with σ̄(Δ_i) ≤ 1: each H_i is a member of the
model on the grid.  The weights are fitted by
:func:`muarc.ident.uncertainty.fit_uncertainty_weight` (|w(jω)| ≥ the bound).
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np

from muarc.ident.uncertainty import fit_uncertainty_weight
from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.atoms import ultidyn
from muarc.robust.uncertain.models.uss import USS

__all__ = ["cover_error", "ucover"]

# MATLAB's utype names are accepted beside the short ones
_KINDS = {
    "input": "input",
    "inputmult": "input",
    "output": "output",
    "outputmult": "output",
    "additive": "additive",
}


def _check_system(x: Any, what: str, allow_frd: bool) -> None:
    kinds = (ct.StateSpace, ct.TransferFunction)
    names = "control.StateSpace or TransferFunction"
    if allow_frd:
        kinds += (ct.FrequencyResponseData,)
        names = "control.StateSpace, TransferFunction or FrequencyResponseData"
    if not isinstance(x, kinds):
        raise UncertainTypeError(f"{what}: expected a {names}, found {type(x).__name__}")


def _default_grid(items: list) -> np.ndarray:
    poles = np.concatenate([np.abs(ct.ss(x).poles()) for x in items])
    poles = poles[poles > 0]
    lo, hi = (poles.min(), poles.max()) if poles.size else (1.0, 1.0)
    return np.logspace(np.log10(lo) - 2, np.log10(hi) + 2, 200)


def _responses(
    samples: Any, shape: tuple[int, int], omega: np.ndarray | None
) -> tuple[list[np.ndarray], np.ndarray]:
    """Each sample's response as an (nw, ny, nu) array on one grid."""
    items = list(samples) if isinstance(samples, list | tuple) else [samples]
    if not items:
        raise UncertainDimensionError("samples: expected at least one response, found none")
    for i, x in enumerate(items):
        _check_system(x, f"samples[{i}]", allow_frd=True)
        if (x.noutputs, x.ninputs) != shape:
            raise UncertainDimensionError(
                f"samples[{i}]: expected a {shape[0]}x{shape[1]} response (the nominal's "
                f"size), found {x.noutputs}x{x.ninputs}"
            )
    frds = [x for x in items if isinstance(x, ct.FrequencyResponseData)]
    if omega is None:
        omega = np.asarray(frds[0].omega, dtype=float) if frds else _default_grid(items)
    out = []
    for i, x in enumerate(items):
        if isinstance(x, ct.FrequencyResponseData):
            w = np.asarray(x.omega, dtype=float)
            if w.shape != omega.shape or not np.allclose(w, omega, rtol=1e-12, atol=0.0):
                raise UncertainDimensionError(
                    f"samples[{i}]: expected the frequency grid of the others "
                    f"({omega.size} points), found {w.size} points"
                )
            h = np.asarray(x.frdata, dtype=complex)
        else:
            h = np.asarray(ct.frequency_response(x, omega).complex)
        out.append(np.moveaxis(h.reshape((*shape, omega.size)), -1, 0))
    return out, omega


def cover_error(H: np.ndarray, P: np.ndarray, kind: str = "input") -> np.ndarray:
    """Error E of responses H about P in the form the cover bounds, per frequency.

    Parameters
    ----------
    H, P : ndarray, shape (nw, ny, nu)
        Complex responses on one grid.
    kind : {"input", "output", "additive"}
        P⁻¹(H − P), (H − P)P⁻¹ or H − P (the multiplicative kinds need square P).

    Returns
    -------
    ndarray
        E, shape (nw, nu, nu), (nw, ny, ny) or (nw, ny, nu).

    Raises
    ------
    UncertainDimensionError
        P singular (to working precision) at a grid frequency of a multiplicative kind.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.ident.ucover import cover_error
    >>> cover_error(np.full((1, 1, 1), 1.1 + 0j), np.ones((1, 1, 1), complex)).round(12)
    array([[[0.1+0.j]]])
    """
    if kind == "additive":
        return H - P
    cond = np.linalg.cond(P)
    bad = ~np.isfinite(cond) | (cond > 1e12)
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise UncertainDimensionError(
            f"nominal: expected an invertible response for kind={kind!r}, found condition "
            f"number {float(cond[i]):.3g} at grid point {i}; use kind='additive'"
        )
    if kind == "input":
        return np.linalg.solve(P, H - P)
    return np.swapaxes(np.linalg.solve(np.swapaxes(P, 1, 2), np.swapaxes(H - P, 1, 2)), 1, 2)


def _channel_bounds(errors: list[np.ndarray], diagonal: bool) -> np.ndarray:
    """Per-channel magnitudes b (nw, n) with E Eᴴ ⪯ diag(b²) for every error E.

    Scalar: b = max σ̄(E) on every channel.  Diagonal: the shape d = max diag(E Eᴴ)
    scaled by λ = max λ_max(D^-½ E Eᴴ D^-½) ≥ 1, which makes the diagonal feasible
    (a PSD matrix is ⪯ n times its diagonal, so λ ≤ n).
    """
    n = errors[0].shape[1]
    if not diagonal:
        s = np.max([np.linalg.norm(E, 2, axis=(1, 2)) for E in errors], axis=0)
        return np.repeat(s[:, None], n, axis=1)
    grams = [E @ np.conj(np.swapaxes(E, 1, 2)) for E in errors]
    d = np.max([np.real(np.diagonal(G, axis1=1, axis2=2)) for G in grams], axis=0)
    floor = 1e-24 * max(1.0, float(np.max(d)))
    d = np.maximum(d, floor)
    r = 1.0 / np.sqrt(d)
    lam = np.max(
        [np.linalg.eigvalsh(r[:, :, None] * G * r[:, None, :])[:, -1] for G in grams], axis=0
    )
    # rounding of the eigenvalue must not make the cover fall short
    return np.sqrt(d * np.maximum(lam, 1.0)[:, None] * (1.0 + 1e-9))


def _weight_system(weights: list) -> ct.StateSpace:
    return ct.append(*[ct.ss(w) for w in weights]) if len(weights) > 1 else ct.ss(weights[0])


def ucover(
    samples: Any,
    nominal: Any,
    order: int | None = None,
    *,
    kind: str = "input",
    diagonal: bool = False,
    omega: Any = None,
    name: str = "Delta",
    max_order: int = 4,
) -> USS:
    """Uncertain model of ``nominal`` whose range contains the given responses.

    Parameters
    ----------
    samples : control.StateSpace/TransferFunction/FrequencyResponseData or a list of them
        Responses to cover, of the nominal's size (FRDs on one common grid).
    nominal : control.StateSpace or TransferFunction
        Nominal model P; square and invertible on the grid for the multiplicative kinds.
    order : int, optional
        Order of each weight; default: the smallest adequate order ≤ ``max_order``.
    kind : {"input", "output", "additive"}
        P(I + WΔ), (I + WΔ)P or P + WΔ (MATLAB's "InputMult", "OutputMult",
        "Additive" are accepted).
    diagonal : bool
        One weight per channel (W diagonal, less conservative where channels differ)
        instead of one scalar weight times the identity.
    omega : array of float, optional
        Grid (rad/s, > 0); default the FRDs' grid, else 200 log points around the
        samples' poles.
    name : str
        Name of the ``ultidyn`` atom Δ.
    max_order : int
        Largest weight order tried when ``order`` is None.

    Returns
    -------
    USS
        The covering model; on the grid every sample is a member (E_i = W Δ_i with
        σ̄(Δ_i) ≤ 1, E_i as in :func:`cover_error`).

    Raises
    ------
    UncertainTypeError, UncertainDimensionError
        Inputs of the wrong type or size, an unknown ``kind``, P singular on the grid.

    Examples
    --------
    Three first-order lags around P = 1/(s + 1):

    >>> import control as ct
    >>> from muarc.uncertain import ucover
    >>> P = ct.tf([1.0], [1.0, 1.0])
    >>> H = [ct.tf([k], [1.0, a]) for k, a in ((1.1, 1.2), (0.9, 0.8), (1.0, 1.3))]
    >>> U = ucover(H, P, order=1)
    >>> sorted(U.atoms), U.atoms["Delta"].bound
    (['Delta'], 1.0)

    A two-axis stage whose axes err by different amounts, one weight per axis:

    >>> import numpy as np
    >>> G = ct.ss(-np.eye(2), np.eye(2), np.eye(2), np.zeros((2, 2)))
    >>> Hs = [ct.ss(-np.eye(2), np.diag([1.0 + e, 1.0 + 10 * e]), np.eye(2), 0 * np.eye(2))
    ...       for e in (0.01, -0.02)]
    >>> U = ucover(Hs, G, order=0, kind="output", diagonal=True)
    >>> U.atoms["Delta"].shape
    (2, 2)
    """
    _check_system(nominal, "nominal", allow_frd=False)
    key = str(kind).lower() if isinstance(kind, str) else None
    if key not in _KINDS:
        raise UncertainDimensionError(
            f"kind: expected 'input', 'output' or 'additive', found {kind!r}"
        )
    kind = _KINDS[key]
    shape = (nominal.noutputs, nominal.ninputs)
    if kind != "additive" and shape[0] != shape[1]:
        raise UncertainDimensionError(
            f"nominal: expected a square model for kind={kind!r}, found "
            f"{shape[0]}x{shape[1]}; use kind='additive'"
        )
    w = None if omega is None else np.asarray(omega, dtype=float)
    H, w = _responses(samples, shape, w)
    P = np.moveaxis(
        np.asarray(ct.frequency_response(nominal, w).complex).reshape((*shape, w.size)), -1, 0
    )
    bounds = _channel_bounds([cover_error(h, P, kind) for h in H], bool(diagonal))
    # a zero error (a sample equal to the nominal) needs no cover there
    bounds = np.maximum(bounds, 1e-12 * max(1.0, float(np.max(bounds))))
    n = bounds.shape[1]
    if diagonal:
        weights = [
            fit_uncertainty_weight(w, bounds[:, k], order=order, max_order=max_order).tf
            for k in range(n)
        ]
    else:
        weights = [
            fit_uncertainty_weight(w, bounds[:, 0], order=order, max_order=max_order).tf
        ] * n
    W = USS._coerce(_weight_system(weights))
    P0 = USS._coerce(nominal)
    if kind == "input":
        return P0 * (np.eye(n) + W * ultidyn(name, (n, n)))
    if kind == "output":
        return (np.eye(n) + W * ultidyn(name, (n, n))) * P0
    return P0 + W * ultidyn(name, shape)
