"""One campaign per folder at a time; honest interruption notes; a bad --scheduler file fails
fast with one line; a campaign never writes through a symbolic link."""

from __future__ import annotations

import json
import os
import time

import pytest

from muarc.campaign import CampaignFolderError, read_results, run_campaign
from muarc.cli import main
from muarc.output_guards import lock_path
from tests.campaign.helpers import assert_every_run_once, toy_process, toy_toml
from tests.campaign.toy import toy_spec

pytest.importorskip("pyarrow")


def test_second_campaign_on_the_same_new_folder_is_refused(tmp_path, capsys):
    """A real second process: the first campaign (about 1 s of runs) holds the folder; the
    second, started while it runs, gets one line and writes nothing."""
    first = toy_toml(tmp_path / "first.toml", 25, sleep=0.01, seed=1)
    second = toy_toml(tmp_path / "second.toml", 3, seed=2)
    out = tmp_path / "out"
    # the holder only has to be another process writing the folder: no report (seconds of
    # matplotlib that the lock does not depend on)
    proc = toy_process(
        "from muarc.campaign import load_spec, run_campaign\n"
        "run_campaign(load_spec(sys.argv[1]), sys.argv[2], workers=1, quiet=True, report=False)",
        str(first),
        str(out),
    )
    try:
        deadline = time.monotonic() + 120
        while not lock_path(out).exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, proc.communicate()
        assert main(["campaign", str(second), "--out", str(out), "--workers", "1"]) == 2
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert capsys.readouterr().err.strip().splitlines() == [
        f"muarc: error: folder {str(out)!r} is being written by another muarc (pid {proc.pid})"
    ]
    assert proc.returncode == 0, err
    man = json.loads((out / "campaign.json").read_text())
    assert man["spec"]["seed"] == 1 and man["status"] == "complete"
    assert_every_run_once(read_results(out), 100)  # the first's runs, nothing of the second
    assert not lock_path(out).exists()


def test_resume_never_writes_through_a_symbolic_link(tmp_path):
    spec = toy_spec(runs=2)
    out = tmp_path / "c"
    run_campaign(spec, out, workers=1, quiet=True, report=False)
    outside = tmp_path / "elsewhere"
    os.rename(out / "results.parquet", outside)
    (out / "results.parquet").symlink_to(outside, target_is_directory=True)
    before = sorted(p.name for p in outside.iterdir())
    with pytest.raises(CampaignFolderError) as exc:
        run_campaign(spec.with_runs(4), out, workers=1, quiet=True, report=False, resume=True)
    assert str(exc.value) == (
        f"--out {out} holds 'results.parquet' as a symbolic link; muarc never writes or "
        "deletes through a symbolic link: move it away first"
    )
    assert sorted(p.name for p in outside.iterdir()) == before


def test_interrupted_montecarlo_without_out_promises_nothing(monkeypatch, capsys):
    """The temporary folder is removed: the note must not point into it (nor tell to resume)."""
    import muarc.campaign.runner as runner

    seen = {}

    def interrupted(spec, out, **kw):
        seen["out"], seen["hint"] = out, kw.get("resume_hint")
        os.makedirs(out)
        exc = KeyboardInterrupt()
        exc.kept = f"1 of 3 runs are saved in {out}/results.parquet"
        raise exc

    monkeypatch.setattr(runner, "run_campaign", interrupted)
    code = main(["montecarlo", "--runs", "3", "--duration", "2", "--controller", "C2", "--quiet"])
    assert code == 130
    assert capsys.readouterr().err.strip().splitlines() == [
        "muarc: interrupted (SIGINT); partial outputs removed"
    ]
    assert seen["hint"] is False and not os.path.exists(os.path.dirname(seen["out"]))


@pytest.mark.parametrize(
    ("content", "found"),
    [
        (b"xx", "found 'xx'"),
        (b"\x00" * (2 << 20), "found a file of more than 1 MiB"),
        (b"[1, 2]", "found [1, 2]"),
        (b"{}", "found address None"),
        (b'{"address": "nowhere:8786"}', "found address 'nowhere:8786'"),
    ],
    ids=["garbage", "huge-nul", "list", "no-address", "bad-address"],
)
def test_bad_scheduler_file_one_line_at_once(tmp_path, capsys, content, found):
    pytest.importorskip("distributed")
    sched = tmp_path / "scheduler.json"
    sched.write_bytes(content)
    f = toy_toml(tmp_path / "c.toml", 2)
    out = tmp_path / "out"
    t0 = time.perf_counter()
    code = main(["campaign", str(f), "--out", str(out), "--scheduler", str(sched)])
    assert code == 2 and time.perf_counter() - t0 < 5
    assert capsys.readouterr().err.strip().splitlines() == [
        f"muarc: error: --scheduler {sched}: expected a Dask scheduler file (JSON with "
        f'"address": "tcp://HOST:PORT"), {found}'
    ]
    assert not out.exists()
