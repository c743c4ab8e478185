"""Safe writes: temporary sibling + atomic move, no overwrite without force, no debris."""

from __future__ import annotations

import pytest

from muarc.io import OutputExistsError, staged_output_dir, write_text_atomic


def test_file_written_atomically_and_not_overwritten(tmp_path):
    p = tmp_path / "a.txt"
    write_text_atomic(p, "one")
    with pytest.raises(OutputExistsError):
        write_text_atomic(p, "two")
    assert p.read_text() == "one"
    write_text_atomic(p, "two", force=True)
    assert p.read_text() == "two"
    assert sorted(q.name for q in tmp_path.iterdir()) == ["a.txt"]  # no temporary left


def test_missing_parent_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_text_atomic(tmp_path / "no" / "a.txt", "x")


def test_staged_dir_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(RuntimeError, match="boom"):
        with staged_output_dir(target) as tmp:
            (tmp / "half.json").write_text("{")
            raise RuntimeError("boom")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_staged_dir_refuses_non_empty_and_merges_with_force(tmp_path):
    target = tmp_path / "out"
    target.mkdir()
    (target / "old.txt").write_text("old")
    with pytest.raises(OutputExistsError, match="not empty; pass --force"):
        with staged_output_dir(target):
            pass
    with staged_output_dir(target, force=True) as tmp:
        (tmp / "new.txt").write_text("new")
        (tmp / "old.txt").write_text("replaced")
    assert (target / "new.txt").read_text() == "new"
    assert (target / "old.txt").read_text() == "replaced"
    assert sorted(q.name for q in tmp_path.iterdir()) == ["out"]
