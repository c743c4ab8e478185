"""On a local Dask cluster of 2 worker processes: a killed worker loses nothing."""

from __future__ import annotations

import os
import signal
import sys

import numpy as np
import pytest

from muarc.campaign import read_results, run_campaign
from tests.campaign.helpers import assert_every_run_once, assert_same_results, churn_faults

pytest.importorskip("distributed")


# slow: a real worker process is SIGKILLed mid-campaign and the nanny starts a new one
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


#: modules a worker running the paper case does not need (it imports the twin, the
#: controllers and the simulator of the study, not its design or identification)
_UNUSED_BY_THE_PAPER_CASE = (
    "muarc.design",
    "muarc.ident",
    "muarc.robust",
    "muarc.studies.chen2013.design",
    "muarc.studies.chen2013.generalized_plant",
    "muarc.studies.chen2013.identification",
)


def _imported(names):
    return [m for m in names if m in sys.modules]


@pytest.mark.slow  # the workers import python-control and scipy (~2.5 s of CPU each)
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
    from distributed import Client

    with Client(cluster, set_as_default=False) as client:
        ran = "muarc.studies.chen2013.cases"
        imported = client.run(_imported, (*_UNUSED_BY_THE_PAPER_CASE, ran))
    # a worker that got no run imported nothing of the study
    assert all(got in ([ran], []) for got in imported.values()), imported
    assert [ran] in imported.values(), imported


def test_scheduler_file_connects_to_the_cluster(cluster, tmp_path, capsys):
    import json

    from muarc.cli import main

    sched = tmp_path / "scheduler.json"
    sched.write_text(json.dumps({"type": "Scheduler", "address": cluster.scheduler_address}))
    toml = tmp_path / "c.toml"
    toml.write_text('case = "toy"\nruns = 5\n[grid]\nomega = [1.0, 2.0]\n')
    assert main(["campaign", str(toml), "--out", str(tmp_path / "o"), "--scheduler", str(sched),
                 "--quiet"]) == 0  # fmt: skip
    out, err = capsys.readouterr()
    assert "(10 of 10 runs; 0 diverged, 0 failed; 10 computed now)" in out
    # the fixture's cluster has Dask's default malloc setting: the user is told how to tune
    assert "2 of 2 workers run glibc's default malloc settings" in err
    assert "MALLOC_MMAP_THRESHOLD_=33554432 MALLOC_TRIM_THRESHOLD_=67108864" in err
    assert_every_run_once(read_results(tmp_path / "o"), 10)


_MALLOC_VARS = ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_ARENA_MAX")


# slow: each case starts its own cluster, since the environment is read when workers spawn
@pytest.mark.parametrize(
    ("exported", "in_worker"),
    [
        # Dask's default, left in os.environ by a cluster started before: replaced
        ({"MALLOC_TRIM_THRESHOLD_": "65536"}, (str(32 << 20), str(64 << 20), None)),
        # the user's own malloc tuning: kept, and muarc sets none of its own
        ({"MALLOC_ARENA_MAX": "2"}, (None, None, "2")),
    ],
)
def test_local_workers_get_fixed_malloc_thresholds(monkeypatch, exported, in_worker):
    """Dask's MALLOC_TRIM_THRESHOLD_ (and glibc's adaptive trim) make every run's arrays
    fault in again (runs 1.4-1.8x slower): the local cluster spawns its workers with
    fixed thresholds, unless the user tunes malloc."""
    from muarc.campaign.executors import DaskExecutor, _malloc_note, open_executor

    for k in _MALLOC_VARS:
        monkeypatch.delenv(k, raising=False)
    for k, v in exported.items():
        monkeypatch.setenv(k, v)
    ex = open_executor(2)
    try:
        assert isinstance(ex, DaskExecutor)
        seen = ex.client.run(lambda: tuple(os.environ.get(k) for k in _MALLOC_VARS))
        assert list(seen.values()) == [in_worker, in_worker]
        assert _malloc_note(ex.client) is None  # tuned: by muarc or by the user
        if in_worker[0] is not None:  # glibc took the values: no faults run after run
            faults = ex.client.submit(churn_faults, pure=False).result()
            assert faults < 100, faults  # about 3,500 with Dask's setting
    finally:
        ex.close()
    for k in _MALLOC_VARS:  # this process: put back as it was
        assert os.environ.get(k) == exported.get(k)
