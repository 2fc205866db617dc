"""The package's layers run one way: no import from a lower subpackage to a higher one, no cycle.

The order (docs/architecture.md): errors < model < ik_han < methods < rundir < experiment <
study < report < cli. The package face (``ssrms_compare/__init__.py``) may import any layer; no
layer imports the face. Every import counts, at module level, inside a function or under
``TYPE_CHECKING``, because a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "ssrms_compare"
LAYERS = ("errors", "model", "ik_han", "methods", "rundir", "experiment", "study", "report", "cli")


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, module: str, *, module_level_only: bool) -> set[str]:
    """The ``ssrms_compare`` modules ``path`` imports (``from x import y``: y if a module)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    nodes = tree.body if module_level_only else list(ast.walk(tree))
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "ssrms_compare"}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            if base.split(".")[0] != "ssrms_compare":
                continue
            for alias in node.names:
                candidate = f"{base}.{alias.name}"
                found.add(candidate if _exists(candidate) else base)
    return found


def _exists(module: str) -> bool:
    path = PACKAGE.parent.joinpath(*module.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _layer(module: str) -> str:
    parts = module.split(".")
    return "__face__" if len(parts) == 1 else parts[1]


def _sources() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "experiments" not in p.parts)


def test_the_layer_order_names_every_subpackage():
    """Every subpackage and top-level module is in the order (a new one must be placed)."""
    present = {_layer(_module_name(p)) for p in _sources()} - {"__face__", "__main__"}
    assert present == set(LAYERS)


def test_no_import_runs_back_up_the_layers():
    back_edges = []
    for path in _sources():
        module = _module_name(path)
        source = _layer(module)
        if source == "__face__":
            continue
        for imported in _imports(path, module, module_level_only=False):
            target = _layer(imported)
            if target == "__face__":
                back_edges.append(f"{module} imports the package face ({imported})")
            elif LAYERS.index(target) > LAYERS.index(source):
                back_edges.append(f"{module} ({source}) imports {imported} ({target})")
    assert back_edges == []


def test_the_subpackage_graph_has_no_cycle():
    graph: dict[str, set[str]] = defaultdict(set)
    for path in _sources():
        module = _module_name(path)
        for imported in _imports(path, module, module_level_only=False):
            if _layer(module) != _layer(imported) and _layer(module) != "__face__":
                graph[_layer(module)].add(_layer(imported))
    assert _cycle(graph) is None


def test_no_module_level_import_cycle_between_files():
    graph: dict[str, set[str]] = defaultdict(set)
    for path in _sources():
        module = _module_name(path)
        for imported in _imports(path, module, module_level_only=True):
            if imported != module and not module.startswith(imported + "."):
                graph[module].add(imported)
    assert _cycle(graph) is None


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes, or ``None`` (depth-first, three colours)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (found := visit(nxt)) is not None:
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)) is not None:
            return found
    return None


@pytest.mark.parametrize(
    ("graph", "expected"),
    [({"a": {"b"}, "b": {"a"}}, ["a", "b", "a"]), ({"a": {"b"}, "b": {"c"}}, None)],
)
def test_the_cycle_finder_finds_a_planted_cycle(graph, expected):
    assert _cycle(graph) == expected
