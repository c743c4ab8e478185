"""python -m muarc.studies.chen2013.measurements: never overwrites, refuses an empty name."""

from muarc.studies.chen2013.measurements import main


def test_empty_folder_name_is_refused_and_nothing_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main([""]) == 2
    assert "expected a folder name, found ''" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_existing_user_file_is_kept(tmp_path, capsys):
    (tmp_path / "frf.csv").write_text("mine\n")
    assert main([str(tmp_path)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert (tmp_path / "frf.csv").read_text() == "mine\n"
    assert not (tmp_path / "track.npz").exists()
