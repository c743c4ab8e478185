"""Every number of the source paper, with its equation number.

Source: Chen, Yao, Wang, "mu-Synthesis Based Adaptive Robust Control of
Linear-Motor-Driven Stages with High-Frequency Flexible Modes", 6th IFAC
Symposium on Mechatronic Systems, 2013.

Units: position in m, time in s, frequency in rad/s, the control input ``u``
in the paper's (normalised) force units.  The paper's printed resonance
frequency 476.5 rad/s is a typo for sqrt(2.186e5) = 467.5 rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np

__all__ = [
    "C1_SETTINGS",
    "ENCODER_RESOLUTION_M",
    "IDENT_FS_HZ",
    "PID_GAINS",
    "PUBLISHED_TABLE1_LOW",
    "RS_MARGIN_PUBLISHED",
    "SAMPLE_RATE_HZ",
    "TIME_DOMAIN",
    "TRAJECTORY",
    "C1Settings",
    "G1",
    "G2",
    "G3",
    "K_paper",
    "P",
    "transfer_functions",
    "weights",
]

s = ct.tf("s")


def _poly(*factors: list[float]) -> np.ndarray:
    """Product of polynomials given by coefficient lists (highest power first)."""
    out = np.array([1.0])
    for f in factors:
        out = np.polymul(out, np.asarray(f, dtype=float))
    return out


# --------------------------------------------------------------------------
# Identified model, eq. (6)-(7):  P(s) = G1(s) G2(s) G3(s)
# --------------------------------------------------------------------------
#: eq. (7): rigid body, M = 0.56, B = 12.3 (frequency-domain fit)
G1_MASS = 0.56
G1_DAMPING = 12.3

#: eq. (7): fundamental flexible mode (anti-resonance 285.5 rad/s,
#: resonance 467.5 rad/s) and a first-order lag at 800 rad/s
G2_GAIN = 2145.6
G2_NUM = _poly([1.0, 32.0, 8.15e4])
G2_DEN = _poly([1.0, 40.0, 2.186e5], [1.0, 800.0])

#: eq. (7): high-frequency dynamics above 1000 rad/s (the uncertain part)
G3_GAIN = 7.825e3
G3_NUM = _poly([1.0, 2000.0], [1.0, 180.0, 1.474e6], [1.0, 144.5, 2.324e6], [1.0, 103.0, 4.9e6])
G3_DEN = _poly(
    [1.0, 3000.0],
    [1.0, 4000.0],
    [1.0, 120.0, 1.774e6],
    [1.0, 112.3, 2.436e6],
    [1.0, 84.0, 5.066e6],
)

#: anti-resonance and resonance of G2 (rad/s), paper §3
OMEGA_AR = float(np.sqrt(8.15e4))  # 285.5
OMEGA_R = float(np.sqrt(2.186e5))  # 467.5 (printed 476.5: typo)


def G1() -> ct.TransferFunction:
    """Rigid-body factor of eq. (7): 1 / (0.56 s^2 + 12.3 s).

    Returns
    -------
    control.TransferFunction
        u -> position (m per input unit).

    Examples
    --------
    >>> round(1 / abs(complex(G1()(1j))), 3)  # |1/G1(j 1 rad/s)|, input units per m
    12.313
    """
    return ct.tf([1.0], [G1_MASS, G1_DAMPING, 0.0])


def G2() -> ct.TransferFunction:
    """Fundamental flexible mode and 800 rad/s lag of eq. (7); DC gain 1.

    Returns
    -------
    control.TransferFunction
        Dimensionless, 3rd order (the printed coefficients give a DC gain of 0.99992).

    Examples
    --------
    >>> round(float(G2().dcgain()), 4), G2().poles().size
    (0.9999, 3)
    """
    return ct.tf(G2_GAIN * G2_NUM, G2_DEN)


def G3() -> ct.TransferFunction:
    """High-frequency factor of eq. (7) (above ~1000 rad/s); DC gain 1.

    Returns
    -------
    control.TransferFunction
        Dimensionless, 8th order (the printed coefficients give a DC gain of 0.99992).

    Examples
    --------
    >>> round(float(G3().dcgain()), 4), G3().poles().size
    (0.9999, 8)
    """
    return ct.tf(G3_GAIN * G3_NUM, G3_DEN)


def P() -> ct.TransferFunction:
    """Full identified plant P = G1 G2 G3 of eq. (6).

    Returns
    -------
    control.TransferFunction
        u -> position (m per input unit), 13th order.

    Examples
    --------
    >>> P().poles().size
    13
    """
    return G1() * G2() * G3()


# --------------------------------------------------------------------------
# mu-synthesis controller, eq. (20): 9th order, strictly proper
# --------------------------------------------------------------------------
K_GAIN = 9.75e7
K_NUM = _poly(
    [1.0, 2e4],
    [1.0, 4362.0],
    [1.0, 800.0],
    [1.0, 3000.0],
    [1.0, 122.9, 7753.0],
    [1.0, 38.2, 2.137e5],
)
K_DEN = _poly(
    [1.0, 4422.0],
    [1.0, 3012.0],
    [1.0, 0.5574],
    [1.0, 120.4, 82270.0],
    [1.0, 3987.0, 5.783e6],
    [1.0, 2199.0, 4.683e6],
)

#: reported robust-stability margin of the eq. (20) design (section 4)
RS_MARGIN_PUBLISHED = 1.13


def K_paper() -> ct.TransferFunction:
    """The printed mu-synthesis controller K(s) of eq. (20) (e in m -> u_fb).

    Returns
    -------
    control.TransferFunction
        Error (m) -> u_fb (input units), 9th order, strictly proper.

    Examples
    --------
    >>> K = K_paper()
    >>> K.poles().size, K.zeros().size
    (9, 8)
    """
    return ct.tf(K_GAIN * K_NUM, K_DEN)


# --------------------------------------------------------------------------
# Weights of eq. (19)
# --------------------------------------------------------------------------
def weights() -> dict[str, ct.TransferFunction]:
    """The five design weights of eq. (19).

    Returns
    -------
    dict
        ``wunc = 2 (G3 - 1)``, ``wd = 100/(s/20 + 1)``,
        ``wn = 0.5e-6 (s + 100)/(s + 500)``, ``wu = (s/200 + 1)/(s/20000 + 1)``,
        ``we = 10000`` (all ``control.TransferFunction``; ``wn`` in m per noise
        unit, ``we`` per m of error).

    Examples
    --------
    >>> w = weights()
    >>> sorted(w), float(w["we"].dcgain()), round(float(w["wd"].dcgain()), 6)
    (['wd', 'we', 'wn', 'wu', 'wunc'], 10000.0, 100.0)
    """
    one = ct.tf([1.0], [1.0])
    wunc = ct.minreal(2.0 * (G3() - one), verbose=False)
    return {
        "wunc": wunc,
        "wd": ct.tf([100.0], [1.0 / 20.0, 1.0]),
        "wn": ct.tf([0.5e-6, 0.5e-6 * 100.0], [1.0, 500.0]),
        "wu": ct.tf([1.0 / 200.0, 1.0], [1.0 / 20000.0, 1.0]),
        "we": ct.tf([10000.0], [1.0]),
    }


def transfer_functions() -> dict[str, ct.TransferFunction]:
    """The paper's transfer functions (continuous time).

    Returns
    -------
    dict
        Keys ``"G1", "G2", "G3", "P"`` (eq. 6-7, u -> position in m) and ``"K"``
        (eq. 20, error in m -> u).

    Examples
    --------
    >>> tfs = transfer_functions()
    >>> sorted(tfs), tfs["K"].poles().size, tfs["P"].poles().size
    (['G1', 'G2', 'G3', 'K', 'P'], 9, 13)
    """
    return {"G1": G1(), "G2": G2(), "G3": G3(), "P": P(), "K": K_paper()}


# --------------------------------------------------------------------------
# Time-domain identification, section 2 (least squares on eq. 1)
# --------------------------------------------------------------------------
#: M (input units per m/s^2), B (per m/s), Af (Coulomb level of Af*arctan(beta v))
TIME_DOMAIN = {"M": 0.61, "B": 0.23, "Af": 0.15}


# --------------------------------------------------------------------------
# Experiments, section 5
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class C1Settings:
    """Adaptive feedforward settings of controller C1 (section 5, eqs. 11-17)."""

    theta_min: tuple[float, float, float, float] = (0.5, 0.08, 0.05, -1.0)
    theta_max: tuple[float, float, float, float] = (0.7, 0.45, 0.35, 1.0)
    alpha: float = 0.02  # forgetting factor, eq. (16)
    nu: float = 0.1  # normalisation, eq. (16)-(17)
    rho_M: float = 1000.0  # covariance bound, eq. (16)
    gamma0: tuple[float, float, float, float] = (1.0, 10.0, 100.0, 100.0)  # diag of Gamma(0)
    theta0: tuple[float, float, float, float] = (0.5, 0.2, 0.1, 0.0)
    tau_f: float = 0.004  # Hf(s) = 1/(tau_f s + 1)^2, eq. (13)-(15)
    filter_order: int = 2


C1_SETTINGS = C1Settings()

#: PID gains of controller C2 (section 5): u_fb = kp e + ki int(e) + kd de/dt
PID_GAINS = {"kp": 15000.0, "ki": 300000.0, "kd": 120.0}

#: control loop sampling rate (Hz), section 5
SAMPLE_RATE_HZ = 5000.0
#: linear encoder resolution (m), section 2
ENCODER_RESOLUTION_M = 0.5e-6
#: identification sampling rate (Hz) and multisine lines (Hz), section 2
IDENT_FS_HZ = 10000.0
IDENT_LINES_HZ = (1, 4999)

#: point-to-point trajectories, section 5 (acceleration not given in the paper)
TRAJECTORY = {"travel_m": 0.4, "vmax_low": 0.4, "vmax_high": 1.0, "final_window_s": 10.0}

#: Table 1 (low speed), the only surviving table of section 5; micrometres
PUBLISHED_TABLE1_LOW = {
    "C1": {"eM_um": 67.9, "eF_um": 36.9},
    "C2": {"eM_um": 84.7, "eF_um": 84.1},
}
