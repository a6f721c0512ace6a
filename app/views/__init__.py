"""The views: the main window, its actions and dialogs, the panels and the 3-D scene
(:mod:`app.views.scene`). They read and assign the state; they never import a controller
(the main window composes one, :func:`app.views.main_window.create_window`)."""
