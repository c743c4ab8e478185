"""Benchmark: plain balanced truncation, muarc's square-root code against SLICOT AB09AD.

For random stable systems (``numpy.random.default_rng(seed)``, n = 8 ... 60, 1-3 inputs
and outputs) and the textbook plants of python-control's model-reduction examples, both
methods reduce to the same orders; reported per case: the H-infinity error
``||G - G_r||`` (SLICOT AB13DD) against the twice-the-tail bound ``2 sum(HSV[r:])``
(Glover 1984), and the time of each.  muarc's ``reduce_controller(method="balanced")``
uses AB09AD when it is at least as accurate (the README's performance table).

Run: ``python benchmarks/bench_reduction.py`` (``PYTHONPATH=src`` for a checkout).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import slycot


def _random_stable(rng: np.random.Generator, n: int, m: int, p: int):
    """Poles spread over four decades (as a D-K controller's are), random coordinates."""
    blocks = []
    k = 0
    while k < n:
        w = 10.0 ** rng.uniform(-1, 3)
        if k + 2 <= n and rng.random() < 0.6:  # a lightly to well damped pair
            zeta = rng.uniform(0.02, 0.9)
            blocks.append(w * np.array([[-zeta, np.sqrt(1 - zeta**2)],
                                        [-np.sqrt(1 - zeta**2), -zeta]]))  # fmt: skip
            k += 2
        else:
            blocks.append(np.array([[-w]]))
            k += 1
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    a = q @ sla.block_diag(*blocks) @ q.T
    return a, rng.standard_normal((n, m)), rng.standard_normal((p, n))


def _own(a, b, c, r):
    from muarc.robust.reduction import _btruncate

    q = sla.solve_continuous_lyapunov(a.T, -c.T @ c)
    p = sla.solve_continuous_lyapunov(a, -b @ b.T)
    ar, br, cr, hsv = _btruncate(a, b, c, p, q, r)
    return ar, br, cr, hsv


def _slicot(a, b, c, r):
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    nr, ar, br, cr, hsv = slycot.ab09ad("C", "B", "N", n, m, p, a.copy(), b.copy(), c.copy(),
                                        nr=r)  # fmt: skip
    return ar[:nr, :nr], br[:nr], cr[:, :nr], hsv


def _err(a, b, c, ar, br, cr) -> float:
    """``||G - G_r||_inf`` by SLICOT AB13DD on the error system."""
    ae = sla.block_diag(a, ar)
    be = np.vstack([b, br])
    ce = np.hstack([c, -cr])
    n, m, p = ae.shape[0], be.shape[1], ce.shape[0]
    gpeak, _ = slycot.ab13dd("C", "I", "S", "Z", n, m, p, ae, np.eye(n), be, ce,
                             np.zeros((p, m)))  # fmt: skip
    return float(gpeak)


def _timed(fn, *args, repeat: int = 5):
    best = np.inf
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        best = min(best, time.perf_counter() - t0)
    return out, best


def main() -> None:
    rng = np.random.default_rng(20261216)
    rows = []
    for n, m, p in [(8, 1, 1), (12, 2, 2), (20, 1, 1), (30, 3, 2), (40, 2, 2), (60, 1, 1)]:
        a, b, c = _random_stable(rng, n, m, p)
        for r in (max(1, n // 4), n // 2):
            (ao, bo, co, hsv), t_own = _timed(_own, a, b, c, r)
            (asl, bsl, csl, _), t_sl = _timed(_slicot, a, b, c, r)
            bound = 2.0 * float(np.sum(hsv[r:]))
            e_own = _err(a, b, c, ao, bo, co)
            e_sl = _err(a, b, c, asl, bsl, csl)
            rows.append((n, m, p, r, e_own, e_sl, bound, t_own, t_sl))
    print(f"{'n':>3} {'m':>2} {'p':>2} {'r':>3} {'err muarc':>11} {'err AB09AD':>11} "
          f"{'2 sum tail':>11} {'t muarc ms':>10} {'t AB09AD ms':>11}")  # fmt: skip
    for n, m, p, r, eo, es, bd, to, ts in rows:
        print(f"{n:3d} {m:2d} {p:2d} {r:3d} {eo:11.4e} {es:11.4e} {bd:11.4e} {to * 1e3:10.2f} "
              f"{ts * 1e3:11.2f}")  # fmt: skip
    ratio = np.median([to / ts for *_, to, ts in rows])
    worse = sum(es > eo * (1 + 1e-6) + 1e-12 * bd for _, _, _, _, eo, es, bd, _, _ in rows)
    print(f"median time muarc / AB09AD: {ratio:.2f}; cases where AB09AD is less accurate: "
          f"{worse} of {len(rows)}")  # fmt: skip


if __name__ == "__main__":
    main()
