"""FRF files: formats, unit conversion, and one clear error per kind of bad data."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from muarc.io import DataFileError, FRFData, as_frf_data, read_frf, write_frf

H1 = 1.0 / (1j * np.array([10.0, 20.0, 40.0]) + 5.0)
F_HZ = np.array([10.0, 20.0, 40.0]) / (2 * np.pi)


def _write(tmp_path, text, name="frf.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_csv_re_im_hz(tmp_path):
    rows = "\n".join(
        f"{float(f)!r},{float(h.real)!r},{float(h.imag)!r}" for f, h in zip(F_HZ, H1, strict=True)
    )
    d = read_frf(_write(tmp_path, "# comment\nfreq_hz,re,im\n" + rows + "\n"))
    np.testing.assert_allclose(d.omega, [10.0, 20.0, 40.0], rtol=1e-15)
    np.testing.assert_array_equal(d.H, H1)
    assert d.variance is None and d.coherence is None


@pytest.mark.parametrize(
    ("header", "cols"),
    [
        (
            "omega_rad_s,mag_db,phase_deg",
            lambda w, h: (w, 20 * np.log10(np.abs(h)), np.degrees(np.angle(h))),
        ),
        ("omega_rad_s,mag,phase_rad", lambda w, h: (w, np.abs(h), np.angle(h))),
        (
            "freq_hz,mag_db,phase_rad",
            lambda w, h: (w / (2 * np.pi), 20 * np.log10(np.abs(h)), np.angle(h)),
        ),
        ("OMEGA_RAD_S, Re, Im", lambda w, h: (w, h.real, h.imag)),
    ],
)
def test_unit_conversions_agree(tmp_path, header, cols):
    w = np.array([10.0, 20.0, 40.0])
    c = cols(w, H1)
    rows = "\n".join(",".join(f"{float(x)!r}" for x in r) for r in zip(*c, strict=True))
    d = read_frf(_write(tmp_path, header + "\n" + rows + "\n"))
    np.testing.assert_allclose(d.omega, w, rtol=1e-15)
    np.testing.assert_allclose(d.H, H1, rtol=1e-13)


def test_optional_columns_and_npz(tmp_path):
    data = FRFData(
        np.array([1.0, 2.0]),
        np.array([1 + 1j, 0.5j]),
        variance=np.array([1e-4, 2e-4]),
        coherence=np.array([0.99, 0.9]),
        source="x",
    )
    for name in ("a.csv", "a.npz"):
        write_frf(tmp_path / name, data)
        back = read_frf(tmp_path / name)
        np.testing.assert_array_equal(back.H, data.H)
        np.testing.assert_array_equal(back.variance, data.variance)
        np.testing.assert_array_equal(back.coherence, data.coherence)
        np.testing.assert_allclose(back.omega, data.omega, rtol=1e-15)


def test_npz_with_complex_h(tmp_path):
    np.savez(tmp_path / "h.npz", omega_rad_s=[1.0, 3.0], h=np.array([1 + 2j, 3 - 1j]))
    assert read_frf(tmp_path / "h.npz").H.tolist() == [1 + 2j, 3 - 1j]


def test_from_frd_and_objects():
    frd = ct.frd(H1, [10.0, 20.0, 40.0])
    for obj in (frd, FRFData.from_frd(frd)):
        d = as_frf_data(obj)
        np.testing.assert_array_equal(d.H, H1)
    with pytest.raises(DataFileError, match="only SISO"):
        FRFData.from_frd(ct.frd(np.ones((2, 1, 3)), [1.0, 2.0, 3.0]))
    with pytest.raises(DataFileError, match="FRF data must be a file path"):
        as_frf_data(42)


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(1e-3, 1e6), min_size=1, max_size=30, unique=True),
    st.floats(-1e3, 1e3),
    st.floats(-1e3, 1e3),
)
def test_csv_round_trip_is_exact(tmp_path_factory, freqs, a, b):
    f = np.sort(np.asarray(freqs))
    H = (a + 1j * b) / (1.0 + 1j * f)
    d = FRFData(2 * np.pi * f, H)
    p = tmp_path_factory.mktemp("rt") / "x.csv"
    write_frf(p, d)
    back = read_frf(p)
    np.testing.assert_array_equal(back.H, d.H)  # 17 significant digits
    np.testing.assert_allclose(back.omega, d.omega, rtol=4e-16)


BAD = [
    ("", "empty file"),
    ("# only a comment\n", "empty file"),
    ("freq_hz,re,im\n", "no data rows"),
    ("freq_hz;re;im\n1;2;3\n", "separated by ';'"),
    ("freq_hz\tre\tim\n1\t2\t3\n", "separated by a tab"),
    ("1.0,2.0,3.0\n2.0,1.0,1.0\n", "must be a header"),
    ("freq_hz,re,im\n1,2,3\n2,nan,1\n", "line 3, column 're': 'nan' is not a finite number"),
    ("freq_hz,re,im\n1,2,3\n2,abc,1\n", "line 3, column 're': 'abc' is not a number"),
    ("freq_hz,re,im\n1,2,3\n2,1\n", "line 3: 2 field(s), the header has 3 columns"),
    ("freq,re,im\n1,2,3\n", "column 'freq': a frequency column needs its unit"),
    ("freq_hz,mag_db,phase\n1,2,3\n", "column 'phase': a phase column needs its unit"),
    ("freq_hz,omega_rad_s,re,im\n1,6.28,2,3\n", "ambiguous frequency"),
    ("freq_hz,re,im\n1,2,3\n3,1,1\n2,1,1\n", "line 4: freq_hz 2 is lower than the previous"),
    ("freq_hz,re,im\n1,2,3\n1,1,1\n", "line 3: freq_hz 1 repeats the previous row's (line 2)"),
    ("freq_hz,re,im\n-1,2,3\n1,1,1\n", "line 2: frequency -1 is negative"),
    ("freq_hz,re,im\n0,2,3\n1,1,1\n", "is zero (DC cannot be fitted)"),
    ("freq_hz,re,im,foo\n1,2,3,4\n", "unknown column 'foo'"),
    ("freq_hz,re\n1,2\n", "column 'im' missing"),
    ("freq_hz,re,im,mag_db,phase_deg\n1,2,3,4,5\n", "ambiguous response"),
    ("freq_hz,mag,phase_deg\n1,-2,3\n", "column 'mag': negative magnitude"),
    ("freq_hz,re,im,coherence\n1,2,3,1.5\n", "line 2, column 'coherence': 1.5 is not in [0, 1]"),
    ("freq_hz,re,im,var\n1,2,3,-1\n", "line 2, column 'var': -1 is not >= 0"),
    ("freq_hz,re,re\n1,2,3\n", "appear more than once"),
]


@pytest.mark.parametrize(("text", "msg"), BAD)
def test_bad_files_one_clear_error(tmp_path, text, msg):
    p = _write(tmp_path, text)
    with pytest.raises(DataFileError) as exc:
        read_frf(p)
    assert msg in str(exc.value)
    assert str(p) in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_bad_npz_and_binary(tmp_path):
    np.savez(tmp_path / "a.npz", freq_hz=[1.0, 2.0], re=[1.0, np.nan], im=[0.0, 0.0])
    with pytest.raises(DataFileError, match="array 're' has 1 NaN/inf value"):
        read_frf(tmp_path / "a.npz")
    np.savez(tmp_path / "b.npz", freq_hz=[1.0, 2.0], re=[1.0], im=[0.0, 0.0])
    with pytest.raises(DataFileError, match="equal lengths"):
        read_frf(tmp_path / "b.npz")
    (tmp_path / "c.npz").write_bytes(b"not a zip")
    with pytest.raises(DataFileError, match="not a readable NPZ"):
        read_frf(tmp_path / "c.npz")
    (tmp_path / "d.csv").write_bytes(b"\xff\xfe\x00bin")
    with pytest.raises(DataFileError, match="not a UTF-8 text file"):
        read_frf(tmp_path / "d.csv")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_frf(tmp_path / "missing.csv")
