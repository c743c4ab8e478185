"""Benchmark: muarc musyn vs dkpy D-K iteration on the paper's generalised plant.

Problem: paper §4.2 weights, plant in micrometres, 221-point grid 0.1 … 1e5 rad/s,
blk = [[1, 1], [2, 2]] (uncertainty block, 2x2 performance block).
muarc: 4 D-steps (max_iter=5), D order 2.  dkpy: DkIterListOrder, fit orders
[2, 2, 2, 2] (HinfSynSlicot, SsvLmiBisection, DScaleFitSlicot).
Second problem: Skogestad & Postlethwaite (2005) section 8.12.4 (distillation
column, 61 frequencies, 3 iterations with 4th-order D-scales), the example
dkpy documents (dkpy.example_skogestad2006_p325).
Third problem: the same distillation robust-performance problem with a full 2x2
complex input-uncertainty block (blk = [[2, 2], [2, 2]]) and musyn's DEFAULTS (grid,
D orders, stopping rule); the mu of the returned loop is checked by mussv on a
fine grid (2000 points, 1e-8 ... 1e3 rad/s).  Reference: Skogestad & Postlethwaite
(2005) section 8.12.4 and their companion file Sec8_124.m (2008): the mu-optimal
D-scale of Lundstrom gives mu = 0.974 (mu < 1: robust performance), which the
same controller also meets for the full block (0.9739 checked with mussv).
Result (2026-12-22, 2 shared cores, load average 3.6): the defaults give mu = 0.97923
(mussv on the fine grid: 0.9792345) at iteration 7; the 8th keeps that controller
(status "converged"), 8.7 s in all.  Per iteration: 1.1799, 1.0343, 1.0278, 1.0193,
1.0039, 0.99187, 0.97923.  Classical D-K (one D candidate per iteration) locks there:
the gamma-optimal K-step makes the scaled loop flat at the low-frequency plateau with
the D it was given, so the next optimal D barely moves (1.0096 after 10 iterations,
about 22 s at load 3-4; mu < 1 only at iteration 31 on 1e-6 ... 1e3 rad/s with
auto_tol 0.005, max_d_order 6).  The over-relaxed D candidate (alpha times the D-step
where mu is within 1 % of its peak, alpha doubled while it wins) unlocks it.  Second
problem with the same change: 1.1798, 1.0296, 1.0243 (classical D-K: 1.0256 at
iteration 3), 4.9 s (classical 4.1 s).
Usage:  python benchmarks/bench_musyn.py [--no-dkpy]
"""

from __future__ import annotations

import sys
import time

import control as ct
import numpy as np

from muarc.robust.dk.musyn import musyn
from muarc.robust.dk.rs_target import musyn_rs_target
from muarc.robust.freqresp import closed_loop_response, freqresp_arrays
from muarc.robust.mu.mussv import mussv


def paper_plant(perf_scale: float = 1.0) -> ct.StateSpace:
    try:
        from muarc.studies.chen2013.generalized_plant import paper_generalized_plant

        return paper_generalized_plant(units="um", perf_scale=perf_scale).sys
    except ImportError:  # stand-alone fallback: same structure, built here
        from muarc.studies.chen2013 import paper

        tf, w = paper.transfer_functions(), paper.weights()
        G = ct.ss(ct.minreal(tf["G1"] * tf["G2"], verbose=False)) * 1e6
        blocks = {
            "G": (G, "vp", "e"),
            "wunc": (ct.ss(w["wunc"]), "v", "zu"),
            "wd": (ct.ss(w["wd"]), "d", "dw"),
            "wn": (ct.ss(w["wn"]) * 1e6, "n", "nw"),
            "wu": (ct.ss(w["wu"]) * perf_scale, "u", "zuu"),
            "we": (ct.ss(w["we"]) * (1e-6 * perf_scale), "e", "ze"),
        }
        syss = []
        for s, i, o in blocks.values():
            s.input_labels, s.output_labels = [i], [o]
            syss.append(s)
        syss += [
            ct.summing_junction(["u", "dw"], "v"),
            ct.summing_junction(["v", "wunc"], "vp"),
            ct.summing_junction(["-e", "-nw"], "y"),
        ]
        P = ct.interconnect(
            syss, inplist=["wunc", "d", "n", "u"], outlist=["zu", "ze", "zuu", "y"]
        )
        return ct.ss(P.A, P.B, P.C, P.D)


def mu_peak(P, K, omega, blk, nmeas=1, ncont=1):
    M = closed_loop_response(
        freqresp_arrays(P.A, P.B, P.C, P.D, omega),
        freqresp_arrays(K.A, K.B, K.C, K.D, omega),
        nmeas,
        ncont,
    )
    return float(np.max(mussv(M, blk, lower=False).upper))


def _dkpy_run(dk_iter, P, nmeas, ncont, omega, blocks):
    """Run a dkpy D-K iteration; returns (seconds, K or None, mu or nan, error text)."""
    t0 = time.perf_counter()
    try:
        K, _, mu, _, _ = dk_iter.synthesize(P, nmeas, ncont, omega, blocks)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # dkpy's LMI solver can panic (pyo3 PanicException)
        return time.perf_counter() - t0, None, np.nan, f"{type(exc).__name__}: {exc}"[:120]
    return time.perf_counter() - t0, ct.ss(K), float(mu), ""


def main() -> None:
    import dkpy

    use_dkpy = "--no-dkpy" not in sys.argv
    rows = []

    # 1. the paper's problem (paper §4.2): um units, rho = 0.75 (the reproduction's
    #    design point), 221 frequencies; 4 D-steps of order 2 on both sides
    omega = np.logspace(-1, 5, 221)
    blk = [[1, 1], [2, 2]]
    rho = float(sys.argv[sys.argv.index("--rho") + 1]) if "--rho" in sys.argv else 0.75
    P = paper_plant(rho)
    t0 = time.perf_counter()
    res = musyn(P, 1, 1, blk, omega, max_iter=5, d_order=2, tol=0.0)
    t_mu = time.perf_counter() - t0
    rows.append(("paper", "muarc.musyn", t_mu, mu_peak(P, res.K, omega, blk), res.K.nstates, ""))
    if use_dkpy:
        dk = dkpy.DkIterListOrder(
            controller_synthesis=dkpy.HinfSynSlicot(),
            structured_singular_value=dkpy.SsvLmiBisection(),
            d_scale_fit=dkpy.DScaleFitSlicot(),
            fit_orders=[2, 2, 2, 2],
        )
        blocks = [dkpy.ComplexFullBlock(1, 1), dkpy.ComplexFullBlock(2, 2)]
        t, K, _, err = _dkpy_run(dk, P, 1, 1, omega, blocks)
        mu = mu_peak(P, K, omega, blk) if K is not None else np.nan
        rows.append(("paper", "dkpy.DkIterListOrder", t, mu, K.nstates if K else 0, err))

    # 2. Skogestad & Postlethwaite (2005) section 8.12.4 (distillation), 61 frequencies,
    #    3 iterations with 4th-order D-scales, as in dkpy's own documented example
    eg = dkpy.example_skogestad2006_p325()
    P2 = ct.ss(eg["P"])
    om2 = np.logspace(-3, 3, 61)
    blk2 = [[1, 1], [1, 1], [2, 2]]
    t0 = time.perf_counter()
    res2 = musyn(P2, 2, 2, blk2, om2, max_iter=3, d_order=4, tol=0.0)
    t_mu2 = time.perf_counter() - t0
    rows.append(("distillation", "muarc.musyn", t_mu2, mu_peak(P2, res2.K, om2, blk2, 2, 2),
                 res2.K.nstates, ""))  # fmt: skip
    if use_dkpy:
        dk2 = dkpy.DkIterFixedOrder(
            controller_synthesis=dkpy.HinfSynSlicot(),
            structured_singular_value=dkpy.SsvLmiBisection(),
            d_scale_fit=dkpy.DScaleFitSlicot(),
            n_iterations=3,
            fit_order=4,
        )
        blocks2 = [dkpy.ComplexFullBlock(1, 1)] * 2 + [dkpy.ComplexFullBlock(2, 2)]
        t, K, _, err = _dkpy_run(dk2, P2, 2, 2, om2, blocks2)
        mu = mu_peak(P2, K, om2, blk2, 2, 2) if K is not None else np.nan
        rows.append(("distillation", "dkpy.DkIterFixedOrder", t, mu, K.nstates if K else 0, err))

    # 3. distillation, full 2x2 input-uncertainty block, musyn defaults; mu checked on a
    #    fine grid (S&P 2005 sec. 8.12.4: mu-optimal 0.974 < 1)
    blk3 = [[2, 2], [2, 2]]
    t0 = time.perf_counter()
    res3 = musyn(P2, 2, 2, blk3)
    t_mu3 = time.perf_counter() - t0
    fine = np.geomspace(1e-8, 1e3, 2000)
    rows.append(("distill-full", "muarc.musyn defaults", t_mu3,
                 mu_peak(P2, res3.K, fine, blk3, 2, 2), res3.K.nstates,
                 f"{len(res3.history)} iterations, {res3.status}"))  # fmt: skip

    print(f"paper problem, rho = {rho}: muarc mu per iteration:",
          ", ".join(f"{h.mu_peak:.5g}" for h in res.history), f"({res.status})")  # fmt: skip
    print("distillation: muarc mu per iteration:",
          ", ".join(f"{h.mu_peak:.5g}" for h in res2.history),
          "(companion file of the book: 1.1798, 1.0275, 1.0207)")  # fmt: skip
    print("distillation, full block, defaults: mu per iteration:",
          ", ".join(f"{h.mu_peak:.5g}" for h in res3.history),
          "(goal < 1; Lundstrom's mu-optimal D: 0.974)")  # fmt: skip
    print(f"\n{'problem':14s}{'method':24s}{'time [s]':>10s}{'mussv mu':>11s}{'order':>6s}  note")
    for prob, name, t, m, n, err in rows:
        print(f"{prob:14s}{name:24s}{t:10.3f}{m:11.7g}{n:6d}  {err}")
    for prob in ("paper", "distillation"):
        r = [row for row in rows if row[0] == prob]
        if len(r) == 2 and np.isfinite(r[1][3]):
            print(f"{prob}: speed-up muarc vs dkpy {r[1][2] / r[0][2]:.1f}x, "
                  f"mu muarc {r[0][3]:.7g} vs dkpy {r[1][3]:.7g}")  # fmt: skip
    t0 = time.perf_counter()
    rs = musyn_rs_target(
        lambda r: paper_plant(r), 1, 1, blk, 1.13, rho_bounds=(1e-2, 1e3), omega=omega
    )
    t_rs = time.perf_counter() - t0
    print(
        f"rs-target search: rho = {rs.rho:.4g}, margin = {rs.rs_margin:.4g}, mu_RS = "
        f"{rs.mu_rs:.4g}, mu_NP = {rs.mu_np:.4g}, mu_RP = {rs.mu_rp:.4g}, "
        f"{len(rs.history)} trials, {t_rs:.2f} s, K order {rs.K.nstates}"
    )


if __name__ == "__main__":
    main()
