"""The folders are the architecture: layers that import only downwards, and no import circle.

The import graph is read from the source with ``ast``: every ``import`` and ``from ... import`` of
fxtrbf's own modules, those inside functions included, those under ``if TYPE_CHECKING:`` left
out (they never run). A module may import modules of its own layer or of a layer below it; the
graph has no circle; at most eight modules sit directly in ``src/fxtrbf``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parents[1] / "src" / "fxtrbf"

#: Each layer and its rank: a module imports only from ranks at most its own.
LAYERS = {
    "fxtrbf.errors": 0, "fxtrbf.validation": 0, "fxtrbf.jit": 0, "fxtrbf.files": 0, "fxtrbf.version": 0,
    "fxtrbf.robot": 1,
    "fxtrbf.control": 2,
    "fxtrbf.sim": 3,
    "fxtrbf.analysis": 4,
    "fxtrbf.hardware": 5,
    "fxtrbf.app": 6,
    # the public API: the lazy names of ``fxtrbf`` and the public name of campaigns
    "fxtrbf": 7, "fxtrbf.campaign": 7,
}
MAX_TOP_LEVEL_MODULES = 8


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _under_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def imports_of(name: str, path: Path, modules: set[str], package: str) -> set[str]:
    """The package's own modules that ``path`` (module ``name``) imports."""
    is_package = path.name == "__init__.py"
    targets: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _under_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            targets.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            for alias in node.names:  # ``from package import module`` imports the module
                candidate = f"{origin}.{alias.name}"
                targets.add(candidate if candidate in modules else origin)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    own = set()
    for target in targets:
        if target != package and not target.startswith(package + "."):
            continue
        while target not in modules and "." in target:
            target = target.rsplit(".", 1)[0]
        if target != name:
            own.add(target)
    return own


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports, for the package in folder ``root``."""
    paths = {module_name(path, root): path for path in root.rglob("*.py")}
    return {name: imports_of(name, path, set(paths), root.name) for name, path in paths.items()}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return found


def layer_of(module: str, layers: dict[str, int]) -> str | None:
    best = None
    for layer in layers:
        if (module == layer or module.startswith(layer + ".")) and (best is None or len(layer) > len(best)):
            best = layer
    return best


def upward_imports(graph: dict[str, set[str]], layers: dict[str, int]) -> list[str]:
    """``a -> b`` for every import of a module of a higher layer than the importer's."""
    wrong = []
    for module, targets in sorted(graph.items()):
        for target in sorted(targets):
            if layers[layer_of(module, layers)] < layers[layer_of(target, layers)]:
                wrong.append(f"{module} -> {target}")
    return wrong


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(SOURCE)


def test_the_import_graph_has_no_circle(graph):
    assert circles(graph) == []


def test_every_module_belongs_to_a_layer(graph):
    assert [m for m in sorted(graph) if layer_of(m, LAYERS) is None] == []


def test_layers_import_only_downwards(graph):
    assert upward_imports(graph, LAYERS) == []


def test_few_modules_sit_at_the_top():
    top = sorted(p.name for p in SOURCE.glob("*.py"))
    assert len(top) <= MAX_TOP_LEVEL_MODULES, top


def test_the_graph_reader_sees_function_level_imports_and_skips_type_checking():
    graph = import_graph(SOURCE)
    # the command line imports its subcommands inside functions: the edge is read
    assert "fxtrbf.app.reproduce" in graph["fxtrbf.app.cli"]
    # the public API's TYPE_CHECKING block names every layer; none of it counts
    assert graph["fxtrbf"] == {"fxtrbf.version"}


def test_the_checks_fail_on_a_circle_and_an_upward_import(tmp_path):
    package = tmp_path / "pkg"
    (package / "low").mkdir(parents=True)
    (package / "high").mkdir()
    (package / "__init__.py").write_text("")
    (package / "low" / "__init__.py").write_text("")
    (package / "high" / "__init__.py").write_text("")
    (package / "low" / "a.py").write_text("from . import b\n")
    (package / "low" / "b.py").write_text("def f():\n    from ..high import c\n")
    (package / "high" / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..low import a\n"
        "from ..low.a import thing\n")
    graph = import_graph(package)
    assert graph["pkg.low.b"] == {"pkg.high.c"}
    assert graph["pkg.high.c"] == {"pkg.low.a"}
    assert circles(graph) == [["pkg.high.c", "pkg.low.a", "pkg.low.b"]]
    layers = {"pkg": 0, "pkg.low": 0, "pkg.high": 1}
    assert upward_imports(graph, layers) == ["pkg.low.b -> pkg.high.c"]
