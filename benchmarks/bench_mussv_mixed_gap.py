"""Benchmark: gap of the mixed D,G upper bound of ``mussv`` to the LMI optimum.

For N random complex matrices (standard complex normal entries, seed given)
per structure with a repeated real scalar block, the fast D,G bound of
``mussv(M, blk, lower=False)`` is compared with the optimum of the same D,G
LMI (``muarc.robust.mu_lmi``, cvxpy/CLARABEL, Fan, Tits & Doyle 1991):
one feasibility solve at ``upper·(1 − 1e-4)``; only where that is feasible
(a gap) the LMI optimum is found by bisection to 1e-7 relative.  Also checks
scale invariance: the bound of ``s·M`` for s = 1e-200, 1e8, 1e200, divided
by s, against the bound of M.  Both run in the same process; timings are
wall-clock of this process (the machine may be shared: compare ratios).

Run:  python benchmarks/bench_mussv_mixed_gap.py [--n 100] [--seed 0]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.mu_lmi import lmi_feasible, lmi_upper_bound
from muarc.robust.mussv import mussv

STRUCTURES = [
    [[-2, 0], [1, 1]],
    [[-2, 0]],
    [[-3, 0]],
    [[-2, 0], [2, 2]],
    [[-2, 0], [-1, 0], [1, 1]],
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="random matrices per structure")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scales", action="store_true", help="also run the scale checks")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    rng = np.random.default_rng(args.seed)
    mussv(np.eye(2), [[-2, 0]], lower=False)  # warm-up
    for blk in STRUCTURES:
        n, m = BlockStructure.from_matlab(blk).m_shape
        M = rng.standard_normal((args.n, n, m)) + 1j * rng.standard_normal((args.n, n, m))
        t0 = time.perf_counter()
        up = np.asarray(mussv(M, blk, lower=False).upper)
        t_fast = time.perf_counter() - t0
        gaps = np.zeros(args.n)
        t0 = time.perf_counter()
        for i in range(args.n):
            if up[i] > 0 and lmi_feasible(M[i], blk, up[i] * (1 - 1e-4)):
                ref = lmi_upper_bound(M[i], blk, rtol=1e-7)
                gaps[i] = up[i] / ref - 1.0
            elif up[i] == 0 and not lmi_feasible(M[i], blk, 0.0):
                gaps[i] = -np.inf  # bound 0 must be certified
        t_lmi = time.perf_counter() - t0
        bad = gaps > 0
        print(
            f"{blk!s:28s} N={args.n}: above LMI by >1e-4 in {int(bad.sum())} "
            f"(max {gaps.max():.2e}); zero bounds uncertified {int(np.isinf(gaps).sum())}; "
            f"mussv {t_fast:.2f} s for the stack, LMI checks {t_lmi:.1f} s"
        )
        if args.scales:
            for s in (1e-200, 1e8, 1e200):
                t0 = time.perf_counter()
                us = np.asarray(mussv(s * M[:10], blk, lower=False).upper) / s
                dt = time.perf_counter() - t0
                err = np.max(np.abs(us - up[:10]) / np.maximum(up[:10], 1e-300))
                print(f"    scale {s:.0e}: max rel. change of upper/s {err:.1e}, {dt:.2f} s")


if __name__ == "__main__":
    main()
