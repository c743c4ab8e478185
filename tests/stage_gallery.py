"""The stage gallery (``examples/stages/physics.py``) as test data: physics, not muarc models.

Shared by the identification, design, simulation and CLI tests.
"""

from __future__ import annotations

import importlib
import shutil
import sys
from functools import cache
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
NOISE = 0.015  # multiplicative complex noise, rms (1.5 %)

#: |S| (-3 dB) bandwidth (Hz) of the best PID of ``physics.pid_reference`` (stable, disk
#: margin >= 0.5) on each stage; recomputed by the slow test in tests/design/test_stage_defaults.py
PID_BANDWIDTH_HZ = {"belt_drive": 5.873, "flexure_voice_coil": 65.75, "gantry": 5.438,
                    "multimode": 15.97}  # fmt: skip

#: per stage: first-mode kind of every mode, spring to ground
KINDS = {
    "belt_drive": ((True,), False),
    "flexure_voice_coil": ((True, False), True),
    "gantry": ((False, True), False),
    "multimode": ((True, True), False),
}


@cache
def physics():
    """The gallery module (imported from ``examples/stages``)."""
    path = str(REPO / "examples" / "stages")
    if path not in sys.path:
        sys.path.insert(0, path)
    return importlib.import_module("physics")


def measured(name: str, seed: int = 21):
    """``(stage, omega rad/s, H)``: the stage's measured FRF with 1.5 % noise, seeded."""
    ph = physics()
    st = ph.stages()[name]
    f, H = ph.measured_frf(st, np.random.default_rng(seed), noise=NOISE)
    return st, 2.0 * np.pi * f, H


def identified(tmp_path_factory, name: str) -> Path:
    """The stage's FRF (``frf.csv``, 1.5 % noise, seed 7) and ``muarc identify`` of it with the
    defaults (``model.json``; its stdout ``identify.txt``): built once per test session and
    shared by the CLI tests (read-only: tests write next to it, never into it)."""
    from tests.session_artefacts import run_cli, shared_folder

    def build(d: Path) -> None:
        ph = physics()
        ph.write_frf_csv(ph.stages()[name], d / "frf.csv", np.random.default_rng(7), noise=NOISE)
        run_cli(["identify", str(d / "frf.csv"), "--out", str(d / "model.json"), "--quiet"],
                d / "identify.txt")  # fmt: skip

    return shared_folder(tmp_path_factory, f"stage_{name}_identified", build)


def designed(tmp_path_factory, name: str) -> Path:
    """:func:`identified` plus ``muarc design`` of its model with the defaults and the stage's
    sample rate (``K.json``; its stdout ``design.txt``), once per test session."""
    from tests.session_artefacts import run_cli, shared_folder

    src = identified(tmp_path_factory, name)

    def build(d: Path) -> None:
        fs = f"{physics().stages()[name].sample_rate_hz:g}"
        for f in ("frf.csv", "model.json", "identify.txt"):
            shutil.copy2(src / f, d / f)
        run_cli(["design", str(d / "model.json"), "--out", str(d / "K.json"), "--sample-rate",
                 fs, "--quiet"], d / "design.txt")  # fmt: skip

    return shared_folder(tmp_path_factory, f"stage_{name}_designed", build)
