"""The engine in this process: runs, seeds, outcomes, batches, folder safety, resume, report."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from muarc.campaign import (
    CampaignError,
    CampaignFolderError,
    read_results,
    run_campaign,
)
from muarc.campaign.spec import draw_seed
from tests.campaign.helpers import assert_every_run_once, assert_same_results
from tests.campaign.toy import TOY, toy_run, toy_spec

pytest.importorskip("pyarrow")


def _run(spec, out, **kw):
    return run_campaign(spec, out, workers=1, quiet=True, **{"report": False, **kw})


def test_every_run_once_with_its_seed_and_draws(tmp_path):
    spec = toy_spec(runs=30)
    res = _run(spec, tmp_path / "c")
    t = read_results(tmp_path / "c")
    assert (res.n_runs, res.n_done, res.n_computed) == (120, 120, 120)
    assert_every_run_once(t, 120)
    for col in ("run", "seed", "eM", "eF", "L2e", "diverged", "mode", "omega", "k", "zeta"):
        assert col in t.column_names
    c = {n: t.column(n).to_numpy(zero_copy_only=False) for n in t.column_names}
    np.testing.assert_array_equal(c["draw"], c["run"] // 4)
    np.testing.assert_array_equal(c["seed"], [draw_seed(spec.seed, d) for d in c["draw"]])
    # common random numbers: the 4 grid points of a draw see the same k and zeta
    assert np.all(c["k"].reshape(30, 4) == c["k"][::4, None])
    # a run is a pure function of (settings, seed): recompute run 37 from its row
    r = 37
    rng = np.random.default_rng(int(c["seed"][r]))
    params = {"k": rng.uniform(-0.5, 0.5), "zeta": rng.normal(0.1, 0.02)}
    assert (params["k"], params["zeta"]) == (c["k"][r], c["zeta"][r])
    settings = {**TOY.settings, "mode": c["mode"][r], "omega": c["omega"][r], **params}
    assert toy_run(settings, params, int(c["seed"][r]))["eM"] == c["eM"][r]


def test_batch_size_does_not_change_results(tmp_path):
    spec = toy_spec(runs=20)
    _run(spec, tmp_path / "a", batch_size=7)
    _run(spec, tmp_path / "b", batch_size=64)
    assert len(list((tmp_path / "a" / "results.parquet").glob("part-*.parquet"))) == 12
    assert_same_results(read_results(tmp_path / "a"), read_results(tmp_path / "b"))


def test_diverged_and_failed_runs_are_recorded_outcomes(tmp_path):
    spec = toy_spec(runs=40, settings={"diverge_above": 0.3, "fail_above": 0.2})
    res = _run(spec, tmp_path / "c")
    t = read_results(tmp_path / "c")
    k = t.column("k").to_numpy()
    status = np.asarray(t.column("status").to_pylist())
    div = t.column("diverged").to_numpy(zero_copy_only=False)
    np.testing.assert_array_equal(div, k > 0.3)
    np.testing.assert_array_equal(status == "failed", (k > 0.2) & (k <= 0.3))
    assert res.n_diverged == div.sum() > 0 and res.n_failed == (status == "failed").sum() > 0
    assert t.column("eM").null_count == res.n_diverged + res.n_failed  # null, not NaN
    msg = t.column("message").to_pylist()
    assert msg[int(np.flatnonzero(div)[0])].startswith("ToyDiverged: k = 0.")
    assert msg[int(np.flatnonzero(status == "failed")[0])].startswith("MuarcInputError: k = 0.")


def test_an_unexpected_error_stops_the_campaign_naming_the_run(tmp_path):
    spec = toy_spec(runs=2, settings={"crash": True})
    with pytest.raises(
        CampaignError,
        match=r"run 0 \(grid point 0, seed \d+\) raised "
        "ZeroDivisionError: a bug in the case",
    ):
        _run(spec, tmp_path / "c")
    assert json.loads((tmp_path / "c" / "campaign.json").read_text())["status"] == "interrupted"


def test_folder_safety(tmp_path):
    spec = toy_spec(runs=2)
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    for resume in (False, True):
        with pytest.raises(CampaignFolderError, match="not empty and holds no muarc campaign"):
            _run(spec, foreign, resume=resume)
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]
    (tmp_path / "file").write_text("x")
    with pytest.raises(CampaignFolderError, match="is a file"):
        _run(spec, tmp_path / "file")
    _run(spec, tmp_path / "c")
    with pytest.raises(CampaignFolderError, match=r"already holds this campaign .8 of 8 runs"):
        _run(spec, tmp_path / "c")
    with pytest.raises(CampaignFolderError, match="holds another campaign"):
        _run(toy_spec(runs=2, seed=9), tmp_path / "c", resume=True)
    with pytest.raises(CampaignFolderError, match="resume with --runs 2 or more"):
        _run(spec.with_runs(1), tmp_path / "c", resume=True)


@pytest.mark.parametrize(
    ("name", "why"),
    [("", "is an empty name"), (".", "is the current folder")],
)
def test_new_folder_follows_the_rules_of_muarc_outputs(tmp_path, monkeypatch, name, why):
    monkeypatch.chdir(tmp_path)
    msg = f"--out: output folder '{re.escape(name)}' {why}"
    with pytest.raises(CampaignFolderError, match=msg):
        _run(toy_spec(runs=2), name)
    assert list(tmp_path.iterdir()) == []


def test_resume_with_more_draws_computes_only_the_new_runs(tmp_path):
    _run(toy_spec(runs=10), tmp_path / "c")
    res = _run(toy_spec(runs=25), tmp_path / "c", resume=True)
    assert (res.n_computed, res.n_done) == (60, 100)
    _run(toy_spec(runs=25), tmp_path / "ref")
    assert_same_results(read_results(tmp_path / "c"), read_results(tmp_path / "ref"))
    again = _run(toy_spec(runs=25), tmp_path / "c", resume=True)
    assert again.n_computed == 0


def test_report_with_paired_heat_map(tmp_path):
    spec = toy_spec(
        runs=12,
        grid={"zeta": [0.05, 0.1, 0.2]},
        random={"zeta": None},
        settings={"diverge_above": 0.2},
        report={
            "compare": "mode",
            "values": ["b", "a"],
            "metrics": ["eM"],
            "heatmap": ["omega", "zeta"],
        },
    )
    res = _run(spec, tmp_path / "c", report=True)
    html = res.report_html.read_text(encoding="utf-8")
    assert "Paired comparison: b against a" in html and "eM (mm)" in html
    figs = {p.name for p in (tmp_path / "c" / "figures").iterdir()}
    assert figs == {"dist_eM.png", "scatter_eM.png", "compare_eM.png"}
    summ = json.loads((tmp_path / "c" / "summary.json").read_text())
    cmp = summ["comparison"]["metrics"]["eM"]
    assert (cmp["x"], cmp["y"], cmp["y_values"]) == ("omega", "zeta", [0.05, 0.1, 0.2])
    pairs = np.array(cmp["panels"]["all"]["pairs"])
    assert pairs.shape == (3, 2) and np.all(pairs == 12)  # one pair per draw in every cell
    # modes "a" and "b" are the same physics: every pair ties (ratio 1, half a win)
    np.testing.assert_allclose(cmp["panels"]["all"]["ratio"], 1.0)
    np.testing.assert_allclose(cmp["panels"]["all"]["win"], 0.5)
    assert summ["groups"]["a"]["runs"] == 72 and summ["groups"]["a"]["diverged"] > 0


def test_without_dask_a_serial_run_says_so(tmp_path, monkeypatch):
    import io

    from muarc.campaign import executors

    monkeypatch.setattr(executors, "_import_distributed", lambda: None)
    err = io.StringIO()
    res = run_campaign(toy_spec(runs=3), tmp_path / "c", workers=2, report=False, stream=err)
    assert "dask.distributed is not installed (pip install 'muarc[dask]')" in err.getvalue()
    assert res.executor.startswith("serially in this process") and res.n_done == 12
