"""The model: the evented state (:mod:`app.model.state`), its undo history, the workspace file,
and the autosave, recovery and session lock of workspaces. No controller and no view is imported here."""
