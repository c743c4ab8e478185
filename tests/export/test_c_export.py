"""Exported C against the Python runtime and the state-space recursion of the controller.

Recorded run: the controller is the paper's C1 (eq. 20 feedback, 9 states, a pole at
0.56 rad/s, and the adaptive feedforward of section 5) at 5 kHz; the record is 20 s of the paper's
low-speed motion on the twin (100001 samples).  The generated sources are compiled with
``-std=c99 -pedantic -Wall -Wextra -Werror -ffp-contract=off``.  Controllers from
physics-like specifications (:mod:`tests.export.motion_controllers`): every variant over
1e4 samples of the export check signal against the float64 state-space recursion.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from muarc.controllers.runtime import LoopRuntime
from muarc.design.controller_file import LoadedController
from muarc.design.feedforward import Feedforward
from muarc.export import (
    CompiledController,
    ExportError,
    coefficient_files,
    compile_shared,
    controller_c_files,
    find_compiler,
)
from muarc.export.selfcheck import (
    DOUBLE_TOL,
    FLOAT_TOL,
    check_signal,
    check_variants,
    compile_and_check,
    reference_output,
    twin_output,
)
from muarc.sim import simulate
from muarc.studies.chen2013 import c1_controller, default_twin, paper_trajectory
from tests.export.motion_controllers import dense, lead_lag_notches, pid_notch_lowpass

pytestmark = pytest.mark.skipif(
    find_compiler() is None, reason="no C compiler (cc/gcc/clang or $CC): cannot build the code"
)

P = "muarc_K"


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    c = c1_controller()
    loaded = LoadedController(
        None, c.feedback, Feedforward(c.estimator, c.beta, True), 50.0, {}, "C1"
    )
    d = tmp_path_factory.mktemp("c")
    files = controller_c_files(loaded, P)
    for k, v in files.items():
        (d / k).write_text(v)
    lib = CompiledController(compile_shared(sorted(d.glob("*.c")), d / "lib.so"), P)
    rec = simulate(c, paper_trajectory("low"), twin=default_twin())
    assert rec.u.size == 100001
    return c, loaded, files, lib, rec


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def test_code_is_self_contained(setup):
    files = setup[2]
    for name, text in files.items():
        includes = re.findall(r"#include\s+(\S+)", text)
        assert set(includes) <= {"<math.h>", f'"{P}.h"'}, (name, includes)
        for bad in ("malloc", "calloc", "realloc", "free(", "printf", "static double s_"):
            assert bad not in text, (name, bad)
        # no mutable file-scope data: every file-scope 'static' is const or a function
        for line in text.splitlines():
            if line.startswith("static ") and "(" not in line:
                assert line.startswith("static const"), (name, line)


# two back-and-forth cycles of the recorded motion (8 s): the rounding difference the
# 0.56 rad/s pole accumulates (its memory is 1 / (1 - p) ~ 9e3 samples) has reached its
# level on the first return move and does not grow from cycle to cycle, and the estimator's
# box projection acts in the first move only
N_TWO_CYCLES = 40_000


@pytest.fixture(scope="module")
def python_run(setup):
    """The Python runtime (LoopRuntime: DiscreteLTI + adaptive.ls_step) on the recorded
    measurements, the first ``N_TWO_CYCLES`` samples (both tests below read its prefixes)."""
    _, loaded, _, _, rec = setup
    rt = loaded.runtime(y0=rec.yd[0])
    n = N_TWO_CYCLES
    return np.array(
        [rt.step(*x) for x in zip(rec.y_meas[:n], rec.yd[:n], rec.vd[:n], rec.ad[:n], strict=True)]
    )


def test_complete_controller_equals_the_recorded_run(setup, python_run):
    _, _, _, lib, rec = setup
    lib.reset(rec.yd[0])
    u = lib.ctrl_run(rec.y_meas, rec.yd, rec.vd, rec.ad)
    # against the simulator's controller over all 1e5 samples: that kernel runs the controller
    # in real Schur coordinates, another rounding (4.5e-12 measured, through the 0.56 rad/s pole)
    assert _rel(u, rec.u) <= 1e-10
    # against the Python runtime on 1e4 samples
    n = 10_000
    assert _rel(u[:n], python_run[:n]) <= 1e-12


# a rounding difference that the 0.56 rad/s pole accumulates over several seconds, which the
# 1e4 steps above do not reach
@pytest.mark.slow
def test_complete_controller_equals_the_python_runtime_over_two_cycles(setup, python_run):
    _, _, _, lib, rec = setup
    n = N_TWO_CYCLES
    lib.reset(rec.yd[0])
    u = lib.ctrl_run(rec.y_meas[:n], rec.yd[:n], rec.vd[:n], rec.ad[:n])
    err = _rel(u, python_run)
    print(f"complete controller, C double vs Python runtime, {n} steps: {err:.2e}")
    assert err <= 1e-12


def test_feedback_variants(setup):
    c, _, _, lib, rec = setup
    K = c.feedback
    w = rec.yd - rec.y_meas
    ref = reference_output(K, w)  # the Python runtime of the feedback (DiscreteLTI)
    lib.reset()
    assert _rel(lib.run("ss", w), ref) <= 1e-12
    # sections: the C runs exactly the recursion of the numpy twin (same operations, no FMA)
    lib.reset()
    y_sos = lib.run("sos", w)
    np.testing.assert_array_equal(y_sos, twin_output(K, "sos", w))
    # another realisation of the same controller, over 1e5 samples of the recorded run:
    # both round at eps = 2.2e-16 per operation, amplified by the 0.56 rad/s pole
    # (1 / (1 - p) ~ 1.8e4 samples): a few 1e-12
    e_sos_ss = _rel(y_sos, ref)
    assert e_sos_ss <= 1e-9
    # float variants: measured against the double runtime (relative to max |u_fb|)
    lib.reset()
    e_ss_f = _rel(lib.run("ss_f", w).astype(float), ref)
    lib.reset()
    e_sos_f = _rel(lib.run("sos_f", w).astype(float), ref)
    print(f"1e5 steps: sos/ss double {e_sos_ss:.2e}; float ss {e_ss_f:.2e}, sos {e_sos_f:.2e}")
    # the lower bound shows the variants really run in single precision (eps = 6e-8)
    assert 1e-8 < e_sos_f <= FLOAT_TOL
    assert 1e-8 < e_ss_f


def test_coefficient_files(setup):
    c, loaded, _, _, _ = setup
    blobs = coefficient_files(loaded, P)
    d = json.loads(blobs[f"{P}_coefficients.json"])
    np.testing.assert_array_equal(np.array(d["A"]), c.feedback.A)
    assert d["Ts"] == c.feedback.Ts and d["feedforward"]["beta"] == c.beta
    import io

    z = np.load(io.BytesIO(blobs[f"{P}_coefficients.npz"]))
    np.testing.assert_array_equal(z["B"], c.feedback.B)
    np.testing.assert_array_equal(z["ff_theta_min"], c.estimator.theta_min)


def test_feedback_only_controller_with_limit(tmp_path):
    from muarc.controllers import DiscreteLTI

    K = DiscreteLTI(A=[[0.9, 0.1], [0.0, 0.5]], B=[1.0, 0.5], C=[2.0, -1.0], D=3.0, Ts=1e-3)
    loaded = LoadedController(None, K, None, 0.5, {}, "K")
    for k, v in controller_c_files(loaded, "fb").items():
        (tmp_path / k).write_text(v)
    lib = CompiledController(compile_shared(sorted(tmp_path.glob("*.c")), tmp_path / "l.so"), "fb")
    rt = LoopRuntime(K, u_max=0.5)
    ym = 1e-3 * np.sin(np.arange(500) / 7.0)
    z = np.zeros(500)
    np.testing.assert_allclose(
        lib.ctrl_run(ym, z, z, z), [rt.step(y, 0.0, 0.0, 0.0) for y in ym], rtol=0, atol=1e-15
    )


def test_bad_prefix():
    with pytest.raises(ExportError, match="prefix must be a C identifier"):
        controller_c_files(None, "9lives")


# ---- controllers from physics-like specifications (not the paper's) ------------------------

PHYSICS = {
    "pid_notch_lowpass": pid_notch_lowpass,
    "lead_lag_notches": lead_lag_notches,
    "pid_notch_lowpass_dense": lambda: dense(pid_notch_lowpass()),
}


@pytest.fixture(scope="module", params=sorted(PHYSICS))
def physics(request, tmp_path_factory):
    K = PHYSICS[request.param]()
    d = tmp_path_factory.mktemp(request.param)
    c = LoadedController(None, K, None, float("inf"), {}, K.name)
    for k, v in controller_c_files(c, "pk").items():
        (d / k).write_text(v)
    return K, CompiledController(compile_shared(sorted(d.glob("*.c")), d / "lib.so"), "pk")


@pytest.fixture(scope="module")
def physics_ref(physics):
    """The export check signal and the float64 state-space recursion's answer to it."""
    K, _ = physics
    w = check_signal()  # 1e4 samples: multisine + pulse, 1 um peak
    return w, reference_output(K, w)


def test_double_variants_equal_the_state_space_recursion(physics, physics_ref):
    K, lib = physics
    w, ref = physics_ref
    errs = {}
    for v in ("ss", "sos", "ss_f", "sos_f"):
        lib.reset()
        errs[v] = _rel(lib.run(v, w).astype(float), ref)
    print(K.name, K.n_states, "states:", ", ".join(f"{k} {e:.1e}" for k, e in errs.items()))
    # rounding argument: the reference and each variant round at eps = 2.2e-16 per
    # operation (~40 per sample), accumulated by the slowest pole over the run (1 / (1 - p)
    # = 3e5 samples for the 0.01 rad/s pole, but only 1e4 samples are run): ~1e-16 * 40 *
    # 1e4 = 4e-11 for the cascades (measured 1e-13 ... 7e-12); a full basis adds the
    # cancellation inside A x (measured 1e-11 here; 3e-10 for the 13-state controller in a
    # full basis, whose float64 recursion is itself 1e-10 from the long-double one)
    assert errs["ss"] <= DOUBLE_TOL and errs["sos"] <= DOUBLE_TOL
    # float: the sections hold each pole's offset from z = 1 to float precision
    # (measured 7e-7 ... 2e-6); the lower bound shows they really run in float
    assert 1e-8 < errs["sos_f"] <= FLOAT_TOL
    # float state space: the entries of A (or A - I) rounded to float move the poles near
    # z = 1 by a large part of their distance to 1 in these bases (measured 9e-4 ... 4e-2)
    assert errs["ss_f"] > 1e-8


def test_sections_beat_polynomial_roots(physics, physics_ref):
    # the former sections (scipy ss2zpk -> zpk2sos: roots of the expanded polynomials)
    # against the new ones, over the same signal
    K, lib = physics
    from scipy import signal

    w, ref = physics_ref
    n = K.n_states
    z, p, k = signal.ss2zpk(K.A, K.B.reshape(n, 1), K.C.reshape(1, n), [[K.D]])
    old = signal.sosfilt(signal.zpk2sos(z[np.isfinite(z)], p, k, pairing="nearest"), w)
    lib.reset()
    new = _rel(lib.run("sos", w), ref)
    assert new <= DOUBLE_TOL < _rel(old, ref)


def test_export_self_check_compiled(physics):
    K, _ = physics
    c = LoadedController(None, K, None, float("inf"), {}, K.name)
    chk = compile_and_check(K, controller_c_files(c, "pk"), "pk")
    assert chk.compiled and "compiled with" in chk.note
    got = {v.variant: v for v in chk.variants}
    assert got["ss"].usable and got["sos"].usable and got["sos_f"].usable
    assert got["sos"].error <= DOUBLE_TOL and got["sos"].tolerance == DOUBLE_TOL
    assert got["sos_f"].tolerance == FLOAT_TOL
    # the numpy twin of the C recursion gives the same numbers (double: identical arithmetic)
    twin = check_variants(K)
    assert {v.variant: v.error for v in twin.variants}["sos"] == got["sos"].error


def _controller_file(tmp_path, K):
    from muarc.io import ModelFile, save_model

    mf = ModelFile(kind="controller", name=K.name, systems={"K_discrete": K.to_statespace()},
                   data={"controller": {"u_max": "inf"}})  # fmt: skip
    return save_model(tmp_path / "K.json", mf)


def test_cli_export_writes_the_measured_errors(tmp_path, capsys):
    from muarc.cli import main

    K = lead_lag_notches()
    out = tmp_path / "c"
    assert main(["export", str(_controller_file(tmp_path, K)), "--c", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    readme = (out / "README.txt").read_text()
    assert "Self-check at export (compiled with" in readme and "10000 samples" in readme
    lines = {ln.split()[0]: ln for ln in readme.splitlines() if ln.startswith("  s")}
    assert set(lines) == {"ss", "ss_f", "sos", "sos_f"}
    for v in ("ss", "sos", "sos_f"):
        assert lines[v].endswith(" ok")
    # the float state space of this controller does not reproduce it: marked, with its number
    assert lines["ss_f"].endswith("UNUSABLE")
    e = float(lines["ss_f"].split("error")[1].split()[0])
    assert e > FLOAT_TOL
    warning = f"muarc_K_ss_f.c (state space, float) is UNUSABLE: error {e:.2e} > tolerance 1e-04"
    assert warning in err
    first = (out / "muarc_K_ss_f.c").read_text().splitlines()[0]
    assert first.startswith(f"/* UNUSABLE: error {e:.2e} relative to max |u| > tolerance 1e-04")
    assert "Most accurate float variant here: sos_f" in readme
    # the coefficient files carry the sections that run, and their z-domain form
    d = json.loads((out / "muarc_K_coefficients.json").read_text())
    assert np.array(d["sos"]).shape[1] == 5 and np.array(d["sos_z"]).shape[1] == 6
