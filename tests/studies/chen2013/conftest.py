"""Shared, session-scoped identification runs (each takes ~1-2 s), the quick design and
the quick study (``muarc reproduce --quick``)."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.studies.chen2013 import identify_twin
from muarc.studies.chen2013.config import load_config
from muarc.studies.chen2013.design import QUICK_SETTINGS, design_mu_controller
from muarc.studies.chen2013.twin import default_twin


@pytest.fixture(scope="session")
def twin():
    return default_twin()


@pytest.fixture(scope="session")
def linearization(twin):
    return twin.linearize()


@pytest.fixture(scope="session")
def ident_full():
    """The default pipeline (10 periods of 10 000 samples, lines 1 ... 4999 Hz)."""
    return identify_twin(rng=np.random.default_rng(0))


@pytest.fixture(scope="session")
def ident_quick():
    return identify_twin(rng=np.random.default_rng(1), quick=True)


#: the xdist work unit of the tests that use :func:`quick_design` (tests/conftest.py): one
#: worker runs them all, so the design (about 6 s on an idle core) is made once
QUICK_DESIGN = pytest.mark.xdist_group("chen2013_quick_design")


@pytest.fixture(scope="session")
def quick_design():
    """``design_mu_controller(**QUICK_SETTINGS)``; tests using it are marked ``QUICK_DESIGN``."""
    return design_mu_controller(**QUICK_SETTINGS)


#: the xdist work unit of the tests that use :func:`quick_reproduce`: one worker runs them
#: all, so the study (about 25 s on an idle core) is run once
QUICK_REPRODUCE = pytest.mark.xdist_group("chen2013_quick_reproduce")


@pytest.fixture(scope="session")
def quick_reproduce(tmp_path_factory):
    """``(folder, result)`` of ``reproduce(load_config(quick=True))``, read-only.

    The folder is ``report`` inside a folder of its own (tests check that nothing else is
    left there).  Tests using it are marked ``QUICK_REPRODUCE``.
    """
    from muarc.studies.chen2013.reproduce import reproduce

    out = tmp_path_factory.mktemp("rep") / "report"
    return out, reproduce(load_config(quick=True), out_dir=out, verbose=False)
