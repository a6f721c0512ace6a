"""The viewer's modules import each other without a cycle, and the model imports no controller nor view.

Every import counts, the ones inside functions too (a lazy import still ties two modules).
The modules are read with :mod:`ast`, nothing is imported.
"""

import ast
from pathlib import Path

import app

ROOT = Path(app.__file__).parent


def _name(path: Path) -> str:
    parts = ("app",) + path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_name(p): p for p in sorted(ROOT.rglob("*.py")) if "__pycache__" not in p.parts}


def _resolve(module: str, level: int, importer: str) -> str:
    if not level:
        return module
    package = importer.split(".") if MODULES[importer].name == "__init__.py" else importer.split(".")[:-1]
    base = package[: len(package) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _owner(name: str) -> str | None:
    """The app module that ``name`` (a module, or a name inside one) lives in."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports(name: str) -> set:
    out = set()
    for node in ast.walk(ast.parse(MODULES[name].read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node.module or "", node.level, name)
            targets = [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        for target in targets:
            if target == "app" or target.startswith("app."):
                owner = _owner(target)
                if owner is not None and owner != name and owner != "app":
                    out.add(owner)
    return out


GRAPH = {name: imports(name) for name in MODULES}


def _cycles(graph: dict) -> list:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_walk_sees_the_imports():
    assert "app.model.state" in GRAPH["app.controllers.controller"]
    assert "app.views.scene.view" in GRAPH["app.views.scene.figure"]


def test_no_import_cycle_between_app_modules():
    assert _cycles(GRAPH) == []


def test_cycle_detection_works():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_model_imports_no_controller_nor_view():
    bad = [
        f"{m} -> {d}"
        for m, deps in GRAPH.items()
        if m.startswith("app.model")
        for d in deps
        if not d.startswith("app.model")
    ]
    assert bad == []


def test_no_module_over_500_lines():
    long = {n: len(p.read_text().splitlines()) for n, p in MODULES.items()}
    assert {n: k for n, k in long.items() if k > 500} == {}


def test_the_views_import_no_controller_but_the_window_that_composes_them():
    bad = [
        f"{m} -> {d}"
        for m, deps in GRAPH.items()
        if m.startswith("app.views") and m != "app.views.main_window"
        for d in deps
        if d.startswith("app.controllers")
    ]
    assert bad == []
