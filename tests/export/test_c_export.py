"""Exported C against the Python runtime over 1e5 samples of a recorded closed-loop run.

The controller is the paper's C1 (eq. 20 feedback, 9 states, a pole at 0.56 rad/s, and
the adaptive feedforward of section 5) at 5 kHz; the record is 20 s of the paper's
low-speed motion on the twin (100001 samples).  The generated sources are compiled with
``-std=c99 -pedantic -Wall -Wextra -Werror -ffp-contract=off``.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from scipy import signal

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
from muarc.sim import simulate
from muarc.studies.chen2013 import c1_controller, default_twin, paper_trajectory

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


def test_complete_controller_equals_the_recorded_run(setup):
    _, loaded, _, lib, rec = setup
    lib.reset(rec.yd[0])
    u = lib.ctrl_run(rec.y_meas, rec.yd, rec.vd, rec.ad)
    # against the simulator's controller over all 1e5 samples: that kernel runs the controller
    # in real Schur coordinates, another rounding (4.5e-12 measured, through the 0.56 rad/s pole)
    assert _rel(u, rec.u) <= 1e-10
    # against the Python runtime (LoopRuntime: DiscreteLTI + adaptive.ls_step) on 1e4 samples
    rt = loaded.runtime(y0=rec.yd[0])
    n = 10_000
    up = [
        rt.step(*x) for x in zip(rec.y_meas[:n], rec.yd[:n], rec.vd[:n], rec.ad[:n], strict=True)
    ]
    assert _rel(u[:n], up) <= 1e-12


@pytest.mark.slow
def test_complete_controller_equals_the_python_runtime_over_1e5_steps(setup):
    _, loaded, _, lib, rec = setup
    lib.reset(rec.yd[0])
    u = lib.ctrl_run(rec.y_meas, rec.yd, rec.vd, rec.ad)
    rt = loaded.runtime(y0=rec.yd[0])
    up = [rt.step(*x) for x in zip(rec.y_meas, rec.yd, rec.vd, rec.ad, strict=True)]
    err = _rel(u, up)
    print(f"complete controller, C double vs Python runtime, 1e5 steps: {err:.2e}")
    assert err <= 1e-12


def test_feedback_variants(setup):
    c, _, _, lib, rec = setup
    K = c.feedback
    w = rec.yd - rec.y_meas
    x = K.initial_state()
    ref = np.empty(w.size)
    for i, wi in enumerate(w):  # the Python runtime of the feedback (DiscreteLTI)
        ref[i] = K.output(x, wi)
        x = K.update(x, wi)
    lib.reset()
    assert _rel(lib.run("ss", w), ref) <= 1e-12
    # sections: the same DF2T as scipy.signal.sosfilt (identical operation order)
    from muarc.export import controller_sos

    sos = controller_sos(K)
    lib.reset()
    y_sos = lib.run("sos", w)
    assert _rel(y_sos, signal.sosfilt(sos, w)) <= 1e-12
    # another realisation of the same controller: agrees to the conditioning of the sections
    e_sos_ss = _rel(y_sos, ref)
    assert e_sos_ss <= 1e-6
    # float variants: measured against the double runtime (relative to max |u_fb|)
    lib.reset()
    e_ss_f = _rel(lib.run("ss_f", w).astype(float), ref)
    lib.reset()
    e_sos_f = _rel(lib.run("sos_f", w).astype(float), ref)
    print(f"1e5 steps: sos/ss double {e_sos_ss:.2e}; float ss {e_ss_f:.2e}, sos {e_sos_f:.2e}")
    # measured on this run: 1.6e-4 (ss) and 9e-5 (sos); the bound leaves a factor ~5, and the
    # lower bound shows the variants really run in single precision
    assert 1e-8 < e_ss_f <= 1e-3 and 1e-8 < e_sos_f <= 1e-3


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
