"""Motion stages of four common kinds, built from physical parameters with numpy.

This module is the *truth* of the stage gallery: it knows nothing of muarc. Each
stage is a force (N) to position (m) plant built from masses, springs, dampers
and modal data, with an input delay (amplifier, encoder, bus) and, for one of
them, a current-loop lag. Measured FRFs are drawn from the exact response with
multiplicative complex noise; a controller designed from such a file is judged
here on the *true* plant, sampled with a zero-order hold, its delay (including
the fractional part) and one sample of computation delay.

Stages (``stages()``):

``belt_drive``
    Two-mass belt (or ball-screw) drive: motor side m1 = 0.8 kg, carriage
    m2 = 2.5 kg, belt stiffness 4e5 N/m, belt damping 30 N s/m, viscous
    friction 5 N s/m at the motor; motor encoder (collocated). First mode
    129.3 Hz, anti-resonance 63.7 Hz. 80 us delay, 4 kHz.
``flexure_voice_coil``
    Voice coil driving 0.15 kg suspended on a flexure (25 Hz, 2 % damping), a
    collocated mode at 800 Hz and a non-collocated one at 2.2 kHz; 30 us
    delay, 20 kHz.
``gantry``
    25 kg gantry axis whose first mode (42 Hz) is non-collocated (resonance
    below anti-resonance), a collocated mode at 260 Hz; 250 us delay, 2 kHz.
``multimode``
    4 kg linear-motor stage with collocated modes at 180 and 620 Hz and a
    3 kHz current-loop lag; 50 us delay, 10 kHz.

Modal form (e.g. Preumont, *Vibration Control of Active Structures*, 3rd ed.,
eq. 2.6 and section 4.4): G(s) = 1/(m s^2 + b s + k) + sum_i r_i / (s^2 + 2
zeta_i w_i s + w_i^2). With every r_i > 0 the poles and zeros alternate
(collocated); a negative r_i puts the mode's anti-resonance above its
resonance (non-collocated).

Run ``python physics.py OUTDIR`` to write ``OUTDIR/<stage>.csv`` (header
``freq_hz,re,im``; m/N) for every stage.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import control as ct
import numpy as np
import scipy.linalg
import scipy.signal

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Stage:
    """One stage of the gallery: its physics, delay, sample rate and lines."""

    name: str
    kind: str
    description: str
    plant: ct.StateSpace  # continuous, force N -> position m, without the delay
    delay_s: float
    sample_rate_hz: float
    first_mode_hz: float  # first flexible resonance
    mass_kg: float  # the mass of the rigid-body (or suspended) line
    stiffness_n_per_m: float  # spring to ground (0: free)
    f_lines_hz: np.ndarray  # measurement lines


def _modal(m: float, b: float, k: float, modes) -> ct.StateSpace:
    """Parallel sum of the mass line and the modal terms (w in rad/s, r in 1/kg)."""
    blocks = [np.array([[0.0, 1.0], [-k / m, -b / m]])]
    Bs = [np.array([[0.0], [1.0 / m]])]
    Cs = [np.array([[1.0, 0.0]])]
    for w, zeta, r in modes:
        blocks.append(np.array([[0.0, 1.0], [-(w**2), -2.0 * zeta * w]]))
        Bs.append(np.array([[0.0], [r]]))
        Cs.append(np.array([[1.0, 0.0]]))
    A = scipy.linalg.block_diag(*blocks)
    return ct.ss(A, np.vstack(Bs), np.hstack(Cs), np.zeros((1, 1)))


def _belt_drive() -> Stage:
    m1, m2, kb, cb, b1 = 0.8, 2.5, 4.0e5, 30.0, 5.0
    # states x1, v1, x2, v2; force on the motor side, motor encoder
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-kb / m1, -(cb + b1) / m1, kb / m1, cb / m1],
            [0.0, 0.0, 0.0, 1.0],
            [kb / m2, cb / m2, -kb / m2, -cb / m2],
        ]
    )
    P = ct.ss(A, [[0.0], [1.0 / m1], [0.0], [0.0]], [[1.0, 0.0, 0.0, 0.0]], [[0.0]])
    wr = math.sqrt(kb * (1.0 / m1 + 1.0 / m2))
    return Stage(
        "belt_drive",
        "two-mass drive, collocated",
        "belt drive: motor 0.8 kg, carriage 2.5 kg, belt 4e5 N/m; motor encoder",
        P,
        80e-6,
        4000.0,
        wr / TWO_PI,
        m1 + m2,
        0.0,
        np.geomspace(2.0, 1800.0, 600),
    )


def _flexure() -> Stage:
    m, f0, z0 = 0.15, 25.0, 0.02
    k = m * (TWO_PI * f0) ** 2
    b = 2.0 * z0 * math.sqrt(k * m)
    modes = [(TWO_PI * 800.0, 0.01, 0.3 / m), (TWO_PI * 2200.0, 0.015, -0.15 / m)]
    return Stage(
        "flexure_voice_coil",
        "suspended mass, collocated + non-collocated mode, delay",
        "voice coil on a flexure: 0.15 kg at 25 Hz; modes 800 Hz (collocated), "
        "2.2 kHz (non-collocated); 30 us delay",
        _modal(m, b, k, modes),
        30e-6,
        20000.0,
        800.0,
        m,
        k,
        np.geomspace(1.0, 8000.0, 800),
    )


def _gantry() -> Stage:
    M, b = 25.0, 40.0
    modes = [(TWO_PI * 42.0, 0.015, -0.4 / M), (TWO_PI * 260.0, 0.02, 0.2 / M)]
    return Stage(
        "gantry",
        "rigid body, non-collocated first mode",
        "gantry axis 25 kg; first mode 42 Hz non-collocated, 260 Hz collocated; 250 us delay",
        _modal(M, b, 0.0, modes),
        250e-6,
        2000.0,
        42.0,
        M,
        0.0,
        np.geomspace(1.0, 900.0, 500),
    )


def _multimode() -> Stage:
    M, b, f_lag = 4.0, 10.0, 3000.0
    modes = [(TWO_PI * 180.0, 0.01, 0.25 / M), (TWO_PI * 620.0, 0.015, 0.15 / M)]
    wl = TWO_PI * f_lag
    lag = ct.ss([[-wl]], [[wl]], [[1.0]], [[0.0]])
    return Stage(
        "multimode",
        "rigid body, two collocated modes, current-loop lag",
        "linear-motor stage 4 kg; collocated modes 180 and 620 Hz; 3 kHz current loop; "
        "50 us delay",
        ct.series(lag, _modal(M, b, 0.0, modes)),
        50e-6,
        10000.0,
        180.0,
        M,
        0.0,
        np.geomspace(1.0, 4500.0, 700),
    )


def stages() -> dict[str, Stage]:
    """The four gallery stages by name."""
    return {s.name: s for s in (_belt_drive(), _flexure(), _gantry(), _multimode())}


def _ss_response(A, B, C, D, s: np.ndarray) -> np.ndarray:
    """SISO response C (sI - A)^-1 B + D at the points s (batched solve)."""
    n = A.shape[0]
    M = s[:, None, None] * np.eye(n) - A
    x = np.linalg.solve(M, np.broadcast_to(B, (len(s), n, 1)))
    return (C @ x)[:, 0, 0] + D[0, 0]


def true_frf(stage: Stage, f_hz) -> np.ndarray:
    """Exact response (m/N) at the frequencies ``f_hz`` (Hz), with the delay."""
    f = np.asarray(f_hz, dtype=float)
    P = stage.plant
    s = 1j * TWO_PI * f
    return _ss_response(P.A, P.B, P.C, P.D, s) * np.exp(-s * stage.delay_s)


def measured_frf(stage: Stage, rng: np.random.Generator, noise: float = 0.015):
    """``(f_hz, H)`` on the stage's lines with multiplicative complex noise of rms ``noise``."""
    f = stage.f_lines_hz
    n = (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) / math.sqrt(2.0)
    return f, true_frf(stage, f) * (1.0 + noise * n)


def write_frf_csv(stage: Stage, path, rng: np.random.Generator, noise: float = 0.015) -> Path:
    """Write ``freq_hz,re,im`` (m/N) of a measured FRF; returns the path."""
    f, H = measured_frf(stage, rng, noise)
    path = Path(path)
    rows = "\n".join(f"{fi:.9g},{h.real:.9e},{h.imag:.9e}" for fi, h in zip(f, H, strict=True))
    path.write_text("freq_hz,re,im\n" + rows + "\n", encoding="utf-8")
    return path


def sampled_plant(stage: Stage, fs_hz: float, computation_delay_samples: int = 1) -> ct.StateSpace:
    """The true plant sampled with a zero-order hold, its delay and the computation delay.

    The delay tau = delay_s + n/fs is split as tau = l T + tau', 0 <= tau' < T;
    with the hold, x[k+1] = Phi x[k] + Gamma0 u[k-l] + Gamma1 u[k-l-1] (Astrom &
    Wittenmark, *Computer-Controlled Systems*, 3rd ed., section 2.3, eq. 2.12).
    The past inputs u[k-1] ... u[k-l-1] are states.
    """
    P = stage.plant
    A, B, C = np.asarray(P.A), np.asarray(P.B), np.asarray(P.C)
    n = A.shape[0]
    T = 1.0 / fs_hz
    tau = stage.delay_s + computation_delay_samples * T
    lag = math.floor(tau / T + 1e-12)
    frac = tau - lag * T

    def hold(t: float):
        E = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, n + 1))]]) * t)
        return E[:n, :n], E[:n, n:]

    Phi, _ = hold(T)
    G0 = hold(T - frac)[1]
    Phi_m, Gf = hold(T - frac)[0], hold(frac)[1]
    G1 = Phi_m @ Gf
    nw = lag + 1  # w_j = u[k - j], j = 1 .. lag + 1
    Ad = np.zeros((n + nw, n + nw))
    Bd = np.zeros((n + nw, 1))
    Ad[:n, :n] = Phi
    if lag == 0:
        Bd[:n] = G0
    else:
        Ad[:n, n + lag - 1 : n + lag] = G0
    Ad[:n, n + lag : n + lag + 1] = G1
    Bd[n, 0] = 1.0
    for j in range(1, nw):
        Ad[n + j, n + j - 1] = 1.0
    Cd = np.hstack([C, np.zeros((1, nw))])
    return ct.ss(Ad, Bd, Cd, np.zeros((1, 1)), T)


def _dt_response(sys: ct.StateSpace, w: np.ndarray) -> np.ndarray:
    z = np.exp(1j * w * sys.dt)
    return _ss_response(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C),
                        np.asarray(sys.D), z)  # fmt: skip


def _grid(fs_hz: float, n: int = 20000) -> np.ndarray:
    """Dense grid (rad/s) up to Nyquist: log-spaced from 0.1 Hz, plus linear lines."""
    nyq = TWO_PI * fs_hz / 2.0
    return np.unique(np.concatenate([np.geomspace(TWO_PI * 0.1, nyq * 0.9999, n),
                                     np.linspace(nyq * 1e-3, nyq * 0.9999, n)]))  # fmt: skip


def check_controller(
    stage: Stage, K_discrete: ct.StateSpace, n_grid: int = 20000, *, sampled=None
) -> dict:
    """Judge u = K e, e = r - y, on the true sampled plant (ZOH, delay, one sample).

    Returns ``stable`` (spectral radius of the closed loop < 1), ``disk_margin``
    (balanced disk margin alpha = 1 / max|S - 1/2|, Seiler, Packard & Gahinet,
    IEEE CSM 2020, eq. 14 with sigma = 0), ``s_bandwidth_hz`` (first frequency
    where |S| reaches -3 dB), ``crossover_hz`` (first |L| = 1), and
    ``peak_sensitivity_db``, on ``2 n_grid`` lines up to Nyquist.
    """
    fs = 1.0 / K_discrete.dt
    # the sampled plant and its response on the grid do not depend on the controller:
    # a sweep of controllers (pid_reference) builds them once per grid
    Pd, w, P = sampled if sampled is not None else _sampled_on_grid(stage, fs, n_grid)
    Ap, Bp, Cp = np.asarray(Pd.A), np.asarray(Pd.B), np.asarray(Pd.C)
    Ak, Bk = np.asarray(K_discrete.A), np.asarray(K_discrete.B)
    Ck, Dk = np.asarray(K_discrete.C), np.asarray(K_discrete.D)
    Acl = np.block([[Ap - Bp @ Dk @ Cp, Bp @ Ck], [-Bk @ Cp, Ak]])
    rho = float(np.max(np.abs(np.linalg.eigvals(Acl))))
    L = P * _dt_response(K_discrete, w)
    S = 1.0 / (1.0 + L)
    magS = np.abs(S)
    above = np.nonzero(magS >= 1.0 / math.sqrt(2.0))[0]
    cross = np.nonzero(np.abs(L) <= 1.0)[0]
    return {
        "stable": rho < 1.0,
        "spectral_radius": rho,
        "disk_margin": float(1.0 / np.max(np.abs(S - 0.5))),
        "s_bandwidth_hz": float(w[above[0]] / TWO_PI) if len(above) else float("nan"),
        "crossover_hz": float(w[cross[0]] / TWO_PI) if len(cross) else float("nan"),
        "peak_sensitivity_db": float(20.0 * np.log10(np.max(magS))),
    }


def _sampled_on_grid(stage: Stage, fs: float, n_grid: int):
    """``(Pd, w, Pd(e^{j w T}))``: the true sampled plant and its response on ``_grid``."""
    Pd = sampled_plant(stage, fs)
    w = _grid(fs, n_grid)
    return Pd, w, _dt_response(Pd, w)


def pid(stage: Stage, fc_hz: float, fs_hz: float) -> ct.StateSpace:
    """A PID with derivative filter and low-pass, crossover ``fc_hz`` on the true plant.

    K(s) = k (s + wc/5)(s + wc/3) / (s (s + 3 wc)) * wl / (s + wl), wl = min(10 wc,
    0.4 * 2 pi fs) (integral zero a fifth, lead zero a third and lead pole three
    times the crossover: about 50 deg of lead at wc); k sets |L(j wc)| = 1 on the
    true continuous response. Discretised by Tustin.
    """
    wc = TWO_PI * fc_hz
    wl = min(10.0 * wc, 0.4 * TWO_PI * fs_hz)
    num = np.polymul([1.0, wc / 5.0], [1.0, wc / 3.0])
    den = np.polymul(np.polymul([1.0, 0.0], [1.0, 3.0 * wc]), [1.0 / wl, 1.0])
    Kc = ct.tf2ss(ct.tf(num, den))
    kc = _ss_response(Kc.A, Kc.B, Kc.C, Kc.D, np.array([1j * wc]))[0]
    g = 1.0 / abs(kc * true_frf(stage, [fc_hz])[0])
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((Kc.A, Kc.B, Kc.C, Kc.D), 1.0 / fs_hz,
                                                   method="bilinear")  # fmt: skip
    return ct.ss(Ad, Bd, g * Cd, g * Dd, 1.0 / fs_hz)


def pid_reference(stage: Stage, fs_hz: float | None = None, min_disk_margin: float = 0.5) -> dict:
    """The best PID of :func:`pid` over a sweep of its crossover on the true sampled plant.

    Returns the best ``check_controller`` result (highest |S| bandwidth that is
    stable with disk margin >= ``min_disk_margin``) with its ``fc_hz``; ``fc_hz``
    is NaN when no crossover in the sweep qualifies.
    """
    fs = fs_hz or stage.sample_rate_hz
    plants = {n: _sampled_on_grid(stage, fs, n) for n in (1500, 20000)}

    def ok(fc: float, n: int):
        r = check_controller(stage, pid(stage, fc, fs), n, sampled=plants[n])
        return r if r["stable"] and r["disk_margin"] >= min_disk_margin else None

    # coarse sweep, then the dense judge on the best few (the coarse grid can miss a peak)
    coarse = [(r["s_bandwidth_hz"], fc) for fc in np.geomspace(0.5, 0.25 * fs, 120)
              if (r := ok(fc, 1500)) is not None]  # fmt: skip
    best = {"fc_hz": float("nan"), "s_bandwidth_hz": 0.0}
    for _, fc in sorted(coarse, reverse=True)[:6]:
        r = ok(fc, 20000)
        if r is not None and r["s_bandwidth_hz"] > best["s_bandwidth_hz"]:
            best = {**r, "fc_hz": float(fc)}
    return best


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: python physics.py OUTDIR", file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(2026)
    for st in stages().values():
        p = write_frf_csv(st, out / f"{st.name}.csv", rng)
        print(f"{p}: {st.description}; sample rate {st.sample_rate_hz:g} Hz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
