"""The viewer's modules import each other without a cycle, and the model imports no controller nor view.

Every import counts, the ones inside functions too (a lazy import still ties two modules).
The modules are read with :mod:`ast`, nothing is imported.
"""

import pytest


@pytest.fixture(scope="module")
def app_graph(import_graph):
    return import_graph("app")


def test_the_walk_sees_the_imports(app_graph):
    assert "app.model.state" in app_graph.graph["app.controllers.controller"]
    assert "app.views.scene.view" in app_graph.graph["app.views.scene.figure"]


def test_no_import_cycle_between_app_modules(app_graph):
    assert app_graph.cycles() == []


def test_the_model_imports_no_controller_nor_view(app_graph):
    bad = [
        f"{m} -> {d}"
        for m, deps in app_graph.graph.items()
        if m.startswith("app.model")
        for d in deps
        if not d.startswith("app.model")
    ]
    assert bad == []


def test_no_module_over_500_lines(app_graph):
    long = {n: len(p.read_text().splitlines()) for n, p in app_graph.modules.items()}
    assert {n: k for n, k in long.items() if k > 500} == {}


def test_the_views_import_no_controller_but_the_window_that_composes_them(app_graph):
    bad = [
        f"{m} -> {d}"
        for m, deps in app_graph.graph.items()
        if m.startswith("app.views") and m != "app.views.main_window"
        for d in deps
        if d.startswith("app.controllers")
    ]
    assert bad == []
