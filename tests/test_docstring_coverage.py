"""Every public function has a numpydoc ``Examples`` section (issue #12).

Public: a plain function (not a class or exception) defined in muarc and listed in
``__all__`` of a muarc package or module.  ``muarc.cli`` (documented by its ``--help``)
and private names (a name, or a module path component, starting with ``_``) are left
out.  The examples themselves are run by ``tests/test_docstrings.py``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import muarc


def _modules() -> list[str]:
    names = ["muarc"] + [m.name for m in pkgutil.walk_packages(muarc.__path__, prefix="muarc.")]
    return sorted(
        n
        for n in names
        if n != "muarc.cli"
        and not n.startswith("muarc.cli.")
        and not n.endswith("__main__")
        and not any(part.startswith("_") for part in n.split("."))
    )


def _public_functions() -> tuple[dict[str, object], list[str]]:
    found: dict[str, object] = {}
    unimportable = []
    for name in _modules():
        try:
            mod = importlib.import_module(name)
        except ImportError as exc:  # an optional extra that is not installed
            unimportable.append(f"{name}: {exc}")
            continue
        for attr in getattr(mod, "__all__", ()):
            obj = getattr(mod, attr, None)
            if attr.startswith("_") or not inspect.isfunction(obj):
                continue
            home = obj.__module__ or ""
            if home != "muarc" and not home.startswith("muarc."):
                continue  # re-exported from another package
            if any(part.startswith("_") for part in home.split(".")) or home.startswith(
                "muarc.cli"
            ):
                continue
            found.setdefault(f"{home}.{obj.__qualname__}", obj)
    return found, unimportable


def test_collection_finds_the_public_functions():
    found, unimportable = _public_functions()
    assert not unimportable, f"modules that could not be imported: {unimportable}"
    # a few known public functions, so that an empty collection cannot pass
    for name in ("muarc.robust.musyn.musyn", "muarc.metrics.l2_norm", "muarc.io.frf.read_frf"):
        assert name in found
    assert "muarc.cli.main" not in found


def test_every_public_function_has_an_examples_section():
    found, _ = _public_functions()
    missing = sorted(
        name
        for name, fn in found.items()
        if "Examples\n" not in inspect.cleandoc(fn.__doc__ or "").replace("\r", "")
        or ">>>" not in (fn.__doc__ or "")
    )
    assert not missing, f"{len(missing)} public functions without an Examples section:\n" + (
        "\n".join(missing)
    )
