"""The package's folders are its architecture: every import points down a layer, no cycles.

Layers, bottom to top: base (exceptions, extras, files, names) < solvers < robot < models <
mechanics < planning < apps (cli, sweep, paper, view, ...). A module may import its own layer
and the layers below it; the top-level ``fictload/__init__.py`` (the public API) may import
anything.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
from helpers import ROOT

PACKAGE = ROOT / "fictload"
ORDER = ["base", "solvers", "robot", "models", "mechanics", "planning", "apps"]
BASE_MODULES = {"exceptions", "extras", "files", "names"}


def layer_of(module: str) -> str:
    """Layer of a dotted module name inside fictload (``fictload.robot.dh`` -> robot)."""
    parts = module.split(".")[1:]
    if not parts:
        return "api"
    if parts[0] in ORDER:
        return parts[0]
    return "base" if parts[0] in BASE_MODULES else "apps"


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """fictload modules imported anywhere in a file (lazy imports in functions included)."""
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("fictload"))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            elif node.module and node.module.startswith("fictload"):
                target = node.module
            else:
                continue
            found.add(target)
            # ``from . import x`` / ``from fictload.solvers import sqp`` name modules too.
            for alias in node.names:
                candidate = f"{target}.{alias.name}"
                if _exists(candidate):
                    found.add(candidate)
    return {m for m in found if m != "fictload" or path.name != "__init__.py"}


def _exists(module: str) -> bool:
    rel = Path(*module.split(".")[1:])
    return (PACKAGE / rel).with_suffix(".py").exists() or (PACKAGE / rel / "__init__.py").exists()


def graph() -> dict[str, set[str]]:
    return {module_name(p): imports_of(p) for p in PACKAGE.rglob("*.py")}


def test_every_import_points_down_a_layer() -> None:
    upward = []
    for module, targets in graph().items():
        if module == "fictload":
            continue  # the public API re-exports every layer
        mine = ORDER.index(layer_of(module))
        for target in targets:
            if target == "fictload":
                if layer_of(module) != "apps":  # the API imports every layer: a cycle below
                    upward.append(f"{module} imports the package root (import the module)")
                continue
            theirs = layer_of(target)
            if theirs != "api" and ORDER.index(theirs) > mine:
                upward.append(f"{module} ({layer_of(module)}) imports {target} ({theirs})")
    assert not upward, "\n".join(sorted(upward))


def test_no_import_cycles() -> None:
    edges = {m: {t for t in ts if t != "fictload"} for m, ts in graph().items() if m != "fictload"}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                cycle = [*stack[stack.index(nxt):], nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node)


def test_the_checker_sees_a_violation() -> None:
    # The rules above would pass on an empty graph; make sure they see real imports.
    imports = graph()["fictload.planning.planner"]
    assert "fictload.mechanics.constraints" in imports
    assert layer_of("fictload.robot.dh") == "robot"
    assert layer_of("fictload.cli") == "apps"
    assert ORDER.index(layer_of("fictload.planning.task")) > ORDER.index("mechanics")
