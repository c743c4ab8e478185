"""Minimal safe output: never a half-written file, never an overwrite without ``force``.

Files are written to a temporary sibling (same folder, so the final move is an
atomic ``os.replace`` on the same file system) and moved into place only when
complete.  A folder of outputs is built in a temporary sibling folder and moved
(or, when the target folder exists and ``force`` is given, merged file by file)
at the end; on an exception the staging folder is removed and nothing is left.

This module is deliberately small so that a generic safe-output helper can
replace it later (same three functions).

Examples
--------
>>> from pathlib import Path
>>> p = write_text_atomic("out.txt", "hello\\n")
>>> p.read_text()
'hello\\n'
>>> try:
...     write_text_atomic("out.txt", "again\\n")
... except OutputExistsError as exc:
...     print("refused:", "exists" in str(exc))
refused: True
>>> with staged_output_dir("report") as tmp:
...     _ = (tmp / "a.json").write_text("{}")
>>> sorted(q.name for q in Path("report").iterdir())
['a.json']
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from muarc.io.errors import OutputExistsError

__all__ = ["check_output_dir", "check_output_file", "staged_output_dir", "write_bytes_atomic",
           "write_text_atomic"]  # fmt: skip


def check_output_file(path: str | os.PathLike, force: bool = False) -> Path:
    """Check that ``path`` may be written: refuse an existing file unless ``force``.

    Raises
    ------
    OutputExistsError
        ``path`` exists (and ``force`` is False) or is a folder.
    FileNotFoundError
        Its parent folder does not exist.

    Examples
    --------
    >>> check_output_file("new_file.json").name
    'new_file.json'
    """
    p = Path(path)
    if p.is_dir():
        raise OutputExistsError(f"output {str(p)!r} is a folder, expected a file name")
    if p.exists() and not force:
        raise OutputExistsError(f"output file {str(p)!r} exists; pass --force to overwrite it")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"folder {str(parent)!r} of output {str(p)!r} does not exist")
    return p


def check_output_dir(path: str | os.PathLike, force: bool = False) -> Path:
    """Check that folder ``path`` may receive outputs: absent, empty, or ``force``.

    Raises
    ------
    OutputExistsError
        ``path`` is a file, or a non-empty folder and ``force`` is False.
    FileNotFoundError
        Its parent folder does not exist.

    Examples
    --------
    >>> check_output_dir("new_folder").name
    'new_folder'
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputExistsError(f"output {str(p)!r} is a file, expected a folder")
    if p.is_dir() and any(p.iterdir()) and not force:
        raise OutputExistsError(
            f"output folder {str(p)!r} exists and is not empty; pass --force to write into it"
        )
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"parent folder {str(parent)!r} of {str(p)!r} does not exist")
    return p


def write_bytes_atomic(path: str | os.PathLike, data: bytes, force: bool = False) -> Path:
    """Write ``data`` to ``path`` through a temporary sibling and an atomic move.

    Examples
    --------
    >>> write_bytes_atomic("blob.bin", b"\\x00\\x01").stat().st_size
    2
    """
    p = check_output_file(path, force)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent or ".")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        if not force and p.exists():  # appeared meanwhile
            raise OutputExistsError(f"output file {str(p)!r} exists; pass --force to overwrite it")
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_text_atomic(path: str | os.PathLike, text: str, force: bool = False) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically (see :func:`write_bytes_atomic`).

    Examples
    --------
    >>> write_text_atomic("note.txt", "hi").read_text()
    'hi'
    """
    return write_bytes_atomic(path, text.encode("utf-8"), force)


@contextmanager
def staged_output_dir(path: str | os.PathLike, force: bool = False) -> Iterator[Path]:
    """Yield a temporary sibling folder; on success its files become ``path``.

    The target is checked first (:func:`check_output_dir`).  On an exception
    inside the ``with`` block the staging folder is deleted and ``path`` is
    left untouched.

    Examples
    --------
    >>> with staged_output_dir("figs") as tmp:
    ...     _ = (tmp / "a.png").write_bytes(b"png")
    >>> [q.name for q in Path("figs").iterdir()]
    ['a.png']
    """
    p = check_output_dir(path, force)
    parent = p.parent if str(p.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".tmp", dir=parent))
    try:
        yield tmp
        if not p.exists():
            os.replace(tmp, p)
            return
        for src in sorted(tmp.rglob("*")):
            dst = p / src.relative_to(tmp)
            if src.is_dir():
                dst.mkdir(exist_ok=True)
            else:
                dst.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, dst)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
