"""What the controller's collaborators share (:class:`Context`), and the status-bar wording of an error."""

from __future__ import annotations

import contextlib


def message(exc: BaseException) -> str:
    """One line for the status bar."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, MemoryError):
        text = "not enough memory for this grid (use a larger cube size)"
    return text


class Context:
    """The state, the 3-D view, the job runner and the undo history of one controller, the
    mesh shown (``loaded``, a :class:`app.controllers.jobs.Loaded` or None) and whether the
    controller is writing the state itself (:meth:`quietly`: its own state handlers then
    ignore the events). Each collaborator holds this object, nothing of the others' insides."""

    def __init__(self, state, scene, runner, history) -> None:
        self.state, self.scene, self.runner, self.history = state, scene, runner, history
        self.loaded = None
        self.quiet = 0  # > 0: the state handlers ignore events (the controller's own writes)
        self.shut = False  # shut down: no background job starts
        self.up_chosen = False  # the up axis was set by the user (menu, --up): never guessed

    @contextlib.contextmanager
    def quietly(self):
        """Write the state without the controller's handlers reacting to it."""
        self.quiet += 1
        try:
            yield
        finally:
            self.quiet -= 1

    def report(self, text: str) -> None:
        """A command succeeded: its message in the status bar, and any earlier error, now
        stale, cleared (it would still be shown, and grabbed into a window image)."""
        self.state.error = ""
        self.state.status = text

    def clear_error(self) -> None:
        """A user action succeeded (a peak, a kind or a cube size shown): an error from an
        earlier action is stale and goes (the status line turns back from red)."""
        if self.state.error:
            self.state.error = ""

    def fail(self, exc) -> None:
        self.state.error = message(exc)
