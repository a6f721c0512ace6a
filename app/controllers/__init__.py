"""The controllers: :class:`app.controllers.controller.Controller` observes the state, runs houghcore
off the GUI thread (:mod:`app.controllers.jobs` through :mod:`app.controllers.workers`) and drives the
3-D view; it is composed of one collaborator per concern (kinds, edits, files)."""
