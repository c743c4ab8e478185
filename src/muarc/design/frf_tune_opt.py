"""Tune a fixed-structure discrete SISO controller directly on measured FRFs.

The controller is a series of tunable blocks of :mod:`muarc.robust.tuning.structures`
(``PID``, ``Notch``, ``LowPass1/2``, ``LeadLag``, ``PI``, ``Gain``), a continuous
w-plane prototype ``K`` whose Tustin image ``K_d`` runs at ``fs``; every loop is
evaluated on its own measured lines by :func:`muarc.design.frf_tune.frf_loop`.

The search maximises the smallest |S| (-3 dB) bandwidth over the FRFs subject to
``|S(j w) - 1/2| <= 1/alpha`` (disk margin ``alpha``) and, optionally,
``|S(j w)| <= M`` on every line of every FRF: a max-min problem solved with SLSQP
on the per-line (smooth) constraints from several starts (cf. Karimi & Galdos,
Automatica 46(1), 2010, for fixed-structure design on frequency-response data).
The starts are PIDs swept over their crossover (integral zero a fifth, lead zero a
third, lead pole three times the crossover: about 50 deg of lead), with notches at
the most prominent resonances found in the data above the best PID's crossover
(:func:`muarc.ident.resonances.detect_resonances`), plus random perturbations from
a seeded generator.  The result is certified on every FRF by the Nyquist count of
:func:`muarc.design.frf_tune.nyquist_certificate`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control as ct
import numpy as np
import scipy.linalg
from scipy.optimize import minimize

from muarc.blas_threads import one_blas_thread
from muarc.design.errors import DesignFailedError, WeightSpecError
from muarc.design.frf_tune import (
    FRFCertificateError,
    FRFLoopMetrics,
    NyquistCertificate,
    _Constraints,
    count_axis_poles,
    hold_and_delay,
    loop_metrics,
    nyquist_certificate,
    refine_frf,
    s_bandwidth,
)
from muarc.design.margins import w_plane_frequency
from muarc.errors import MuarcInputError
from muarc.robust.tuning.response import series_response
from muarc.robust.tuning.structures import (
    PI,
    PID,
    Gain,
    LeadLag,
    LowPass1,
    LowPass2,
    Notch,
    Tunable,
)

__all__ = ["DEFAULT_STRUCTURE", "FRFTuneResult", "parse_structure", "tune_on_frfs"]

TWO_PI = 2.0 * math.pi

#: the default controller structure of :func:`tune_on_frfs`
DEFAULT_STRUCTURE = "pid,notch:2,lowpass2"

_KINDS = ("pid", "pi", "gain", "leadlag", "lowpass", "lowpass1", "lowpass2", "notch")
_INTEGRATORS = {"pid": 1, "pi": 1}
_REFINE = 3  # points the search inserts between adjacent measured lines
_SCREEN = 0.3  # constraints within this of active (log |.| or rad) form SLSQP's working set
_GUARD = 16  # ... with every _GUARD-th one
_FTOL = 1e-5  # SLSQP's tolerance on t = log(bandwidth) and on its constraints


def parse_structure(spec: str) -> tuple[tuple[str, int], ...]:
    """``"pid,notch:2,lowpass"`` -> ``(("pid", 1), ("notch", 2), ("lowpass1", 1))``.

    Raises
    ------
    WeightSpecError
        An unknown block, a bad count, no gain block (pid, pi or gain), or two of them.

    Examples
    --------
    >>> parse_structure("pid, notch:2, lowpass")
    (('pid', 1), ('notch', 2), ('lowpass1', 1))
    >>> parse_structure("notch")
    Traceback (most recent call last):
    ...
    muarc.design.errors.WeightSpecError: structure 'notch': expected exactly one of pid, ...
    """
    out = []
    for tok in (t.strip().lower() for t in str(spec).split(",")):
        name, _, count = tok.partition(":")
        if name not in _KINDS or (count and not count.isdigit()) or (count and int(count) < 1):
            raise WeightSpecError(
                f"structure {str(spec)[:200]!r}: expected comma-separated blocks of "
                f"{', '.join(_KINDS)} (notch:K for K notches), found {tok[:80]!r}"
            )
        out.append(("lowpass1" if name == "lowpass" else name, int(count or 1)))
    if sum(n for k, n in out if k in ("pid", "pi", "gain")) != 1:
        raise WeightSpecError(
            f"structure {str(spec)[:200]!r}: expected exactly one of pid, pi, gain (the loop "
            "gain), found " + str(sum(n for k, n in out if k in ("pid", "pi", "gain")))
        )
    return tuple(out)


@dataclass(frozen=True)
class FRFTuneResult:
    """A controller tuned on measured FRFs (frequencies in Hz unless named otherwise).

    Attributes
    ----------
    K : control.StateSpace
        Continuous w-plane prototype, ``u = K (yd - y)``; ``K_discrete`` is its Tustin image.
    K_discrete : control.StateSpace
        The controller that runs, ``dt = 1/sample_rate_hz``.
    structure : str
        The block list (``"pid,notch:2,lowpass2"``).
    parameters : dict
        Block parameters of ``K`` (w-plane, rad/s); notch centres also as ``*.f0_hz`` (physical).
    metrics : tuple of FRFLoopMetrics
        Per FRF, on its lines.
    certificates : tuple of NyquistCertificate
        Per FRF.
    margin_target : float
        Required disk margin.
    sample_rate_hz : float
    notches_hz : tuple of float
        Resonances the notches started at (physical Hz).
    starts : int
        Local searches run.
    sign : float
        Sign of the plant's low-frequency gain (K includes it).
    disk_margin_between_lines : tuple of float
        Per FRF, the disk margin on the lines and the points interpolated between them
        (:func:`muarc.design.frf_tune.refine_frf`).
    """

    K: ct.StateSpace
    K_discrete: ct.StateSpace
    structure: str
    parameters: dict
    metrics: tuple[FRFLoopMetrics, ...]
    certificates: tuple[NyquistCertificate, ...]
    margin_target: float
    sample_rate_hz: float
    notches_hz: tuple[float, ...]
    starts: int
    sign: float
    disk_margin_between_lines: tuple[float, ...] = ()

    def summary(self) -> dict:
        """JSON-compatible record of the tuning (the ``design`` entry of a controller file)."""
        return {
            "method": "tuned on measured FRFs (no parametric model)",
            "structure": self.structure, "sample_rate_hz": self.sample_rate_hz,
            "margin_target": self.margin_target, "parameters": dict(self.parameters),
            "notches_start_hz": list(self.notches_hz), "starts": self.starts,
            "order": int(self.K.nstates),
            "per_frf": [{**m.to_dict(), "disk_margin_between_lines": b,
                         "nyquist": c.__dict__ | {"worst_band_hz": list(c.worst_band_hz)}}
                        for m, c, b in zip(self.metrics, self.certificates,
                                           self.disk_margin_between_lines, strict=True)],
        }  # fmt: skip


class _Problem:
    """The FRFs, their hold and w-plane frequencies, and the structure's response."""

    def __init__(self, frfs, fs: float, sign: float) -> None:
        self.w = [np.asarray(w, float) for w, _ in frfs]
        self.G = [sign * np.asarray(H, complex) * hold_and_delay(w, fs)
                  for (w, H) in frfs]  # fmt: skip
        self.nu = [w_plane_frequency(w, fs) for w in self.w]
        self.fs = fs
        # above the top line nothing is measured: the plant is taken as no larger than there
        # (twice, for the alias near Nyquist) and |L| <= 1/2 asked of that bound
        self.nu_hi = [w_plane_frequency(np.geomspace(w[-1], 0.999 * math.pi * fs, 24), fs)
                      for w in self.w]  # fmt: skip
        self.top = [2.0 * abs(H[-1]) for _, H in frfs]

    def above_top(self, tun: _Chain, theta) -> np.ndarray:
        """``log(1/2) - log |P_top K|`` above every FRF's top line (>= 0 required)."""
        with np.errstate(all="ignore"):
            out = [math.log(0.5) - np.log(g * np.abs(tun.response(theta, nu)))
                   for nu, g in zip(self.nu_hi, self.top, strict=True)]  # fmt: skip
        return np.concatenate(out)

    def loops(self, tun: _Chain, theta) -> list[np.ndarray]:
        """``L`` on every FRF's lines for the parameters ``theta`` (NaN when out of range)."""
        with np.errstate(all="ignore"):
            K = [tun.response(theta, nu) for nu in self.nu]
        return [G * k for G, k in zip(self.G, K, strict=True)]


class _Chain(Tunable):
    """A :class:`~muarc.robust.tuning.structures.Tunable` series of blocks, evaluated
    block by block."""

    def __init__(self, blocks) -> None:
        prod = blocks[0]
        for b in blocks[1:]:
            prod = prod * b
        super().__init__(prod)
        self.parts = tuple(blocks)

    def response(self, theta, nu: np.ndarray) -> np.ndarray:
        """``K(j nu)`` (the product of the blocks' responses)."""
        return series_response(self.parts, theta, 1j * np.asarray(nu, float), grad=False)[0]


def _blocks(parts, wc: float, fs: float, notches: list[float]):
    """Blocks of the structure for the start crossover ``wc`` (w-plane, rad/s), gain 1."""
    blocks, nyq_w = [], w_plane_frequency(np.array([0.45 * TWO_PI * fs]), fs)[0]
    pos = (0.0, np.inf)
    it = iter(notches)
    for kind, count in parts:
        for j in range(count):
            if kind == "pid":  # k (s + wc/5)(s + wc/3) / (s (s + 3 wc)), as kp, ki, kd, tf
                kp, ki, kd = 23.0 / 135.0, wc / 45.0, (112.0 / 135.0) / (3.0 * wc)
                tf_lo = min(0.25 / nyq_w, 0.5 / (3.0 * wc))  # derivative filtered below ~4 nyq
                blocks.append(PID(kp, ki, kd, 1.0 / (3.0 * wc), bounds={
                    "kp": pos, "ki": pos, "kd": pos, "tf": (tf_lo, np.inf)}))  # fmt: skip
            elif kind == "pi":
                blocks.append(PI(1.0, wc / 5.0, bounds={"kp": pos, "ki": pos}))
            elif kind == "gain":
                blocks.append(Gain(1.0, 0.0, np.inf))
            elif kind == "leadlag":
                blocks.append(LeadLag(wc / 3.0, 3.0 * wc, name=f"leadlag{j}"))
            elif kind in ("lowpass1", "lowpass2"):
                wl = min(10.0 * wc, 0.95 * nyq_w)
                cls = LowPass1 if kind == "lowpass1" else LowPass2
                # a well-damped roll-off (a resonant one would peak in the unmeasured band)
                blocks.append(cls(wl, bounds={"wc": (0.0, 4.0 * nyq_w), "zeta": (0.3, 2.0)},
                                  name=f"{kind}_{j}"))  # fmt: skip
            else:
                f = next(it, None)
                if f is None:
                    continue
                w0 = w_plane_frequency(np.array([TWO_PI * f]), fs)[0]
                blocks.append(Notch(w0, 0.1, 0.3, name=f"notch{len(blocks)}", bounds={
                    "w0": (0.8 * w0, 1.25 * w0), "depth": (0.003, 1.0),
                    "width": (0.03, 1.5)}))  # fmt: skip
    return _Chain(blocks)


def _normalised(prob: _Problem, tun: Tunable, wc_hz: float) -> np.ndarray:
    """theta with the loop gain scaled so that |L| = 1 at ``wc_hz`` (geometric mean over FRFs)."""
    theta = tun.theta0()
    logs = []
    for w, L in zip(prob.w, prob.loops(tun, theta), strict=True):
        logs.append(np.interp(math.log(TWO_PI * wc_hz), np.log(w), np.log(np.abs(L))))
    g = math.exp(-float(np.mean(logs)))
    gains = [
        i for i, p in enumerate(tun.params) if p.name.split(".")[1] in ("kp", "ki", "kd", "k")
    ]
    vals = [p.init * (g if i in gains else 1.0) for i, p in enumerate(tun.params)]
    return np.array([p.to_theta(v) for p, v in zip(tun.params, vals, strict=True)])


def _evaluate(prob, tun, theta, axis, unstable, max_step):
    Ls = prob.loops(tun, theta)
    ms = [loop_metrics(w, L) for w, L in zip(prob.w, Ls, strict=True)]
    try:
        cs = [nyquist_certificate(w, L, axis_poles=n, unstable_poles=unstable,
                                  max_step_deg=max_step, gain_sign=1.0)
              for w, L, n in zip(prob.w, Ls, axis, strict=True)]  # fmt: skip
    except FRFCertificateError as exc:
        return ms, None, str(exc)
    return ms, cs, ""


def _local(prob, tun, theta0, alpha_d, s_max, ctx, rounds: int = 6):
    """SLSQP on ``(theta, t)``: maximise ``t`` s.t. ``|W_t S| <= 1`` and the per-line margins.

    ``W_t(s) = (s/10 + e^t) / (s + 1e-6 e^t)`` asks ``|S| <~ w / e^t`` below ``e^t``
    (rad/s): the smooth stand-in of the |S| bandwidth (Skogestad & Postlethwaite, 2nd ed.,
    eq. 2.72); the disk margin is ``log |S - 1/2| <= log(1 / alpha)`` on every line.

    The constraints are semi-infinite in frequency: SLSQP sees those within ``_SCREEN``
    of active and every ``_GUARD``-th (with exact gradients,
    :class:`muarc.design.frf_tune._Constraints`), the whole set is checked at every point
    SLSQP returns, and the rows it violated join the working set before the search goes
    on from the best point that met every row (an exchange method, Hettich & Kortanek,
    SIAM Review 35(3), 1993, sec. 7).
    """
    cons = _Constraints(prob, tun, ctx, math.log(1.0 / alpha_d),
                        math.radians(0.9 * ctx["max_step"]), s_max, _REFINE)  # fmt: skip
    # the start's t: the largest with |W_t S| <= 1 (a few halvings from its bandwidth)
    L0 = prob.loops(tun, theta0)
    bw = min(s_bandwidth(w, np.abs(1.0 / (1.0 + L))) for w, L in zip(prob.w, L0, strict=True))
    t0 = math.log(bw if bw == bw else prob.w[0][0])
    x0 = np.append(theta0, t0)
    for _ in range(12):
        if np.min(cons.values(x0)) >= -1e-9:
            break
        x0[-1] -= 0.2
    grad = np.zeros(x0.size)
    grad[-1] = -1.0
    lo_t, hi_t = math.log(prob.w[0][0] * 0.5), math.log(min(w[-1] for w in prob.w))
    # theta within +-3 of the start (a factor e^3 ~ 20 on a free parameter): no overflow
    bounds = [(t - 3.0, t + 3.0) for t in theta0] + [(lo_t, hi_t)]
    x = x0
    c0 = cons.values(x0)
    # near-active rows, and every _GUARD-th row so that no band is left unguarded
    act = (c0 < _SCREEN) | (np.arange(c0.size) % _GUARD == 0)
    for _ in range(rounds + 4):  # SLSQP may stop short on a kink: restart where it stopped
        sel = np.flatnonzero(act)
        # SLSQP ends within _FTOL of its constraints: ask them with that much to spare
        con = {"type": "ineq", "fun": lambda x, sel=sel: cons.values(x)[sel] - _FTOL,
               "jac": lambda x, sel=sel: cons.jacobian(x, sel)}  # fmt: skip
        with np.errstate(all="ignore"):
            r = minimize(lambda x: -x[-1], x, jac=lambda x: grad, method="SLSQP",
                         constraints=[con], bounds=bounds,
                         options={"maxiter": 150, "ftol": _FTOL})  # fmt: skip
        c = cons.values(r.x).copy() if np.all(np.isfinite(r.x)) else None
        ok = c is not None and np.min(c) >= -1e-6
        if c is not None and not ok and np.any((c < -1e-6) & ~act):
            # rows the working set missed: search again with them, from the best point
            # that met every row on the way
            act |= c < _SCREEN
            x = cons.best if cons.best is not None and cons.best[-1] > x[-1] else x
            continue
        if not ok or r.x[-1] < x[-1] + 0.01:
            x = r.x if ok and r.x[-1] > x[-1] else x
            break
        x = r.x
        act |= c < _SCREEN
        rounds -= 1
        if rounds <= 0:
            break
    return x[:-1]


def _bandwidth(prob, tun, theta) -> float:
    """Smallest |S| bandwidth (rad/s) over the FRFs; 0 when undefined."""
    bws = [s_bandwidth(w, np.abs(1.0 / (1.0 + L)))
           for w, L in zip(prob.w, prob.loops(tun, theta), strict=True)]  # fmt: skip
    b = min(bws)
    return b if b == b else 0.0


def _resonances(frfs, above_hz: float, k: int) -> list[float]:
    """The ``k`` most prominent resonances above ``above_hz`` of all FRFs (merged within 15 %)."""
    from muarc.ident.resonances import detect_resonances

    found = []
    for w, H in frfs:
        r = detect_resonances(w, H)
        found += [(p, f / TWO_PI) for f, p in zip(r.peaks, r.prominence_db, strict=True)
                  if f / TWO_PI > above_hz]  # fmt: skip
    picked: list[tuple[float, float]] = []
    for p, f in sorted(found, reverse=True):
        if all(abs(f / g - 1.0) > 0.15 for _, g in picked):
            picked.append((p, f))
    return sorted(f for _, f in picked[:k])


def _check_frfs(frfs, fs: float) -> list[tuple[np.ndarray, np.ndarray]]:
    out = []
    for i, item in enumerate(frfs):
        w, H = (np.asarray(x) for x in item)
        if w.ndim != 1 or w.shape != H.shape or w.size < 8 or not (
            np.all(np.isfinite(w)) and np.all(np.isfinite(H)) and np.all(np.diff(w) > 0)
            and w[0] > 0
        ):  # fmt: skip
            raise MuarcInputError(
                f"FRF {i}: expected >= 8 increasing finite lines (rad/s) and "
                f"as many finite responses, found shapes {w.shape}, {H.shape}"
            )
        if w[-1] >= math.pi * fs:
            raise MuarcInputError(
                f"FRF {i}: its top line {w[-1] / TWO_PI:.6g} Hz is not below the Nyquist "
                f"frequency {fs / 2:.6g} Hz: expected a sample rate > {w[-1] / math.pi:.6g} Hz "
                f"(twice the top line), found {fs:.6g} Hz"
            )
        out.append((w.astype(float), H.astype(complex)))
    if not out:
        raise MuarcInputError("expected at least one FRF, found none")
    return out


def _sweep(prob, parts, fs, notches, fcs, ctx):
    """(bandwidth, min disk margin, fc, theta, tunable) of the PID start at each crossover."""
    rows = []
    for fc in fcs:
        tun = _blocks(parts, TWO_PI * fc, fs, notches)
        th = _normalised(prob, tun, fc)
        ms, cs, _ = _evaluate(prob, tun, th, ctx["axis"], ctx["unstable"], ctx["max_step"])
        ok = cs is not None and all(c.stable for c in cs)
        dm = min(m.disk_margin for m in ms) if ok else 0.0
        bw = min(m.s_bandwidth_hz for m in ms) if ok else 0.0
        rows.append((bw if dm >= ctx["margin"] else 0.0, dm, float(fc), th, tun))
    return rows


@one_blas_thread()  # many small SLSQP subproblems: idle OpenBLAS threads would only spin
def tune_on_frfs(
    frfs,
    sample_rate_hz: float,
    *,
    structure: str = DEFAULT_STRUCTURE,
    margin: float = 0.5,
    unstable_poles: int = 0,
    integrators: int | None = None,
    max_sensitivity_db: float | None = None,
    seed: int = 0,
    n_starts: int = 4,
    backoff: float = 0.05,
    max_step_deg: float = 45.0,
) -> FRFTuneResult:
    """Tune ``structure`` so every FRF's sampled loop meets the margins, bandwidth maximal.

    Parameters
    ----------
    frfs : sequence of (omega, H)
        Measured plant responses: lines (rad/s, increasing, each FRF its own) and complex
        response (position per input unit).
    sample_rate_hz : float
        Rate of the controller (Hz); above twice every top line.
    structure : str
        Blocks (:func:`parse_structure`).
    margin : float
        Disk margin every loop must reach on its lines (balanced, -).
    unstable_poles : int
        Open-loop plant poles in ``Re s > 0`` (not on the axis).
    integrators : int, optional
        Plant poles at ``s = 0``; default: counted from each FRF's low-frequency slope.
    max_sensitivity_db : float, optional
        Bound on ``|S|`` on every line (dB); default: only the one the disk margin implies.
    seed : int
        Seed of the random perturbed starts.
    n_starts : int
        Local searches (the best sweep starts, then perturbations of the best).
    backoff : float
        The search aims at ``margin (1 + backoff)`` so that noise between the lines does not
        eat the margin (-).
    max_step_deg : float
        Largest phase step of ``1 + L`` between lines that certifies the Nyquist count (deg).

    Returns
    -------
    FRFTuneResult

    Raises
    ------
    muarc.errors.MuarcInputError
        Malformed FRFs, a sample rate not above twice a top line, bad settings.
    FRFCertificateError
        The lines cannot certify the loop (names the band to measure).
    DesignFailedError
        No start reaches the margin on every FRF (says the best margin reached).

    Examples
    --------
    >>> w = 2 * np.pi * np.geomspace(1.0, 400.0, 300)
    >>> H = 1.0 / (2.0 * (1j * w) ** 2) * np.exp(-1j * w * 1e-4)
    >>> r = tune_on_frfs([(w, H)], 1000.0, structure="pid,lowpass", n_starts=1)
    >>> r.certificates[0].stable, bool(r.metrics[0].disk_margin >= 0.5), r.K_discrete.dt
    (True, True, 0.001)
    """
    fs = float(sample_rate_hz)
    frfs = _check_frfs(frfs, fs)
    if not (isinstance(margin, int | float) and 0 < margin < 2):
        raise MuarcInputError(f"margin: expected a disk margin in (0, 2), found {margin!r}")
    if isinstance(n_starts, bool) or not isinstance(n_starts, int) or n_starts < 1:
        raise MuarcInputError(f"n_starts: expected an integer >= 1, found {n_starts!r}")
    parts = parse_structure(structure)
    axis_p = [integrators if integrators is not None else count_axis_poles(w, H)[0]
              for w, H in frfs]  # fmt: skip
    w0, H0 = frfs[0]
    c = H0[0] * (1j * w0[0]) ** axis_p[0]
    sign = 1.0 if c.real >= 0 else -1.0
    # the search sees the lines and points between them (resonance peaks fall between lines)
    prob = _Problem([refine_frf(w, H, _REFINE) for w, H in frfs], fs, sign)
    raw = _Problem(frfs, fs, sign)
    n_k = sum(_INTEGRATORS.get(k, 0) * n for k, n in parts)
    ctx = {"axis": [n + n_k for n in axis_p], "unstable": int(unstable_poles),
           "max_step": max_step_deg, "margin": float(margin)}  # fmt: skip
    f_lo = 3.0 * max(w[0] for w, _ in frfs) / TWO_PI
    f_hi = min(0.2 * fs, min(w[-1] for w, _ in frfs) / TWO_PI / 3.0)
    fcs = np.geomspace(f_lo, max(f_hi, 1.01 * f_lo), 36)
    base = [(k, n) for k, n in parts if k != "notch"]
    pid_rows = _sweep(prob, base, fs, [], fcs, ctx)
    best_pid = max(pid_rows, key=lambda r: (r[0], r[1]))
    n_notch = sum(n for k, n in parts if k == "notch")
    notches = _resonances(frfs, 2.0 * best_pid[2], n_notch) if n_notch else []
    rows = _sweep(prob, parts, fs, notches, fcs, ctx) if n_notch else pid_rows
    rows.sort(key=lambda r: (r[0], r[1]), reverse=True)
    rng = np.random.default_rng(seed)
    starts = _starts(rows, n_starts, rng)
    s_max = None if max_sensitivity_db is None else 10.0 ** (max_sensitivity_db / 20.0)
    alpha_d = float(margin) * (1.0 + backoff)
    cands = [(r[3], r[4]) for r in rows[:2]]
    for th, tun in starts:
        cands.append((_local(prob, tun, th, alpha_d, s_max, ctx), tun))
    # polish: the local optimum with the highest bandwidth target, perturbed, once more
    top = max(cands[2:], key=lambda c: _bandwidth(prob, c[1], c[0]))
    cands.append((_local(prob, top[1], top[0] + 0.1 * rng.standard_normal(top[0].size),
                         alpha_d, s_max, ctx), top[1]))  # fmt: skip
    s_db = max_sensitivity_db
    best = _pick(cands, raw, prob, ctx, s_db, f"no {structure} controller", max_step_deg)
    _, th, tun, ms, cs, between = best
    res = _result(tun, th, sign, fs, structure, ms, cs, margin, notches, len(starts))
    return replace(res, disk_margin_between_lines=between)


def _starts(rows, n_starts: int, rng) -> list:
    """The best sweep start, the best at a crossover at least 1.5x away, then perturbations."""
    starts = [(rows[0][3], rows[0][4])]
    far = [r for r in rows if abs(math.log(r[2] / rows[0][2])) > math.log(1.5)]
    if far and n_starts > 1:
        starts.append((far[0][3], far[0][4]))
    while len(starts) < n_starts:
        starts.append((rows[0][3] + 0.3 * rng.standard_normal(rows[0][3].size), rows[0][4]))
    return starts


def _pick(cands, raw, prob, ctx, max_sensitivity_db, what: str, max_step_deg: float):
    """The candidate of highest |S| bandwidth that is certified and meets the margins.

    Certified on the measured lines and on the refined grid, with ``|L| <= 1/2`` asked
    above the top lines; raises :class:`DesignFailedError` naming the best margin reached.
    """
    margin, s_max = ctx["margin"], max_sensitivity_db
    best, best_dm = None, (0.0, -1)
    for th, tun in cands:
        ms, cs, _ = _evaluate(raw, tun, th, ctx["axis"], ctx["unstable"], max_step_deg)
        mr, cr, _ = _evaluate(prob, tun, th, ctx["axis"], ctx["unstable"], max_step_deg)
        ok = (cs is not None and cr is not None and all(c.stable for c in cs + cr)
              and bool(np.min(raw.above_top(tun, th)) >= -1e-6))  # fmt: skip
        dm = min(m.disk_margin for m in ms + mr) if ok else 0.0
        best_dm = max(best_dm, (dm, int(np.argmin([m.disk_margin for m in ms]))))
        if not ok or dm < margin or (s_max is not None and max(
                m.peak_sensitivity_db for m in ms) > s_max + 1e-9):  # fmt: skip
            continue
        bw = min(m.s_bandwidth_hz for m in ms)
        if best is None or bw > best[0]:
            best = (bw, th, tun, ms, cs, tuple(m.disk_margin for m in mr))
    if best is None:
        raise DesignFailedError(
            f"{what} reached the disk margin {margin:g} on every FRF (and "
            f"a certified stable loop): the best reached {best_dm[0]:.3g} (FRF {best_dm[1]}) "
            f"over {len(cands)} candidates; lower --margin or change --structure"
        )
    return best


def _result(tun, th, sign, fs, structure, ms, cs, margin, notches, n) -> FRFTuneResult:
    from muarc.design.margins import w_plane_hz

    K = tun.controller(th)
    # the series realisation couples blocks of very different scales: balance it (a diagonal
    # similarity, Parlett & Reinsch) before Tustin, which solves with I - A T/2
    _, (sc, _) = scipy.linalg.matrix_balance(K.A, permute=False, separate=True)
    K = ct.ss(K.A * (1.0 / sc)[:, None] * sc[None, :], K.B / sc[:, None],
              sign * K.C * sc[None, :], sign * K.D)  # fmt: skip
    Kd = ct.sample_system(K, 1.0 / fs, method="tustin")
    params = tun.values(th)
    for name in [k for k in params if k.endswith(".w0")]:
        params[name[:-3] + ".f0_hz"] = float(w_plane_hz(params[name], 1.0 / fs))
    if sign < 0:
        params["sign"] = -1.0
    return FRFTuneResult(
        K=K, K_discrete=Kd, structure=structure, parameters=params, metrics=tuple(ms),
        certificates=tuple(cs), margin_target=float(margin), sample_rate_hz=fs,
        notches_hz=tuple(float(f) for f in notches), starts=n, sign=sign,
    )  # fmt: skip
