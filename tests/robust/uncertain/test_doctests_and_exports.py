"""The public names of the uncertain models: from muarc.uncertain, and from muarc.robust.

Docstring examples run in tests/test_docstrings.py (every module of the package).
"""

import pytest


def test_both_import_paths():
    from muarc.robust import diskmargin, lftdata, robstab, ultidyn, ureal, usample, uss, wcgain
    from muarc.robust import feedback as f1
    from muarc.uncertain import feedback, ucomplex, usubs
    from muarc.uncertain import lftdata as l2
    from muarc.uncertain import robstab as r2
    from muarc.uncertain import ureal as u2

    assert ureal is u2 and lftdata is l2 and robstab is r2 and f1 is feedback
    assert callable(diskmargin) and callable(wcgain) and callable(usample)
    assert callable(uss) and callable(ultidyn) and callable(ucomplex) and callable(usubs)
    import muarc.robust as rb

    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        rb.nonexistent  # noqa: B018
