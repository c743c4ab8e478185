"""The public names of the uncertain models: one home, muarc.uncertain.

Docstring examples run in tests/test_docstrings.py (every module of the package).
"""

import pytest


def test_public_names_live_in_muarc_uncertain():
    from muarc.robust import diskmargin
    from muarc.uncertain import (
        feedback,
        lftdata,
        musyn,
        robstab,
        ucomplex,
        ultidyn,
        ureal,
        usample,
        uss,
        usubs,
        wcgain,
    )

    for f in (diskmargin, feedback, lftdata, musyn, robstab, ucomplex, ultidyn, ureal):
        assert callable(f)
    assert callable(usample) and callable(uss) and callable(usubs) and callable(wcgain)


def test_toolbox_layering_robust_does_not_reexport_uncertain():
    # muarc.uncertain imports muarc.robust; the reverse would be an import cycle
    import muarc.robust as rb

    with pytest.raises(AttributeError, match="has no attribute 'ureal'"):
        rb.ureal  # noqa: B018
