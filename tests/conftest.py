"""Shared fixtures, and one warm-up of the compiled kernels before any test; GUI tests get Xvfb
from tests/app/conftest.py."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_MODELS = REPO.parent / "shared" / "models"


def pytest_sessionstart(session) -> None:
    """Compile every kernel the engine runs once, here, or load it from numba's on-disk cache
    (``cache=True`` on every kernel; tests/test_layering.py checks it). Every later process
    of the run (the CLI and batch subprocesses, the viewer's worker threads) then loads them
    instead of compiling, and no test's timeout includes a compilation (a clean clone spends
    about 40 s here, a warm one about 3 s)."""
    from houghcore import synthetic as S
    from houghcore.api import detect, from_arrays
    from houghcore.assess.error import warmup as warm_error
    from houghcore.vote.dense import warmup as warm_votes

    warm_votes()
    warm_error()
    parts = (
        S.icosphere(radius=1.0, subdivisions=3),
        *S.closed_cylinder((3, 0, 0), 0.5, 2.0),
        S.cone((0, 3, 0), 30.0, 0.5, 2.0),
        S.torus((3, 3, 0), 1.0, 0.3),
        S.box((6, 0, 0), (1, 1, 1), 2),
    )
    scene = S.combine(*parts)
    detect(from_arrays(scene.vertices, scene.faces), kinds="all", objective="coverage")


@pytest.fixture
def shared_models() -> Path:
    """../shared/models, or skip when this checkout has no shared folder beside it."""
    if not (SHARED_MODELS / "cow.obj").is_file():
        pytest.skip(f"real meshes not available at {SHARED_MODELS}")
    return SHARED_MODELS


class ImportGraph:
    """Which modules of a package import which, read with :mod:`ast` (nothing is imported).

    Every import counts, those inside functions and under ``TYPE_CHECKING`` too: a lazy import
    still ties two modules. ``graph[name]`` is the set of the package's modules ``name``
    imports (a name imported from a module counts as that module)."""

    def __init__(self, package: str) -> None:
        import importlib

        self.package = package
        self.root = Path(importlib.import_module(package).__file__).parent
        self.modules = {self._name(p): p for p in sorted(self.root.rglob("*.py")) if "__pycache__" not in p.parts}
        self.graph = {name: self._imports(name) for name in self.modules}

    def cycles(self) -> list:
        return import_cycles(self.graph)

    def _name(self, path: Path) -> str:
        parts = (self.package,) + path.relative_to(self.root).with_suffix("").parts
        return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)

    def _resolve(self, module: str, level: int, importer: str) -> str:
        if not level:
            return module
        package = importer.split(".") if self.modules[importer].name == "__init__.py" else importer.split(".")[:-1]
        return ".".join(package[: len(package) - (level - 1)] + ([module] if module else []))

    def _owner(self, name: str) -> str | None:
        """The module that ``name`` (a module, or a name inside one) lives in."""
        while name and name not in self.modules:
            name = name.rpartition(".")[0]
        return name or None

    def _imports(self, name: str) -> set:
        import ast

        out = set()
        for node in ast.walk(ast.parse(self.modules[name].read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = self._resolve(node.module or "", node.level, name)
                targets = [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            for target in targets:
                if target == self.package or target.startswith(self.package + "."):
                    owner = self._owner(target)
                    if owner is not None and owner not in (name, self.package):
                        out.add(owner)
        return out


def import_cycles(graph: dict) -> list:
    """Strongly connected components of more than one module (Tarjan), each sorted."""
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


@pytest.fixture(scope="session")
def import_graph():
    """``import_graph(package)``: its :class:`ImportGraph` (``.cycles()``: its import circles);
    ``import_graph.cycles_of(graph)``: the circles of any graph."""
    made: dict = {}

    def make(package: str) -> ImportGraph:
        if package not in made:
            made[package] = ImportGraph(package)
        return made[package]

    make.cycles_of = import_cycles  # type: ignore[attr-defined]
    return make
