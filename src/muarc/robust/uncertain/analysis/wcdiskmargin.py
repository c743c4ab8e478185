"""Worst-case disk margin of an uncertain feedback loop (MATLAB ``wcdiskmargin``).

The disk margin of a loop L (unit negative feedback) for the σ-skewed disk is
α = 1/‖S + (σ − 1)/2·I‖∞ with S = (I + L)⁻¹, the small-gain bound of the
complex disk perturbation δ (|δ| < α) closing around T_σ = S + (σ − 1)/2·I
(Seiler, Packard & Gahinet 2020, "An introduction to disk margins", §3, the
disk D(α, σ) and its robust-stability condition; independent δ_i per channel
for the multiloop margin, a μ problem).  With L = L(Δ) uncertain the worst-case
margin over the stated uncertainty is

    α_wc = min_{Δ ∈ B} α(L(Δ)),

a skewed μ problem: append the disk block(s) scaled by α to the uncertainty
(kept at level 1) and find the α where the robust stability margin m(α) of
that loop crosses 1 (:func:`muarc.robust.uncertain.analysis.robgain.skewed_margin`).  m_lower ≥ 1
certifies α_wc ≥ m_lower·α; robstab's destabiliser with m_upper ≤ 1 has an
uncertainty part Δ* in the unit ball whose loop L(Δ*) has disk margin ≤
m_upper·α — checked here with :func:`muarc.robust.diskmargin` of L(Δ*).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import control as ct
import numpy as np

from muarc.robust.margins.diskmargin import diskmargin
from muarc.robust.margins.disks import disk_gain_phase
from muarc.robust.uncertain.analysis.robgain import skewed_margin
from muarc.robust.uncertain.errors import UncertainDimensionError, UncertainTypeError
from muarc.robust.uncertain.models.atoms import ultidyn
from muarc.robust.uncertain.models.sampling import usubs
from muarc.robust.uncertain.models.umat import assemble
from muarc.robust.uncertain.models.uss import USS, feedback

__all__ = ["WcDiskMarginResult", "wcdiskmargin"]

#: relative excess of the substituted loop's disk margin over the claimed upper bound
#: still accepted: the destabiliser is bisected to ~1e-9 and diskmargin's H∞ norm is
#: computed to ~1e-7 relative
_VERIFY_RTOL = 1e-6


@dataclass(frozen=True)
class WcDiskMarginResult:
    """Worst-case disk margin bounds over the uncertainty.

    Attributes
    ----------
    lower, upper : float
        lower ≤ min_Δ α(L(Δ)) ≤ upper (disk size α, dimensionless; 0 if the loop is
        not robustly stable for the stated uncertainty).
    gain_margin : (float, float)
        Gain interval of the disk of size ``lower`` (σ-skewed).
    phase_margin : float
        Degrees, phase margin of the disk of size ``lower``.
    critical_frequency : float
        rad/s where the worst loop's disk perturbation crosses the axis (nan if none).
    worst_perturbation : dict
        atom name → value (atom units) of Δ*, accepted by ``usubs``; empty if none
        was verified.
    worst_disk_margin : float
        ``diskmargin`` of the loop at ``worst_perturbation`` (≤ upper up to rounding).
    nominal_disk_margin : float
    sigma : float
    history : tuple of (alpha, m_lower, m_upper)
    seconds : float
    """

    lower: float
    upper: float
    gain_margin: tuple[float, float]
    phase_margin: float
    critical_frequency: float
    worst_perturbation: dict[str, Any]
    worst_disk_margin: float
    nominal_disk_margin: float
    sigma: float
    history: tuple[tuple[float, float, float], ...] = field(default=(), repr=False)
    seconds: float = 0.0


def _loop(L: Any, C: Any, at: str) -> USS:
    if at not in ("input", "output"):
        raise UncertainTypeError(f"at: expected 'input' or 'output', found {at!r}")
    for x, nm in ((L, "L"), (C, "C")):
        if x is not None and not isinstance(x, USS | ct.StateSpace | ct.TransferFunction):
            raise UncertainTypeError(
                f"{nm}: expected an uncertain system (USS) or control.StateSpace/"
                f"TransferFunction, found {type(x).__name__}"
            )
    Lu = USS._coerce(L)
    if C is not None:  # u = −C y, broken at the plant's inputs (L = C P) or outputs (P C)
        Lu = USS._coerce(C) * Lu if at == "input" else Lu * USS._coerce(C)
    if Lu.ninputs != Lu.noutputs:
        raise UncertainDimensionError(
            f"L: expected a square loop transfer, found {Lu.noutputs} outputs and "
            f"{Lu.ninputs} inputs"
        )
    return Lu


def _disk_name(L: USS) -> str:
    name = "disk"
    while any(a.startswith(name) for a in L.atoms):
        name += "_"
    return name


def _nominal_margin(Lss: ct.StateSpace, sigma: float, multi: bool) -> float:
    if multi:
        return float(diskmargin(Lss, sigma=sigma, multiloop=True).disk_margin)
    return float(diskmargin(Lss, sigma=sigma).disk_margin)


def wcdiskmargin(
    L: Any,
    C: Any = None,
    sigma: float = 0.0,
    *,
    at: str = "input",
    omega: Any = None,
    rng: np.random.Generator | None = None,
    rtol: float = 1e-3,
    max_iter: int = 10,
    **robstab_options: Any,
) -> WcDiskMarginResult:
    """Worst-case disk margin of an uncertain loop over its stated uncertainty.

    Parameters
    ----------
    L : USS or control.StateSpace/TransferFunction
        Loop transfer (square), unit negative feedback; with ``C``, the plant P.
    C : USS or control.StateSpace/TransferFunction, optional
        Controller of the loop u = −C y.
    sigma : float
        Disk skew (0 balanced), as in :func:`muarc.robust.diskmargin`.
    at : {"input", "output"}
        With ``C``: the loop is broken at the plant's inputs (L = C P, disks on
        every input at once) or at its outputs (L = P C).  The same for SISO.
    omega, rng, **robstab_options
        Passed to :func:`muarc.uncertain.robstab`.
    rtol : float
        Stop when upper ≤ lower·(1 + rtol).
    max_iter : int
        Maximum robstab evaluations.

    Returns
    -------
    WcDiskMarginResult
        For a MIMO loop the margin is the multiloop one (independent disks in every
        channel at once, ``diskmargin(..., multiloop=True)``).

    Examples
    --------
    L = k/(s + 1)³ with k ∈ [1, 3]: the disk margin falls with the gain, so the
    worst case is k = 3 (a grid of ``diskmargin`` over k gives 0.5521 there).

    >>> import control as ct
    >>> from muarc.uncertain import ureal, uss, wcdiskmargin
    >>> L = uss(ct.tf([1.0], [1.0, 3.0, 3.0, 1.0])) * ureal("k", 2.0, plusminus=1.0)
    >>> r = wcdiskmargin(L)
    >>> round(r.lower, 2), round(r.upper, 2), round(r.worst_perturbation["k"], 2)
    (0.55, 0.55, 3.0)
    """
    t0 = time.perf_counter()
    Lu = _loop(L, C, at)
    if isinstance(sigma, bool) or not isinstance(sigma, int | float) or not np.isfinite(sigma):
        raise UncertainTypeError(f"sigma: expected a finite real number, found {sigma!r}")
    sigma = float(sigma)
    n = Lu.ninputs
    multi = n > 1
    nom = _nominal_margin(Lu.nominal, sigma, multi)
    gm0, pm0 = disk_gain_phase(0.0, sigma)
    if not nom > 0.0:  # the nominal loop is unstable
        return WcDiskMarginResult(0.0, 0.0, gm0, pm0, np.nan, {}, nom, nom, sigma, (), 0.0)
    S = feedback(np.eye(n), Lu)
    T = S + (sigma - 1.0) / 2.0 * np.eye(n)
    name = _disk_name(Lu)
    disks = [ultidyn(f"{name}{i}", (1, 1)) for i in range(n)]
    D = assemble([[disks[i] if i == j else 0.0 for j in range(n)] for i in range(n)])

    def loop(alpha: float) -> USS:
        return feedback(T, alpha * D, sign=1)

    def verify(res, alpha):
        vals = {k: v for k, v in res.destabilizing.items() if not k.startswith(name)}
        Ls = usubs(Lu, vals) if vals else Lu.nominal
        if isinstance(Ls, USS):
            Ls = Ls.nominal
        dm = _nominal_margin(Ls, sigma, multi)
        return dm <= alpha * res.upper * (1.0 + _VERIFY_RTOL), vals, dm

    sk = skewed_margin(
        loop,
        verify,
        nom,
        omega=omega,
        rng=rng,
        rtol=rtol,
        max_iter=max_iter,
        robstab_options=robstab_options,
    )
    vals, dm, crit = sk.best
    gm, pm = disk_gain_phase(sk.lower, sigma)
    return WcDiskMarginResult(
        lower=sk.lower,
        upper=sk.upper,
        gain_margin=gm,
        phase_margin=pm,
        critical_frequency=crit,
        worst_perturbation=vals,
        worst_disk_margin=dm,
        nominal_disk_margin=nom,
        sigma=sigma,
        history=sk.history,
        seconds=time.perf_counter() - t0,
    )
