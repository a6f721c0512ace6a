"""The views' shared fixture: a :class:`app.views.scene.view.SceneView` shown at the test
module's ``W x H``."""

import pytest


@pytest.fixture
def view(qtbot, request):
    from app.views.scene.view import SceneView

    size = (request.module.W, request.module.H)
    v = SceneView(window_size=size)
    v.widget.show()
    qtbot.waitExposed(v.widget)
    assert tuple(v.plotter.window_size) == size
    yield v
    v.close()
