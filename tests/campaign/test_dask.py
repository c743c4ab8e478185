"""On a local Dask cluster of 2 worker processes: a killed worker loses nothing."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from muarc.campaign import read_results, run_campaign
from tests.campaign.helpers import assert_every_run_once, assert_same_results

pytest.importorskip("distributed")


def test_killed_worker_loses_nothing_and_results_match_serial(cluster, serial_2000, tmp_path):
    from distributed import Client

    spec, serial = serial_2000
    assert spec.n_runs == 2000
    client = Client(cluster, set_as_default=False)
    killed = []

    def kill_a_busy_worker(done, total):
        if killed:
            return
        busy = [w for w, tasks in client.processing().items() if tasks]
        if not busy:  # try again after the next batch
            return
        pids = client.run(os.getpid, workers=busy[:1])
        ((addr, pid),) = pids.items()
        os.kill(pid, signal.SIGKILL)
        killed.append((addr, pid, done))

    try:
        res = run_campaign(
            spec,
            tmp_path / "c",
            scheduler=cluster.scheduler_address,
            quiet=True,
            report=False,
            on_batch=kill_a_busy_worker,
        )
        assert killed and killed[0][2] < 2000  # killed mid-campaign
        assert res.n_computed == 2000 and res.n_batches == 16
        table = read_results(tmp_path / "c")
        assert_every_run_once(table, 2000)
        assert_same_results(table, serial)
        assert killed[0][1] not in client.run(os.getpid).values()  # it is gone
    finally:
        client.close()


@pytest.mark.slow  # the workers import python-control and scipy (~4 s of CPU each)
def test_paper_case_on_two_workers_equals_serial(cluster, tmp_path):
    import muarc.studies.chen2013.campaigns  # noqa: F401
    from muarc.campaign import parse_spec

    spec = parse_spec(
        {
            "case": "paper",
            "runs": 3,
            "seed": 5,
            "settings": {
                "speed": "high",
                "duration": 0.8,
                "final_window": 0.4,
                "start_dwell": 0.1,
            },
            "grid": {"controller": ["C1", "C2"]},
            "random": {"load_mass": {"uniform": [0.0, 0.2]}, "Fdis": {"uniform": [-0.2, 0.2]}},
        }
    )
    a = run_campaign(spec, tmp_path / "a", workers=1, quiet=True, report=False)
    b = run_campaign(
        spec,
        tmp_path / "b",
        scheduler=cluster.scheduler_address,
        quiet=True,
        report=False,
        batch_size=1,
    )
    assert (a.n_done, b.n_done, b.n_batches) == (6, 6, 6)
    ta, tb = read_results(tmp_path / "a"), read_results(tmp_path / "b")
    assert_same_results(ta, tb)
    assert np.all(np.isfinite(ta.column("eM").to_numpy()))


def test_scheduler_file_connects_to_the_cluster(cluster, tmp_path, capsys):
    import json

    from muarc.cli import main

    sched = tmp_path / "scheduler.json"
    sched.write_text(json.dumps({"type": "Scheduler", "address": cluster.scheduler_address}))
    toml = tmp_path / "c.toml"
    toml.write_text('case = "tests.campaign.toy:TOY"\nruns = 5\n[grid]\nomega = [1.0, 2.0]\n')
    assert main(["campaign", str(toml), "--out", str(tmp_path / "o"), "--scheduler", str(sched),
                 "--quiet"]) == 0  # fmt: skip
    assert "(10 of 10 runs; 0 diverged, 0 failed; 10 computed now)" in capsys.readouterr().out
    assert_every_run_once(read_results(tmp_path / "o"), 10)


@pytest.mark.parametrize(
    ("exported", "in_worker"),
    [
        ("65536", None),  # Dask's default, left by a cluster started before: taken out
        ("1048576", "1048576"),  # the user's own value: kept
    ],
)
def test_local_workers_start_with_adaptive_malloc(monkeypatch, exported, in_worker):
    """Dask's MALLOC_TRIM_THRESHOLD_ makes every run's arrays fault in again (about 1.8x
    slower runs): the engine's local cluster spawns its workers without it."""
    from muarc.campaign.executors import DaskExecutor, open_executor

    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", exported)
    ex = open_executor(2)
    try:
        assert isinstance(ex, DaskExecutor)
        seen = ex.client.run(lambda: os.environ.get("MALLOC_TRIM_THRESHOLD_"))
        assert sorted(seen.values(), key=str) == [in_worker, in_worker]
    finally:
        ex.close()
    assert os.environ["MALLOC_TRIM_THRESHOLD_"] == exported  # this process: put back
