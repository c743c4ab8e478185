"""Property test of hinfsyn: on random stabilisable, detectable plants of
order 2-12 with 1-3 channels each (w, z, u, y; nz = nu and nw = ny included;
imaginary-axis poles included) the returned loop is stable, its independently
computed H-inf norm is at most gamma (1 + 1e-3) plus the rounding floor of its
evaluation, and SLICOT SB10FD cannot certify a loop at gamma / (1 + 1e-3) (gamma
within 0.1 % of SLICOT's) unless gamma is at that floor (optimal gamma 0).
"""

from __future__ import annotations

import control as ct
import numpy as np
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from muarc.robust.hinf.hinfsyn import hinfsyn
from tests.robust.hinf.test_hinf_certified import _slycot_floor

N_EXAMPLES = 30
EPS = np.finfo(float).eps


def _plant(seed: int, jw: bool):
    """Well-conditioned random plant: A = T diag(blocks) T^-1 with cond(T) <= ~10."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 13))
    nw, nz, nu, ny = (int(rng.integers(1, 4)) for _ in range(4))
    nz, nw = max(nz, nu), max(nw, ny)
    if rng.random() < 0.35:
        nz = nu
    if rng.random() < 0.35:
        nw = ny
    blocks, m = [], 0
    if jw:
        kind = int(rng.integers(0, 3))
        blocks.append(
            [np.zeros((1, 1)), np.array([[0.0, 1.0], [0.0, 0.0]]),
             np.array([[0.0, 2.0], [-2.0, 0.0]])][kind]
        )  # fmt: skip
        m = blocks[0].shape[0]
    while m < n:
        if n - m >= 2 and rng.random() < 0.5:
            re, im = rng.uniform(-3.0, 1.0), rng.uniform(0.1, 5.0)
            blocks.append(np.array([[re, im], [-im, re]]))
            m += 2
        else:
            blocks.append(np.array([[rng.uniform(-3.0, 1.0)]]))
            m += 1
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    t = q * 10 ** rng.uniform(-0.5, 0.5, n)
    a = np.linalg.solve(t, sla.block_diag(*blocks) @ t)
    b = rng.standard_normal((n, nw + nu))
    c = rng.standard_normal((nz + ny, n))
    d = np.zeros((nz + ny, nw + nu))
    d[:nz, nw:] = rng.standard_normal((nz, nu)) + 0.5 * np.eye(nz, nu)
    d[nz:, :nw] = rng.standard_normal((ny, nw)) + 0.5 * np.eye(ny, nw)
    if rng.random() < 0.5:
        d[:nz, :nw] = 0.3 * rng.standard_normal((nz, nw))
    return (a, b, c, d), ny, nu


def loop_peak(cl, omegas) -> tuple[float, float]:
    """Largest evaluated sigma_max of ``cl`` near the given peak frequencies (a true
    lower bound of its H-inf norm; AB13DD's value itself can be off on badly
    conditioned loops, in either direction), and the rounding floor of those
    evaluations.

    ``G = D + C x`` with ``x = (jwI - A)^-1 B``.  Rounding moves the sum by up to
    ``n eps (|D| + |C| |x|)`` and, through an LU solve (backward error ``|E| <~ n eps |M|``,
    ``M = jwI - A``), ``C x`` by up to ``|C M^-1| n eps |M| |x|`` (Higham 2002, eq. 3.5 and
    thm. 9.3, componentwise): a loop whose terms cancel (optimal gamma 0) evaluates to noise
    of that size, not to 0.  The floor is the largest such bound over the frequencies read.
    """
    a, b, c, d = (np.asarray(m, dtype=float) for m in (cl.A, cl.B, cl.C, cl.D))
    n = a.shape[0]
    vals = [float(np.linalg.norm(d, 2))]
    ws: list[float] = []
    for w0 in omegas:
        if np.isfinite(w0) and w0 > 0:
            ws += list(w0 * (1 + np.linspace(-0.02, 0.02, 201)))
        elif np.isfinite(w0):
            ws.append(0.0)
    terms = [vals[0]]
    if ws:  # all frequencies at once: one batched LU solve per quantity
        w = np.asarray(ws)
        m = 1j * w[:, None, None] * np.eye(n) - a
        x = np.linalg.solve(m, np.broadcast_to(b, (w.size, *b.shape)))
        vals += list(np.linalg.norm(c @ x + d, 2, axis=(1, 2)))
        xa = np.abs(x)
        size = np.abs(c) @ xa + np.abs(c @ np.linalg.inv(m)) @ np.abs(m) @ xa
        terms += list(vals[0] + np.linalg.norm(size, 2, axis=(1, 2)))
    return max(vals), (n + 1) * EPS * max(terms)


@settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(seed=st.integers(0, 2**32 - 1), jw=st.booleans())
def test_certified_and_as_good_as_slycot(seed, jw):
    arrays, ny, nu = _plant(seed, jw)
    r = hinfsyn(ct.ss(*arrays), ny, nu)
    cl = r.closed_loop
    assert np.max(np.linalg.eigvals(cl.A).real) < 0
    # independent norm: SLICOT AB13DD through python-control, read at its own peak, within
    # the search's precision (gamma_tol 1e-3) plus the rounding floor of the evaluations: a
    # gamma at that floor (optimal gamma 0, the loop's terms cancel) has no relative accuracy
    peak, floor = loop_peak(cl, (ct.linfnorm(cl)[1], r.diagnostics["peak_omega"]))
    assert peak <= r.gamma * (1 + 1e-3) + floor
    assert r.achieved <= r.gamma * (1 + 1e-9)
    assert 0.0 <= r.diagnostics["lower_bound"] <= r.gamma
    # optimal gamma 0 (to working accuracy): any level at the floor is as good as SLICOT's
    at_floor = r.gamma <= floor or any("resolution floor" in n for n in r.notes)
    if not at_floor:
        assert _slycot_floor(arrays, ny, nu, r.gamma) == r.gamma
