"""Benchmark: muarc.robust.mussv against dkpy.SsvLmiBisection on the paper's problem.

Generalised plant: muarc.studies.chen2013.generalized_plant.paper_generalized_plant(units="m")
(paper §4.2: P maps [w_unc, d, n, u_fb] -> [z_unc, z_e, z_u, y], nominal
G = G1 G2 with multiplicative input uncertainty), closed with the printed K of
eq. 20: N = Fl(P, K).  blk = [[1, 1], [2, 2]] (Delta 1x1 complex, performance
block 2x2 complex); 221 log-spaced frequencies 0.1 ... 1e5 rad/s.  Both
methods run in the same process.

Run:  python benchmarks/bench_mussv.py [--repeat 5] [--n-jobs -1]
"""

from __future__ import annotations

import argparse
import time
import warnings

import control as ct
import numpy as np

from muarc.robust.closed_loop import lft
from muarc.robust.mu.mussv import mussv
from muarc.studies.chen2013 import paper
from muarc.studies.chen2013.generalized_plant import paper_generalized_plant


def closed_loop() -> ct.StateSpace:
    """N = Fl(P, K_paper) of the paper's generalised plant (metres), stable."""
    gp = paper_generalized_plant(units="m")
    N = lft(gp, ct.tf2ss(paper.K_paper()))
    cl_poles = N.poles()
    if np.max(cl_poles.real) >= 0:
        raise RuntimeError(f"closed loop unstable: max Re(pole) = {np.max(cl_poles.real):.3g}")
    return N


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timing repeats of each mussv call")
    ap.add_argument("--n-jobs", type=int, default=-1, help="dkpy joblib workers")
    args = ap.parse_args()
    import dkpy

    N = closed_loop()
    omega = np.logspace(-1, 5, 221)
    resp = N(1j * omega)  # (3, 3, nw)
    stack = np.moveaxis(resp, -1, 0)
    blk = [[1, 1], [2, 2]]

    mussv(stack, blk, lower=False)  # warm-up (imports, caches)
    t_up = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r_up = mussv(stack, blk, lower=False)
        t_up.append(time.perf_counter() - t0)
    t_def = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r_full = mussv(stack, blk)
        t_def.append(time.perf_counter() - t0)
    t_full = min(t_def)

    rows = []
    for label, kw in (
        ("dkpy default", {}),
        # a tighter bisection (rtol 1e-5) makes CLARABEL panic here; see LMI check below
    ):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            try:
                mu_dk, *_ = dkpy.SsvLmiBisection(n_jobs=args.n_jobs, **kw).compute_ssv(resp, blk)
            except BaseException as exc:  # clarabel panics surface as BaseException
                print(f"{label}: failed ({type(exc).__name__}: {exc})")
                continue
            t_dk = time.perf_counter() - t0
        mu_dk = np.asarray(mu_dk, dtype=float)
        rel = np.abs(r_up.upper - mu_dk) / mu_dk
        rows.append((label, t_dk, rel))
        if not kw:
            dk_default = mu_dk

    t_best = min(t_up)
    print(f"closed loop N = Fl(P, K_paper): {N.nstates} states, 221 frequencies 0.1..1e5 rad/s")
    print(
        f"mussv peak upper {np.max(r_up.upper):.6f} at {r_up.peak_index} "
        f"(omega = {omega[r_up.peak_index]:.4g} rad/s); RS peak |wunc T| = "
        f"{np.max(np.abs(resp[0, 0])):.4f}"
    )
    print(
        f"mussv lower bound peak {np.max(r_full.lower):.6f}; max gap upper/lower - 1 = "
        f"{np.max(r_full.upper / np.maximum(r_full.lower, 1e-300) - 1):.2e}"
    )
    print()
    print(f"{'method':<28}{'time [s]':>12}{'ratio':>10}{'max rel diff':>16}{'median':>12}")
    print(
        f"{'mussv upper (best of ' + str(args.repeat) + ')':<28}{t_best:>12.4f}{1.0:>10.1f}"
        f"{'-':>16}{'-':>12}"
    )
    print(
        f"{'mussv upper+lower (best)':<28}{t_full:>12.4f}{t_full / t_best:>10.1f}{'-':>16}"
        f"{'-':>12}"
    )
    for label, t_dk, rel in rows:
        print(
            f"{label:<28}{t_dk:>12.4f}{t_dk / t_best:>10.1f}{np.max(rel):>16.2e}"
            f"{np.median(rel):>12.2e}"
        )
    for label, t_dk, rel in rows:
        print(f"{label}: frequencies with rel diff > 1e-4: {int(np.sum(rel > 1e-4))}")
        print(
            f"{label} / mussv: {t_dk / t_best:.0f}x (upper), {t_dk / t_full:.0f}x (default "
            f"call); medians of {args.repeat}: {t_dk / np.median(t_up):.0f}x, "
            f"{t_dk / np.median(t_def):.0f}x"
        )
    # arbitrate the worst frequencies with a tight LMI bisection (rtol 1e-8)
    from muarc.robust.mu.lmi import lmi_upper_bound

    worst = np.argsort(rows[0][2])[-5:][::-1]
    print("\nworst frequencies vs tight LMI (muarc.robust.mu.lmi, CLARABEL, rtol 1e-8):")
    print(f"{'omega':>12}{'mussv':>14}{'dkpy':>14}{'LMI':>14}{'mussv/LMI-1':>14}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in worst:
            ref = lmi_upper_bound(stack[k], blk, rtol=1e-8)
            print(
                f"{omega[k]:>12.4g}{r_up.upper[k]:>14.8f}{dk_default[k]:>14.8f}{ref:>14.8f}"
                f"{r_up.upper[k] / ref - 1:>14.2e}"
            )


if __name__ == "__main__":
    main()
