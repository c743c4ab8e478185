"""Acceptance: a user's stage from measured data to a compiled controller, CLI verbs only.

The twin's measured FRF (``freq_hz,re,im``, no variances: the external contract)
and a tracking record are written to files; then only ``muarc identify``,
``design``, ``analyze``, ``export`` and ``simulate`` run, from the data folder with
the relative paths a user types.  They run in-process through :func:`muarc.cli.main`,
the function the console script and ``python -m muarc.cli`` call, so the outputs are
those of the command; what only a separate process shows (its exit status and one-line
stderr, its imports, its signals) is checked by ``test_own_stage_cli.py``,
``test_startup_imports.py`` and the signal tests.  The exported C is compiled with the
system compiler, loaded with ctypes and run in closed loop with the twin; its tracking
metrics must be within 1 % of the same run with the Python runtime of the controller
file (``muarc simulate --runtime python``).
"""

from __future__ import annotations

import contextlib
import io
import json

import numpy as np
import pytest

from muarc.cli import main
from muarc.export import CompiledController, compile_shared, find_compiler
from muarc.io import write_frf, write_time_record
from tests.own_stage_data import frf_without_variance, twin_data

# the whole chain from measured data to a compiled controller on the twin (five verbs, with
# the identify and analyze figures, and two 4 s loops): no faster test covers it end to end
pytestmark = pytest.mark.slow

DURATION = 4.0  # s of the paper's low-speed motion (two moves)


def _muarc(*args: str) -> None:
    """``muarc ARGS`` in-process (a module fixture: no capsys); exit 0, no traceback."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    assert rc == 0, f"muarc {' '.join(args)} failed:\n{err.getvalue()}"
    assert "Traceback" not in err.getvalue()


@pytest.fixture(scope="module")
def user_run(tmp_path_factory):
    d = twin_data()
    wd = tmp_path_factory.mktemp("own_stage")
    write_frf(wd / "frf.csv", frf_without_variance(d))
    write_time_record(wd / "track.npz", d.tracking)
    assert (wd / "frf.csv").read_text().splitlines()[1] == "freq_hz,re,im"
    with contextlib.chdir(wd):
        _muarc("identify", "frf.csv", "--record", "track.npz", "--out", "model.json",
               "--figures", "fit")  # fmt: skip
        # the paper's weights on the paper's stage (the defaults derive mixsyn weights instead)
        _muarc("design", "model.json", "--out", "K.json", "--quick", "--weights", "paper",
               "--sample-rate", "5000")  # fmt: skip
        _muarc("analyze", "K.json", "model.json", "--out", "report")
        _muarc("export", "K.json", "--c", "c_out")
        # the tests read its metrics.json only, not its tracking figure
        _muarc("simulate", "K.json", "--twin", "--runtime", "python", "--duration",
               str(DURATION), "--out", "sim_python", "--no-figures")  # fmt: skip
    return wd


def test_identify_design_analyze_outputs(user_run):
    wd = user_run
    model = json.loads((wd / "model.json").read_text())
    ident = model["data"]["identification"]
    # the twin's fundamental mode (paper eq. 7: anti-resonance 285.5, resonance 467.5 rad/s)
    mode = ident["stage"]["modes"][0]
    assert mode["omega_ar_rad_s"] == pytest.approx(285.5, rel=0.01)
    assert mode["omega_r_rad_s"] == pytest.approx(467.5, rel=0.01)
    assert ident["fit_percent"] > 95.0
    # time-domain LS of eq. 1 on the twin (M = 0.61, B = 0.23, Af = 0.15, Fdis = 0.1)
    td = model["data"]["time_domain"]
    assert (td["M"], td["B"], td["Af"]) == pytest.approx((0.61, 0.23, 0.15), rel=0.02)
    assert td["beta_s_per_m"] == pytest.approx(80.47, rel=0.02)
    assert {"nominal", "full", "high", "wunc", "variant_large_motion"} <= set(model["systems"])
    for f in ("fit_frf.png", "weight.png", "time_domain.png"):
        assert (wd / "fit" / f).stat().st_size > 10_000
    K = json.loads((wd / "K.json").read_text())
    des = K["data"]["design"]
    assert des["rs_margin"] >= 1.13 and des["order"] <= 9
    assert des["stable_nominal"] and des["stable_full"] and des["stable_sampled"]
    assert K["data"]["feedforward"]["adaptive"] is True
    an = json.loads((wd / "report" / "analysis.json").read_text())
    assert an["rs_margin"] == pytest.approx(des["rs_margin"], rel=1e-3)
    assert an["margins_nominal"]["phase_margin_deg"] > 30.0
    assert all((wd / "report" / f).exists() for f in ("report.md", "mu.png", "loop.png"))


def test_compiled_controller_tracks_like_python(user_run):
    cc_path = find_compiler()
    if cc_path is None:
        pytest.skip("no C compiler (cc/gcc/clang or $CC) on this machine")
    from muarc.metrics import tracking_metrics
    from muarc.sim.stepwise import run_closed_loop
    from muarc.studies.chen2013 import default_twin, paper_trajectory

    wd = user_run
    srcs = sorted((wd / "c_out").glob("*.c"))
    assert srcs and (wd / "c_out" / "muarc_K.h").exists()
    lib = compile_shared(srcs, wd / "libmuarc_K.so")
    ctrl = CompiledController(lib, "muarc_K")
    traj = paper_trajectory("low", duration=DURATION)
    ctrl.reset(float(traj.evaluate(np.zeros(1))[0][0]))
    res = run_closed_loop(ctrl.ctrl_step, traj, twin=default_twin(), Ts=2e-4)
    m_c = tracking_metrics(res, final_window=DURATION / 2)
    m_py = json.loads((wd / "sim_python" / "metrics.json").read_text())
    for k in ("eM", "eF", "L2e", "L2u"):
        assert m_c[k] == pytest.approx(m_py[k], rel=0.01), k
    # a sub-100 um tracking error at 0.4 m/s (the paper's Table 1: eM = 67.9 um for C1)
    assert m_c["eM"] < 100e-6
