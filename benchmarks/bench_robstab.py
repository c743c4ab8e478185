"""Benchmark: robstab on four published real-parameter problems, against a baseline.

Problems (exact margins in normalised units):

- ``ee5235_wide`` / ``ee5235_narrow``: Seiler, EE5235 (Univ. of Minnesota) notes
  "Robust stability margin", Example 4: P(s) = 1/(s² + c1 s + c2),
  c1 = 4 − (a−2)² − 4(b−4)², c2 = 1 + (a−2) + 2(b−4) + 4(b−4)(a−2), nominal
  (a, b) = (2, 4).  a ∈ [1, 3], b ∈ [3.5, 4.5]: c2 = 1 − 2t² at δ = (t, −t),
  margin 1/√2 = 0.70711 at ω = 0; a ∈ [1.5, 2.5], b ∈ [3.75, 4.25]: margin √2.
- ``q1q2``: MATLAB Robust Control Toolbox tutorial loop
  G = (s² + 3s + 1 + r²)/(s³ + (q1+q2)s² + (q1+q2)s + 6q1 + 6q2 + 2q1q2), r = 0.1,
  q1 ∈ [0.3, 2.5], q2 ∈ [0, 1.7], H = feedback(G, 1).  Routh–Hurwitz on
  s³ + (S+1)s² + (S+3)s + 6S + 2P + 1.01 (S = q1 + q2, P = q1 q2) at the corner
  q1 = 1.4 − 1.1α: margin 3/11 = 0.272727.
- ``two_mass``: MATLAB doc "Robust Stability and Worst-Case Gain of Uncertain
  System": m1, m2, k = 1 ± 20 %, C = 100((s+1)/(0.001s+1))³, T = feedback(P C, 1);
  margin 2.8864 at 575.03 rad/s (MATLAB's printed bounds 2.8826 / 2.8864).

The baseline is the package at a git revision (``git archive``, renamed
``muarc_base`` in a temporary folder) or an unpacked copy (``--baseline-dir``);
both run in this process, interleaved problem by problem.

Run:  python benchmarks/bench_robstab.py [--baseline-rev HEAD] [--repeat 3]
(one BLAS thread for a fair CPU time: OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1)
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from robstab_problems import EXACT, PROBLEMS  # this folder: the one copy of the problems


def baseline_package(rev: str | None, folder: str | None, tmp: str):
    """Import a baseline copy of muarc as ``muarc_base`` (from a git revision or a folder)."""
    root = Path(tmp) / "muarc_base"
    if folder is not None:
        src = Path(folder)
        subprocess.run(["cp", "-r", str(src), str(root)], check=True)
    else:
        repo = Path(__file__).resolve().parents[1]
        arch = subprocess.run(
            ["git", "-C", str(repo), "archive", rev, "src/muarc"], check=True, capture_output=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
        (Path(tmp) / "src" / "muarc").rename(root)
    pat = re.compile(r"\bmuarc\.(?=[A-Za-z_])")
    imp = re.compile(r"^(\s*)(from|import) muarc\b", re.MULTILINE)
    for f in root.rglob("*.py"):
        text = f.read_text()
        f.write_text(imp.sub(r"\1\2 muarc_base", pat.sub("muarc_base.", text)))
    sys.path.insert(0, tmp)
    import muarc_base.uncertain as ub

    return ub


def run(u, name: str, repeat: int) -> tuple[float, float, object]:
    """Best wall-clock and best process CPU seconds over ``repeat`` calls, and the result.

    The CPU time is the steadier figure on a loaded machine (other processes'
    share of the cores is not counted; run with one BLAS thread for it to be a
    fair measure).
    """
    sys_ = PROBLEMS[name](u)
    best, best_cpu, r = float("inf"), float("inf"), None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        r = u.robstab(sys_)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return best, best_cpu, r


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline-rev", default=None, help="git revision of the baseline")
    ap.add_argument("--baseline-dir", default=None, help="a copy of src/muarc as baseline")
    ap.add_argument("--repeat", type=int, default=3, help="timing repeats (best kept)")
    ap.add_argument("--problems", nargs="*", default=list(PROBLEMS), choices=list(PROBLEMS))
    args = ap.parse_args()
    import muarc.uncertain as un

    with tempfile.TemporaryDirectory() as tmp:
        base = None
        if args.baseline_rev is not None or args.baseline_dir is not None:
            base = baseline_package(args.baseline_rev, args.baseline_dir, tmp)
        print(f"load: {os.getloadavg()[0]:.2f} (1-min), cores: {os.cpu_count()}")
        head = f"{'problem':14s} {'exact':>9s} {'lower':>9s} {'upper':>9s} {'w_crit':>9s}"
        head += f" {'new s':>7s} {'cpu s':>6s}"
        tail = "  base lower base upper  base s  cpu s  ratio (cpu)"
        print(head + (tail if base else ""))
        for name in args.problems:
            t_new, c_new, r = run(un, name, args.repeat)
            line = (
                f"{name:14s} {EXACT[name]:9.6f} {r.lower:9.6f} {r.upper:9.6f} "
                f"{r.critical_frequency:9.4g} {t_new:7.3f} {c_new:6.3f}"
            )
            if base is not None:
                t_old, c_old, r0 = run(base, name, args.repeat)
                line += (
                    f"  {r0.lower:10.6f} {r0.upper:10.6f} {t_old:7.2f} {c_old:6.2f}"
                    f" {t_old / t_new:5.1f}x ({c_old / c_new:.1f}x)"
                )
            print(line, flush=True)


if __name__ == "__main__":
    main()
