"""The package's layers, counted on every import (inside functions and TYPE_CHECKING too).

Rules (docs/design.md): no import cycle between modules; ``core`` imports only the base modules
and itself; ``kinematics`` base, ``core`` and itself; ``planning`` base, ``core``, ``kinematics``
and itself; ``simulation`` those and ``planning``; ``viewer`` those and ``simulation``; ``export``
base, ``core``, ``kinematics``, ``planning``. A subpackage's ``__init__.py`` re-exports and is not
counted as an edge. Inside ``planning`` the rooms (``seam``, ``timing``, ``cell``, ``checks`` and
planning's own top modules) are layered too (``PLANNING_ROOMS``); ``runs`` and ``taskfile``
are top packages that no lower layer imports. And module sizes: none over 600 lines.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "weldopt"

BASE = {"errors", "resources", "_io", "_schema", "ceilings", "_interrupts"}
"""Modules every layer may import: they import only each other (and the standard library)."""

ALLOWED = {
    "base": {"base"},
    "core": {"base", "core"},
    "kinematics": {"base", "core", "kinematics"},
    "planning": {"base", "core", "kinematics", "planning"},
    "simulation": {"base", "core", "kinematics", "planning", "simulation"},
    "viewer": {"base", "core", "kinematics", "planning", "simulation", "viewer"},
    "export": {"base", "core", "kinematics", "planning", "export"},
}
"""Layer -> the layers it may import. Modules outside these (task, runs, taskfile, plots,
cli, study) are the top: they read files and call the stages, and nothing below imports them."""


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The weldopt module that ``name`` (a module or a module.attribute) refers to."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(mod: str, path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                root = ".".join(base + ([node.module] if node.module else []))
            else:
                root = node.module or ""
            names = [f"{root}.{a.name}" for a in node.names] + [root]
        else:
            continue
        for n in names:
            if n == "weldopt" or n.startswith("weldopt."):
                target = _resolve(n)
                if target and target != mod:
                    out.add(target)
    return out


def _layer(mod: str) -> str:
    parts = mod.split(".")
    if len(parts) == 2 and parts[1] in BASE:
        return "base"
    if len(parts) >= 2 and parts[1] in ALLOWED:
        return parts[1]
    return "top"


def _is_reexport(mod: str) -> bool:
    return MODULES[mod].name == "__init__.py"


EDGES = {m: _imports(m, p) for m, p in MODULES.items()}


@pytest.mark.parametrize(
    "mod", sorted(m for m in MODULES if _layer(m) != "top" and not _is_reexport(m))
)
def test_every_module_imports_only_its_own_and_lower_layers(mod):
    layer = _layer(mod)
    bad = sorted(t for t in EDGES[mod] if _layer(t) not in ALLOWED[layer])
    assert not bad, f"{mod} ({layer}) imports {bad}"


def test_no_import_cycle_between_modules():
    graph = {
        m: {t for t in e if not _is_reexport(t)} for m, e in EDGES.items() if not _is_reexport(m)
    }
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if state.get(t) == 1:
                cycle = stack[stack.index(t) :] + [t]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)


def test_the_layer_rules_see_an_edge_that_breaks_them():
    # the checker itself: a planning module importing the task reader is caught
    assert _layer("weldopt.planning.seam.timeline") == "planning"
    assert _layer("weldopt.taskfile") == "top" and "top" not in ALLOWED["planning"]
    assert _resolve("weldopt.taskfile.load_task") == "weldopt.taskfile"


def test_module_sizes():
    sizes = {m: len(p.read_text().splitlines()) for m, p in MODULES.items()}
    over_600 = {m: n for m, n in sizes.items() if n > 600}
    assert not over_600, f"modules over 600 lines: {over_600}"


# --- planning rooms and the top packages (restructure.py) ---

PLANNING_ROOMS = {
    "timing": {"timing"},
    "cell": {"timing", "cell"},
    "checks": {"timing", "checks"},
    "seam": {"timing", "cell", "seam"},
    "top": {"timing", "cell", "checks", "seam", "top"},
}
"""Planning room -> the rooms it may import. ``top`` is planning's own modules (the stage chains:
``plan``, ``job``): any room below may be used by them, none of them by a room. The rooms are
layered, so they stay acyclic as rooms: timing < cell, checks < seam < top."""

TOP_PACKAGES = {"runs", "taskfile"}
"""The top-level tower's packages (a plan run, the task file reader): no lower layer imports them."""


def _room(mod: str) -> str | None:
    """The planning room of ``mod`` (``top`` for planning's own modules), or None outside planning."""
    parts = mod.split(".")
    if parts[:2] != ["weldopt", "planning"] or len(parts) < 3:
        return None
    if parts[2] in PLANNING_ROOMS and parts[2] != "top":
        return parts[2]
    if len(parts) == 3 and MODULES.get(mod, PKG).name != "__init__.py":
        return "top"
    return "?" + parts[2]


def test_the_planning_rooms_table_is_acyclic():
    state: dict[str, int] = {}

    def visit(r: str, path: list[str]) -> None:
        state[r] = 1
        for t in sorted(PLANNING_ROOMS[r] - {r}):
            assert state.get(t) != 1, "room cycle: " + " -> ".join(path + [r, t])
            if t not in state:
                visit(t, path + [r])
        state[r] = 2

    for r in sorted(PLANNING_ROOMS):
        if r not in state:
            visit(r, [])


@pytest.mark.parametrize(
    "mod", sorted(m for m in MODULES if _room(m) is not None and not _is_reexport(m))
)
def test_every_planning_module_imports_only_its_own_and_lower_rooms(mod):
    room = _room(mod)
    assert room in PLANNING_ROOMS, f"{mod}: {room[1:]}/ is no room of PLANNING_ROOMS"
    bad = sorted(
        t for t in EDGES[mod] if _room(t) is not None and _room(t) not in PLANNING_ROOMS[room]
    )
    assert not bad, f"{mod} ({room}) imports {bad}"


def test_no_lower_layer_imports_the_top_packages():
    bad = sorted(
        f"{m} -> {t}"
        for m, e in EDGES.items()
        if _layer(m) != "top"
        for t in e
        if (t.split(".") + [""])[1] in TOP_PACKAGES
    )
    assert not bad, f"lower layers import the top packages: {bad}"


def test_the_room_rules_see_an_edge_that_breaks_them():
    assert _room("weldopt.planning.timing.time_law") == "timing"
    assert _room("weldopt.planning.seam.nlp") == "seam"
    assert "seam" not in PLANNING_ROOMS["timing"] and "top" not in PLANNING_ROOMS["seam"]
    assert _layer("weldopt.runs.plan") == "top" and _room("weldopt.core.seam") is None
