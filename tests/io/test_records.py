"""Time-record files: sampling rate from a comment or from t_s, units of y, bad data."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.io import DataFileError, TimeRecord, read_time_record, write_time_record


def test_round_trip_csv_npz(tmp_path):
    rec = TimeRecord(np.arange(6.0), np.arange(6.0) * 1e-6, 2000.0, r=np.ones(6), period=6)
    for name in ("r.csv", "r.npz"):
        write_time_record(tmp_path / name, rec)
        back = read_time_record(tmp_path / name)
        np.testing.assert_array_equal(back.u, rec.u)
        np.testing.assert_array_equal(back.y, rec.y)
        np.testing.assert_array_equal(back.r, rec.r)
        assert (back.fs, back.period) == (2000.0, 6)


def test_rate_from_time_column_and_units(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("t_s,u,y_um\n0.0,1,2\n0.001,1,3\n0.002,1,4\n")
    rec = read_time_record(p)
    assert rec.fs == pytest.approx(1000.0)
    np.testing.assert_allclose(rec.y, [2e-6, 3e-6, 4e-6])


@pytest.mark.parametrize(
    ("text", "msg"),
    [
        ("u,y_m\n1,2\n3,4\n", "sampling rate unknown"),
        ("# fs_hz = 100\nu,y\n1,2\n3,4\n", "column 'y' needs its unit"),
        ("# fs_hz = 100\nu,y_m,y_um\n1,2,3\n3,4,5\n", "ambiguous position"),
        ("# fs_hz = 100\ny_m\n1\n2\n", "column 'u' (plant input) missing"),
        ("t_s,u,y_m\n0,1,2\n0.001,1,2\n0.003,1,2\n", "not uniformly sampled"),
        ("t_s,u,y_m\n0,1,2\n0,1,2\n", "must increase strictly"),
        ("# fs_hz = 500\nt_s,u,y_m\n0,1,2\n0.001,1,2\n", "disagrees with the 't_s' column"),
        ("# fs_hz = -5\nu,y_m\n1,2\n3,4\n", "fs_hz must be > 0"),
        ("# fs_hz = 100\nu,y_m,v\n1,2,3\n3,4,5\n", "unknown column 'v'"),
        ("# fs_hz = 100\n# period = 1\nu,y_m\n1,2\n3,4\n", "period must be an integer in [4, 2]"),
        ("# fs_hz = 100\nu,y_m\n1,2\n", "need at least 2 samples"),
    ],
)
def test_bad_records(tmp_path, text, msg):
    p = tmp_path / "rec.csv"
    p.write_text(text)
    with pytest.raises(DataFileError) as exc:
        read_time_record(p)
    assert msg in str(exc.value)
