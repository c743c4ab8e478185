"""The paper's stage with real parametric uncertainty, and its D-G-K design.

The paper's design (§4.2) lumps every uncertainty into one complex
multiplicative block ``G (1 + wunc Δ)``.  Here the parameters of the nominal
``G1 G2`` (eq. 7) that the paper varies are uncertain *real* parameters
(:func:`muarc.uncertain.ureal`), next to the same complex block for the
high-frequency dynamics G3:

- the mass ``M`` of G1 (the twin: 0.61 kg plus a load up to 0.2 kg);
- the damping ``B`` of G1 (friction varies with speed, §5);
- the stiffness ``k = ω_r²`` of the bearing mode of G2 (its resonance).

Each atom enters once (a minimal LFT): G1 = 1/(M s² + B s) is the loop
``v' = (u − B v)/M``, and G2 = N(s) / ((s² + b s + k)(s + p)) is realised so
that ``k`` is a single entry of ``A`` (the output ``N(s)`` of the lag state
``r`` uses ``r'' = z' − p (z − p r)``, with ``z`` the mode's position).

:func:`design_dgk` runs D-G-K iteration (:func:`muarc.uncertain.musyn`, Young
1996) on that model at the performance scale ρ of the complex design, and
:func:`analyse_on_real_model` compares any controller on it: robust stability
margin (:func:`muarc.uncertain.robstab`, mixed μ) and μ_RP (mixed μ with the
2 × 2 performance block).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np

from muarc.robust.mu.mussv import mussv
from muarc.robust.reduction import reduce_controller
from muarc.robust.uncertain.errors import UncertainError
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.generalized_plant import (
    UNIT_SCALE,
    controller_to_metres,
    paper_weights,
)
from muarc.uncertain import interconnect, lftdata, musyn, robstab, ultidyn, ureal, uss

__all__ = [
    "REAL_RANGES",
    "RealModelAnalysis",
    "RealUncertaintyDesign",
    "analyse_on_real_model",
    "design_dgk",
    "mirror_slow_unstable_poles",
    "uncertain_stage",
    "uncertain_generalized_plant",
]

#: ranges (fractions of nominal): M −10 … +50 % (a load up to 0.2 kg on the
#: twin's 0.61 kg, from eq. 7's 0.56), B ±30 % (the twin's friction spread is
#: ±33 %), bearing stiffness ω_r² ±10 %
REAL_RANGES: Mapping[str, tuple[float, float]] = {
    "M": (-0.10, 0.50),
    "B": (-0.30, 0.30),
    "k_bearing": (-0.10, 0.10),
}


def uncertain_stage(
    M: float = paper.G1_MASS,
    B: float = paper.G1_DAMPING,
    ranges: Mapping[str, tuple[float, float]] | None = None,
):
    """``G1 G2`` of eq. 7 with uncertain real ``M``, ``B`` and bearing stiffness ``ω_r²``.

    Parameters
    ----------
    M, B : float
        Nominal mass (kg) and damping (N·s/m) of G1.
    ranges : mapping, optional
        Relative ranges ``(lo, hi)`` of ``"M"``, ``"B"``, ``"k_bearing"``
        (default :data:`REAL_RANGES`).

    Returns
    -------
    muarc.uncertain.USS
        Input ``u_p`` (force), output ``e`` (position, m); 5 states.

    Examples
    --------
    >>> G = uncertain_stage()
    >>> sorted(G.atoms), G.nstates
    (['B', 'M', 'k_bearing'], 5)
    >>> w = [10.0, 300.0]  # rad/s: the nominal is eq. 7's G1 G2
    >>> ref = (paper.G1() * paper.G2())(1j * np.array(w))
    >>> bool(np.allclose(G.nominal(1j * np.array(w)).ravel(), ref, rtol=1e-9))
    True
    """
    r = dict(REAL_RANGES if ranges is None else ranges)
    m = ureal("M", M, range=(M * (1 + r["M"][0]), M * (1 + r["M"][1])))
    b = ureal("B", B, range=(B * (1 + r["B"][0]), B * (1 + r["B"][1])))
    n2, n1, n0 = paper.G2_GAIN * paper.G2_NUM
    p = 800.0  # the lag pole of G2 (rad/s)
    _, bm, kr = np.polydiv(paper.G2_DEN, [1.0, p])[0]
    k = ureal("k_bearing", kr, range=(kr * (1 + r["k_bearing"][0]), kr * (1 + r["k_bearing"][1])))
    # G2: states kr [z, z'] and kr p r: z'' = v - bm z' - k z, r' = z - p r; f = N(s) r
    # (scaled by kr and kr p so that the entries coupling into G1 stay moderate)
    g2 = uss(
        [[0.0, 1.0, 0.0], [-k, -bm, 0.0], [p, 0.0, -p]],
        [[0.0], [kr], [0.0]],
        [[(n1 - n2 * p) / kr, n2 / kr, (n0 - n1 * p + n2 * p * p) / (kr * p)]],
        [[0.0]],
    ).with_labels(inputs="u_p", outputs="f")
    # G1: v' = (f - B v) / M, x' = v
    inv_m = uss(1.0 / m).with_labels(inputs="f_net", outputs="acc")
    damp = uss(b).with_labels(inputs="v", outputs="f_b")
    integ_v = ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], inputs="acc", outputs="v")
    integ_x = ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], inputs="v", outputs="e")
    net = ct.summing_junction(inputs=["f", "-f_b"], output="f_net")
    return interconnect([g2, inv_m, damp, integ_v, integ_x, net], ["u_p"], ["e"])


def uncertain_generalized_plant(
    G_unc=None,
    weights: Mapping | None = None,
    units: str = "um",
    perf_scale: float = 1.0,
):
    """Fig. 3 with the uncertain stage: inputs ``[d, n, u]``, outputs ``[z_e, z_u, y]``.

    The same signals as :func:`~muarc.studies.chen2013.generalized_plant.paper_generalized_plant`,
    with ``w_unc = Δ z_unc`` closed inside (``Δ`` a 1 × 1 ``ultidyn``, ``‖Δ‖∞ ≤ 1``),
    and the stage ``G_unc`` (default :func:`uncertain_stage`) in place of ``G``.

    Parameters
    ----------
    G_unc : muarc.uncertain.USS, optional
        Uncertain stage, input ``u_p``, output ``e`` (m).
    weights : mapping, optional
        Overrides of the eq. 19 weights.
    units : {"um", "m"}
        Unit of the measurement ``y``.
    perf_scale : float
        ρ multiplying ``[z_e, z_u]``.

    Returns
    -------
    muarc.uncertain.USS

    Examples
    --------
    >>> P = uncertain_generalized_plant()
    >>> P.input_labels, P.output_labels, sorted(P.atoms)
    (('d', 'n', 'u'), ('z_e', 'z_u', 'y'), ['B', 'Delta', 'M', 'k_bearing'])
    """
    w = paper_weights(weights)
    se = UNIT_SCALE[units]
    G_unc = uncertain_stage() if G_unc is None else G_unc
    rho = float(perf_scale)

    def lab(sys, i, o):
        return (
            ct.ss(sys, inputs=i, outputs=o)
            if not np.isscalar(sys)
            else ct.ss([], [], [], [[float(sys)]], inputs=i, outputs=o)
        )

    unc = (uss(ct.ss(w["wunc"])) * ultidyn("Delta", 1)).with_labels(inputs="u", outputs="w_unc")
    blocks = [
        G_unc,
        unc,
        lab(w["wd"], "d", "dw"),
        lab(w["wn"], "n", "nw"),
        lab(rho * w["we"], "e", "z_e"),
        lab(rho * ct.ss(w["wu"]), "u", "z_u"),
        ct.summing_junction(inputs=["u", "w_unc", "dw"], output="u_p"),
        ct.ss([], [], [], [[-se, -se]], inputs=["e", "nw"], outputs="y"),
    ]
    return interconnect(blocks, ["d", "n", "u"], ["z_e", "z_u", "y"])


@dataclass(frozen=True)
class RealModelAnalysis:
    """A controller on the real-parameter model (:func:`analyse_on_real_model`).

    Attributes
    ----------
    rs_margin, rs_margin_lower : float
        Robust-stability margin (:func:`muarc.uncertain.robstab`): upper and lower bounds
        (1 = the stated ranges and ``‖Δ‖∞ ≤ 1``).
    omega_rs : float
        Critical frequency (rad/s).
    mu_rp : float
        Peak of the mixed-μ upper bound with the performance block (ρ-scaled).
    omega, mu_rp_curve : numpy.ndarray
        Grid (rad/s) and the mixed-μ RP upper bound on it.
    omega_rs_curve, mu_rs_curve : numpy.ndarray
        robstab's grid (rad/s) and its μ upper bound (uncertainty blocks only).
    destabilizing : dict
        Parameter values of the smallest destabilising perturbation found.
    """

    rs_margin: float
    rs_margin_lower: float
    omega_rs: float
    mu_rp: float
    omega: np.ndarray
    mu_rp_curve: np.ndarray
    omega_rs_curve: np.ndarray
    mu_rs_curve: np.ndarray
    destabilizing: Mapping[str, object]


def analyse_on_real_model(P_unc, K_um, omega: np.ndarray) -> RealModelAnalysis:
    """Robust stability (robstab) and μ_RP (mixed μ) of ``u = K_um y`` on ``P_unc``.

    Parameters
    ----------
    P_unc : muarc.uncertain.USS
        :func:`uncertain_generalized_plant` (inputs ``[d, n, u]``, outputs ``[z_e, z_u, y]``).
    K_um : control.StateSpace
        Controller, input ``y`` (µm), output ``u``.
    omega : numpy.ndarray
        Grid of the μ curves (rad/s).

    Returns
    -------
    RealModelAnalysis

    Examples
    --------
    The printed K of eq. 20 (input in m) on a coarse grid:

    >>> a = analyse_on_real_model(uncertain_generalized_plant(), paper.K_paper() * 1e-6,
    ...                           np.geomspace(1.0, 1e4, 9))
    >>> bool(0.5 < a.rs_margin < 1.0), bool(a.mu_rp > 50)  # rho = 1: RP floor 100 below 20 rad/s
    (True, True)
    """
    omega = np.asarray(omega, dtype=float)
    k = ct.ss(K_um, inputs="y", outputs="u")
    T = interconnect([P_unc, k], ["d", "n"], ["z_e", "z_u"])
    rs = robstab(T)
    M, blk, _ = lftdata(T)
    nd = int(sum(abs(r) if c == 0 else r for r, c in blk))  # inputs fed by Δ (w = Δ z)
    nz = int(sum(abs(r) if c == 0 else c for r, c in blk))
    resp = np.asarray(ct.frequency_response(M, omega).complex)  # (outputs, inputs, nw)
    m = np.moveaxis(resp, -1, 0)
    blk_rp = np.vstack([blk, [[m.shape[2] - nd, m.shape[1] - nz]]])
    mu_rp = np.asarray(mussv(m, blk_rp, lower=False).upper, dtype=float)
    return RealModelAnalysis(
        rs_margin=float(rs.upper),
        rs_margin_lower=float(rs.lower),
        omega_rs=float(rs.critical_frequency),
        mu_rp=float(np.max(mu_rp)),
        omega=omega,
        mu_rp_curve=mu_rp,
        omega_rs_curve=np.asarray(rs.omega, dtype=float),
        mu_rs_curve=np.asarray(rs.mu_upper, dtype=float),
        destabilizing={k_: v for k_, v in rs.destabilizing.items()},
    )


def mirror_slow_unstable_poles(K, max_rate: float = 1e-5) -> tuple[ct.StateSpace, int]:
    """``K`` with its poles ``0 < Re p <= max_rate`` (rad/s) moved to ``-Re p``.

    A full-order H∞ K-step on a plant with an integrator can return a controller
    with a pole at ``+1e-6`` rad/s, which the sampled-data runs refuse.  Over a
    run of ``T`` seconds such a mode grows by ``exp(Re p · T) - 1 <= 1e-4`` for
    ``T <= 10`` s, so mirroring it changes nothing the runs can see; the
    robustness analyses use the controller as designed.

    Parameters
    ----------
    K : control.StateSpace
    max_rate : float
        Largest real part moved (rad/s).

    Returns
    -------
    (control.StateSpace, int)
        The controller and the number of poles moved (0: ``K`` itself).

    Examples
    --------
    >>> K = ct.ss([[2e-6, 0.0], [0.0, -3.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]])
    >>> K2, n = mirror_slow_unstable_poles(K)
    >>> n, np.sort(K2.poles().real).round(9).tolist()  # rad/s
    (1, [-3.0, -2e-06])
    """
    k = ct.ss(K)
    lam, V = np.linalg.eig(k.A) if k.nstates else (np.zeros(0), np.eye(0))
    move = (lam.real > 0) & (lam.real <= max_rate)
    if not np.any(move) or np.linalg.cond(V) > 1e8:
        return k, 0
    lam2 = np.where(move, -lam.real + 1j * lam.imag, lam)
    a = np.real(V @ np.diag(lam2) @ np.linalg.inv(V))
    return ct.ss(a, k.B, k.C, k.D), int(np.sum(move))


@dataclass(frozen=True)
class RealUncertaintyDesign:
    """Result of :func:`design_dgk`.

    Attributes
    ----------
    K, K_um : control.StateSpace
        D-G-K controller, input in m (eq. 20 convention) and in µm (full order).
    K_reduced_um : control.StateSpace or None
        Its balanced truncation to ``max_order`` states, or None.
    K_run : control.StateSpace
        ``K`` for the sampled-data runs (:func:`mirror_slow_unstable_poles`).
    notes : tuple of str
    rho : float
        Performance scale (that of the complex design).
    mu_peak : float
        Mixed-μ RP peak that D-G-K reports.
    dgk : RealModelAnalysis
        ``K`` on the real-parameter model it was designed for.
    complex_design : RealModelAnalysis
        The complex-only design's controller on the same model.
    time_s : float
        Wall time (s) of the design and both analyses.
    status : str
        Stop reason of :func:`muarc.uncertain.musyn`.
    """

    K: ct.StateSpace
    K_um: ct.StateSpace
    K_reduced_um: ct.StateSpace | None
    K_run: ct.StateSpace
    notes: tuple[str, ...]
    rho: float
    mu_peak: float
    dgk: RealModelAnalysis
    complex_design: RealModelAnalysis
    time_s: float
    status: str

    @property
    def order(self) -> int:
        """States of the D-G-K controller."""
        return int(self.K_um.nstates)


def design_dgk(
    K_complex_um,
    rho: float,
    omega: np.ndarray,
    *,
    G_unc=None,
    weights: Mapping | None = None,
    max_iter: int = 3,
    max_d_order: int = 1,
    g_poles: int = 1,
    max_order: int | None = None,
) -> RealUncertaintyDesign:
    """D-G-K design on the real-parameter model, compared with a complex-only design's K.

    Parameters
    ----------
    K_complex_um : control.StateSpace
        The complex-only design's controller (input in µm).
    rho : float
        Performance scale (that of the complex design).
    omega : numpy.ndarray
        Design grid (rad/s).
    G_unc : muarc.uncertain.USS, optional
        Uncertain stage (default :func:`uncertain_stage`).
    weights : mapping, optional
        Overrides of the eq. 19 weights.
    max_iter, max_d_order, g_poles : int
        D-G-K iterations, D-scale order and poles of the G-scalings
        (:func:`muarc.uncertain.musyn`).  Low orders keep the K-step plant, and so
        the controller, small (each G pole adds states per real channel).
    max_order : int, optional
        Also reduce the controller to this order (weighted balanced truncation).

    Returns
    -------
    RealUncertaintyDesign

    Examples
    --------
    It runs D-G-K on a 16-state plant (seconds), so it is not run as a doctest:

    >>> d = design_dgk(K_um, 0.75, np.geomspace(0.1, 1e5, 61))  # doctest: +SKIP
    >>> d.dgk.rs_margin > 1  # doctest: +SKIP
    True
    """
    t0 = time.perf_counter()
    P = uncertain_generalized_plant(G_unc, weights, units="um", perf_scale=rho)
    omega = np.asarray(omega, dtype=float)
    res = musyn(
        P,
        1,
        1,
        omega=omega,
        max_iter=int(max_iter),
        max_d_order=int(max_d_order),
        g_poles=int(g_poles),
    )
    K_um = ct.ss(res.K)
    K_red = None
    if max_order is not None and K_um.nstates > max_order:
        try:
            K_red = reduce_controller(K_um, int(max_order), method="balanced").K
        except (UncertainError, ValueError, RuntimeError):
            K_red = None
    K_m = ct.ss(controller_to_metres(K_um, "um"))
    K_run, moved = mirror_slow_unstable_poles(K_m)
    notes = (
        ()
        if not moved
        else (
            f"{moved} pole(s) of the D-G-K controller with 0 < Re p <= 1e-5 rad/s mirrored "
            "for the runs on the twin (the analyses use the controller as designed)",
        )
    )
    return RealUncertaintyDesign(
        K=K_m,
        K_um=K_um,
        K_reduced_um=K_red,
        K_run=K_run,
        notes=notes,
        rho=float(rho),
        mu_peak=float(res.mu_peak),
        dgk=analyse_on_real_model(P, K_um, omega),
        complex_design=analyse_on_real_model(P, K_complex_um, omega),
        time_s=time.perf_counter() - t0,
        status=res.status,
    )
