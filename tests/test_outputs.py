"""Safe output folders (issue 11, items 1-4): never delete what muarc did not write."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from muarc import MuarcError
from muarc.outputs import (
    MANIFEST,
    Interrupted,
    OutputError,
    check_output_dir,
    output_folder,
    read_manifest,
    strict_json,
)

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _strict_loads(text: str):
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def _tree(root: Path) -> dict[str, bytes]:
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _write_report(target, files, *, force=False):
    with output_folder(target, force=force, kind="test") as out:
        for name, text in files.items():
            out.write_text(name, text)
    return Path(target)


def test_new_folder_gets_files_and_manifest(tmp_path):
    target = _write_report(tmp_path / "rep", {"a.txt": "A", "sub/b.txt": "B"})
    assert (target / "a.txt").read_text() == "A"
    assert (target / "sub" / "b.txt").read_text() == "B"
    man = read_manifest(target)
    assert man["kind"] == "test" and man["complete"] is True and man["format"] == 1
    assert set(man["files"]) == {"a.txt", "sub/b.txt"}
    assert man["files"]["a.txt"]["bytes"] == 1
    # nothing else in the parent: the staging folder is gone
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


@pytest.mark.parametrize("umask", [0o022, 0o077, 0o002])
def test_folder_mode_follows_the_umask(tmp_path, umask):
    old = os.umask(umask)
    try:
        target = _write_report(tmp_path / "rep", {"a.txt": "A"})
    finally:
        os.umask(old)
    assert (target.stat().st_mode & 0o777) == 0o777 & ~umask
    assert ((target / "a.txt").stat().st_mode & 0o777) == 0o666 & ~umask


def test_parents_are_created(tmp_path):
    target = _write_report(tmp_path / "x" / "y" / "rep", {"a.txt": "A"})
    assert (target / "a.txt").is_file()


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("", "is an empty name"),
        ("   ", "is an empty name"),
        (".", "is the current folder"),
        ("./", "is the current folder"),
        ("..", "is the current folder"),
        ("/", "is a filesystem root"),
    ],
)
def test_refused_names(tmp_path, monkeypatch, name, match):
    work = tmp_path / "work"
    work.mkdir()
    (work / "keep.txt").write_text("mine")
    monkeypatch.chdir(work)
    before = _tree(tmp_path)
    with pytest.raises(OutputError, match=match) as exc:
        check_output_dir(name)
    assert isinstance(exc.value, MuarcError) and isinstance(exc.value, ValueError)
    with pytest.raises(OutputError, match=match), output_folder(name):
        pytest.fail("the body must not run")
    assert _tree(tmp_path) == before


def test_home_folder_refused(tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    with pytest.raises(OutputError, match="is the home folder"):
        check_output_dir(home)
    with pytest.raises(OutputError, match="is the home folder"):
        check_output_dir(tmp_path)  # contains the home folder


def test_file_and_symlink_refused(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("mine")
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_output_dir(f)
    d = tmp_path / "real"
    d.mkdir()
    link = tmp_path / "link"
    link.symlink_to(d)
    with pytest.raises(OutputError, match="is a symbolic link"):
        check_output_dir(link)
    with pytest.raises(OutputError, match=r"cannot be created: .* is a file"):
        check_output_dir(f / "sub")
    assert f.read_text() == "mine"


def test_non_empty_foreign_folder_refused_even_with_force(tmp_path):
    d = tmp_path / "data"
    d.mkdir()
    (d / "thesis.tex").write_text("years of work")
    before = _tree(tmp_path)
    for force in (False, True):
        with pytest.raises(OutputError, match=r"not a muarc output \(it holds thesis.tex\)"):
            _write_report(d, {"a.txt": "A"}, force=force)
    assert _tree(tmp_path) == before


def test_empty_folder_is_used(tmp_path):
    d = tmp_path / "empty"
    d.mkdir()
    assert check_output_dir(d).state == "empty"
    _write_report(d, {"a.txt": "A"})
    assert (d / "a.txt").read_text() == "A"


def test_previous_report_needs_force_and_keeps_user_files(tmp_path):
    d = _write_report(tmp_path / "rep", {"a.txt": "old", "gone.txt": "old", "sub/c.txt": "old"})
    (d / "notes.md").write_text("my notes")  # the user adds a file to the report folder
    with pytest.raises(OutputError, match="holds a previous muarc output; pass --force"):
        _write_report(d, {"a.txt": "new"})
    assert (d / "a.txt").read_text() == "old"
    _write_report(d, {"a.txt": "new", "b.txt": "new"}, force=True)
    assert (d / "a.txt").read_text() == "new" and (d / "b.txt").read_text() == "new"
    assert not (d / "gone.txt").exists() and not (d / "sub").exists()
    assert (d / "notes.md").read_text() == "my notes"
    assert set(read_manifest(d)["files"]) == {"a.txt", "b.txt"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_edited_report_file_is_not_replaced(tmp_path):
    d = _write_report(tmp_path / "rep", {"report.md": "generated"})
    (d / "report.md").write_text("generated, then annotated by hand")
    with pytest.raises(OutputError, match=r"changed since muarc wrote them \(report.md\)"):
        _write_report(d, {"report.md": "new"}, force=True)
    assert (d / "report.md").read_text() == "generated, then annotated by hand"


def test_user_file_with_a_new_output_name_is_not_overwritten(tmp_path):
    d = _write_report(tmp_path / "rep", {"a.txt": "old"})
    (d / "b.txt").write_text("mine")
    with pytest.raises(OutputError, match=r"names of new outputs \(b.txt\)"):
        _write_report(d, {"a.txt": "new", "b.txt": "new"}, force=True)
    assert (d / "b.txt").read_text() == "mine" and (d / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_manifest_entries_outside_the_folder_are_never_deleted(tmp_path):
    d = _write_report(tmp_path / "rep", {"a.txt": "A"})
    victim = tmp_path / "victim.txt"
    victim.write_text("mine")
    man = json.loads((d / MANIFEST).read_text())
    man["files"]["../victim.txt"] = {"bytes": 4, "sha256": None}
    man["files"]["/etc/passwd"] = {"bytes": 1, "sha256": None}
    (d / MANIFEST).write_text(json.dumps(man))
    _write_report(d, {"b.txt": "B"}, force=True)
    assert victim.read_text() == "mine"


def test_failure_inside_leaves_target_untouched(tmp_path):
    d = _write_report(tmp_path / "rep", {"a.txt": "old"})
    before = _tree(tmp_path)
    with pytest.raises(RuntimeError, match="boom"), output_folder(d, force=True) as out:
        out.write_text("a.txt", "half")
        raise RuntimeError("boom")
    assert _tree(tmp_path) == before
    with pytest.raises(KeyboardInterrupt), output_folder(tmp_path / "new" / "deep") as out:
        out.write_text("a.txt", "half")
        raise KeyboardInterrupt
    assert _tree(tmp_path) == before and not (tmp_path / "new").exists()


def test_unwritable_parent_detected_before_the_body(tmp_path, monkeypatch):
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    with pytest.raises(OutputError, match=r"cannot be written: .* is read-only"):
        check_output_dir(tmp_path / "rep")


def test_staging_failure_is_reported_before_the_body(tmp_path, monkeypatch):
    real_mkdir = os.mkdir

    def deny(path, *args, **kwargs):
        if ".muarc-tmp-" in str(path):
            raise PermissionError(13, "Permission denied")
        return real_mkdir(path, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", deny)
    ran = []
    with (
        pytest.raises(OutputError, match="cannot be written"),
        output_folder(tmp_path / "a" / "r"),
    ):
        ran.append(1)
    assert not ran and list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permission bits")
def test_read_only_parent_really_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(OutputError, match="read-only"):
            check_output_dir(ro / "rep")
    finally:
        ro.chmod(0o755)


def test_file_names_stay_inside(tmp_path):
    with output_folder(tmp_path / "rep") as out:
        for bad in ("../x", "/abs", "", "a/../../b", MANIFEST):
            with pytest.raises(OutputError, match="relative path inside the folder"):
                out.file(bad)


def test_strict_json_replaces_and_reports():
    obj = {
        "a": float("nan"),
        "b": [1.0, float("-inf"), np.float64(np.inf)],
        "c": {"d": np.array([1.0, np.nan]), "e": np.int64(3), "f": True, "g": None},
        "p": Path("x/y"),
    }
    text, nulls = strict_json(obj, reasons={"a": "not measured"})
    data = _strict_loads(text)
    assert data == {"a": None, "b": [1.0, None, None],
                    "c": {"d": [1.0, None], "e": 3, "f": True, "g": None}, "p": "x/y"}  # fmt: skip
    assert nulls == {
        "a": "not measured",
        "b.1": "not a finite number (-inf)",
        "b.2": "not a finite number (inf)",
        "c.d.1": "not a finite number (nan)",
    }
    with pytest.raises(TypeError, match="x: not JSON serialisable: object"):
        strict_json({"x": object()})
    with pytest.raises(TypeError, match="complex"):
        strict_json({"z": 1j})


def test_interrupted_exit_codes():
    assert Interrupted(signal.SIGINT).exit_code == 130
    assert Interrupted(signal.SIGTERM).exit_code == 143
    assert isinstance(Interrupted(signal.SIGTERM), KeyboardInterrupt)


_CHILD = textwrap.dedent(
    """
    import sys, time
    from muarc.outputs import Interrupted, catch_signals, output_folder
    try:
        with catch_signals(), output_folder(sys.argv[1]) as out:
            out.write_text("half.txt", "x")
            print("ready", flush=True)
            time.sleep(60)
    except Interrupted as exc:
        print(f"interrupted {exc.args[0]}", file=sys.stderr)
        sys.exit(exc.exit_code)
    """
)


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_cleans_up_the_staging_folder(tmp_path, sig, code):
    target = tmp_path / "rep"
    env = {**os.environ, "PYTHONPATH": SRC}
    p = subprocess.Popen([sys.executable, "-c", _CHILD, str(target)], env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        assert p.stdout.readline().strip() == "ready"
        staging = [q for q in tmp_path.iterdir() if ".muarc-tmp-" in q.name]
        assert len(staging) == 1 and (staging[0] / "half.txt").is_file()
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == code
    assert err.strip() == f"interrupted {signal.Signals(sig).name}"
    assert list(tmp_path.iterdir()) == []


def test_manifest_reader_ignores_foreign_json(tmp_path):
    (tmp_path / MANIFEST).write_text('{"tool": "other", "files": {}}')
    assert read_manifest(tmp_path) is None
    (tmp_path / MANIFEST).write_bytes(b"\xff\xfe")
    assert read_manifest(tmp_path) is None
    # a folder holding only a foreign manifest is not a muarc output
    with pytest.raises(OutputError, match="not a muarc output"):
        check_output_dir(tmp_path, force=True)
