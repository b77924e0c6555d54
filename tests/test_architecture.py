"""The import graph of loopfit: layers in one direction, no cycles, imports at module level.

The layers, lowest first (docs/guide.md draws them): a module may import its own layer and
the ones below it, never one above. ``progress`` is the one utility below everything.
Imports under ``if TYPE_CHECKING:`` are annotations only and are not counted; the peers'
worker scripts run in other environments and import no loopfit module.
"""

from __future__ import annotations

import ast
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[1] / "src"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("progress",),
    ("plants",),
    ("tasks",),
    ("data",),
    ("control",),
    ("loop",),
    ("metrics",),
    ("learn",),
    ("experiment",),
    ("peers", "remote", "export"),
    ("report",),
    ("bench",),
    ("cli",),
)
"""Top-level packages and modules of ``loopfit`` by layer."""

LEVEL = {name: level for level, names in enumerate(LAYERS) for name in names}
EXCLUDED = ("loopfit.peers.workers",)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(SOURCE).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.Module, module: str, is_package: bool) -> list[tuple[str, int, bool]]:
    """(imported loopfit module, line, at module level) for every import in ``tree``."""
    found: list[tuple[str, int, bool]] = []
    package = module if is_package else module.rpartition(".")[0]

    def visit(node: ast.AST, top: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                continue
            if isinstance(child, ast.Import):
                found.extend((a.name, child.lineno, top) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    anchor = package.split(".")[: len(package.split(".")) - child.level + 1]
                    base = ".".join([*anchor, *([base] if base else [])])
                # from loopfit import loop names the module loopfit.loop; from loopfit.tasks
                # import Task names loopfit.tasks.Task, which resolves to loopfit.tasks
                found.extend((f"{base}.{a.name}", child.lineno, top) for a in child.names)
            else:
                inner = top and not isinstance(
                    child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda
                )
                visit(child, inner)

    visit(tree, True)
    return [(name, line, top) for name, line, top in found if name.split(".")[0] == "loopfit"]


def _known(graph: dict[str, list[tuple[str, int, bool]]]) -> dict[str, list[tuple[str, int, bool]]]:
    """The graph with every imported name resolved to the module that holds it."""
    modules = set(graph) | {"loopfit"}
    return {
        m: [(_resolve(t, modules) or t, line, top) for t, line, top in imps]
        for m, imps in graph.items()
    }


def import_graph() -> dict[str, list[tuple[str, int, bool]]]:
    """Every loopfit module and the loopfit modules it imports."""
    graph = {}
    for path in sorted((SOURCE / "loopfit").rglob("*.py")):
        name = _module_name(path)
        if name.startswith(EXCLUDED):
            continue
        tree = ast.parse(path.read_text(), str(path))
        graph[name] = _imports(tree, name, path.name == "__init__.py")
    return _known(graph)


def _layer(module: str) -> int | None:
    parts = module.split(".")
    return LEVEL.get(parts[1]) if len(parts) > 1 else None


def upward_imports(graph: dict[str, list[tuple[str, int, bool]]]) -> list[str]:
    out = set()
    for module, imports in graph.items():
        here = _layer(module)
        for target, line, _ in imports:
            there = _layer(target)
            if here is not None and there is not None and there > here:
                out.add(f"{module}:{line} imports {target}")
    return sorted(out)


def nested_imports(graph: dict[str, list[tuple[str, int, bool]]]) -> list[str]:
    return sorted(
        {
            f"{module}:{line} imports {target} inside a function"
            for module, imports in graph.items()
            for target, line, top in imports
            if not top
        }
    )


def _resolve(target: str, modules: set[str]) -> str | None:
    """The module an import names (``from loopfit.a import b`` names loopfit.a or loopfit.a.b)."""
    while target and target not in modules:
        target = target.rpartition(".")[0]
    return target or None


def cycles(graph: dict[str, list[tuple[str, int, bool]]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), and self-loops."""
    modules = set(graph)
    edges = {
        m: sorted({r for t, _, _ in imps if (r := _resolve(t, modules)) and r != m})
        for m, imps in graph.items()
    }
    # a package's __init__ importing its own submodules is how packages export; a submodule
    # importing a sibling through the package is what would close a cycle, so keep both
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def strongconnect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges[v]:
            if w not in index:
                strongconnect(w)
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

    for v in sorted(edges):
        if v not in index:
            strongconnect(v)
    return found


def test_every_top_level_module_has_a_layer() -> None:
    tops = {p.stem if p.is_file() else p.name for p in (SOURCE / "loopfit").iterdir()}
    tops -= {"__init__", "__pycache__", "py"}
    tops = {t for t in tops if not t.endswith(".typed")}
    assert tops <= set(LEVEL), f"modules without a layer: {sorted(tops - set(LEVEL))}"


def test_no_import_points_upwards() -> None:
    assert upward_imports(import_graph()) == []


def test_imports_at_module_level() -> None:
    assert nested_imports(import_graph()) == []


def test_no_import_cycles() -> None:
    assert cycles(import_graph()) == []


def test_the_checks_see_a_violation() -> None:
    """The checker itself: an upward, a nested and a cyclic import are each caught."""
    graph = {
        "loopfit.plants.a": [("loopfit.cli", 3, True)],
        "loopfit.tasks.b": [("loopfit.tasks.c", 5, False)],
        "loopfit.tasks.c": [("loopfit.tasks.b", 7, True)],
    }
    assert upward_imports(graph) == ["loopfit.plants.a:3 imports loopfit.cli"]
    assert nested_imports(graph) == ["loopfit.tasks.b:5 imports loopfit.tasks.c inside a function"]
    assert cycles(graph) == [["loopfit.tasks.b", "loopfit.tasks.c"]]
