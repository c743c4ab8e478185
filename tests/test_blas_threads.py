"""The simulator's one-BLAS-thread limit: set in the main thread, restored after the block."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from muarc.blas_threads import one_blas_thread


@pytest.fixture(autouse=True)
def _two_blas_threads():
    """The suite runs with one BLAS thread (tests/conftest.py): these tests need two."""
    with threadpool_limits(limits=2, user_api="blas"):
        yield


def _blas_threads() -> list[int]:
    np.ones(2) @ np.ones(2)  # BLAS loaded
    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_limit_in_nested_blocks_restored_after_the_outermost():
    before = _blas_threads()
    if not before or max(before) < 2:
        pytest.skip("needs a BLAS library with 2 or more threads that threadpoolctl controls")
    seen = []
    with one_blas_thread():
        with one_blas_thread():
            seen.append(_blas_threads())
        seen.append(_blas_threads())  # the outer block still holds the limit
    assert seen == [[1] * len(before)] * 2
    assert _blas_threads() == before


def test_other_threads_leave_blas_as_it_is():
    before = _blas_threads()
    seen = []

    def run():
        with one_blas_thread():
            seen.append(_blas_threads())

    t = threading.Thread(target=run)
    t.start()
    t.join(10)
    assert seen == [before] and _blas_threads() == before
