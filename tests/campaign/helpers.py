"""Assertions shared by the campaign tests."""

from __future__ import annotations

import numpy as np


def assert_same_results(a, b):
    """Two result tables hold the same runs with bit-identical values (column by column)."""
    a, b = a.sort_by("run"), b.sort_by("run")
    assert a.column_names == b.column_names
    assert a.num_rows == b.num_rows
    for name in a.column_names:
        x = a.column(name).to_numpy(zero_copy_only=False)
        y = b.column(name).to_numpy(zero_copy_only=False)
        if x.dtype.kind == "f":
            # bit for bit: compare the IEEE-754 patterns (NaN and -0.0 included)
            np.testing.assert_array_equal(x.view(np.int64), y.view(np.int64), err_msg=name)
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)
        assert a.column(name).null_count == b.column(name).null_count, name


def assert_every_run_once(table, n_runs):
    runs = np.sort(table.column("run").to_numpy())
    np.testing.assert_array_equal(runs, np.arange(n_runs))


def churn_faults(n_iter: int = 8) -> float:
    """Minor page faults of the calling thread per allocation and release of ~15 MB of
    arrays (the size of a 20 s run's outputs), after two warm-up rounds."""
    import resource

    def once():
        arrs = [np.ones(100_001) for _ in range(18)]
        return sum(float(a[0]) for a in arrs)

    once()
    once()
    f0 = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    for _ in range(n_iter):
        once()
    return (resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - f0) / n_iter
