"""Docstring examples run as doctests; both import paths of the public names work."""

import doctest
import importlib

import pytest

MODULES = [
    "muarc.uncertain.atoms",
    "muarc.uncertain.errors",
    "muarc.uncertain.umat",
    "muarc.uncertain.uss",
    "muarc.uncertain.interconnect",
    "muarc.uncertain.sampling",
    "muarc.uncertain.robstab",
    "muarc.uncertain.wcgain",
    "muarc.robust.diskmargin",
]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert res.failed == 0
    assert res.attempted > 0


def test_both_import_paths():
    from muarc.robust import diskmargin, lftdata, robstab, ultidyn, ureal, usample, uss, wcgain
    from muarc.uncertain import feedback, ucomplex, usubs
    from muarc.uncertain import lftdata as l2
    from muarc.uncertain import robstab as r2
    from muarc.uncertain import ureal as u2

    assert ureal is u2 and lftdata is l2 and robstab is r2
    assert callable(diskmargin) and callable(wcgain) and callable(usample)
    assert callable(uss) and callable(ultidyn) and callable(feedback)
    assert callable(ucomplex) and callable(usubs)
    import muarc.robust as rb

    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        rb.nonexistent  # noqa: B018
