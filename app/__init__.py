"""hough-simplify viewer/editor (PySide6 + pyvistaqt) on top of the headless :mod:`houghcore`.

Model: :mod:`app.state` (one psygnal-evented state). Controller: :mod:`app.controller`
(with :mod:`app.edits`, :mod:`app.files`; work in :mod:`app.jobs` via :mod:`app.workers`).
Views: :mod:`app.scene_view` and the panels; composed by :mod:`app.main_window`.
"""
