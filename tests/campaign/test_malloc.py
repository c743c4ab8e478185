"""tune_malloc: a serial campaign's process reuses its pages run after run."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's mallopt")

# in a fresh process: tune_malloc, then the page faults of a run-sized churn
_CHURN = """
from muarc.campaign.executors import tune_malloc
print(tune_malloc())
from tests.campaign.helpers import churn_faults
print(churn_faults())
"""
_ROOT = Path(__file__).resolve().parents[2]  # where ``tests`` imports from


def _churn(env: dict[str, str]) -> tuple[str, float]:
    base = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    run = subprocess.run([sys.executable, "-c", _CHURN], env={**base, **env}, cwd=_ROOT,
                         check=True, capture_output=True, text=True, timeout=120)  # fmt: skip
    did, faults = run.stdout.split()
    return did, float(faults)


def test_tuned_process_reuses_its_pages():
    did, faults = _churn({})
    assert did == "True"
    assert faults < 100, faults  # about 3,500 a round with glibc's adaptive thresholds


def test_users_malloc_variables_are_left_alone():
    # the user's own tuning, here one that maps every array afresh: muarc keeps it
    did, faults = _churn({"MALLOC_MMAP_THRESHOLD_": "131072"})
    assert did == "False"
    assert faults > 1000, faults
