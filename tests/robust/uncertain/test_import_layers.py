"""The uncertain layer imports bottom-up: no module imports one that imports it back."""

import ast
import importlib
import pathlib

import pytest

import muarc.robust.uncertain

PKG = pathlib.Path(muarc.robust.uncertain.__file__).parent


def _imports(path: pathlib.Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module:
            parts = node.module.split(".")
            if parts[:3] == ["muarc", "robust", "uncertain"]:
                if len(parts) == 4:
                    out.add(parts[3])
                else:
                    out.update(a.name for a in node.names)
    return out


def test_no_import_cycle_and_no_registry():
    graph = {p.stem: _imports(p) for p in PKG.glob("*.py") if p.stem != "__init__"}
    graph = {m: {d for d in deps if d in graph} for m, deps in graph.items()}
    done: set[str] = set()

    def visit(m, stack):
        assert m not in stack, f"import cycle: {' -> '.join([*stack, m])}"
        if m in done:
            return
        for d in sorted(graph[m]):
            visit(d, [*stack, m])
        done.add(m)

    for m in sorted(graph):
        visit(m, [])
    assert set(graph) >= {"errors", "musyn_uncertain"}  # the walk saw the room's modules
    with pytest.raises(ModuleNotFoundError, match=r"muarc\.robust\.uncertain\.kinds"):
        importlib.import_module("muarc.robust.uncertain.kinds")


def test_interface_contract():
    from muarc.uncertain import (  # noqa: F401
        RobgainResult,
        feedback,
        interconnect,
        robgain,
        robstab,
        ultidyn,
        ureal,
        usample,
        uss,
        usubs,
        wcgain,
    )

    assert set(RobgainResult.__dataclass_fields__) >= {"lower", "upper", "critical_frequency"}
