"""``muarc simulate K.json --model model.json``: the closed loop on the user's own model.

The model file is built from the *true* plant of the gallery's flexure stage
(``examples/stages/physics.py``) in the form ``muarc identify`` writes (``nominal``
with the Pade of the delay, ``nominal_no_delay``, the delay in the stage summary);
the controllers are a lead-lag PID (stable), the same with the opposite sign
(unstable: diverges) and a proportional gain on an undamped spring-mass stage (a
loop whose oscillation the computation delay makes grow slowly: no divergence
within the run, but no settling).
"""

from __future__ import annotations

import json
import math
from types import SimpleNamespace

import control as ct
import numpy as np
import pytest

from muarc.cli import main
from muarc.controllers import DiscreteLTI
from muarc.design.controller_file import controller_model_file
from muarc.io import ModelFile, save_model
from tests.stage_gallery import physics

S = ct.tf("s")


def _pid_file(path, mass: float, fc: float, fs: float, sign: float = 1.0) -> None:
    """Lead-lag PID for crossover ``fc`` (Hz) on a mass (kg): |L(j wc)| = 1, 55 deg lead."""
    wc = 2 * math.pi * fc
    K = ct.ss(sign * mass * wc**2 / 3 * (1 + 3 * S / wc) / (1 + S / (3 * wc)) * (1 + wc / 10 / S))
    d = SimpleNamespace(K=K, K_discrete=DiscreteLTI.from_continuous(K, 1 / fs, method="tustin"),
                        summary=lambda: {"sample_rate_hz": fs})  # fmt: skip
    save_model(path, controller_model_file(d, name="PID"))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    wd = tmp_path_factory.mktemp("simulate_model")
    st = physics().stages()["flexure_voice_coil"]
    nominal = ct.series(ct.ss(ct.tf(*ct.pade(st.delay_s, 2))), st.plant)
    summary = {"delay_s": st.delay_s, "modes": [{"f_hz": 800.0, "collocated": True}]}
    # the friction of a time-domain fit (identify --record): Coulomb 0.02 N, beta 500 s/m
    td = {"M": st.mass_kg, "B": 0.94, "Af": 0.02, "Fdis": 0.0, "beta_s_per_m": 500.0}
    data = {"identification": {"structure": "modal", "modal": summary, "stage": summary},
            "time_domain": td}  # fmt: skip
    save_model(wd / "model.json", ModelFile("plant", st.name, {
        "nominal": nominal, "nominal_no_delay": st.plant}, data=data))  # fmt: skip
    _pid_file(wd / "K.json", st.mass_kg, 150.0, st.sample_rate_hz)
    _pid_file(wd / "Kneg.json", st.mass_kg, 150.0, st.sample_rate_hz, sign=-1.0)
    # 0.15 kg on 3.7e3 N/m, no damping, K = 1e3 N/m: the one-sample computation delay
    # gives the 30 Hz closed-loop pair a negative damping of about -K tau / (2 m)
    save_model(wd / "spring.json", ModelFile("plant", "spring", {
        "nominal": ct.ss(1 / (0.15 * S**2 + 3.7e3))}))  # fmt: skip
    save_model(wd / "P.json", ModelFile("controller", "P", {"K": ct.ss([], [], [], [[1e3]])},
                                        data={"design": {"sample_rate_hz": 2e4}}))  # fmt: skip
    return wd


def test_simulate_on_the_model(files, tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", str(files / "K.json"), "--model", str(files / "model.json"),
                 "--out", str(out), "--quiet"]) == 0  # fmt: skip
    line = capsys.readouterr().out.strip()
    assert line.startswith("eM ") and "eF " in line and "eS " in line and "L2u " in line
    m = json.loads((out / "metrics.json").read_text())
    sig = np.load(out / "signals.npz")
    # the metrics are of the written signals
    assert m["eM"] == float(np.max(np.abs(sig["e"])))
    assert 0 < m["eS"] < m["eF"] <= m["eM"]
    assert m["settling"]["kind"] == "settled"
    assert m["friction"] == {"Af": 0.02, "beta": 500.0, "Fdis": 0.0}
    # the defaults chosen for a 0.15 kg flexure: the static force k travel <= m amax
    assert m["motion"]["travel"] == pytest.approx(0.15 * 2.0 / 3701.1, rel=1e-3)
    assert float(np.max(sig["yd"])) == pytest.approx(m["motion"]["travel"], rel=1e-12)
    # one sample of computation + the model's 30 us as a Pade
    assert m["sample_shift"] and m["pade_delay_s"] == 30e-6 and m["pade_order"] >= 2
    for f in ("tracking.png", "signals.png"):
        assert (out / f).stat().st_size > 10_000


def test_options(files, tmp_path, capsys):
    out = tmp_path / "sim"
    argv = ["simulate", str(files / "K.json"), "--model", str(files / "model.json"), "--out",
            str(out), "--quiet", "--trajectory", "travel=2e-4,dwell=0.4,cycles=1",
            "--encoder-resolution", "1e-9", "--noise-std", "2e-10",
            "--no-computation-delay", "--no-friction", "--no-figures"]  # fmt: skip
    assert main(argv) == 0
    assert not list(out.glob("*.png")) and (out / "signals.npz").is_file()
    m = json.loads((out / "metrics.json").read_text())
    assert (m["motion"]["travel"], m["motion"]["dwell"], m["motion"]["cycles"]) == (
        2e-4, 0.4, 1.0)  # fmt: skip
    assert (m["encoder_resolution_m"], m["noise_std_m"]) == (1e-9, 2e-10)
    assert m["friction"]["Af"] == 0.0
    # no computation delay, and the model's 30 us is less than a sample (50 us): all Pade
    assert not m["sample_shift"] and m["pade_delay_s"] == 30e-6
    sig = np.load(out / "signals.npz")
    assert np.all(np.abs(np.round(sig["y_meas"] / 1e-9) * 1e-9 - sig["y_meas"]) < 1e-18)


@pytest.mark.parametrize(("controller", "model", "starts"), [
    ("Kneg.json", "model.json", "muarc: error: closed loop diverged at t = "),
    ("P.json", "spring.json", "muarc: error: closed loop oscillates: "),
])  # fmt: skip
def test_unstable_loop_exits_nonzero_with_one_line(files, tmp_path, capsys, controller, model,
                                                   starts):  # fmt: skip
    # the outputs are written before the error; the figures of simulate are
    # test_simulate_on_the_model's, those of a loop that does not settle the twin test's below
    argv = ["simulate", str(files / controller), "--model", str(files / model), "--out",
            str(tmp_path / "sim"), "--quiet", "--no-figures"]  # fmt: skip
    assert main(argv) == 1
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(starts), cap.err
    assert cap.out == ""


@pytest.mark.parametrize(("extra", "msg"), [
    (["--twin"], "found both"),
    ([], "found neither"),
])  # fmt: skip
def test_one_plant(files, capsys, extra, msg):
    argv = ["simulate", str(files / "K.json"), *extra]
    if msg == "found both":
        argv += ["--model", str(files / "model.json")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["muarc: error: give --twin [PARAMS.toml] (the paper's digital twin) or "
                   f"--model MODEL.json (your identified stage), {msg}"]  # fmt: skip


def test_runtime_c_needs_the_twin(files, capsys):
    argv = ["simulate", str(files / "K.json"), "--model", str(files / "model.json"),
            "--runtime", "c"]  # fmt: skip
    assert main(argv) == 2
    assert capsys.readouterr().err.strip() == (
        "muarc: error: --model runs on the muarc.sim kernel only, got --runtime c: use --twin "
        "for the Python and C runtimes")  # fmt: skip


@pytest.mark.parametrize(("lf", "f_low", "u_max", "expect"), [
    # 25 kg gantry, first mode 42 Hz: 10 mm at 2 m/s^2 (50 N); with a 20 N limit, a
    # quarter of it for the acceleration: 0.2 m/s^2
    ((25.0, 40.0, 0.0, True), 42.0, math.inf, {"travel": 10e-3, "amax": 2.0, "jmax": 84.0}),
    ((25.0, 40.0, 0.0, True), 42.0, 20.0, {"travel": 10e-3, "amax": 0.2}),
    # 0.15 kg flexure on 3.7e3 N/m (25 Hz): the spring takes the force of m amax (80 um);
    # with a 40 N limit a quarter of it would hold 2.7 mm: the 0.5 mm cap
    ((0.15, 0.94, 3.7e3, False), 25.0, math.inf, {"travel": 0.3 / 3.7e3, "dwell": 1.6}),
    ((0.15, 0.94, 3.7e3, False), 25.0, 40.0, {"travel": 0.5e-3}),
])  # fmt: skip
def test_default_motion(lf, f_low, u_max, expect):
    from muarc.cli.simulate import _default_motion
    from muarc.sim import LowFrequencyDynamics

    mo = _default_motion(LowFrequencyDynamics(*lf), f_low, u_max, 0.0, {})
    assert {k: mo[k] for k in expect} == pytest.approx(expect, rel=1e-12)
    assert _default_motion(LowFrequencyDynamics(*lf), f_low, u_max, 0.0, {"travel": 1e-3})[
        "travel"] == 1e-3  # fmt: skip


def test_oscillating_loop_on_the_twin_exits_nonzero(files, tmp_path, capsys):
    """A belt-drive controller (3.3 kg, 40 Hz) limit-cycles by about 1 mm on the twin."""
    _pid_file(tmp_path / "belt.json", 3.3, 40.0, 5000.0)
    argv = ["simulate", str(tmp_path / "belt.json"), "--twin", "--duration", "6", "--out",
            str(tmp_path / "sim"), "--quiet"]  # fmt: skip
    assert main(argv) == 1
    cap = capsys.readouterr()
    assert cap.out == "" and len(cap.err.strip().splitlines()) == 1
    assert cap.err.startswith("muarc: error: closed loop oscillates: ")
    m = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    assert m["settling"]["kind"] == "oscillating" and m["settling"]["amplitude_m"] > 1e-4
