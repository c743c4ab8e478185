"""The ``muarc`` parser and ``muarc info`` import no numerical stack; the discovery of
campaign plug-ins imports no study and no python-control.

Every verb module is imported to build the parser, so one heavy import at module
level (or in a ``register``) makes ``muarc --help`` and every verb pay for
python-control, matplotlib and scipy.signal (seconds on a loaded machine).  Every
``muarc campaign`` process discovers the plug-ins, whichever case it runs.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "control", "matplotlib", "numba", "distributed", "pyarrow")


def _imported_after(code: str, modules: tuple[str, ...] = HEAVY) -> list[str]:
    """The ``modules`` imported once ``code`` ran in a fresh interpreter."""
    found = f"[m for m in {modules!r} if m in sys.modules]"
    probe = f"{code}\nimport json, sys\nprint(json.dumps({found}))"
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_building_the_parser_imports_no_numerical_package():
    assert _imported_after("from muarc.cli import build_parser\nbuild_parser()") == []


@pytest.mark.parametrize("verb", ["identify", "design", "simulate", "campaign"])
def test_a_verbs_help_imports_no_numerical_package(verb):
    code = (
        "import contextlib, io\nfrom muarc.cli import main\n"
        f"with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        f"    main([{verb!r}, '--help'])"
    )
    assert _imported_after(code) == []


def test_info_imports_neither_control_nor_matplotlib():
    code = (
        "import contextlib, io\nfrom muarc.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n    main(['info'])"
    )
    got = _imported_after(code)
    assert "control" not in got and "matplotlib" not in got, got


def test_plug_in_discovery_imports_no_study_and_no_control():
    """What ``muarc campaign`` imports before it knows its case: the entry points and the
    ``campaigns`` module of every study register names; a case's module waits for its
    look-up."""
    code = (
        "from muarc.cli.campaign import load_studies\nload_studies()\n"
        "from muarc.campaign import known_cases\nassert 'paper' in known_cases()"
    )
    study = ("muarc.studies.chen2013.campaigns.paper_case", "muarc.studies.chen2013.paper")
    light = ("control", "matplotlib", "scipy", "numba", "distributed", "pyarrow")
    assert _imported_after(code, (*light, *study, "muarc.studies.chen2013.campaigns")) == [
        "muarc.studies.chen2013.campaigns"
    ]
