"""The study's campaign case ``paper`` and its shipped campaigns."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from muarc.metrics import tracking_metrics
from muarc.plant.twin import DigitalTwin
from muarc.sim.loop import SimulationDivergedError
from muarc.studies.chen2013 import run_paper_case
from muarc.studies.chen2013.campaigns import paper_case as camp
from muarc.studies.chen2013.twin import TWIN_PARAMETERS

_SHORT = {"speed": "high", "duration": 1.0, "final_window": 0.5, "start_dwell": 0.1}


@pytest.mark.parametrize("controller", ["C1", "C2"])
def test_paper_case_equals_a_direct_run(controller):
    s = {**camp.PAPER_CASE.settings, **_SHORT, "controller": controller, "load_mass": 0.15}
    got = camp.run_paper(camp.prepare_paper(s, None), {"load_mass": 0.15}, seed=4)
    twin = DigitalTwin(dataclasses.replace(TWIN_PARAMETERS, load_mass=0.15))
    res = run_paper_case(controller, "high", twin=twin, duration=1.0, start_dwell=0.1)
    want = tracking_metrics(res, final_window=0.5)
    assert got == {k: want[k] for k in camp.METRICS}


def test_divergence_is_the_case_outcome():
    s = {**camp.PAPER_CASE.settings, **_SHORT, "controller": "C2", "e_max": 1e-7}
    with pytest.raises(SimulationDivergedError):
        camp.run_paper(s, {}, 0)
    assert camp.PAPER_CASE.diverged == (SimulationDivergedError,)


def test_check_lists_trajectory_input_and_twin_problems():
    s = {**camp.PAPER_CASE.settings, "amax": 100.0, "final_window": 30.0, "split": 2.0}
    problems = camp.check_paper(s)
    assert len(problems) == 3
    assert "more than u_max = 50" in problems[0] and "final_window must be in" in problems[1]
    assert "TwinParameters.split must be in [0, 1], got 2.0" in problems[2]


def test_noise_uses_its_own_stream_of_the_run_seed():
    s = {**camp.PAPER_CASE.settings, **_SHORT, "controller": "C2", "noise_std": 2e-7}
    a, b, c = (camp.run_paper(s, {}, seed) for seed in (1, 1, 2))
    assert a == b and a["eM"] != c["eM"]


@pytest.mark.slow  # the --quick identification and mu design (~20 s)
def test_synthesised_controller_is_designed_once_and_cached(tmp_path, monkeypatch):
    from muarc.studies.chen2013.campaigns import synthesis

    s = {**camp.PAPER_CASE.settings, **_SHORT, "K": "synthesised-quick"}
    p = camp.prepare_paper(s, tmp_path)
    assert (tmp_path / "K_synthesised_quick.npz").is_file()
    assert (tmp_path / "K_synthesised_quick.json").is_file()
    camp._discretised.cache_clear()
    monkeypatch.setattr(synthesis, "_design", lambda quick: pytest.fail("designed again"))
    again = camp.prepare_paper(s, tmp_path)
    np.testing.assert_array_equal(p["K"].A, again["K"].A)
    m = camp.run_paper(p, {}, 0)
    assert np.isfinite(m["eM"]) and m["eM"] < 1e-3
