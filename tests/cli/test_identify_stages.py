"""``muarc identify`` on stages unlike the paper's: what it prints, writes and refuses."""

from __future__ import annotations

import json
import re

import control as ct
import numpy as np
import pytest

from muarc.cli import main
from muarc.io import load_model
from tests.stage_gallery import identified, physics


@pytest.fixture(scope="module")
def flexure(tmp_path_factory):
    """The flexure voice coil (suspended, collocated + non-collocated mode, 30 us delay).

    Its FRF and default identification are the session's shared run of the stage gallery
    (tests/stage_gallery.py: ``muarc identify`` in-process, its stdout kept): read-only.
    """
    st = physics().stages()["flexure_voice_coil"]
    return st, identified(tmp_path_factory, st.name)


def test_identify_prints_what_an_engineer_asks_first(flexure):
    st, wd = flexure
    out = wd / "model.json"
    text = (wd / "identify.txt").read_text()
    assert "structure: 'suspended mass + 2 modes + delay'" in text and "held-out error" in text
    assert "suspended mass 0.15" in text and "(25 Hz)" in text
    # the modes in Hz, to the 4 digits printed: the identified frequency moves with the noise
    # by about 0.1 % (800.1 Hz from this FRF), the physics has 800 and 2200 Hz
    modes = re.findall(r"^mode (\d): ([0-9.]+) Hz, damping [0-9.]+, (\S+),", text, re.MULTILINE)
    assert [(n, kind) for n, _, kind in modes] == [("1", "collocated"), ("2", "non-collocated")]
    assert [float(f) for _, f, _ in modes] == pytest.approx([800.0, 2200.0], rel=3e-3)
    assert ", collocated, anti-resonance" in text
    assert "lag: none" in text and "delay: 30.0 us (Pade order 2" in text
    assert text.count(" dB RMS (") == 4 and "fit: within the noise in every band" in text
    m = load_model(out)
    # no high-frequency factor: the data did not ask for one
    assert sorted(m.systems) == ["nominal", "nominal_no_delay", "wunc"]
    p = m.data["plant"]
    assert p["kind"] == "suspended" and p["pade_order"] == 2
    assert p["mass_kg"] == pytest.approx(st.mass_kg, rel=0.05)
    assert p["stiffness_n_per_m"] == pytest.approx(st.stiffness_n_per_m, rel=0.05)
    assert p["first_mode_hz"] == pytest.approx(st.first_mode_hz, rel=0.03)
    assert p["delay_s"] == pytest.approx(st.delay_s, rel=0.05)
    assert [md["collocated"] for md in p["modes"]] == [True, False]
    assert m.data["identification"]["selection"]["chosen"] == "suspended mass + 2 modes + delay"
    # the design model (Pade delay) against the physics with the exact delay
    w = 2 * np.pi * np.geomspace(1.0, 8000.0, 300)
    G = np.asarray(ct.frequency_response(m.system("nominal"), w).complex).ravel()
    r = G / physics().true_frf(st, w / (2 * np.pi))
    assert np.max(np.abs(np.log(np.abs(r)))) < 0.02 and np.max(np.abs(np.angle(r, deg=True))) < 2
    # the weight covers the data error, no model term above it: within the band it stays
    # below -12 dB (4 std of 1.5 % noise is -24 dB; the cover is a low-order envelope)
    W = np.abs(np.asarray(ct.frequency_response(m.system("wunc"), w).complex).ravel())
    assert 20 * np.log10(W.max()) < -12.0


def test_overrides_and_a_poor_fit_reported_as_poor(flexure, capsys, tmp_path):
    _, wd = flexure
    out = tmp_path / "m2.json"
    # one mode and no delay for a stage with two and a delay: written, exit 0, marked POOR
    argv = ["identify", str(wd / "frf.csv"), "--out", str(out), "--quiet", "--weight-order",
            "1", "--structure", "suspended", "--modes", "1", "--no-lag", "--no-delay"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "structure: 'suspended mass + 1 mode' (7 parameters)" in text
    assert "delay: none" in text and "lag: none" in text
    lines = [ln for ln in text.splitlines() if " dB RMS (" in ln]
    # the missing 2.2 kHz mode and 30 us (86 deg at 8 kHz): the top decade is poor, the
    # two lowest (suspension, mass line) are not
    assert [ln.endswith("POOR") for ln in lines[:2] + lines[-1:]] == [False, False, True]
    assert "fit: POOR in the band(s) marked" in text
    m = json.loads(out.read_text())
    assert m["data"]["plant"]["status"] == "poor"
    assert m["data"]["identification"]["weight"]["order"] <= 1
    assert m["data"]["identification"]["notes"][-1].startswith("poor fit in ")


def test_unusable_fit_is_one_line_and_writes_nothing(tmp_path, capsys):
    # smooth, falling, but with a phase no stage has (+-143 deg wobbling with log f)
    f = np.geomspace(10.0, 1000.0, 200)
    H = 1 / (2.0 * (2j * np.pi * f) ** 2) * np.exp(2.5j * np.sin(6 * np.pi * np.log10(f)))
    out = tmp_path / "m.json"
    line = _fails(["identify", _csv(tmp_path / "odd.csv", f, H), "--out", str(out)], capsys,
                  (out,))  # fmt: skip
    assert "misses the data by more than 3 dB / 20 deg RMS in" in line
    assert line.endswith("no stage model describes this FRF; check the data or use "
                         "--structure rational")  # fmt: skip


def test_rational_structure_is_a_vector_fit(flexure, capsys, tmp_path):
    _, wd = flexure
    out = tmp_path / "rational.json"
    argv = ["identify", str(wd / "frf.csv"), "--out", str(out), "--quiet", "--structure",
            "rational", "--no-weight"]  # fmt: skip
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "structure: rational, a vector fit of order " in text
    m = load_model(out)
    vf = m.data["identification"]["vector_fit"]
    assert m.system("nominal").nstates == vf["order"] and m.data["plant"]["kind"] == "rational"
    assert np.all(np.linalg.eigvals(m.system("nominal").A).real < 0)


def _fails(argv, capsys, written):
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1].startswith("muarc: error: ") and "Traceback" not in "\n".join(err)
    assert not any(p.exists() for p in written)
    return err[-1]


def _csv(path, f, H):
    rows = "\n".join(f"{a:.17g},{h.real:.17g},{h.imag:.17g}" for a, h in zip(f, H, strict=True))
    path.write_text("freq_hz,re,im\n" + rows + "\n")
    return str(path)


@pytest.mark.parametrize(
    ("case", "msg"),
    [
        ("one line", "1 line(s) (10 ... 10 Hz) cannot identify a stage model: need at least 12"),
        ("four lines", "4 line(s) (10 ... 10.72 Hz) cannot identify a stage model"),
        ("five lines", "5 line(s) (10 ... 10.97 Hz) cannot identify a stage model"),
        ("flat noise", "the FRF looks like noise: its line-to-line scatter is"),
        ("all nan", "line 2, column 're'"),
    ],
)
def test_not_a_stage_frf_is_one_line_and_writes_nothing(case, msg, tmp_path, capsys):
    f = np.geomspace(10.0, 1000.0, 200)
    H = 1 / (2.0 * (2j * np.pi * f) ** 2)
    n = {"one line": 1, "four lines": 4, "five lines": 5}.get(case, f.size)
    if case == "flat noise":
        rng = np.random.default_rng(0)
        H = 1e-6 * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    if case == "all nan":
        H = np.full(f.size, np.nan + 0j)
    src = _csv(tmp_path / "frf.csv", f[:n], H[:n])
    out, figs = tmp_path / "m.json", tmp_path / "figs"
    line = _fails(["identify", src, "--out", str(out), "--figures", str(figs)], capsys,
                  (out, figs))  # fmt: skip
    assert msg in line
