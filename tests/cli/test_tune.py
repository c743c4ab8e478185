"""``muarc tune`` on a small synthetic FRF: the file it writes, what it prints, its refusals."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.cli import main
from muarc.design.controller_file import read_controller
from muarc.io import FRFData, load_model, write_frf


@pytest.fixture(scope="module")
def frf(tmp_path_factory):
    d = tmp_path_factory.mktemp("tune")
    # a smooth mass line: 100 lines (about 40 a decade) keep each phase step of 1 + L small
    w = 2 * np.pi * np.geomspace(1.0, 400.0, 100)
    H = 1.0 / (2.0 * (1j * w) ** 2 + 5.0 * 1j * w) * np.exp(-1j * w * 1e-4)
    return write_frf(d / "mass.csv", FRFData(w, H))


def _tune(frf, out, *extra):
    return main(["tune", str(frf), "--out", str(out), "--sample-rate", "1000", "--structure",
                 "pid,lowpass", "--starts", "1", "--quiet", *extra])  # fmt: skip


def test_tune_writes_a_controller_file_that_export_reads(frf, tmp_path, capsys):
    out = tmp_path / "K.json"
    assert _tune(frf, out) == 0
    text = capsys.readouterr().out
    assert "tuned pid,lowpass on 1 FRF(s) at 1000 Hz" in text
    assert "Nyquist: 0 encirclement(s) of -1 (needed 0)" in text and "-> stable" in text
    mf = load_model(out, kind="controller")
    c = read_controller(mf)
    assert c.discrete.Ts == pytest.approx(1e-3, rel=1e-12)
    rec = mf.data["design"]
    assert rec["structure"] == "frf_tune:pid,lowpass" and rec["frf_files"] == [str(frf)]
    assert rec["per_frf"][0]["disk_margin"] >= 0.5 and rec["per_frf"][0]["nyquist"]["stable"]
    assert set(rec["parameters"]) >= {"pid.kp", "pid.ki", "pid.kd", "pid.tf", "lowpass1_0.wc"}
    # the loop it was tuned for, for muarc analyze: measured plant, ZOH, one sample
    assert rec["design_plant"]["kind"] == "frf_tuned"
    assert rec["design_plant"]["computation_delay_samples"] == 1
    assert main(["export", str(out), "--c", str(tmp_path / "c"), "--quiet"]) == 0


def test_tune_keeps_an_existing_file(frf, tmp_path, capsys):
    out = tmp_path / "K.json"
    out.write_text("mine")
    assert _tune(frf, out) == 2
    assert "exists" in capsys.readouterr().err and out.read_text() == "mine"


def test_tune_refuses_a_file_that_is_no_frf(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,y\n0,1\n1,2\n")
    assert _tune(bad, tmp_path / "K.json") == 2
    err = capsys.readouterr().err
    assert err.startswith("muarc: error: ") and "bad.csv: unknown column" in err
    assert "accepted columns: freq_hz, omega_rad_s" in err


def test_tune_refuses_a_sample_rate_below_twice_the_top_line(frf, tmp_path, capsys):
    argv = ["tune", str(frf), "--out", str(tmp_path / "K.json"), "--sample-rate", "700"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "top line 400 Hz is not below the Nyquist frequency 350 Hz" in err
    assert "expected a sample rate > 800 Hz" in err
    assert not (tmp_path / "K.json").exists()
