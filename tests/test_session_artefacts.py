"""The session-shared test artefacts: built once, a failed build leaves nothing, others wait."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import pytest

from muarc.output_guards import WriterLock
from tests.session_artefacts import session_root, shared_folder


def _factory(base):
    return SimpleNamespace(getbasetemp=lambda: base)


def test_built_once_then_read(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    calls = []

    def build(d):
        calls.append(d)
        (d / "x.txt").write_text("artefact")

    a = shared_folder(_factory(tmp_path), "art", build)
    b = shared_folder(_factory(tmp_path), "art", build)
    assert a == b == tmp_path / "art" and len(calls) == 1
    assert (a / "x.txt").read_text() == "artefact"


def test_xdist_workers_share_the_session_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    assert session_root(_factory(tmp_path / "popen-gw1")) == tmp_path
    monkeypatch.delenv("PYTEST_XDIST_WORKER")
    assert session_root(_factory(tmp_path / "popen-gw1")) == tmp_path / "popen-gw1"


def test_failed_build_leaves_nothing_and_is_built_again(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)

    def fails(d):
        (d / "half.txt").write_text("half")
        raise RuntimeError("build failed")

    with pytest.raises(RuntimeError, match="build failed"):
        shared_folder(_factory(tmp_path), "art", fails)
    assert list(tmp_path.iterdir()) == []  # neither the folder nor the lock
    d = shared_folder(_factory(tmp_path), "art", lambda d: (d / "ok.txt").write_text("ok"))
    assert sorted(p.name for p in d.iterdir()) == [".built", "ok.txt"]


def test_waits_for_the_process_that_builds_it(tmp_path, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    folder = tmp_path / "art"
    lock = WriterLock(folder).acquire()  # another builder (here a thread) holds the lock

    def finish():
        time.sleep(0.2)
        folder.mkdir()
        (folder / ".built").write_text("")
        lock.release()

    t = threading.Thread(target=finish)
    t.start()

    def build(d):
        raise AssertionError("built again although another process built it")

    try:
        assert shared_folder(_factory(tmp_path), "art", build) == folder
    finally:
        t.join()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["art"]
