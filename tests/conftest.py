"""Test-suite settings shared by all test folders."""

import os

import pytest
from hypothesis import settings
from threadpoolctl import threadpool_limits

# One BLAS thread per test process: the suite runs one xdist worker per core, so a
# second OpenBLAS thread only spins on the other worker's core (the small matrix
# problems of the suite gain nothing from it).  Children started by tests inherit the
# variable; tests of the thread limit itself raise it again (tests/test_blas_threads.py).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
threadpool_limits(limits=1, user_api="blas")

# CI runs the property tests derandomised (same examples every run), so a
# landing never depends on luck; locally they explore new examples each time.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


def pytest_configure(config: pytest.Config) -> None:
    """The xdist controller compiles the simulator's kernels before the workers start.

    numba caches them on disk; without this, each worker and each process a test starts
    before the cache is written compiles them again (tens of seconds of CPU each on a
    fresh install).  Two processes compile side by side: numba compiles in one thread and
    no worker runs yet.  A worker, or a run without xdist, compiles on first use as usual.
    """
    if hasattr(config, "workerinput") or not getattr(config.option, "numprocesses", None):
        return
    from muarc.sim.warmup import compile_kernels

    compile_kernels(processes=2)


def _group(item: pytest.Item) -> str:
    names = sorted(str(m.args[0]) for m in item.iter_markers("xdist_group") if m.args)
    return "_".join(names)


@pytest.hookimpl(trylast=True)  # after pytest's own fixture-scope reordering
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """One xdist work unit per file, slow units first.

    The suite runs with ``--dist loadgroup --no-loadscope-reorder``.  A test without an
    ``xdist_group`` mark is grouped with its file (as ``--dist loadfile``: a module
    fixture is built once); a file whose heavy module fixture is parametrised (one
    identification / design per stage) marks each parameter with its own group, so
    its stages run on both workers.  Units holding a slow test are queued first, then
    the others by their number of tests, as in longest-processing-time-first
    scheduling (Graham 1969), so that no long unit starts last while the other
    worker idles.
    """
    if not config.pluginmanager.hasplugin("xdist"):  # -p no:xdist: nothing to schedule
        return
    for item in items:
        if not _group(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))
    order: dict[str, int] = {}
    count: dict[str, int] = {}
    slow: set[str] = set()
    for item in items:
        g = _group(item)
        order.setdefault(g, len(order))
        count[g] = count.get(g, 0) + 1
        if item.get_closest_marker("slow"):
            slow.add(g)
    # then the other units by their number of tests (its proxy of a unit's time), so that
    # the small ones come last: a file of 225 docstring examples queued near the end left
    # one worker 7 s idle; stable: a unit's tests keep their order (and module fixtures)
    items.sort(key=lambda it: (_group(it) not in slow, -count[_group(it)], order[_group(it)]))
