"""The own-stage verbs: --help, the external contract, one-line errors that write nothing."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from muarc.cli import main
from tests.own_stage_data import paper_plant_files

VERBS = ("identify", "design", "analyze", "simulate", "export")


@pytest.mark.parametrize("verb", VERBS)
def test_help(verb, capsys):
    with pytest.raises(SystemExit) as exc:
        main([verb, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert f"usage: muarc {verb}" in out and "--quiet" in out


@pytest.fixture(scope="module")
def contract(tmp_path_factory):
    """identify FRF.csv (header freq_hz,re,im) -> design (default weights) -> export.

    identify and design: the session's shared run (tests/own_stage_data.py), in-process, as
    here; the process boundary is tested by :func:`test_subprocess_error_is_one_line`.
    """
    shared = paper_plant_files(tmp_path_factory)
    wd = tmp_path_factory.mktemp("contract")
    for f in ("FRF.csv", "model.json", "K.json"):
        shutil.copy2(shared / f, wd / f)
    assert (wd / "FRF.csv").read_text().splitlines()[0] == "freq_hz,re,im"
    rc = main(["export", str(wd / "K.json"), "--c", str(wd / "c"), "--quiet"])
    return wd, rc


def test_contract_identify_design_export(contract):
    wd, rc = contract
    assert rc == 0
    m = json.loads((wd / "model.json").read_text())
    assert m["format"] == "muarc-model" and m["format_version"] == 1 and m["kind"] == "plant"
    stage = m["data"]["identification"]["stage"]
    assert stage["modes"][0]["omega_r_rad_s"] == pytest.approx(467.5, rel=1e-3)
    k = json.loads((wd / "K.json").read_text())
    assert k["kind"] == "controller" and k["data"]["design"]["rs_margin"] >= 1.13
    assert "feedforward" not in k["data"]  # no time record: feedback only
    assert list((wd / "c").glob("*.c")) and list((wd / "c").glob("*.h"))


def _fails(argv, capsys, must_not_exist=()):
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert len(err) >= 1 and err[-1].startswith("muarc: error: ")
    assert "Traceback" not in "\n".join(err)
    for p in must_not_exist:
        assert not p.exists(), p
    return err[-1]


def test_identify_bad_inputs(tmp_path, capsys):
    out, figs = tmp_path / "m.json", tmp_path / "figs"
    (tmp_path / "semi.csv").write_text("freq_hz;re;im\n1;2;3\n")
    msg = _fails(
        ["identify", str(tmp_path / "semi.csv"), "--out", str(out), "--figures", str(figs)],
        capsys,
        (out, figs),
    )
    assert "separated by ';'" in msg
    (tmp_path / "nan.csv").write_text("freq_hz,re,im\n1,2,3\n2,nan,1\n")
    assert "line 3, column 're'" in _fails(
        ["identify", str(tmp_path / "nan.csv"), "--out", str(out)], capsys, (out,)
    )
    assert "does not exist" in _fails(
        ["identify", str(tmp_path / "x.csv"), "--out", str(out)], capsys, (out,)
    )
    out.write_text("mine")
    assert "pass --force" in _fails(
        ["identify", str(tmp_path / "nan.csv"), "--out", str(out)], capsys
    )
    assert out.read_text() == "mine"


def test_design_analyze_export_simulate_bad_inputs(tmp_path, capsys, contract):
    wd, _ = contract
    model, K = wd / "model.json", wd / "K.json"
    out = tmp_path / "K2.json"
    (tmp_path / "bad.json").write_text('{"format": "muarc-model", "format_version": 2}')
    assert "format_version 2 is not supported" in _fails(
        ["design", str(tmp_path / "bad.json"), "--out", str(out)], capsys, (out,)
    )
    assert "expected a plant file, found a controller file" in _fails(
        ["design", str(K), "--out", str(out)], capsys, (out,)
    )
    (tmp_path / "w.toml").write_text("[weights]\nwd = 1.0\n")
    assert "missing for structure 'fig3'" in _fails(
        ["design", str(model), "--weights", str(tmp_path / "w.toml"), "--out", str(out)],
        capsys,
        (out,),
    )
    rep = tmp_path / "rep"
    assert "expected a controller file" in _fails(
        ["analyze", str(model), str(model), "--out", str(rep)], capsys, (rep,)
    )
    c = tmp_path / "c"
    assert "prefix must be a C identifier" in _fails(
        ["export", str(K), "--c", str(c), "--prefix", "1x"], capsys, (c,)
    )
    assert "give --twin" in _fails(["simulate", str(K)], capsys)
    (tmp_path / "tw.toml").write_text("mass = 2.0\n")
    assert "unknown twin parameter(s) ['mass']" in _fails(
        ["simulate", str(K), "--twin", str(tmp_path / "tw.toml"), "--out", str(rep)],
        capsys,
        (rep,),
    )


def test_subprocess_error_is_one_line(tmp_path):
    (tmp_path / "e.csv").write_text("")
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "muarc.cli",
            "identify",
            str(tmp_path / "e.csv"),
            "--out",
            str(tmp_path / "m.json"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "empty file" in r.stderr
    assert not (tmp_path / "m.json").exists()


def test_output_folders_are_muarc_outputs(tmp_path, capsys, contract):
    # the folder verbs write through muarc.outputs: a manifest, --force replaces only a
    # previous muarc output, and a folder holding the user's files is refused even with --force
    from muarc.outputs import read_manifest

    wd, rc = contract
    c = tmp_path / "c"
    # the contract's export of the same K.json, copied (the manifest names the files by
    # relative path, size and SHA-256): the folder export writes, here to be written again
    assert rc == 0
    shutil.copytree(wd / "c", c, symlinks=True)
    assert read_manifest(c)["kind"] == "export" and "muarc_K.h" in read_manifest(c)["files"]
    argv = ["export", str(wd / "K.json"), "--c", str(c), "--quiet"]
    assert "holds a previous muarc output; pass --force" in _fails(argv, capsys)
    (c / "notes.txt").write_text("mine")
    assert main([*argv, "--force"]) == 0
    assert (c / "notes.txt").read_text() == "mine"  # the user's file stays
    mine = tmp_path / "firmware"
    mine.mkdir()
    (mine / "main.c").write_text("int main(void) { return 0; }\n")
    msg = _fails(["export", str(wd / "K.json"), "--c", str(mine), "--force"], capsys)
    assert "not a muarc output (it holds main.c)" in msg
    assert sorted(p.name for p in mine.iterdir()) == ["main.c"]
    capsys.readouterr()
