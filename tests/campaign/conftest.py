"""Shared fixtures of the campaign tests: a serial reference, one 2-worker local cluster."""

from __future__ import annotations

import logging

import pytest

from tests.campaign.toy import toy_spec


# module scope: an idle cluster still costs ~10 % of a core (heartbeats of the scheduler,
# nannies and workers), which a session fixture would spend until the session ends
@pytest.fixture(scope="module")
def cluster():
    """A LocalCluster of 2 worker processes (1 thread each), shared by a module's Dask tests."""
    distributed = pytest.importorskip("distributed")
    c = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    yield c
    c.close()


@pytest.fixture(scope="session")
def serial_2000(tmp_path_factory):
    """The 2,000-run toy campaign, serially, and its results sorted by run."""
    from muarc.campaign import read_results, run_campaign

    spec = toy_spec(runs=500)
    out = tmp_path_factory.mktemp("serial") / "c"
    run_campaign(spec, out, workers=1, quiet=True, report=False)
    return spec, read_results(out)
