"""Default weights on the stage gallery: judged on the true sampled plant, against a PID."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import control as ct
import numpy as np
import pytest

from muarc.cli import main
from muarc.design import DesignOptions, design_controller
from muarc.design.default_weights import StageDesignModel, default_weights, modes_from_poles
from muarc.io import ModelFile, save_model
from tests import stage_gallery
from tests.stage_gallery import PID_BANDWIDTH_HZ


@pytest.fixture(scope="module")
def physics():
    return stage_gallery.physics()


def _stage_model(st) -> StageDesignModel:
    """What identification will give: the plant without its delay, the delay, the band."""
    return StageDesignModel(nominal=st.plant, delay_s=st.delay_s,
                            modes=modes_from_poles(st.plant),
                            band_max_hz=float(st.f_lines_hz[-1]))  # fmt: skip


def _design(st):
    dw = default_weights(_stage_model(st), st.sample_rate_hz)
    t0 = time.perf_counter()
    d = design_controller(dw.G_design, dw.weights, structure="mixsyn",
                          sampled_plant=dw.G_sampled,
                          options=DesignOptions.from_table(dw.design))  # fmt: skip
    return dw, d, time.perf_counter() - t0


# slow: about 1 s of CPU a design (the rho search: eight certified H-infinity syntheses); what
# the fast tests of default_weights cannot check: the defaults on four stages of unlike
# physics, from the exact model (tests/cli/test_stage_gallery.py: from the identified one),
# judged on the true sampled plant.  One xdist work unit per stage (tests/conftest.py), so
# they run on both workers.
STAGES = [
    pytest.param(n, marks=[pytest.mark.slow, pytest.mark.xdist_group(f"stage_defaults_{n}")])
    for n in sorted(PID_BANDWIDTH_HZ)
]


@pytest.mark.parametrize("name", STAGES)
def test_defaults_beat_pid_on_the_true_sampled_plant(physics, name):
    st = physics.stages()[name]
    dw, d, elapsed = _design(st)
    Kd = d.K_discrete.to_statespace()
    r = physics.check_controller(st, Kd)
    print(f"{name}: |S| bandwidth {r['s_bandwidth_hz']:.4g} Hz (PID {PID_BANDWIDTH_HZ[name]} Hz), "
          f"disk margin {r['disk_margin']:.3f}, crossover {r['crossover_hz']:.4g} Hz, order "
          f"{d.order}, rho {d.rho:.3g}, {elapsed:.1f} s")  # fmt: skip
    assert Kd.dt == pytest.approx(1.0 / st.sample_rate_hz, rel=1e-12)
    assert r["stable"]
    assert r["disk_margin"] >= 0.5
    assert r["s_bandwidth_hz"] >= PID_BANDWIDTH_HZ[name]
    # the printed disk margin is that of the design model (Pade of the fractional delay,
    # within 5 deg up to Nyquist) sampled exactly: close to the true plant's
    assert d.loop["disk_margin"] == pytest.approx(r["disk_margin"], abs=0.03)
    assert d.loop["crossover_hz"] == pytest.approx(r["crossover_hz"], rel=0.03)
    assert d.order == dw.design["max_order"]  # the full controller, no reduction needed


@pytest.mark.parametrize("name", STAGES)
def test_pid_references_are_current(physics, name):
    # a few seconds per stage: the PID sweep of the gallery, 120 crossovers judged each; in the
    # stage's work unit, so that the four sweeps run on both workers
    ref = physics.pid_reference(physics.stages()[name])
    assert ref["s_bandwidth_hz"] == pytest.approx(PID_BANDWIDTH_HZ[name], rel=2e-3)


def test_first_mode_limits_only_when_non_collocated(physics):
    gal = physics.stages()
    gantry = default_weights(_stage_model(gal["gantry"]), 2000.0)
    assert gantry.limited_by == "first_mode"
    assert gantry.crossover_hz == pytest.approx(21.0, rel=1e-9)  # 42 Hz / 2
    belt = default_weights(_stage_model(gal["belt_drive"]), 4000.0)
    assert "first_mode" not in belt.limits_hz and belt.limited_by == "delay"
    # 0.6 rad / (80 us + 1 sample + half a sample at 4 kHz)
    assert belt.crossover_hz == pytest.approx(0.6 / 455e-6 / (2 * math.pi), rel=1e-9)
    assert any("collocated" in n for n in belt.notes)
    lines = "\n".join(belt.lines())
    for word in ("target crossover", "limit delay", "limit nyquist", "W1", "W2", "W3", "Pade"):
        assert word in lines


def _model_file(st, path: Path, with_rate: bool) -> Path:
    stage = {"delay_s": st.delay_s, "f_max_hz": float(st.f_lines_hz[-1])}
    if with_rate:
        stage["sample_rate_hz"] = st.sample_rate_hz
    save_model(path, ModelFile("plant", st.name, {"nominal": st.plant},
                               data={"identification": {"stage": stage}}))  # fmt: skip
    return path


def test_cli_defaults_print_the_loop_and_write_k_discrete(physics, tmp_path, capsys):
    st = physics.stages()["gantry"]
    model = _model_file(st, tmp_path / "model.json", with_rate=True)
    out = tmp_path / "K.json"
    assert main(["design", str(model), "--out", str(out), "--quiet", "--no-feedforward"]) == 0
    text = capsys.readouterr().out
    for word in ("crossover", "gain margins lower", "phase margin", "delay margin",
                 "disk margin", "RS margin", "mu_NP", "controller order", "sample rate 2000 Hz",
                 "limited by first_mode"):  # fmt: skip
        assert word in text, word
    k = json.loads(out.read_text())["systems"]["K_discrete"]
    Kd = ct.ss(np.array(k["A"]), np.array(k["B"]), np.array(k["C"]), np.array(k["D"]), k["dt"])
    r = physics.check_controller(st, Kd)
    assert r["stable"] and r["disk_margin"] >= 0.5
    assert r["s_bandwidth_hz"] >= PID_BANDWIDTH_HZ["gantry"]


def test_cli_needs_a_sample_rate_when_the_model_has_none(physics, tmp_path, capsys):
    model = _model_file(physics.stages()["gantry"], tmp_path / "model.json", with_rate=False)
    out = tmp_path / "K.json"
    assert main(["design", str(model), "--out", str(out)]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "give --sample-rate HZ" in err[0], err
    assert not out.exists()


def test_the_delay_is_counted_once_from_an_identified_file():
    # identify writes `nominal` WITH the delay's Pade (pade_order > 0) and `nominal_no_delay`
    # without it: the design model takes the delay-free plant plus delay_s, never both
    import control as ct

    from muarc.design.default_weights import stage_model_from_file
    from muarc.io import ModelFile

    s = ct.tf("s")
    G = ct.ss(1 / (2.0 * s**2))
    pade = ct.ss(ct.tf(*ct.pade(1e-4, 2)))
    plant = {"delay_s": 1e-4, "pade_order": 2, "modes": []}
    ident = {"identification": {"stage": {"delay_s": 1e-4, "modes": []}}, "plant": plant}
    both = ModelFile("plant", "t", {"nominal": G * pade, "nominal_no_delay": G}, data=ident)
    m = stage_model_from_file(both)
    assert (m.nominal.nstates, m.delay_s) == (2, 1e-4)
    only = ModelFile("plant", "t", {"nominal": G * pade}, data=ident)
    m = stage_model_from_file(only)
    assert (m.nominal.nstates, m.delay_s) == (4, 0.0)
