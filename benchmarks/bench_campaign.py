"""Benchmark: a campaign of 20 s C1 runs, serial against a local Dask cluster of 2 workers.

In one process, chunk by chunk (``--chunk`` runs), three ways in a rotating order
(each first, second and third in turn) so that a drift of the machine's speed, large
on this shared 2-core VM, hits all three alike:

1. *bare loop*: draws the same parameters and calls ``run_paper_case`` +
   ``tracking_metrics`` itself (with the same pre-discretised K, as any loop would);
2. *engine, serial*: the same runs by ``run_campaign(workers=1)`` (seeds, draws,
   batches, Parquet writes, manifest; each chunk a ``--resume`` of the campaign, so
   its fixed costs count once per chunk).  Per-run overhead = engine time / bare time
   - 1 (goal <= 5 %); a second estimate times the case function inside the engine;
3. *engine, LocalCluster(2)* (one thread per worker, started once by
   :func:`muarc.campaign.executors.open_executor`, each chunk a ``--resume`` through
   ``scheduler=`` its address): speed-up against the serial engine (goal >= 1.7x on
   2 cores), on the chunks alone and with the cluster's start-up (spawn, imports,
   the kernels loaded in each worker) added once.  Its results must equal the
   serial ones bit for bit;
4. *two plain processes* (``concurrent.futures.ProcessPoolExecutor(2)``, started
   once), each running the bare loop on half of the chunk: the speed-up this machine
   gives two processes of this work at all, the ceiling for any engine.

Run: ``python benchmarks/bench_campaign.py [--runs 2000] [--chunk 250] [--duration 20]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

import muarc.studies.chen2013.campaigns as camp
from muarc.campaign import parse_spec, read_results, register_case, run_campaign
from muarc.campaign.executors import open_executor
from muarc.campaign.spec import draw_seed
from muarc.metrics import tracking_metrics
from muarc.plant import twin as _twin
from muarc.plant.twin import DigitalTwin
from muarc.sim import loop as _loop
from muarc.studies.chen2013 import run_paper_case
from muarc.studies.chen2013.monte_carlo import DEFAULT_SPREAD
from muarc.studies.chen2013.twin import TWIN_PARAMETERS

_CASE_TIME = [0.0]


def timed_run(settings, params, seed):
    t0 = time.perf_counter()
    out = camp.run_paper(settings, params, seed)
    _CASE_TIME[0] += time.perf_counter() - t0
    return out


TIMED = register_case(dataclasses.replace(camp.PAPER_CASE, name="bench-paper", run=timed_run))


def spec_for(runs: int, duration: float, case: str = "paper"):
    return parse_spec(
        {
            "case": case,
            "runs": runs,
            "seed": 2013,
            "settings": {
                "controller": "C1",
                "speed": "low",
                "K": "paper",
                "duration": duration,
                "final_window": min(10.0, duration / 2),
            },
            "random": {k: {"uniform": list(v)} for k, v in DEFAULT_SPREAD.items()},
        },
        name="bench",
    )


def _cold_plants() -> None:
    # simulate() caches the plant discretisation per twin (32 twins): clear it so
    # neither side reuses the other's (a run on a cached twin is faster); the
    # controller and trajectory caches stay warm (every run shares them)
    for name in ("schur", "disc"):
        _loop._CACHES.get(name, {}).clear()
    _twin._linear_part.cache_clear()
    _twin._stage_model.cache_clear()


def bare_loop(runs: range, duration: float, K) -> float:
    """The same runs without the engine: draw, build the twin, run, score."""
    _cold_plants()
    t0 = time.perf_counter()
    for r in runs:
        seed = draw_seed(2013, r)
        rng = np.random.default_rng(seed)
        params = {k: rng.uniform(lo, hi) for k, (lo, hi) in DEFAULT_SPREAD.items()}
        twin = DigitalTwin(dataclasses.replace(TWIN_PARAMETERS, **params))
        res = run_paper_case(
            "C1", "low", twin=twin, K=K, rng=np.random.default_rng([seed, 1]), duration=duration
        )
        tracking_metrics(res, final_window=min(10.0, duration / 2))
    return time.perf_counter() - t0


def _bare_half(runs: range, duration: float) -> float:
    """The bare loop in a pool process (the K is built there once)."""
    return bare_loop(runs, duration, camp._feedback("paper"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--chunk", type=int, default=250)
    ap.add_argument("--duration", type=float, default=20.0)
    args = ap.parse_args()
    n, chunk, dur = args.runs, args.chunk, args.duration
    K = camp._feedback("paper")
    work = Path(tempfile.mkdtemp(prefix="muarc-bench-campaign-"))
    ex = pool = None
    try:
        load0 = os.getloadavg()[0]
        bare_loop(range(2), dur, K)  # warm: kernel loaded, caches filled
        # warm the engine too (pyarrow and the report-free path imported once)
        run_campaign(spec_for(1, dur), work / "warm", workers=1, quiet=True, report=False)
        t0 = time.perf_counter()
        ex = open_executor(2)  # the cluster a campaign with --workers 2 starts
        address = ex.cluster.scheduler_address
        # warm-up on the cluster (imports, kernels loaded from disk in each worker)
        run_campaign(spec_for(2, dur), work / "warm-dask", scheduler=address, quiet=True,
                     report=False, batch_size=1)  # fmt: skip
        t_start = time.perf_counter() - t0
        pool = ProcessPoolExecutor(2, mp_context=get_context("spawn"))
        list(pool.map(_bare_half, [range(0, 2), range(2, 4)], [dur, dur]))  # warm
        case_time = 0.0

        def bare(start: int, stop: int) -> None:
            bare_loop(range(start, stop), dur, K)

        def engine(start: int, stop: int) -> None:
            nonlocal case_time
            _CASE_TIME[0] = 0.0
            _cold_plants()
            run_campaign(spec_for(stop, dur, "bench-paper"), work / "serial", workers=1,
                         resume=True, quiet=True, report=False, batch_size=chunk)  # fmt: skip
            case_time += _CASE_TIME[0]

        def dask(start: int, stop: int) -> None:
            # one task per worker and chunk, as the plain processes get (a campaign run
            # whole has batches of up to 250 and connects once)
            half = -(-(stop - start) // 2)
            run_campaign(spec_for(stop, dur), work / "dask", scheduler=address, resume=True,
                         quiet=True, report=False, batch_size=half)  # fmt: skip

        def plain2(start: int, stop: int) -> None:
            mid = (start + stop) // 2
            list(pool.map(_bare_half, [range(start, mid), range(mid, stop)], [dur, dur]))

        ways = [bare, engine, dask, plain2]
        spent = dict.fromkeys(ways, 0.0)  # seconds of each way, over all chunks
        load1 = os.getloadavg()[0]
        for i, start in enumerate(range(0, n, chunk)):
            stop = min(n, start + chunk)
            # each way at each position alike (the rotations and their reverses)
            rot = ways[i % 4 :] + ways[: i % 4]
            order = rot if (i // 4) % 2 == 0 else rot[::-1]
            for pos, way in enumerate(order):
                t0 = time.perf_counter()
                way(start, stop)
                dt = time.perf_counter() - t0
                spent[way] += dt
                if os.environ.get("BENCH_TRACE"):
                    per_run = dt / (stop - start) * 1e3
                    print(f"    chunk {i} pos {pos} {way.__name__}: {per_run:.1f} ms/run")
            print(
                f"  {stop}/{n}: bare {spent[bare] / stop * 1e3:.1f} ms/run, engine "
                f"{spent[engine] / stop * 1e3:.1f} ms/run, LocalCluster(2) "
                f"{spent[dask] / stop * 1e3:.1f} ms/run",
                flush=True,
            )
        t_bare, t_eng, t_dask, t_pool = (spent[w] for w in ways)
        load2 = os.getloadavg()[0]
        a = read_results(work / "serial").drop(["message"])
        b = read_results(work / "dask").drop(["message"])
        same = all(
            np.array_equal(
                a.column(c).to_numpy(zero_copy_only=False),
                b.column(c).to_numpy(zero_copy_only=False),
                equal_nan=True,
            )
            for c in a.column_names
            if c not in ("run", "point", "draw", "seed", "status")
        ) and a.column("seed").equals(b.column("seed"))
    finally:
        if ex is not None:
            ex.close()
        if pool is not None:
            pool.shutdown()
        shutil.rmtree(work, ignore_errors=True)

    print(
        f"\n{n} runs of a {dur:g} s C1 case (low speed, K of eq. 20, twin spread); "
        f"{os.cpu_count()} cores, load average {load0:.1f} / {load1:.1f} / {load2:.1f}"
    )
    t_dask_all = t_dask + t_start
    rows = [
        ("bare loop of run_paper_case", n / t_bare, t_bare),
        ("engine, serial (workers=1)", n / t_eng, t_eng),
        ("engine, LocalCluster(2), with start-up", n / t_dask_all, t_dask_all),
        ("engine, LocalCluster(2), chunks only", n / t_dask, t_dask),
        ("bare loop in two plain processes", n / t_pool, t_pool),
    ]
    for name, rate, t in rows:
        print(f"  {name:<42}{rate:>8.2f} runs/s {t:>9.1f} s")
    print(
        f"  engine overhead per run vs bare loop: {100 * (t_eng / t_bare - 1):+.1f} % "
        f"(goal <= 5 %); outside the case function: {100 * (t_eng / case_time - 1):.1f} %"
    )
    print(
        f"  speed-up LocalCluster(2) vs serial engine: {t_eng / t_dask_all:.2f}x with start-up "
        f"({t_start:.1f} s), {t_eng / t_dask:.2f}x chunks only (goal >= 1.7x)"
    )
    print(
        f"  this machine's ceiling, two plain processes vs one: {t_bare / t_pool:.2f}x; "
        f"LocalCluster(2) reaches {(t_eng / t_dask) / (t_bare / t_pool):.0%} of it (chunks only)"
    )
    print(f"  results of the 2 workers equal the serial ones bit for bit: {same}")


if __name__ == "__main__":
    main()
