"""A campaign names a registered case; it never imports a module named in the file."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from muarc.campaign import CampaignSpecError, known_cases, load_spec, parse_spec
from muarc.campaign.registry import get_case

_HOW = (
    "a campaign names a case registered through the 'muarc.campaigns' entry points, it never "
    "imports a module"
)


def _evil_module(folder: Path) -> Path:
    """A module that leaves a marker file when it is imported; returns the marker's path."""
    marker = folder / "IMPORTED"
    (folder / "evilmod.py").write_text(
        f"open({str(marker)!r}, 'w').close()\nfrom tests.campaign.toy import TOY as X\n",
        encoding="utf-8",
    )
    return marker


@pytest.mark.parametrize(
    ("case", "shown"),
    [
        ("this:s", "'this:s'"),  # printed the Zen of Python when it was imported
        ("evilmod:X", "'evilmod:X'"),
        ("tests.campaign.toy:TOY", "'tests.campaign.toy:TOY'"),  # even a real Case
        ("nope", "'nope'"),
        ("x" * 200, "'" + "x" * 76 + "..."),  # a long value is cut
    ],
    ids=["this", "evilmod", "real-case-by-reference", "nope", "long"],
)
def test_unknown_name_lists_the_registered_cases_and_imports_nothing(
    tmp_path, monkeypatch, case, shown
):
    marker = _evil_module(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop("this", None)
    with pytest.raises(CampaignSpecError) as exc:
        parse_spec({"case": case, "runs": 2})
    assert isinstance(exc.value, ValueError)
    registered = ", ".join(known_cases())
    assert "toy" in registered.split(", ") and "paper" in registered.split(", ")
    assert str(exc.value) == (
        f"invalid campaign <dict> (1 problem): case: unknown case {shown} "
        f"(registered: {registered}; {_HOW})"
    )
    assert get_case(case) is None
    assert not marker.exists() and "evilmod" not in sys.modules and "this" not in sys.modules


@pytest.mark.parametrize("case", [3, None, ["toy"], True])
def test_case_that_is_not_a_name(case):
    with pytest.raises(CampaignSpecError) as exc:
        parse_spec({"case": case})
    assert str(exc.value) == (
        "invalid campaign <dict> (1 problem): case: expected the name of a registered case "
        f"({', '.join(known_cases())}), got {case!r}"
    )


def test_campaign_file_with_a_module_reference_imports_nothing(tmp_path, monkeypatch):
    marker = _evil_module(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    f = tmp_path / "c.toml"
    f.write_text('case = "evilmod:X"\nruns = 2\n', encoding="utf-8")
    with pytest.raises(CampaignSpecError, match=r"case: unknown case 'evilmod:X' \(registered"):
        load_spec(f)
    assert not marker.exists()


def test_a_case_registered_by_reference_is_imported_on_its_look_up_only(tmp_path, monkeypatch):
    """The provider, not the campaign file, names the module of a case registered by
    reference: listing the cases or looking up another one imports nothing."""
    from muarc.campaign.registry import register_case_reference
    from muarc.errors import MuarcInputError, MuarcTypeError

    marker = _evil_module(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    register_case_reference("by-reference", "evilmod:X")
    try:
        assert "by-reference" in known_cases() and get_case("toy").name == "toy"
        assert not marker.exists() and "evilmod" not in sys.modules
        # the module's attribute must be the case of that name (here the toy's)
        with pytest.raises(MuarcTypeError, match="evilmod:X should be the Case 'by-reference'"):
            get_case("by-reference")
        assert marker.exists()
    finally:
        sys.modules.pop("evilmod", None)
        from muarc.campaign import registry

        registry._REFERENCES.pop("by-reference", None)
    with pytest.raises(MuarcInputError, match="expects a name and 'module:attribute'"):
        register_case_reference("by-reference", "evilmod")
