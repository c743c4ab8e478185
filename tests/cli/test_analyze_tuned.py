"""``muarc analyze`` on a controller ``muarc tune`` wrote: the loop that runs, no weights.

A tuned controller is made for the measured plant times a zero-order hold and one
sample of computation delay, and records no weights.  Its analysis on a model file
must be that sampled loop (the model's nominal with its delay, ZOH at the file's
rate, ``z^-1``), whose disk margin is that of the true sampled plant
(``physics.check_controller``), and must say that no weights were recorded instead
of falling back to the paper's weights on the continuous model.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import control as ct
import numpy as np
import pytest

from muarc.cli import main
from muarc.design import analyze_controller
from muarc.design.analysis import loop_plants
from muarc.design.controller_file import read_loop_facts
from muarc.design.default_weights import sampled_design_plant, w_plane
from muarc.io import ModelFile, ModelFileError, load_model, save_model
from tests.stage_gallery import NOISE, physics

S = ct.tf("s")
FS = 1000.0
TUNED = {"kind": "frf_tuned", "computation_delay_samples": 1}


def _mass_stage():
    """A 2 kg mass, 5 N s/m, 100 us delay, lines 1 ... 400 Hz: physics.py's truth at 1 kHz."""
    st = physics().stages()["belt_drive"]
    return replace(st, name="mass", plant=ct.ss(1 / (2.0 * S**2 + 5.0 * S)), delay_s=1e-4,
                   sample_rate_hz=FS, first_mode_hz=math.nan, mass_kg=2.0,
                   f_lines_hz=np.geomspace(1.0, 400.0, 300))  # fmt: skip


def _model_file(st) -> ModelFile:
    """The stage in the form ``muarc identify`` writes (delay in the stage summary)."""
    nominal = ct.series(ct.ss(ct.tf(*ct.pade(st.delay_s, 2))), st.plant)
    data = {"identification": {"stage": {"delay_s": st.delay_s, "modes": []}},
            "plant": {"pade_order": 2}}  # fmt: skip
    return ModelFile("plant", st.name, {"nominal": nominal, "nominal_no_delay": st.plant},
                     data=data)  # fmt: skip


def _tuned_file(fc_hz: float = 25.0) -> ModelFile:
    """A lead-lag PI(D) w-plane prototype and its Tustin image, recorded as tune does."""
    wc = 2 * math.pi * fc_hz
    K = ct.ss(2.0 * wc**2 / 3 * (1 + 3 * S / wc) / (1 + S / (3 * wc)) * (1 + wc / 10 / S))
    design = {"structure": "frf_tune:pid", "sample_rate_hz": FS, "design_plant": dict(TUNED)}
    return ModelFile("controller", "K", {"K": K, "K_discrete": ct.c2d(K, 1 / FS, "tustin")},
                     data={"controller": {"u_max": math.inf}, "design": design})  # fmt: skip


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    wd = tmp_path_factory.mktemp("analyze_tuned")
    st = _mass_stage()
    save_model(wd / "model.json", _model_file(st))
    save_model(wd / "K.json", _tuned_file())
    return wd, st


def test_analyze_of_a_tuned_file_reports_the_sampled_loop(files, tmp_path, capsys):
    wd, st = files
    out = tmp_path / "an"
    assert main(["analyze", str(wd / "K.json"), str(wd / "model.json"), "--out", str(out),
                 "--quiet"]) == 0  # fmt: skip
    text = capsys.readouterr().out
    assert text.startswith("no weights recorded (tuned on measured FRFs): margins only; nominal")
    a = json.loads((out / "analysis.json").read_text())
    assert a["loop"]["loop"] == "sampled at 1000 Hz" and a["loop_facts"]["kind"] == "frf_tuned"
    assert a["structure"] == "none" and a["weight_bounds"] == {} and a["mu_rs"] == "nan"
    assert a["weights_source"].startswith("none recorded")
    true = physics().check_controller(st, load_model(wd / "K.json").system("K_discrete"))
    # the model is the truth up to the Pade of the 100 us delay (far below 1e-4 rad of phase
    # where |S - 1/2| peaks) and check_controller's grid of 40000 lines: agree to 1e-4 (they
    # differ by ~1e-9); the continuous-loop margin the analysis reported before is 0.876
    assert true["stable"] and a["loop"]["disk_margin"] == pytest.approx(
        true["disk_margin"], abs=1e-4
    )
    assert a["loop"]["crossover_hz"] == pytest.approx(true["crossover_hz"], rel=1e-3)
    report = (out / "report.md").read_text()
    assert "No weights were recorded" in report and "| mu_RS" not in report
    assert "(the loop muarc tune assumed on the measured FRFs)" in report
    assert not (out / "mu.png").exists() and (out / "loop.png").stat().st_size > 10_000


def test_loop_plants_of_a_tuned_file_is_its_sampled_w_plane_loop(files):
    wd, st = files
    mf = load_model(wd / "model.json")
    lp = loop_plants(mf, TUNED, sample_rate_hz=FS)
    Gd, _ = sampled_design_plant(st.plant, st.delay_s, FS, 1)
    assert lp.w_plane and lp.full is None and lp.sampled.dt == pytest.approx(1 / FS, rel=1e-15)
    w = np.geomspace(1.0, 3000.0, 50)
    for got, want in ((lp.sampled, Gd), (lp.G, w_plane(Gd))):
        g, h = (np.asarray(ct.frequency_response(x, w).complex).ravel() for x in (got, want))
        assert np.max(np.abs(g - h) / np.abs(h)) < 1e-12  # the same computation
    K = _tuned_file()
    a = analyze_controller(K.system("K"), lp.G, None, K_discrete=K.system("K_discrete"),
                           G_sampled=lp.sampled)  # fmt: skip
    assert a.report is None and math.isnan(a.mu_rs) and a.stable
    with pytest.raises(ModelFileError, match=r"^K\.json: a controller tuned on FRFs needs its "
                       r"sampling rate \(Hz\), found none$"):  # fmt: skip
        loop_plants(mf, TUNED, source="K.json")


@pytest.mark.parametrize(
    ("facts", "design", "message"),
    [
        ({"kind": "frf_tuned"}, {"sample_rate_hz": FS},
         "data.design.design_plant.computation_delay_samples must be an integer in [0, 100], "
         "found None"),
        ({"kind": "frf_tuned", "computation_delay_samples": True}, {"sample_rate_hz": FS},
         "computation_delay_samples must be an integer in [0, 100], found True"),
        (dict(TUNED), {}, "K.json: a tuned controller needs data.design.sample_rate_hz, "
         "found none"),
        ({"kind": "tuned"}, {"sample_rate_hz": FS},
         'data.design.design_plant must be an object with kind "w_plane" or "model" or '
         "\"frf_tuned\", found {'kind': 'tuned'}"),
    ],
)  # fmt: skip
def test_loop_facts_refused(facts, design, message):
    one = ct.ss([], [], [], [[1.0]])
    mf = ModelFile("controller", "K", {"K": one}, data={"design": {**design,
                   "design_plant": facts}}, path="K.json")  # fmt: skip
    with pytest.raises(ModelFileError) as info:
        read_loop_facts(mf)
    assert message in str(info.value)


# identify + tune + analyze + simulate + export through the CLI on a measured FRF; what it
# checks that the tests above cannot: tune's own file
def test_tune_identify_analyze_agree_with_the_true_plant(tmp_path, capsys):
    st = _mass_stage()
    frf = physics().write_frf_csv(st, tmp_path / "frf.csv", np.random.default_rng(3), NOISE)
    model, K = tmp_path / "model.json", tmp_path / "K.json"
    assert main(["identify", str(frf), "--out", str(model), "--quiet"]) == 0
    assert main(["tune", str(frf), "--out", str(K), "--sample-rate", "1000", "--structure",
                 "pid,lowpass", "--starts", "1", "--quiet"]) == 0  # fmt: skip
    kf = load_model(K)
    assert kf.data["design"]["design_plant"]["kind"] == "frf_tuned"
    assert read_loop_facts(kf)["computation_delay_samples"] == 1
    capsys.readouterr()
    assert main(["analyze", str(K), str(model), "--out", str(tmp_path / "an"), "--quiet",
                 "--no-figures"]) == 0  # fmt: skip
    a = json.loads((tmp_path / "an" / "analysis.json").read_text())
    true = physics().check_controller(st, kf.system("K_discrete"))
    print(f"disk margin: analyze {a['loop']['disk_margin']:.4f}, true sampled plant "
          f"{true['disk_margin']:.4f}, tune on the lines "
          f"{kf.data['design']['per_frf'][0]['disk_margin']:.4f}")  # fmt: skip
    # identify fits the noisy lines to about 1.5 % (0.6 deg): the disk margins agree to 0.02
    assert a["loop"]["disk_margin"] == pytest.approx(true["disk_margin"], abs=0.02)
    assert main(["simulate", str(K), "--model", str(model), "--quiet"]) == 0
    assert main(["export", str(K), "--c", str(tmp_path / "c"), "--quiet"]) == 0
