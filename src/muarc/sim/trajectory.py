"""Jerk-limited point-to-point trajectories, repeated back and forth (paper §5).

The paper moves 0.4 m with a maximum velocity of 0.4 m/s (low speed) or
1 m/s (high speed) and does not give the acceleration profile.  Defaults here:

* ``amax = 10 m/s^2``: the twin's moving mass (0.61) needs ``M amax = 6.1``
  force units plus ``B v + Af pi/2 <= 0.5``, far below ``u_max = 50``, so the
  feedback keeps > 80 % of the input range for disturbance rejection.
* ``jmax = 500 m/s^3``: the acceleration ramps in ``amax/jmax = 20 ms``, about
  one period of the fundamental flexible mode (anti-resonance 285.5 rad/s:
  22 ms), so the acceleration is continuous (paper §5: "continuous acceleration at
  least") and the mode is only mildly excited.  (With 1000 m/s^3 both C1 and C2
  reach ~130 um in the first jerk phase, where feedback alone acts.)

The profile is the classic seven-segment (piecewise-constant jerk) S-curve;
``yd, yd', yd''`` are evaluated exactly (piecewise polynomials).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from muarc.errors import MuarcError

__all__ = [
    "DEFAULT_AMAX",
    "DEFAULT_JMAX",
    "BackAndForth",
    "PointToPoint",
    "SumOfCosines",
    "TrajectoryLimitError",
    "back_and_forth",
    "check_profile",
    "smooth_back_and_forth",
]

DEFAULT_AMAX = 10.0  # m/s^2, see module docstring
DEFAULT_JMAX = 500.0  # m/s^3


class TrajectoryLimitError(MuarcError, ValueError):
    """A trajectory limit is invalid or a trajectory violates its limits."""


def _positive(name: str, v: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
        raise TrajectoryLimitError(f"{name} must be a finite number > 0, got {v!r}")
    return float(v)


def _accel_phase(v: float, a: float, j: float) -> tuple[float, float, float]:
    """Jerk time, constant-acceleration time and distance to reach ``v`` from rest."""
    if v * j >= a * a:
        tj = a / j
        ta = v / a - tj
    else:
        tj = math.sqrt(v / j)
        ta = 0.0
    t_total = 2 * tj + ta
    return tj, ta, 0.5 * v * t_total


@dataclass(frozen=True)
class PointToPoint:
    """Seven-segment S-curve from rest to rest over ``distance`` (m, signed).

    Parameters
    ----------
    distance : float
        Signed travel (m), nonzero.
    vmax, amax, jmax : float
        Limits of velocity (m/s), acceleration (m/s^2) and jerk (m/s^3).
    """

    distance: float
    vmax: float
    amax: float = DEFAULT_AMAX
    jmax: float = DEFAULT_JMAX
    _segments: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("vmax", "amax", "jmax"):
            _positive(name, getattr(self, name))
        d = self.distance
        if (
            isinstance(d, bool)
            or not isinstance(d, (int, float))
            or not math.isfinite(d)
            or d == 0
        ):
            raise TrajectoryLimitError(f"distance must be finite and nonzero, got {d!r}")
        D, a, j = abs(d), self.amax, self.jmax
        v = self.vmax
        tj, ta, dist = _accel_phase(v, a, j)
        if 2 * dist > D:  # the peak velocity cannot be reached: bisect on it
            lo, hi = 0.0, v
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if 2 * _accel_phase(mid, a, j)[2] > D:
                    hi = mid
                else:
                    lo = mid
            v = lo
            tj, ta, dist = _accel_phase(v, a, j)
        tc = max(0.0, (D - 2 * dist) / v)
        s = math.copysign(1.0, d)
        durations = (tj, ta, tj, tc, tj, ta, tj)
        jerks = (s * j, 0.0, -s * j, 0.0, -s * j, 0.0, s * j)
        # integrate the segments exactly: start state (p, v, a) of each segment
        segs, p0, v0, a0, t0 = [], 0.0, 0.0, 0.0, 0.0
        for dt, jj in zip(durations, jerks, strict=True):
            segs.append((t0, p0, v0, a0, jj))
            p0 += v0 * dt + a0 * dt**2 / 2 + jj * dt**3 / 6
            v0 += a0 * dt + jj * dt**2 / 2
            a0 += jj * dt
            t0 += dt
        object.__setattr__(self, "_segments", tuple(segs))
        object.__setattr__(self, "_duration", t0)
        object.__setattr__(self, "_vpeak", s * v)

    @property
    def duration(self) -> float:
        """Move time (s)."""
        return self._duration  # type: ignore[attr-defined]

    @property
    def peak_velocity(self) -> float:
        """Reached peak velocity (m/s, signed)."""
        return self._vpeak  # type: ignore[attr-defined]

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t`` (s from the move start).

        Before the move the profile is at rest at 0, after it at ``distance``.
        """
        t = np.asarray(t, dtype=float)
        table = np.array(self._segments)
        idx = np.clip(np.searchsorted(table[:, 0], t, side="right") - 1, 0, len(table) - 1)
        seg = table[idx]
        tau = np.clip(t, 0.0, self.duration) - seg[..., 0]
        p0, v0, a0, jj = seg[..., 1], seg[..., 2], seg[..., 3], seg[..., 4]
        pos = p0 + v0 * tau + a0 * tau**2 / 2 + jj * tau**3 / 6
        vel = v0 + a0 * tau + jj * tau**2 / 2
        acc = a0 + jj * tau
        done = t >= self.duration
        pos = np.where(done, self.distance, pos)
        vel = np.where(done | (t < 0), 0.0, vel)
        acc = np.where(done | (t < 0), 0.0, acc)
        return pos, vel, acc


@dataclass(frozen=True)
class BackAndForth:
    """Repeated moves ``+travel``, dwell, ``-travel``, dwell, ... until ``duration``.

    Parameters
    ----------
    move : PointToPoint
        The forward move (travel = ``move.distance``).
    dwell : float
        Parking time after every move (s).
    duration : float
        Total time (s). Only complete move + dwell pairs are scheduled.
    start_dwell : float
        Parking time before the first move (s).
    y0 : float
        Start position (m).
    """

    move: PointToPoint
    dwell: float = 1.0
    duration: float = 20.0
    start_dwell: float = 0.5
    y0: float = 0.0

    def __post_init__(self) -> None:
        _positive("duration", self.duration)
        for name in ("dwell", "start_dwell"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise TrajectoryLimitError(f"{name} must be finite and >= 0, got {v!r}")
        if self.start_dwell + self.move.duration > self.duration:
            raise TrajectoryLimitError(
                f"duration {self.duration} s is shorter than start_dwell + one move "
                f"({self.start_dwell + self.move.duration:.4g} s)"
            )

    @property
    def move_starts(self) -> np.ndarray:
        """Start times of the moves (s)."""
        period = self.move.duration + self.dwell
        n = int((self.duration - self.start_dwell) // period)
        if self.start_dwell + n * period + self.move.duration <= self.duration:
            n += 1  # a last move whose dwell is cut by the end of the run
        return self.start_dwell + period * np.arange(n)

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact ``yd, yd', yd''`` at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        starts = self.move_starts
        idx = np.searchsorted(starts, t, side="right") - 1
        local = t - starts[np.maximum(idx, 0)]
        local = np.where(idx < 0, -1.0, local)
        p, v, a = self.move.evaluate(local)
        odd = (idx >= 0) & (idx % 2 == 1)
        sign = np.where(odd, -1.0, 1.0)
        base = self.y0 + np.where(odd, self.move.distance, 0.0)
        return base + sign * p, sign * v, sign * a

    def parked(self, t: np.ndarray, settle: float = 0.0) -> np.ndarray:
        """True where no move is active and at least ``settle`` s passed since the last one."""
        t = np.asarray(t, dtype=float)
        moving = np.zeros(t.shape, dtype=bool)
        for t0 in self.move_starts:
            moving |= (t >= t0) & (t < t0 + self.move.duration + settle)
        return ~moving

    @property
    def limits(self) -> tuple[float, float]:
        """``(vmax, amax)`` of the profile."""
        return self.move.vmax, self.move.amax

    def check_limits(self, t: np.ndarray, rtol: float = 1e-9) -> None:
        """Raise :class:`TrajectoryLimitError` if the sampled profile exceeds its limits."""
        _, v, a = self.evaluate(t)
        check_profile(v, a, self.move.vmax, self.move.amax, rtol)


@dataclass(frozen=True)
class SumOfCosines:
    """Persistently exciting motion ``yd = y0 + sum_i A_i (1 - cos(w_i t))`` (rest at t = 0).

    Parameters
    ----------
    amplitudes : tuple of float
        ``A_i`` (m).
    frequencies : tuple of float
        ``w_i`` (rad/s), > 0.
    duration : float
        Run length (s).
    """

    amplitudes: tuple
    frequencies: tuple
    duration: float = 10.0
    y0: float = 0.0

    def __post_init__(self) -> None:
        _positive("duration", self.duration)
        if len(self.amplitudes) != len(self.frequencies) or not self.amplitudes:
            raise TrajectoryLimitError("amplitudes and frequencies must be equal-length, nonempty")
        for w in self.frequencies:
            _positive("frequency", w)

    @property
    def limits(self) -> tuple[float, float]:
        """Bounds ``(sum |A| w, sum |A| w^2)``."""
        a, w = np.abs(self.amplitudes), np.asarray(self.frequencies, float)
        return float(np.sum(a * w)), float(np.sum(a * w * w))

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact ``yd, yd', yd''``."""
        t = np.asarray(t, float)[..., None]
        a, w = np.asarray(self.amplitudes, float), np.asarray(self.frequencies, float)
        pos = self.y0 + np.sum(a * (1 - np.cos(w * t)), axis=-1)
        return pos, np.sum(a * w * np.sin(w * t), axis=-1), np.sum(a * w * w * np.cos(w * t), -1)

    def parked(self, t: np.ndarray, settle: float = 0.0) -> np.ndarray:
        """Never parked."""
        return np.zeros(np.shape(t), dtype=bool)


def check_profile(v: np.ndarray, a: np.ndarray, vmax: float, amax: float,
                  rtol: float = 1e-9) -> None:  # fmt: skip
    """Raise :class:`TrajectoryLimitError` if ``|v| > vmax`` or ``|a| > amax`` anywhere.

    Parameters
    ----------
    v, a : numpy.ndarray
        Velocity (m/s) and acceleration (m/s^2) samples.
    vmax, amax : float
        Limits of ``|v|`` (m/s) and ``|a|`` (m/s^2).
    rtol : float
        Relative tolerance on the limits (-).

    Raises
    ------
    TrajectoryLimitError
        A limit is exceeded or a sample is not finite (the message gives the peak).

    Examples
    --------
    >>> _, v, a = PointToPoint(0.1, vmax=0.4).evaluate(np.linspace(0.0, 1.0, 1001))
    >>> check_profile(v, a, vmax=0.4, amax=DEFAULT_AMAX)  # within limits: no error
    >>> check_profile(v, a, vmax=0.3, amax=DEFAULT_AMAX)
    Traceback (most recent call last):
    ...
    muarc.sim.trajectory.TrajectoryLimitError: velocity 0.4 exceeds its limit 0.3
    """
    for name, val, lim in (("velocity", v, vmax), ("acceleration", a, amax)):
        peak = float(np.max(np.abs(val))) if np.size(val) else 0.0
        if not np.isfinite(peak) or peak > lim * (1 + rtol):
            raise TrajectoryLimitError(f"{name} {peak:.6g} exceeds its limit {lim:.6g}")


def back_and_forth(
    travel: float = 0.4,
    vmax: float = 0.4,
    amax: float = DEFAULT_AMAX,
    jmax: float = DEFAULT_JMAX,
    dwell: float = 1.0,
    duration: float = 20.0,
    start_dwell: float = 0.5,
) -> BackAndForth:
    """The paper's motion: ``travel`` m forth and back with dwell, for ``duration`` s.

    Parameters
    ----------
    travel : float
        Length of one move (m).
    vmax, amax, jmax : float
        Limits of velocity (m/s), acceleration (m/s^2) and jerk (m/s^3).
    dwell : float
        Parking time after every move (s).
    duration : float
        Total time (s).
    start_dwell : float
        Parking time before the first move (s).

    Returns
    -------
    BackAndForth

    Examples
    --------
    >>> traj = back_and_forth(travel=0.4, vmax=0.4, duration=6.0)
    >>> traj.move_starts.round(2).tolist(), round(traj.move.duration, 2)  # s
    ([0.5, 2.56, 4.62], 1.06)
    >>> y, v, a = traj.evaluate(np.linspace(0.0, 6.0, 6001))
    >>> round(float(y.max()), 3), round(float(np.abs(v).max()), 3)  # m, m/s
    (0.4, 0.4)
    """
    return BackAndForth(PointToPoint(travel, vmax, amax, jmax), dwell, duration, start_dwell)


def smooth_back_and_forth(
    fs: float,
    speeds: tuple[float, ...] = (0.4, 1.0),
    travel: float = 0.4,
    dwell: float = 0.05,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Back-and-forth strokes with a 7th-order smoothstep (zero v, a, jerk at both ends).

    The reference of the identification runs (:mod:`muarc.ident.experiment`).  Each
    stroke has its own whole number of samples, so the profile is arrays at ``fs``
    rather than a trajectory object of continuous time.

    One stroke out and one back per entry of ``speeds`` (peak velocities,
    m/s); ``travel`` in m, ``dwell`` at each end in s.  Returns ``(yd, vd, ad)``
    sampled at ``fs``.

    Parameters
    ----------
    fs : float
        Sampling rate (Hz).
    speeds : tuple of float
        Peak velocity of each out-and-back pair (m/s).
    travel : float
        Stroke length (m).
    dwell : float
        Rest at each end (s).

    Returns
    -------
    yd, vd, ad : ndarray
        Position (m), velocity (m/s) and acceleration (m/s^2).

    Examples
    --------
    >>> from muarc.sim.trajectory import smooth_back_and_forth
    >>> yd, vd, ad = smooth_back_and_forth(1000.0, speeds=(0.5,), travel=0.1, dwell=0.01)
    >>> yd.size, round(float(yd.max()), 3), round(float(vd.max()), 2), float(yd[-1])
    (896, 0.1, 0.5, 0.0)
    """
    ys, vs, as_ = [], [], []
    pos = 0.0
    for vmax in speeds:
        # s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7, max slope 35/16 at tau = 1/2
        T = travel * 35.0 / 16.0 / vmax
        tau = np.arange(round(T * fs)) / (T * fs)
        s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
        ds = 140 * tau**3 * (1 - tau) ** 3
        dds = 420 * tau**2 * (1 - tau) ** 2 * (1 - 2 * tau)
        for direction in (1.0, -1.0):
            ys.append(pos + direction * travel * s)
            vs.append(direction * travel * ds / T)
            as_.append(direction * travel * dds / T**2)
            pos += direction * travel
            nd = round(dwell * fs)
            ys.append(np.full(nd, pos))
            vs.append(np.zeros(nd))
            as_.append(np.zeros(nd))
    return np.concatenate(ys), np.concatenate(vs), np.concatenate(as_)
