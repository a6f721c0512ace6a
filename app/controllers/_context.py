"""What the controller's collaborators share (:class:`Context`), and the status-bar wording of an error."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from psygnal import Signal

if TYPE_CHECKING:
    from app.controllers.jobs import Loaded


def message(exc: BaseException) -> str:
    """One line for the status bar."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, MemoryError):
        text = "not enough memory for this grid (use a larger cube size)"
    return text


@dataclass
class Opened:
    """A mesh newly shown, as :class:`Context`'s signals carry it to each collaborator.

    ``loaded`` is the :class:`app.controllers.jobs.Loaded` mesh, ``workspace`` the
    :class:`app.model.workspace.Workspace` restored with it (None: none), ``recovered`` whether
    that is an autosave, ``guess`` the ``(axis, why)`` up axis guessed from the file (None: kept).
    A collaborator with something to say in the status line adds it to ``notes``."""

    loaded: Any
    workspace: Any = None
    recovered: bool = False
    guess: tuple | None = None
    notes: list = field(default_factory=list)

    @property
    def guess_note(self) -> str:
        """What the status line says of a guessed up axis ("" when none was guessed)."""
        if not self.guess:
            return ""
        return f"shown {self.guess[0].upper()} up ({self.guess[1]}; View > Up axis to change)"


class Context:
    """The state, the 3-D view, the job runner and the undo history of one controller, the
    mesh shown (``loaded``, a :class:`app.controllers.jobs.Loaded` or None) and whether the
    controller is writing the state itself (:meth:`quietly`: its own state handlers then
    ignore the events). Each collaborator holds this object, nothing of the others' insides.

    A newly loaded mesh is told to every collaborator by three signals, each carrying its
    :class:`Opened` and each handler connected by the collaborator itself, in the order the
    collaborators are made (lod, analysis, display, surfaces, error map, edits, files):

    * ``opening``: the state is being written (quietly) for the new mesh: forget the last one's
      work and caches, take the workspace's fields;
    * ``showing``: the mesh is in the 3-D view: draw what the state holds over it (styles,
      substitutions) before its first frame;
    * ``opened``: the first frame and the status line are shown: start the work (the cube
      size and the candidates, Table I, the level-of-detail copy).
    """

    opening = Signal(object)
    showing = Signal(object)
    opened = Signal(object)

    def __init__(self, state, scene, runner, history) -> None:
        self.state, self.scene, self.runner, self.history = state, scene, runner, history
        self.loaded: Loaded | None = None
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
