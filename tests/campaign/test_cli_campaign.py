"""``muarc campaign`` and ``muarc montecarlo``: listing, errors before anything starts,
an interrupted (SIGINT) or killed (SIGKILL) client resumed, ``--workers 1`` = ``--workers 2``."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest

from muarc.campaign import load_spec, read_results, run_campaign
from muarc.cli import main
from tests.campaign.helpers import (
    CLI,
    assert_every_run_once,
    assert_same_results,
    toy_process,
    toy_toml,
)
from tests.campaign.toy import REF, toy_spec

pytest.importorskip("pyarrow")
ROOT = Path(__file__).resolve().parents[2]


def test_list_names_the_shipped_campaigns(capsys):
    assert main(["campaign", "--list"]) == 0
    out = capsys.readouterr().out
    assert "paper-montecarlo" in out and "trajectory-sensitivity" in out
    assert "1000 x 1 = 1000 runs" in out


@pytest.mark.parametrize(
    ("extra", "msg"),
    [
        ("[random.mass]\nuniform = [0, 1]\n", "random: unknown parameter 'mass'"),
        ("[random.k]\nuniform = [1.0, 0.0]\n", "random.k: empty range [1, 0]"),
        ("", "runs: expected an integer >= 1, got -4"),
    ],
)
def test_bad_campaign_file_one_line_nothing_started(tmp_path, capsys, extra, msg):
    f = tmp_path / "bad.toml"
    runs = -4 if not extra else 2
    f.write_text(f'case = "{REF}"\nruns = {runs}\n{extra}', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["campaign", str(f), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("muarc: error: invalid campaign") and msg in err[0]
    assert not out.exists()


def test_negative_runs_option_is_refused(tmp_path, capsys):
    f = toy_toml(tmp_path / "c.toml", 2)
    assert main(["campaign", str(f), "--out", str(tmp_path / "o"), "--runs", "-3"]) == 2
    assert "runs: expected an integer >= 1, got -3" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("addr", "msg"),
    [
        (
            "tcp://127.0.0.1:9",
            "could not connect to the Dask scheduler tcp://127.0.0.1:9 within 1 s",
        ),
        ("nowhere:8786", "--scheduler expects tcp://HOST:PORT"),
        ("missing-scheduler.json", "no such scheduler file"),
    ],
)
def test_unknown_scheduler_fails_fast_nothing_written(tmp_path, capsys, addr, msg):
    pytest.importorskip("distributed")
    f = toy_toml(tmp_path / "c.toml", 2)
    out = tmp_path / "out"
    t0 = time.perf_counter()
    code = main(
        ["campaign", str(f), "--out", str(out), "--scheduler", addr, "--connect-timeout", "1"]
    )
    assert code == 2 and time.perf_counter() - t0 < 20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and msg in err[0]
    assert not out.exists()


@pytest.fixture(scope="module")
def serial_200(tmp_path_factory):
    """The 200 runs of the interrupted campaign, serially in this process."""
    out = tmp_path_factory.mktemp("ref") / "c"
    run_campaign(toy_spec(runs=50), out, workers=1, quiet=True, report=False)
    return read_results(out)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["ctrl-c", "killed"])
def test_interrupted_client_resumes_to_the_serial_result(tmp_path, serial_200, sig):
    # 20 batches of 40 ms: the client is stopped after 3 (the rest, resumed, takes < 1 s)
    toml = toy_toml(tmp_path / "c.toml", 50, sleep=0.004, batch=10)
    out = tmp_path / "out"
    # a separate client: the signal and the kill must hit the process that writes
    proc = toy_process(CLI, "campaign", str(toml), "--out", str(out), "--workers", "1", "--quiet")
    parts = out / "results.parquet"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if parts.is_dir() and len(list(parts.glob("part-*.parquet"))) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    n_parts = len(list(parts.glob("part-*.parquet")))
    assert 3 <= n_parts < 20, err
    if sig == signal.SIGINT:
        # one line, and it says what is kept: nothing removes the saved runs
        assert proc.returncode == 130 and err.strip().splitlines() == [
            f"muarc: interrupted (SIGINT); {10 * n_parts} of 200 runs are saved in "
            f"{out / 'results.parquet'}; run again with --resume to compute the rest"
        ]
        assert json.loads((out / "campaign.json").read_text())["status"] == "interrupted"
    else:
        assert proc.returncode == -signal.SIGKILL
    # no half-written batch is visible: the dataset reads, whole batches only
    partial = read_results(out)
    assert partial.num_rows == 10 * n_parts
    res = run_campaign(load_spec(toml), out, workers=1, resume=True, quiet=True, report=False)
    assert res.n_computed == 200 - 10 * n_parts
    table = read_results(out)
    assert_every_run_once(table, 200)
    assert_same_results(table.drop(["message"]), serial_200.drop(["message"]))


# slow: the verb end to end, the paper case run and its report written
def test_montecarlo_is_a_one_case_campaign(tmp_path, capsys):
    out = tmp_path / "mc"
    assert (
        main(
            [
                "montecarlo",
                "--runs",
                "3",
                "--duration",
                "2",
                "--controller",
                "C2",
                "--quiet",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "eM um" in text and "diverged: 0 of 3" in text
    t = read_results(out)
    assert t.num_rows == 3 and {"load_mass", "Fdis", "Af", "B"} <= set(t.column_names)
    assert (out / "report.html").is_file()


# slow: `--workers 2` starts the local cluster of muarc itself (no shared fixture)
def test_workers_1_and_2_identical_run_by_run(tmp_path):
    pytest.importorskip("distributed")
    f = toy_toml(tmp_path / "c.toml", 50, report="eM")
    for w in ("1", "2"):
        assert main(["campaign", str(f), "--out", str(tmp_path / w), "--workers", w,
                     "--quiet"]) == 0  # fmt: skip
    a, b = read_results(tmp_path / "1"), read_results(tmp_path / "2")
    assert_every_run_once(a, 200)
    assert_same_results(a, b)
    assert (tmp_path / "2" / "report.html").is_file()
