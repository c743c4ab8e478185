"""Shared, session-scoped identification runs (each takes ~1-2 s) and the quick design."""

from __future__ import annotations

import numpy as np
import pytest

from muarc.studies.chen2013 import identify_twin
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
