"""tune_malloc: a serial campaign's process reuses its pages run after run."""

from __future__ import annotations

import os
import platform
import subprocess
import sys

import pytest

pytestmark = pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's mallopt")

# allocate and free ~15 MB of arrays (a 20 s run's outputs) in the main thread, and
# print the minor page faults of the last 8 rounds per round
_CHURN = """
import resource, sys
import numpy as np
from muarc.campaign.executors import tune_malloc
print(tune_malloc())
def once():
    arrs = [np.ones(100_001) for _ in range(18)]
    return sum(float(a[0]) for a in arrs)
once(); once()
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(8):
    once()
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 8)
"""


def _churn(env: dict[str, str]) -> tuple[str, float]:
    base = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    out = subprocess.run([sys.executable, "-c", _CHURN], env={**base, **env}, check=True,
                         capture_output=True, text=True, timeout=120).stdout.split()  # fmt: skip
    return out[0], float(out[1])


def test_tuned_process_reuses_its_pages():
    did, faults = _churn({})
    assert did == "True"
    assert faults < 100, faults  # about 3,500 a round with glibc's adaptive thresholds


def test_users_malloc_variables_are_left_alone():
    # the user's own tuning, here one that maps every array afresh: muarc keeps it
    did, faults = _churn({"MALLOC_MMAP_THRESHOLD_": "131072"})
    assert did == "False"
    assert faults > 1000, faults
