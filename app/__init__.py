"""hough-simplify viewer/editor (PySide6 + pyvistaqt) on top of the headless :mod:`houghcore`.

Model: :mod:`app.model.state` (one psygnal-evented state). Controller: :mod:`app.controllers.controller`
(with :mod:`app.controllers.edits`, :mod:`app.controllers.files`; work in :mod:`app.controllers.jobs` via :mod:`app.controllers.workers`).
Views: :mod:`app.views.scene.view` and the panels; composed by :mod:`app.views.main_window`.
"""
