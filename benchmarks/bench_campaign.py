"""Benchmark: a campaign of 20 s C1 runs, serial against a local Dask cluster of 2 workers.

In one session, chunk by chunk (``--chunk`` runs), five ways in a rotating order
(each at every position in turn) so that a drift of the machine's speed, large on
this shared 2-core VM, hits all alike.  Ways 1 and 2 run in one fresh process of
this environment with :func:`~muarc.campaign.executors.tune_malloc`, as ``muarc campaign
--workers 1`` runs (the Dask client of way 3, made and closed here once a chunk,
would change this process's heap):

1. *bare loop*: draws the same parameters and calls ``run_paper_case`` +
   ``tracking_metrics`` itself (with the same pre-discretised K, as any loop would);
2. *engine, serial*: the same runs by ``run_campaign(workers=1)`` (seeds, draws,
   batches, Parquet writes, manifest; each chunk a ``--resume`` of the campaign, so
   its fixed costs count once per chunk).  Per-run overhead = engine time / bare time
   - 1 (goal <= 5 %); a second estimate times the case function inside the engine;
3. *engine, LocalCluster(2)*: the cluster that ``--workers 2`` starts
   (:func:`muarc.campaign.executors.open_executor`), each chunk a ``--resume``
   through ``scheduler=`` its address: speed-up against the serial engine (goal
   >= 1.7x on 2 cores), on the chunks alone and with the cluster's start-up (spawn,
   imports, the kernels loaded in each worker) added once.  Its results must equal
   the serial ones bit for bit.  The cluster lives in a helper process, as it would
   beside a campaign's client: started in this process, its threads change this
   process's heap so that the serial runs here fault in 2,800 pages a run instead
   of 50 (measured), which would flatter the speed-up;
4. and 5. *one and two plain processes* (``ProcessPoolExecutor``, started once, with
   the workers' environment: malloc settings
   :data:`~muarc.campaign.executors.WORKER_MALLOC`, one BLAS thread),
   each running the bare loop on its share of the chunk: what the workers'
   environment alone gives (4 against 1) and the speed-up this machine gives two processes of
   this work at all (5 against 4), the ceiling for any engine.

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
from unittest import mock

import numpy as np

import muarc.studies.chen2013.campaigns as camp
from muarc.campaign import parse_spec, read_results, register_case, run_campaign
from muarc.campaign.executors import WORKER_MALLOC, open_executor, tune_malloc
from muarc.campaign.spec import draw_seed
from muarc.metrics import tracking_metrics
from muarc.plant import twin as _twin
from muarc.plant.twin import DigitalTwin
from muarc.sim import loop as _loop
from muarc.studies.chen2013 import run_paper_case
from muarc.studies.chen2013.campaigns import paper_case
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


def _bare_part(runs: range, duration: float) -> float:
    """The bare loop in a pool process (the K is built there once)."""
    return bare_loop(runs, duration, paper_case._feedback("paper"))


def _serial_way(engine: bool, start: int, stop: int, dur: float, chunk: int, out: Path):
    """In the serial process: the bare loop or the serial engine; (wall s, case s)."""
    if not engine:
        t = _bare_part(range(start, stop), dur)
        return t, t
    _CASE_TIME[0] = 0.0
    _cold_plants()
    t0 = time.perf_counter()
    run_campaign(spec_for(stop, dur, "bench-paper"), out, workers=1, resume=True, quiet=True,
                 report=False, batch_size=chunk)  # fmt: skip
    return time.perf_counter() - t0, _CASE_TIME[0]


def _serve_cluster(conn) -> None:
    """In a helper process: the cluster of ``--workers 2``, until told to stop."""
    t0 = time.perf_counter()
    ex = open_executor(2)
    try:
        conn.send((ex.cluster.scheduler_address, time.perf_counter() - t0))
        conn.recv()
    finally:
        ex.close()


#: the environment of the local cluster's workers: muarc's malloc settings and Dask's
#: one thread per BLAS (two processes of 2 BLAS threads each on 2 cores spin: 1.0x)
WORKER_ENV = {**WORKER_MALLOC, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "OPENBLAS_NUM_THREADS": "1"}  # fmt: skip


def _pool(n: int, duration: float) -> ProcessPoolExecutor:
    """``n`` spawned processes with the workers' environment (spawn inherits it)."""
    with mock.patch.dict(os.environ, WORKER_ENV):  # put back as it was afterwards
        pool = ProcessPoolExecutor(n, mp_context=get_context("spawn"))
        list(pool.map(_bare_part, [range(2 * i, 2 * i + 2) for i in range(n)], [duration] * n))
    return pool


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--chunk", type=int, default=250)
    ap.add_argument("--duration", type=float, default=20.0)
    args = ap.parse_args()
    n, chunk, dur = args.runs, args.chunk, args.duration
    work = Path(tempfile.mkdtemp(prefix="muarc-bench-campaign-"))
    helper = conn = None
    pools: list[ProcessPoolExecutor] = []
    try:
        load0 = os.getloadavg()[0]
        # the serial ways run in a fresh process of this environment, as `muarc campaign
        # --workers 1` would: Dask clients made and closed in this process (one a chunk)
        # would change its heap too
        serial = ProcessPoolExecutor(1, mp_context=get_context("spawn"), initializer=tune_malloc)
        pools.append(serial)
        # warm: kernel loaded, caches filled; pyarrow and the report-free path imported
        serial.submit(_serial_way, False, 0, 2, dur, chunk, work / "warm").result()
        serial.submit(_serial_way, True, 0, 1, dur, chunk, work / "warm").result()
        conn, child = get_context("spawn").Pipe()
        helper = get_context("spawn").Process(target=_serve_cluster, args=(child,))
        helper.start()
        address, t_start = conn.recv()  # the helper's own imports are not counted
        # warm-up on the cluster (imports, kernels loaded from disk in each worker)
        t0 = time.perf_counter()
        run_campaign(spec_for(2, dur), work / "warm-dask", scheduler=address, quiet=True,
                     report=False, batch_size=1)  # fmt: skip
        t_start += time.perf_counter() - t0
        pool1, pool2 = _pool(1, dur), _pool(2, dur)
        pools += [pool1, pool2]
        case_time = 0.0

        def bare(start: int, stop: int) -> None:
            serial.submit(_serial_way, False, start, stop, dur, chunk, work / "bare").result()

        def engine(start: int, stop: int) -> None:
            nonlocal case_time
            job = serial.submit(_serial_way, True, start, stop, dur, chunk, work / "serial")
            case_time += job.result()[1]

        def dask(start: int, stop: int) -> None:
            # one task per worker and chunk, as the plain processes get (a campaign run
            # whole has batches of up to 250 and connects once)
            half = -(-(stop - start) // 2)
            run_campaign(spec_for(stop, dur), work / "dask", scheduler=address, resume=True,
                         quiet=True, report=False, batch_size=half)  # fmt: skip

        def plain1(start: int, stop: int) -> None:
            pool1.submit(_bare_part, range(start, stop), dur).result()

        def plain2(start: int, stop: int) -> None:
            mid = (start + stop) // 2
            list(pool2.map(_bare_part, [range(start, mid), range(mid, stop)], [dur, dur]))

        ways = [bare, engine, dask, plain1, plain2]
        spent = dict.fromkeys(ways, 0.0)  # seconds of each way, over all chunks
        load1 = os.getloadavg()[0]
        m = len(ways)
        for i, start in enumerate(range(0, n, chunk)):
            stop = min(n, start + chunk)
            # each way at each position alike (the rotations and their reverses)
            rot = ways[i % m :] + ways[: i % m]
            order = rot if (i // m) % 2 == 0 else rot[::-1]
            for pos, way in enumerate(order):
                t0 = time.perf_counter()
                way(start, stop)
                dt = time.perf_counter() - t0
                spent[way] += dt
                if os.environ.get("BENCH_TRACE"):
                    per_run = dt / (stop - start) * 1e3
                    print(f"    chunk {i} pos {pos} {way.__name__}: {per_run:.1f} ms/run")
            print(
                f"  {stop}/{n}: "
                + ", ".join(f"{w.__name__} {spent[w] / stop * 1e3:.1f}" for w in ways)
                + " ms/run",
                flush=True,
            )
        t_bare, t_eng, t_dask, t_one, t_two = (spent[w] for w in ways)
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
        if conn is not None:
            conn.send("stop")
        if helper is not None:
            helper.join(30)
        for pool in pools:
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
        ("bare loop, one plain process*", n / t_one, t_one),
        ("bare loop, two plain processes*", n / t_two, t_two),
    ]
    for name, rate, t in rows:
        print(f"  {name:<42}{rate:>8.2f} runs/s {t:>9.1f} s")
    print("  * with the workers' environment (WORKER_MALLOC, one BLAS thread)")
    print(
        f"  engine overhead per run vs bare loop: {100 * (t_eng / t_bare - 1):+.1f} % "
        f"(goal <= 5 %); outside the case function: {100 * (t_eng / case_time - 1):.1f} %"
    )
    print(
        f"  speed-up LocalCluster(2) vs serial engine: {t_eng / t_dask_all:.2f}x with start-up "
        f"({t_start:.1f} s), {t_eng / t_dask:.2f}x chunks only (goal >= 1.7x)"
    )
    print(
        f"  of which the workers' environment: {t_bare / t_one:.2f}x (one plain process "
        f"vs the bare loop here); two plain processes vs one: {t_one / t_two:.2f}x, the "
        f"ceiling; LocalCluster(2) reaches {t_two / t_dask:.0%} of two plain processes"
    )
    print(f"  results of the 2 workers equal the serial ones bit for bit: {same}")


if __name__ == "__main__":
    main()
