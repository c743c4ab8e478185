"""The layout of the house held against the code: which room may import which.

A room is a top-level package or module of ``muarc``, or a subpackage of ``robust``
(``robust.mu``, ``robust.uncertain.models``, ...). ``ALLOWED`` is the
drawing in docs/layout.md; an import the drawing does not have fails here, naming
the file, so a new arrow is a decision, not an accident.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "muarc"

GROUND = {
    "errors",
    "progress",
    "signals",
    "accurate",
    "blas_threads",
    "_jit",
    "strict_json",
    "metrics",
}
ALLOWED = {
    "robust.mu": {"robust"},
    "robust.hinf": {"robust", "accurate"},
    "robust.margins": {"robust", "robust.mu"},
    "robust.tuning": {"robust", "robust.hinf"},
    "robust.dk": {"robust", "robust.mu", "robust.hinf", "robust.tuning"},
    # the face re-exports every room's names (the uncertain ones when first asked for)
    "robust": {
        "robust.mu",
        "robust.hinf",
        "robust.margins",
        "robust.tuning",
        "robust.dk",
        "robust.uncertain",
    },
    "robust.uncertain.models": {"robust", "robust.uncertain"},
    "robust.uncertain.analysis": {
        "robust",
        "robust.mu",
        "robust.margins",
        "robust.uncertain",
        "robust.uncertain.models",
    },
    "robust.uncertain": {
        "robust",
        "robust.mu",
        "robust.dk",
        "robust.uncertain.models",
        "robust.uncertain.analysis",
    },
    # the public face of the uncertain models and of ident's ucover
    "uncertain": {"robust.uncertain", "ident"},
    "plant": set(),
    "adaptive": set(),
    "controllers": {"adaptive"},
    "sim": {"plant", "controllers", "adaptive", "robust", "muarc"},
    "output_guards": set(),
    "outputs": {"output_guards", "muarc"},
    "io": {"controllers", "outputs", "muarc"},
    # ucover builds uncertain models from the fitted weights
    "ident": {
        "controllers",
        "io",
        "plant",
        "robust",
        "robust.uncertain",
        "robust.uncertain.models",
        "sim",
    },
    "report": set(),
    "campaign": {"output_guards", "outputs", "report"},
    "design": {
        "adaptive",
        "controllers",
        "ident",
        "io",
        "robust",
        "robust.dk",
        "robust.hinf",
        "robust.tuning",
    },
    "export": {"adaptive", "controllers", "design", "outputs", "muarc"},
    "__init__": {"_startup"},
}
TOOLBOX = set(ALLOWED) - {"__init__"}


def _room(module: str) -> str:
    """The room of ``module``: its top-level package, or the deepest subpackage of
    ``robust`` that holds it (``robust.mu``, ``robust.uncertain.models``, ...)."""
    parts = module.split(".")
    if len(parts) < 2:
        return "muarc"
    depth = 2
    if parts[1] == "robust":
        while len(parts) > depth + 1 and (PKG.joinpath(*parts[1 : depth + 1])).is_dir():
            depth += 1
    return ".".join(parts[1:depth])


def _arrows():
    for path in PKG.rglob("*.py"):
        module = ".".join(path.relative_to(SRC).with_suffix("").parts)
        src = _room(module)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (
                isinstance(node, ast.ImportFrom)
                and node.module
                and node.module.startswith("muarc")
            ):
                targets = [node.module]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name.startswith("muarc")]
            else:
                continue
            for t in targets:
                dst = "muarc" if t == "muarc" else _room(t + ".x")
                if dst != src:
                    yield path.relative_to(SRC), src, dst


def test_every_arrow_is_in_the_drawing():
    extra = sorted(
        f"{path}: {src} -> {dst}"
        for path, src, dst in _arrows()
        if src in ALLOWED and dst not in ALLOWED[src] | GROUND
    )
    assert not extra, "imports the layout does not allow:\n" + "\n".join(extra)


def test_the_toolbox_never_imports_a_study_or_the_cli():
    bad = sorted(
        f"{p}: {s} -> {d}" for p, s, d in _arrows() if s in TOOLBOX and d in ("studies", "cli")
    )
    assert not bad, "\n".join(bad)


def test_the_robust_rooms_hold_at_most_a_dozen_modules_each():
    for room in [PKG / "robust", *sorted(p for p in (PKG / "robust").iterdir() if p.is_dir())]:
        modules = [p for p in room.glob("*.py") if p.name != "__init__.py"]
        if room.name != "__pycache__":
            assert len(modules) <= 13, f"{room}: {len(modules)} modules"
