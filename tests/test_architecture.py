"""The package's layout as a test: no import cycle, no floor importing from a floor above it.

The floors, bottom to top, follow the data flow (image -> target -> controller -> torque
-> MuJoCo -> metrics -> campaigns -> command line). Every ``import`` of a
``compliant_hand`` module counts, also the ones inside functions; imports under
``if TYPE_CHECKING:`` are annotations only and do not.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "compliant_hand"

#: top-level module or subpackage -> floor (a module may import its own floor and below).
FLOORS = {
    "exceptions": 0,
    "io": 0,
    "assets": 0,
    "metrics": 0,
    "hooks": 0,
    "shipping": 0,
    "executors": 0,
    "hand_model": 1,
    "controllers": 2,
    "sim": 2,
    "scenarios": 3,
    "vision": 3,
    "results": 4,
    "recorder": 4,
    "targets": 4,
    "faults": 4,
    "rollout": 5,
    "pacing": 5,
    "campaigns": 6,
    "viz": 6,
    "envs": 6,
    "export": 6,
    "cli": 7,
}
MAX_LINES = 450  # a longer module says in its docstring why it is one idea


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The compliant_hand modules ``path`` imports (resolved to an existing module)."""
    tree = ast.parse(path.read_text())
    found: set[str] = set()

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" for a in node.names]
        else:
            names = []
        for name in names:
            if name.startswith("compliant_hand"):
                target = resolve(name)
                if target:
                    found.add(target)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def _graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    modules = set(files)
    return {name: _imports(path, modules) - {name} for name, path in files.items()}


def _floor(module: str) -> int | None:
    parts = module.split(".")
    return FLOORS.get(parts[1]) if len(parts) > 1 else None


def test_every_top_level_module_has_a_floor():
    tops = {
        _module_name(p).split(".")[1]
        for p in PACKAGE.rglob("*.py")
        if p.parent != PACKAGE or p.stem != "__init__"
    }
    assert tops <= set(FLOORS), f"modules without a floor: {sorted(tops - set(FLOORS))}"


def test_no_import_cycle():
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def strongconnect(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    assert not cycles, f"import cycles: {cycles}"


def test_no_module_imports_from_a_floor_above_it():
    bad = []
    for module, targets in _graph().items():
        here = _floor(module)
        if here is None:
            continue
        for target in targets:
            there = _floor(target)
            if there is not None and there > here:
                bad.append(f"{module} (floor {here}) imports {target} (floor {there})")
    assert not bad, "\n".join(sorted(bad))


def test_the_checks_can_fail(tmp_path, monkeypatch):
    """The walker sees lazy imports inside functions and ignores TYPE_CHECKING blocks."""
    mod = tmp_path / "m.py"
    mod.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from compliant_hand.cli import main\n"
        "def f():\n    from compliant_hand.campaigns.compare import compare\n"
    )
    modules = {"compliant_hand.cli", "compliant_hand.campaigns.compare", "compliant_hand.campaigns"}
    assert _imports(mod, modules) == {"compliant_hand.campaigns.compare"}


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_stay_small_or_say_why(path):
    lines = path.read_text().count("\n")
    if lines > MAX_LINES:
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        assert "one idea" in doc, (
            f"{path.name} has {lines} lines; split it or say in its docstring why it is one idea"
        )
