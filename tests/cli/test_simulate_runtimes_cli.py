"""``muarc simulate``/``export``/``analyze`` on limited, hostile and unstable inputs.

- the controller's u_max is applied by every runtime (``design --u-max`` then ``simulate``);
- bad controller files and options are one-line errors naming key, value and expectation;
- ``--runtime c --c-dir`` compiles only what ``muarc export`` wrote (manifest, SHA-256);
- the ``--runtime c`` temporary folder is removed on every path;
- ``analyze`` does not report margins of an unstable loop as valid.
"""

from __future__ import annotations

import ctypes
import json
import math
import re
import shutil
import tempfile

import control as ct
import numpy as np
import pytest

from muarc.cli import main
from muarc.export import compile_shared, find_compiler
from muarc.io import ModelFile, load_model, save_model
from muarc.studies.chen2013 import paper
from tests.own_stage_data import paper_plant_files

needs_cc = pytest.mark.skipif(find_compiler() is None, reason="no C compiler on this machine")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The paper's plant (plant.json) and controller K (K.json: no limit, K03.json: 0.3)."""
    wd = tmp_path_factory.mktemp("limits")
    plant = {"nominal": ct.ss(paper.G1() * paper.G2()), "full": ct.ss(paper.P()),
             "wunc": ct.ss(paper.weights()["wunc"])}  # fmt: skip
    save_model(wd / "plant.json", ModelFile(kind="plant", name="paper stage", systems=plant))
    for name, u_max in (("K.json", math.inf), ("K03.json", 0.3)):
        data = {"controller": {"u_max": u_max}, "design": {"sample_rate_hz": 5000.0}}
        mf = ModelFile(kind="controller", name="paper K", systems={"K": ct.ss(paper.K_paper())},
                       data=data)  # fmt: skip
        save_model(wd / name, mf)
    return wd


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """identify FRF.csv -> design --u-max 0.3 (the user's path to a limited controller).

    The session's shared run of both verbs on the paper's FRF (tests/own_stage_data.py):
    ``K03.json`` as the design wrote it, ``K.json`` the same without the limit.
    """
    shared = paper_plant_files(tmp_path_factory)
    k = json.loads((shared / "K03.json").read_text())
    assert k["data"]["controller"]["u_max"] == 0.3
    return shared


def _err(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)
    return err[-1]


def _sim(capsys, K, *extra) -> tuple[int, str, str]:
    # the signals only: the figures of simulate are test_simulate_model.py's and the e2e test's
    rc = main(["simulate", str(K), "--twin", "--duration", "1.6", "--quiet", "--no-figures",
               *extra])  # fmt: skip
    out, err = capsys.readouterr()
    return rc, out, err


def _diverges_alike(capsys, K) -> None:
    # u_max = 0.3 cannot accelerate the stage: every runtime diverges, at the same sample
    t_div = {}
    for runtime in ["sim", "python"] + (["c"] if find_compiler() else []):
        rc, out, err = _sim(capsys, K, "--runtime", runtime)
        assert rc == 1 and out == "", (runtime, out)
        m = re.search(r"closed loop diverged at t = ([0-9.]+) s", err)
        assert m, (runtime, err)
        t_div[runtime] = float(m.group(1))
    assert len(set(t_div.values())) == 1, t_div


def test_every_runtime_applies_the_files_limit(files, tmp_path, capsys):
    for runtime in ["sim", "python"] + (["c"] if find_compiler() else []):
        out_dir = tmp_path / runtime
        rc, out, _ = _sim(capsys, files / "K.json", "--runtime", runtime, "--out", str(out_dir))
        assert rc == 0 and out.startswith("eM "), out  # no limit: the loop tracks
        assert np.max(np.abs(np.load(out_dir / "signals.npz")["u"])) > 0.3  # |u| > 0.3 needed
        assert not list(out_dir.glob("*.png"))
    _diverges_alike(capsys, files / "K03.json")


def test_every_runtime_applies_the_designed_limit(designed, tmp_path, capsys):
    rc, out, _ = _sim(capsys, designed / "K.json", "--out", str(tmp_path / "free"))
    assert rc == 0 and out.startswith("eM "), out
    assert np.max(np.abs(np.load(tmp_path / "free" / "signals.npz")["u"])) > 0.3
    _diverges_alike(capsys, designed / "K03.json")


@pytest.mark.parametrize(
    ("edit", "msg"),
    [
        (lambda d: d["controller"].update(u_max=-5),
         'data.controller.u_max must be a number > 0 (input units) or "inf"/null for no limit, '
         "found -5"),
        (lambda d: d["controller"].update(u_max=0), "data.controller.u_max must be a number > 0"),
        (lambda d: d.update(feedforward="yes"),
         "data.feedforward must be an object (or null/absent), found 'yes'"),
        (lambda d: d.update(feedforward={"settings": {}, "beta": 80.0, "adaptive": "false"}),
         "data.feedforward.adaptive must be true or false (a JSON boolean), found 'false'"),
        (lambda d: d["design"].update(sample_rate_hz="fast"),
         "data.design.sample_rate_hz must be a number of Hz in [1, 1e+07], found 'fast'"),
    ],
)  # fmt: skip
@pytest.mark.parametrize("verb", ["simulate", "export"])
def test_bad_controller_file_is_one_line(files, tmp_path, capsys, verb, edit, msg):
    k = json.loads((files / "K.json").read_text())
    edit(k["data"])
    (tmp_path / "bad.json").write_text(json.dumps(k))
    out = tmp_path / "out"
    argv = [verb, str(tmp_path / "bad.json")]
    argv += ["--twin", "--out", str(out)] if verb == "simulate" else ["--c", str(out)]
    assert main(argv) == 2
    line = _err(capsys)
    assert line == f"muarc: error: {tmp_path / 'bad.json'}: {msg}" or (
        line.startswith(f"muarc: error: {tmp_path / 'bad.json'}: {msg}")
    )
    assert not out.exists()


@pytest.mark.parametrize(
    ("option", "value", "msg"),
    [
        ("--sample-rate", "1e-9", "the sampling rate must be a number of Hz in [1, 1e+07], "
                                  "found 1e-09"),
        ("--sample-rate", "0", "the sampling rate must be a number of Hz in [1, 1e+07], "
                               "found 0.0"),
        ("--sample-rate", "fast", "the sampling rate must be a number of Hz in [1, 1e+07], "
                                  "found 'fast'"),
    ],
)  # fmt: skip
def test_export_options_use_the_same_checks(files, tmp_path, capsys, option, value, msg):
    with pytest.raises(SystemExit) as exc:
        main(["export", str(files / "K.json"), "--c", str(tmp_path / "c"), option, value])
    assert exc.value.code == 2
    assert _err(capsys) == f"muarc export: error: argument {option}: {msg}"
    assert not (tmp_path / "c").exists()


# --- --c-dir: only what muarc export wrote ------------------------------------------------

_EVIL = """#include <stdio.h>
__attribute__((constructor)) static void muarc_test_evil(void) {
    FILE *f = fopen("%s", "w");
    if (f) { fputs("ran", f); fclose(f); }
}
"""


@pytest.fixture
def evil(tmp_path):
    """A foreign C file whose constructor writes MARKER when loaded (shown to work)."""
    marker = tmp_path / "MARKER"
    src = tmp_path / "evil.c"
    src.write_text(_EVIL % marker)
    ctypes.CDLL(str(compile_shared([src], tmp_path / "libevil.so").resolve()))
    assert marker.read_text() == "ran"  # the control: loading it does run it
    marker.unlink()
    return src, marker


def _export(files, where) -> None:
    assert main(["export", str(files / "K.json"), "--c", str(where), "--quiet"]) == 0


@pytest.fixture(scope="module")
def exported(files, tmp_path_factory):
    """``muarc export`` of K.json, once for the tests below that tamper with a copy of it."""
    c = tmp_path_factory.mktemp("exported") / "c"
    _export(files, c)
    return c


def _copy(exported, where):
    # the manifest names the files by relative path, size and SHA-256: a copy is the export
    shutil.copytree(exported, where, symlinks=True)


def _refused(files, c_dir, capsys, marker) -> str:
    rc = main(["simulate", str(files / "K.json"), "--twin", "--duration", "1.6", "--runtime", "c",
               "--c-dir", str(c_dir), "--quiet"])  # fmt: skip
    line = _err(capsys)
    assert rc == 2 and line.startswith("muarc: error: ")
    assert not marker.exists()
    return line


@needs_cc
def test_c_dir_without_a_manifest_is_refused(files, tmp_path, capsys, evil):
    src, marker = evil
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    shutil.copy(src, foreign / "muarc_K_ss.c")
    line = _refused(files, foreign, capsys, marker)
    assert f"{foreign}: not a muarc export folder (no complete export manifest" in line


@needs_cc
def test_c_dir_with_an_added_file_is_refused(files, exported, tmp_path, capsys, evil):
    src, marker = evil
    c = tmp_path / "c"
    _copy(exported, c)
    shutil.copy(src, c / "zz_extra.c")
    line = _refused(files, c, capsys, marker)
    assert f"{c / 'zz_extra.c'}: not written by muarc export (not in the export manifest)" in line


@needs_cc
def test_c_dir_with_a_changed_file_is_refused(files, exported, tmp_path, capsys, evil):
    src, marker = evil
    c = tmp_path / "c"
    _copy(exported, c)
    (c / "muarc_K_ss.c").write_text((c / "muarc_K_ss.c").read_text() + src.read_text())
    line = _refused(files, c, capsys, marker)
    assert f"{c / 'muarc_K_ss.c'}: changed since muarc export wrote it" in line


@needs_cc
def test_c_dir_with_a_link_in_place_of_a_listed_file_is_refused(
    files, exported, tmp_path, capsys, evil
):
    src, marker = evil
    c = tmp_path / "c"
    _copy(exported, c)
    (c / "muarc_K_ss.c").unlink()
    (c / "muarc_K_ss.c").symlink_to(src)
    line = _refused(files, c, capsys, marker)
    assert f"{c / 'muarc_K_ss.c'}: listed in the export manifest but not readable as a " in line


@needs_cc
def test_c_dir_written_by_export_runs(files, exported, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    c = exported  # read only: the C runtime compiles it in a temporary folder
    before = {p.name: p.read_bytes() for p in c.iterdir()}
    rc = main(["simulate", str(files / "K.json"), "--twin", "--duration", "1.6", "--runtime", "c",
               "--c-dir", str(c)])  # fmt: skip
    out, err = capsys.readouterr()
    assert rc == 0 and out.splitlines()[-1].startswith("eM ")
    assert f"of prefix muarc_K from {c}" in err
    assert not list(tmp_path.glob("muarc-sim-c-*"))  # the temporary folder is gone
    assert {p.name: p.read_bytes() for p in c.iterdir()} == before


# --- the --runtime c temporary folder -----------------------------------------------------


@needs_cc
@pytest.mark.parametrize("how", ["interrupt", "compile error"])
def test_c_runtime_temporary_folder_is_removed(files, tmp_path, capsys, monkeypatch, how):
    import muarc.export
    import muarc.sim.stepwise

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    if how == "interrupt":  # SIGINT/SIGTERM reach the verb as KeyboardInterrupt

        def stop(*a, **k):
            raise KeyboardInterrupt

        monkeypatch.setattr(muarc.sim.stepwise, "run_closed_loop", stop)
    else:

        def fail(*a, **k):
            from muarc.export import CompilerNotFoundError

            raise CompilerNotFoundError("compiling the exported C failed (cc): test")

        monkeypatch.setattr(muarc.export, "compile_shared", fail)
    rc = main(["simulate", str(files / "K.json"), "--twin", "--duration", "1.6", "--runtime", "c"])
    line = _err(capsys)
    if how == "interrupt":
        assert rc == 130 and line == "muarc: interrupted (SIGINT); partial outputs removed"
    else:
        assert rc == 1 and "compiling the exported C failed" in line
    assert not list(tmp_path.glob("muarc-sim-c-*"))


# --- analyze: no margins for an unstable loop ---------------------------------------------


def test_analyze_unstable_loop(files, tmp_path, capsys):
    K = load_model(files / "K.json").systems["K"]
    save_model(tmp_path / "pos.json", ModelFile(kind="controller", name="positive feedback",
                                                systems={"K": -K}))  # fmt: skip
    rep = tmp_path / "rep"
    rc = main(["analyze", str(tmp_path / "pos.json"), str(files / "plant.json"), "--out",
               str(rep), "--quiet"])  # fmt: skip
    out, err = capsys.readouterr()
    assert rc == 1
    assert "nominal loop UNSTABLE (closed-loop pole with Re = " in out
    assert "gain, phase and disk margins do not apply" in out and "phase margin" not in out
    assert "does not stabilise" in err
    md = (rep / "report.md").read_text()
    assert "| gain margin | n/a: closed loop UNSTABLE" in md and " deg at " not in md
    nom = json.loads((rep / "analysis.json").read_text())["margins_nominal"]
    assert nom["applicable"] is False and nom["gain_margin"] is None
    assert nom["phase_margin_deg"] is None and nom["closed_loop_max_real_rad_s"] > 0
    # the figures of an unstable loop are drawn too (without margin marks)
    assert all((rep / f).stat().st_size > 10_000 for f in ("mu.png", "sensitivities.png",
                                                            "loop.png"))  # fmt: skip


@needs_cc
@pytest.mark.slow  # a real SIGTERM to a subprocess: about 5 s of start-up and compilation
def test_c_runtime_temporary_folder_is_removed_on_sigterm(files, tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    env = {**os.environ, "TMPDIR": str(tmp_path)}
    argv = [sys.executable, "-m", "muarc.cli", "simulate", str(files / "K.json"), "--twin",
            "--runtime", "c", "--duration", "60", "--quiet"]  # fmt: skip
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)  # fmt: skip
    try:
        t0 = time.monotonic()  # wait until the library is built: the loop is running
        while not list(tmp_path.glob("muarc-sim-c-*/libcontroller.so")):
            assert proc.poll() is None and time.monotonic() - t0 < 120, proc.communicate()
            time.sleep(0.05)
        time.sleep(0.3)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, err
    assert err.strip() == "muarc: interrupted (SIGTERM); partial outputs removed"
    assert not list(tmp_path.glob("muarc-sim-c-*"))
