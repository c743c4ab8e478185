"""Nothing is imported from the current folder: not under ``python -m muarc.cli``, not in the
worker processes of a local Dask cluster (``python -c`` would put the folder first)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from muarc.campaign import read_results
from tests.campaign.helpers import ROOT, assert_every_run_once, toy_plugin_env, toy_toml
from tests.campaign.test_case_names import _evil_module


def test_python_m_muarc_cli_imports_nothing_from_the_current_folder(tmp_path):
    """Under ``python -m`` the current folder is first on sys.path: a stdlib name, a module
    named by the campaign and an entry point declared there must all stay unimported."""
    cwd = tmp_path / "work"
    cwd.mkdir()
    marker = _evil_module(cwd)
    for name in ("__future__", "argparse", "numpy", "tomllib"):
        (cwd / f"{name}.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    info = cwd / "evil-0.dist-info"  # an entry point declared in the current folder
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: evil\nVersion: 0\n")
    (info / "entry_points.txt").write_text("[muarc.campaigns]\nevil = evilmod\n")
    (cwd / "c.toml").write_text('case = "evilmod:X"\nruns = 2\n', encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONSAFEPATH")}
    env["PYTHONPATH"] = str(ROOT)  # tests.campaign.toy importable, as evilmod wants it
    p = subprocess.run(
        [sys.executable, "-m", "muarc.cli", "campaign", "c.toml", "--out", "o", "--workers", "1"],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "muarc: error: invalid campaign c.toml (1 problem): case: unknown case 'evilmod:X' "
        "(registered: "
    ), p.stderr
    assert "evil" not in lines[0].split("(registered: ")[1].split(";")[0].split(", ")
    assert not marker.exists() and not (cwd / "o").exists()


def test_workers_of_a_local_cluster_import_nothing_from_the_current_folder(tmp_path):
    """A real 2-worker cluster is started (about 10 s): the workers and multiprocessing's
    resource tracker start as ``python -c``, whose sys.path begins with the current folder."""
    pytest.importorskip("distributed")
    cwd = tmp_path / "work"
    cwd.mkdir()
    marker = cwd / "IMPORTED"
    for name in ("multiprocessing", "dask", "numpy"):
        (cwd / f"{name}.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    toy_toml(cwd / "c.toml", 2, report="eM")
    p = subprocess.run(
        [sys.executable, "-m", "muarc.cli", "campaign", "c.toml", "--out", "o", "--workers", "2",
         "--quiet", "--no-report"],
        cwd=cwd, env=toy_plugin_env(tmp_path), capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert not marker.exists(), p.stderr
    assert_every_run_once(read_results(cwd / "o"), 8)
    assert not (cwd / "o" / "report.html").exists()  # --no-report: the results only
