"""``muarc export --force`` never deletes through a symbolic link a hand-edited manifest names,
and a second muarc on the same --c folder is refused (one line each, nothing touched)."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import control as ct
import pytest

from muarc.cli import main
from muarc.io import ModelFile, save_model
from muarc.output_guards import WriterLock
from muarc.outputs import MANIFEST


@pytest.fixture(scope="module")
def exported_once(tmp_path_factory):
    """K.json (a hand-written controller) and its export in c, once for the module."""
    wd = tmp_path_factory.mktemp("exported")
    K = ct.ss(ct.tf([10.0, 100.0], [1.0, 1000.0]))
    save_model(wd / "K.json", ModelFile(kind="controller", name="k", systems={"K": K}, data={}))
    assert main(_export(wd)) == 0
    return wd


@pytest.fixture
def exported(exported_once, tmp_path):
    """K.json and its export in tmp_path/c: a copy of the module's (its manifest names the
    files by their relative paths, sizes and hashes, so the copy is an export folder alike)."""
    shutil.copy2(exported_once / "K.json", tmp_path / "K.json")
    shutil.copytree(exported_once / "c", tmp_path / "c", symlinks=True)
    return tmp_path


def _export(wd: Path, *extra: str) -> list[str]:
    return ["export", str(wd / "K.json"), "--c", str(wd / "c"), "--sample-rate", "1000",
            "--quiet", *extra]  # fmt: skip


def _list_in_manifest(folder: Path, rel: str) -> None:
    man = json.loads((folder / MANIFEST).read_text())
    man["files"][rel] = {"bytes": 4, "sha256": None}
    (folder / MANIFEST).write_text(json.dumps(man))


@pytest.mark.parametrize("rel", ["old.h", "sub/old.h"], ids=["link", "inside-a-linked-folder"])
def test_force_refuses_a_listed_symlink_and_deletes_nothing_outside(exported, capsys, rel):
    c = exported / "c"
    outside = exported / "outside"
    outside.mkdir()
    victim = outside / "old.h"
    victim.write_text("mine")
    if rel == "old.h":
        (c / "old.h").symlink_to(victim)
    else:
        (c / "sub").symlink_to(outside, target_is_directory=True)
    _list_in_manifest(c, rel)
    before = sorted(os.listdir(c))
    capsys.readouterr()
    assert main(_export(exported, "--force")) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"muarc: error: output folder {str(c)!r} holds {rel!r} as (or inside) a symbolic link; "
        "muarc never deletes or writes through a symbolic link: move it away first"
    ]
    assert victim.read_text() == "mine" and sorted(os.listdir(c)) == before


def test_export_to_a_folder_another_muarc_is_writing(exported, capsys):
    new = exported / "c2"
    capsys.readouterr()
    with WriterLock(new):  # the other writer (this process: its pid is named)
        argv = ["export", str(exported / "K.json"), "--c", str(new), "--sample-rate", "1000"]
        assert main([*argv, "--quiet"]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"muarc: error: folder {str(new)!r} is being written by another muarc (pid {os.getpid()})"
    ]
    assert not new.exists()
