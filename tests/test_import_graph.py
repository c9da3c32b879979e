"""The modules of src/kgp import each other in one direction: no import circle, not even through a
function-level import.

Edges come from every ``import`` statement of every module (module level, in functions, under
``TYPE_CHECKING``): ``from a.b import c`` points at ``a.b.c`` when that is a module, else at ``a.b``.
A package's ``__init__`` is a module like any other; importing ``a.b.c`` is an edge to ``a.b.c``
only (Python also runs ``a.b``'s ``__init__``, but an ``__init__`` that re-exports its children
would otherwise make every package a circle).
"""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import REPO

SRC = REPO / "src"


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted((SRC / "kgp").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """Module name -> the kgp modules it imports."""
    modules = _modules()
    graph: dict[str, set[str]] = {name: set() for name in modules}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from . import x / from ..a import b
                    anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                    base = ".".join(anchor + ([base] if base else []))
                targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
            for target in targets:
                while target and target not in modules:  # "import kgp.a.b" of a name inside a module
                    target = target.rpartition(".")[0]
                if target and target != name and target.startswith("kgp"):
                    graph[name].add(target)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle as [a, b, ..., a], or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state:
            found = visit(start)
            if found:
                return found
    return None


def test_the_finder_sees_a_circle_through_a_function_level_import(tmp_path):
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    graph = import_graph()
    assert "kgp.planner.kg" in graph["kgp.planner.registry"]  # module level
    assert "kgp.planner.models" in graph["kgp.bench.runner"]  # inside a function


def test_no_import_circles_in_src_kgp():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def test_the_simulate_loops_share_modules_below_both():
    graph = import_graph()
    assert "kgp.simulate.timed" in graph["kgp.simulate.episode"]
    assert not any(name == "kgp.simulate.episode" for name in graph["kgp.simulate.timed"])


def test_human_and_workspace_no_longer_import_each_other():
    graph = import_graph()
    assert not any(name.startswith("kgp.human") for name in graph["kgp.world.workspace"]) and "kgp.world.arm" in graph["kgp.world.workspace"]
    assert "kgp.world.workspace" not in graph["kgp.human.motion"] | graph["kgp.human.bodies"] | graph["kgp.human.poses"]
    assert not any(name.startswith("kgp.") and name != "kgp.errors" for name in graph["kgp.world.arm"])
    assert "kgp.planner.registry" not in graph["kgp.planner.kg"] | graph["kgp.planner.ompl_planners"]


def test_the_worker_layer_knows_no_stage_above_it():
    """kgp.parallel runs the oracle's and the benchmark's tasks; it never imports either, nor a planner."""
    graph = import_graph()
    layer = [name for name in graph if name == "kgp.parallel" or name.startswith("kgp.parallel.")]
    assert len(layer) >= 4
    above = ("kgp.oracle", "kgp.bench", "kgp.planner", "kgp.contract", "kgp.dagger", "kgp.cli")
    assert not [(name, target) for name in layer for target in graph[name] if target.startswith(above)]
    assert "kgp.parallel.pool" in graph["kgp.oracle.run"] and "kgp.parallel.pool" in graph["kgp.bench.runner"]
