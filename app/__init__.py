"""hough-simplify viewer/editor (PySide6 + pyvistaqt) on top of the headless :mod:`houghcore`.

Model (:mod:`app.model`): one psygnal-evented state (:mod:`app.model.state`), its undo history,
the workspace file, autosave and recovery. Controllers (:mod:`app.controllers`):
:class:`app.controllers.controller.Controller`, composed of collaborators (analysis, display, kinds,
edits, files); work in :mod:`app.controllers.jobs` via :mod:`app.controllers.workers`.
Views (:mod:`app.views`): the 3-D scene (:mod:`app.views.scene`) and the panels, composed by
:mod:`app.views.main_window`.
"""
