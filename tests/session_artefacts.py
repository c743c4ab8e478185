"""Expensive test artefacts (an identification, a design) built once per test session.

A folder is built by the first test process that asks for it and read by every other one:
under pytest-xdist the workers share ``tmp_path_factory.getbasetemp().parent`` (the
session's folder, the pattern of the pytest-xdist documentation), and the project's own
writer lock (:class:`muarc.output_guards.WriterLock`, a lock of a dead process is taken
over) makes the other workers wait instead of building it again.  Without xdist the
folder is the session's base folder.  Tests must treat a shared folder as read-only:
write next to it (``tmp_path``), never into it.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest

from muarc.output_guards import WriterLock
from muarc.outputs import OutputBusyError

_DONE = ".built"  # written last: a folder without it is a build that did not finish
_WAIT_S = 1800.0  # the slowest shared build takes about a minute on a loaded machine


def session_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder shared by every process of this test session."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _locked(target: Path) -> WriterLock:
    lock = WriterLock(target)
    t0 = time.monotonic()
    while True:
        try:
            return lock.acquire()
        except OutputBusyError:  # another worker builds it: wait for it
            if time.monotonic() - t0 > _WAIT_S:
                raise
            time.sleep(0.05)


def shared_folder(
    tmp_path_factory: pytest.TempPathFactory, name: str, build: Callable[[Path], None]
) -> Path:
    """The folder ``name``, filled once per session by ``build(folder)``.

    A build that raised leaves no folder behind: the next process to ask builds it again
    (and fails the same way, so that each of its tests reports the error).
    """
    folder = session_root(tmp_path_factory) / name
    if (folder / _DONE).is_file():
        return folder
    lock = _locked(folder)
    try:
        if not (folder / _DONE).is_file():
            shutil.rmtree(folder, ignore_errors=True)  # a build that raised
            folder.mkdir()
            try:
                build(folder)
            except BaseException:
                shutil.rmtree(folder, ignore_errors=True)
                raise
            (folder / _DONE).write_text("")
    finally:
        lock.release()
    return folder


def run_cli(argv: Sequence[str], log: Path | None = None) -> str:
    """``muarc ARGV`` in-process (an artefact's build: no capsys); its stdout, kept in ``log``.

    Raises AssertionError, with the output, when the command does not exit 0.
    """
    from muarc.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(list(argv))
    if log is not None:
        log.write_text(buf.getvalue())
    assert rc == 0, f"muarc {' '.join(argv)} exited {rc}:\n{buf.getvalue()[-2000:]}"
    return buf.getvalue()
