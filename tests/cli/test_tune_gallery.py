"""Acceptance of ``muarc tune``: the stage gallery tuned on its measured FRFs, defaults only.

For each stage of ``examples/stages/physics.py`` the FRF is written with 1.5 % noise
(as in tests/cli/test_stage_gallery.py); ``muarc tune FRF --sample-rate FS`` runs with
its defaults and the controller that runs (``systems.K_discrete``) is judged on the
TRUE plant, sampled with a zero-order hold, its delay and one sample of computation:
stable, disk margin >= 0.5 and an |S| bandwidth of at least 1.5 times that of the
best PID swept over its crossover.  A belt drive with an 8 % heavier carriage and a
5 % stiffer belt, as a second FRF file, must meet the margin in both loops.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import control as ct
import numpy as np
import pytest

from muarc.cli import main
from muarc.io import load_model
from tests.stage_gallery import NOISE, PID_BANDWIDTH_HZ, physics

# 2-4 s of CPU a stage (multi-start SLSQP on ~2400 points per FRF), about 25 s of CPU in
# all with the start-up; what it checks that tests/design/test_frf_tune.py cannot: the
# defaults on four stages of unlike physics, judged on the true sampled plant, not on the lines
pytestmark = pytest.mark.slow


def _tune(d, frfs, fs) -> dict:
    argv = ["tune", *map(str, frfs), "--out", str(d / "K.json"), "--sample-rate", f"{fs:g}",
            "--quiet"]  # fmt: skip
    assert main(argv) == 0, f"muarc {' '.join(argv)} failed"
    return load_model(d / "K.json", kind="controller")


# one xdist work unit per stage (tests/conftest.py): the stages run on both workers
STAGES = [pytest.param(n, marks=pytest.mark.xdist_group(f"tune_gallery_{n}"))
          for n in sorted(PID_BANDWIDTH_HZ)]  # fmt: skip


@pytest.fixture(scope="module", params=STAGES)
def tuned(request, tmp_path_factory):
    ph = physics()
    st = ph.stages()[request.param]
    d = tmp_path_factory.mktemp(st.name)
    ph.write_frf_csv(st, d / "frf.csv", np.random.default_rng(7), noise=NOISE)
    return st, _tune(d, [d / "frf.csv"], st.sample_rate_hz)


def test_tuned_controller_on_the_true_sampled_plant(tuned):
    st, mf = tuned
    Kd = mf.system("K_discrete")
    assert Kd.dt == pytest.approx(1.0 / st.sample_rate_hz, rel=1e-12)
    r = physics().check_controller(st, Kd)
    rec = mf.data["design"]["per_frf"][0]
    ratio = r["s_bandwidth_hz"] / PID_BANDWIDTH_HZ[st.name]
    print(f"{st.name}: |S| bandwidth {r['s_bandwidth_hz']:.4g} Hz ({ratio:.2f} x PID "
          f"{PID_BANDWIDTH_HZ[st.name]} Hz), disk margin {r['disk_margin']:.3f} (lines "
          f"{rec['disk_margin']:.3f}), crossover {r['crossover_hz']:.4g} Hz, "
          f"{Kd.nstates} states")  # fmt: skip
    assert r["stable"]
    assert r["disk_margin"] >= 0.5
    assert r["s_bandwidth_hz"] >= 1.5 * PID_BANDWIDTH_HZ[st.name]
    # the record says what was tuned and certified, on the lines
    assert mf.data["design"]["structure"].startswith("frf_tune:")
    assert rec["nyquist"]["stable"] and rec["disk_margin"] >= 0.5


def _belt_variant(st, carriage=1.08, belt=1.05):
    """The belt drive of physics.py with a heavier carriage and a stiffer belt."""
    m1, m2, kb, cb, b1 = 0.8, 2.5 * carriage, 4.0e5 * belt, 30.0, 5.0
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-kb / m1, -(cb + b1) / m1, kb / m1, cb / m1],
                  [0.0, 0.0, 0.0, 1.0], [kb / m2, cb / m2, -kb / m2, -cb / m2]])  # fmt: skip
    P = ct.ss(A, [[0.0], [1.0 / m1], [0.0], [0.0]], [[1.0, 0.0, 0.0, 0.0]], [[0.0]])
    wr = math.sqrt(kb * (1.0 / m1 + 1.0 / m2))
    return replace(st, name="belt_variant", plant=P, first_mode_hz=wr / (2 * math.pi),
                   mass_kg=m1 + m2)  # fmt: skip


def test_two_belt_drives_both_meet_the_margin(tmp_path):
    ph = physics()
    st = ph.stages()["belt_drive"]
    var = _belt_variant(st)
    rng = np.random.default_rng(11)
    a = ph.write_frf_csv(st, tmp_path / "belt.csv", rng, noise=NOISE)
    b = ph.write_frf_csv(var, tmp_path / "belt_heavy.csv", rng, noise=NOISE)
    mf = _tune(tmp_path, [a, b], st.sample_rate_hz)
    Kd = mf.system("K_discrete")
    per = mf.data["design"]["per_frf"]
    assert len(per) == 2 and all(p["disk_margin"] >= 0.5 and p["nyquist"]["stable"] for p in per)
    for stage in (st, var):
        r = ph.check_controller(stage, Kd)
        print(f"{stage.name}: |S| bandwidth {r['s_bandwidth_hz']:.4g} Hz, disk margin "
              f"{r['disk_margin']:.3f}")  # fmt: skip
        assert r["stable"] and r["disk_margin"] >= 0.5
    assert json.loads((tmp_path / "K.json").read_text())["kind"] == "controller"
