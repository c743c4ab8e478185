"""Benchmark: D-G-K iteration vs complex-only D-K on a two-mass stage with real m and k.

Problem (built here with ``ureal``/``uss``, independent of the paper): a motor
mass m1 = 1 kg ± 20 % coupled by a spring k = 400 N/m ± 30 % (damping
c = 0.4 N·s/m) to a load m2 = 0.5 kg; force u plus disturbance d act on m1, the
motor position x1 is measured (noise weight 1e-3), the load position x2 is the
performance output weighted by W_e(s) = 1/Ms + wb(1 − ε/Ms)/(s + wb ε)
(wb = 30 rad/s, Ms = 2, ε = 0.5), control effort weight 0.02.
State vector [x1, q = x1 − x2, p1 = m1 v1, v2] so that each atom is a 1×1 block.

Compared, on the same 40-point grid 0.3 … 3000 rad/s:

* complex D-K: ``muarc.uncertain.musyn(..., real_as_complex=True)`` (m, k as
  complex scalars; μ reported = complex μ), and ``muarc.robust.musyn`` on the
  LFT data with the real blocks flagged complex (the existing D-K);
* D-G-K: ``muarc.uncertain.musyn(...)`` (real blocks, D and G scalings); its
  μ is the mixed-μ upper bound of the actual closed loop (refined around the
  peak), with a certified lower bound.

The mixed μ of the complex-D-K controller is printed too (same controller,
real analysis) so the gain due to the synthesis, not the analysis, is visible.
Measured (2 shared cores, load average about 4): complex D-K μ 0.6464
(uncertain.musyn, 5 iterations, 2.0 s) and 0.6566 (robust.musyn, 5 iterations,
1.0 s); D-G-K mixed μ 0.3815 (best of 5 iterations, iteration 2; certified lower
bound 0.313), ratio 0.590, 9.2 s (one BLAS thread: a second one only spin-waits
in the K-steps' Schur forms and H∞ norms of these small dense problems).
Usage:  python benchmarks/bench_dgk.py
"""

from __future__ import annotations

import time

import control as ct
import numpy as np

from muarc.robust.blocks import BlockStructure
from muarc.robust.dk.dgk_scaling import dg_analysis
from muarc.robust.dk.musyn import musyn as musyn_complex
from muarc.robust.freqresp import closed_loop_response, freqresp_arrays
from muarc.uncertain import lftdata, musyn, ureal, uss


def two_mass_stage(wb: float = 30.0, Ms: float = 2.0, eps: float = 0.5, wu: float = 0.02):
    """Uncertain generalised plant: inputs [d, n, u], outputs [z_e, z_u, y]."""
    m1 = ureal("m", 1.0, percentage=20)
    k = ureal("k", 400.0, percentage=30)
    im = 1 / m1
    m2, c, wn = 0.5, 0.4, 1e-3
    # states x1, q = x1 - x2, p1 = m1 v1, v2, x_e (weight state)
    A = [
        [0, 0, im, 0, 0],
        [0, 0, im, -1, 0],
        [0, -k, -c * im, c, 0],
        [0, k / m2, c / m2 * im, -c / m2, 0],
        [1, -1, 0, 0, -wb * eps],
    ]
    B = [[0, 0, 0], [0, 0, 0], [1, 0, 1], [0, 0, 0], [0, 0, 0]]
    C = [[1 / Ms, -1 / Ms, 0, 0, wb * (1 - eps / Ms)], [0, 0, 0, 0, 0], [1, 0, 0, 0, 0]]
    D = [[0, 0, 0], [0, 0, wu], [0, wn, 0]]
    return uss(A, B, C, D)


def mixed_mu_of(P, K, omega) -> float:
    """Mixed-μ upper-bound peak (grid) of F_l(M, K) with the real blocks real."""
    M, blk, _ = lftdata(P)
    bs = BlockStructure.from_matlab(np.vstack([blk, [[2, 2]]]))
    p = freqresp_arrays(*(np.asarray(x, float) for x in (M.A, M.B, M.C, M.D)), omega)
    k = freqresp_arrays(*(np.asarray(x, float) for x in (K.A, K.B, K.C, K.D)), omega)
    return float(np.max(dg_analysis(closed_loop_response(p, k, 1, 1), bs).upper))


def main() -> None:
    P = two_mass_stage()
    omega = np.geomspace(0.3, 3000.0, 40)
    rows = []

    t = time.perf_counter()
    rc = musyn(P, 1, 1, omega=omega, max_iter=5, use_g=False, real_as_complex=True)
    t_c = time.perf_counter() - t
    rows.append(("complex D-K (uncertain.musyn)", rc.mu_peak, rc, t_c))

    M, blk, _ = lftdata(P)
    blk_c = np.vstack([np.abs(blk), [[2, 2]]])
    t = time.perf_counter()
    ro = musyn_complex(ct.ss(M.A, M.B, M.C, M.D), 1, 1, blk_c, omega, max_iter=5)
    t_o = time.perf_counter() - t

    t = time.perf_counter()
    rg = musyn(P, 1, 1, omega=omega, max_iter=5)
    t_g = time.perf_counter() - t

    print("two-mass stage, m ±20 %, k ±30 % (real), 40 frequencies 0.3 … 3000 rad/s")
    head = f"{'method':36s} {'mu (its bound)':>14s} {'mixed mu of K':>14s}"
    print(f"{head} {'iters':>5s} {'time':>7s}")
    mu_c_mixed = mixed_mu_of(P, rc.K, omega)
    mu_o_mixed = mixed_mu_of(P, ro.K, omega)
    print(
        f"{'complex D-K, uncertain.musyn':36s} {rc.mu_peak:14.4f} {mu_c_mixed:14.4f} "
        f"{len(rc.history):5d} {t_c:6.1f}s"
    )
    print(
        f"{'complex D-K, robust.musyn':36s} {ro.mu_peak:14.4f} {mu_o_mixed:14.4f} "
        f"{len(ro.history):5d} {t_o:6.1f}s"
    )
    print(
        f"{'D-G-K, uncertain.musyn':36s} {rg.mu_peak:14.4f} {rg.mu_peak:14.4f} "
        f"{len(rg.history):5d} {t_g:6.1f}s"
    )
    print(f"D-G-K certified lower bound {rg.mu_lower:.4f}, best iteration {rg.best_iteration}")
    print(f"ratio D-G-K mu / complex D-K mu: {rg.mu_peak / min(rc.mu_peak, ro.mu_peak):.3f}")
    print("D-G-K history (step, gamma, mixed mu upper, lower, candidates):")
    for h in rg.history:
        cands = ", ".join(f"{s}:{v:.3f}" for s, v in h.candidates)
        print(
            f"  {h.iteration}: {h.step:4s} gamma={h.gamma:.3f} upper={h.mu_upper:.4f} "
            f"lower={h.mu_lower:.4f} [{cands}] K-step {h.time_k:.1f}s analysis {h.time_mu:.1f}s"
        )


if __name__ == "__main__":
    main()
