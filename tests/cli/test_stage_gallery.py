"""Acceptance: four stages unlike the paper's, from a measured FRF to compiled C, defaults only.

For each stage of ``examples/stages/physics.py`` (physics, not muarc models) the
FRF is written with 1.5 % noise; then only the CLI verbs run, with defaults and
the stage's sample rate: ``identify`` -> ``design`` -> ``simulate --model`` ->
``export``.  The controller that runs (``systems.K_discrete`` of K.json) is
judged on the TRUE plant, sampled with a zero-order hold, its delay and one
sample of computation: stable, disk margin >= 0.5 and an |S| bandwidth at least
that of the best PID swept over its crossover on the same plant.  The identified
first mode and mass are checked against the physics, and the export's own
self-check of its double-precision C against K_discrete.
"""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from muarc.cli import main
from muarc.io import load_model
from tests.stage_gallery import PID_BANDWIDTH_HZ, designed, physics

# 10-20 s of CPU a stage (identification's structure search and the rho search of the design,
# built once per session and shared with the identify and analyze tests);
# what it checks that the unit tests cannot: the four verbs chained on files, defaults only,
# judged on the true plant
pytestmark = pytest.mark.slow


def _run(*argv: str) -> None:
    assert main(list(argv)) == 0, f"muarc {' '.join(argv)} failed"


# one xdist work unit per stage (tests/conftest.py): the stages run on both workers
STAGES = [pytest.param(n, marks=pytest.mark.xdist_group(f"stage_gallery_{n}"))
          for n in sorted(PID_BANDWIDTH_HZ)]  # fmt: skip


@pytest.fixture(scope="module", params=STAGES)
def chain(request, tmp_path_factory):
    # identify and design: the session's shared run of the stage (tests/stage_gallery.py), the
    # same defaults-only CLI calls, also read by the identify and analyze tests
    st = physics().stages()[request.param]
    shared = designed(tmp_path_factory, st.name)
    d = tmp_path_factory.mktemp(st.name)
    for f in ("model.json", "K.json"):
        shutil.copy2(shared / f, d / f)
    # the test reads metrics.json only (figures: tests/cli/test_simulate_model.py)
    _run("simulate", str(d / "K.json"), "--model", str(d / "model.json"), "--out",
         str(d / "sim"), "--quiet", "--no-figures")  # fmt: skip
    _run("export", str(d / "K.json"), "--c", str(d / "c"), "--quiet")
    return st, d


def test_identified_first_mode_and_mass(chain):
    st, d = chain
    plant = load_model(d / "model.json", kind="plant").data["plant"]
    assert plant["first_mode_hz"] == pytest.approx(st.first_mode_hz, rel=0.03)
    assert plant["mass_kg"] == pytest.approx(st.mass_kg, rel=0.05)


def test_controller_on_the_true_sampled_plant(chain):
    st, d = chain
    Kd = load_model(d / "K.json", kind="controller").system("K_discrete")
    assert Kd.dt == pytest.approx(1.0 / st.sample_rate_hz, rel=1e-12)
    r = physics().check_controller(st, Kd)
    print(f"{st.name}: |S| bandwidth {r['s_bandwidth_hz']:.4g} Hz (PID "
          f"{PID_BANDWIDTH_HZ[st.name]} Hz), disk margin {r['disk_margin']:.3f}, crossover "
          f"{r['crossover_hz']:.4g} Hz, {Kd.nstates} states")  # fmt: skip
    assert r["stable"]
    assert r["disk_margin"] >= 0.5
    assert r["s_bandwidth_hz"] >= PID_BANDWIDTH_HZ[st.name]


def test_simulation_on_the_model_settles(chain):
    _, d = chain
    m = json.loads((d / "sim" / "metrics.json").read_text())
    # the loop settled (simulate exits 1 otherwise): the final error is a small part of the peak
    assert np.isfinite(m["eM"]) and m["eS"] < m["eM"]


def test_exported_double_variants_equal_k_discrete(chain):
    _, d = chain
    text = (d / "c" / "README.txt").read_text()
    for variant in ("ss", "sos"):
        m = re.search(rf"^\s*{variant}\s.*?error\s+([0-9.e+-]+)", text, re.MULTILINE)
        assert m, f"no self-check line for {variant} in the export README:\n{text}"
        assert float(m.group(1)) <= 1e-9
