"""The accepted primitives in the 3-D view: balls (spheres) whole, the other kinds inside their
regions' loops, as the written file holds them (trimmed in the background).

The job function has no Qt; :class:`AcceptedSurfaces` is a collaborator of
:class:`app.controllers.controller.Controller`.
"""

from __future__ import annotations

import numpy as np
from qtpy.QtCore import QTimer

from app.controllers.workers import JobKind
from app.model.primitives import ball, surface, trimmed_surface

BACKGROUND_MS = 700  # trimming and the error map start after this long without an edit


# -- the job (worker thread, no Qt) ----------------------------------------------------------
def trimmed_surfaces(mesh, substitutions):
    """Yield ``{substitution: (vertices, faces)}`` for each accepted primitive in turn: its
    surface inside its region's loops (:func:`app.model.primitives.trimmed_surface`), on the
    mesh's working vertices and faces (a job that stops between two primitives when stale)."""
    from app.controllers.workers import report
    from houghcore.io.objsize import working_parts

    vertices, faces = working_parts(mesh)
    for i, s in enumerate(substitutions):
        report("primitive", i + 1, len(substitutions))
        yield {s: trimmed_surface(s.primitive, vertices, faces)}


# -- the controller's part --------------------------------------------------------------------
class AcceptedSurfaces:
    """Draws ``state.accepted``; the surfaces other than spheres are trimmed to their loops in
    the background: after an edit, once the edits pause for :data:`BACKGROUND_MS` (at once
    when synchronous), and an edit stops the trimming at its next primitive, so the edit's
    candidates (the user's job) never wait behind it. Until trimmed, the whole surface."""

    def __init__(self, ctx, *, parent=None) -> None:
        self.ctx = ctx
        self._drawn: dict = {}  # substitution -> its trimmed surface, for the mesh loaded
        self._drawn_mesh = None  # the mesh they were trimmed on
        self.timer = QTimer(parent)  # the trimming waits for a pause in the edits
        self.timer.setSingleShot(True)
        self.timer.setInterval(BACKGROUND_MS)
        self.timer.timeout.connect(self._start)
        ctx.opening.connect(lambda opened: self.clear())

    def clear(self) -> None:
        self.timer.stop()
        self._drawn.clear()
        self._drawn_mesh = None

    def draw(self) -> None:
        """Spheres whole; the other kinds inside their regions' loops (as the file holds
        them), trimmed in the worker once per substitution: until then the whole surface."""
        acc = self.ctx.state.accepted
        mesh = self.ctx.loaded.mesh if self.ctx.loaded is not None else None
        if self._drawn_mesh is not mesh:
            self._drawn.clear()
            self._drawn_mesh = mesh
        balls = [ball(s.primitive) for s in acc]
        others = [s for s, b in zip(acc, balls) if b is None]
        self.ctx.scene.set_accepted_spheres(
            [(np.asarray(b[0]), b[1]) for b in balls if b is not None],
            surfaces=[self._drawn.get(s) or surface(s.primitive) for s in others],
            surface_kinds=[s.kind for s in others],
        )
        if any(s not in self._drawn for s in others) and mesh is not None:
            self._schedule()

    def _schedule(self) -> None:
        if self.ctx.runner.synchronous:
            return self._start()
        self.ctx.runner.cancel(JobKind.TRIM)  # stale now: it stops at its next primitive
        self.timer.start()  # (again: the work waits for the edits to pause)

    def _start(self) -> None:
        loaded = self.ctx.loaded
        if loaded is None or self.ctx.shut:
            return
        mesh = loaded.mesh
        missing = [s for s in self.ctx.state.accepted if ball(s.primitive) is None and s not in self._drawn]
        if missing:
            self.ctx.runner.submit(
                JobKind.TRIM,
                trimmed_surfaces,
                mesh,
                missing,
                label="Trimming the primitives",
                on_yield=lambda got: self._on_trimmed(mesh, got),
                on_error=self.ctx.fail,
                lane="side",  # arrays in, arrays out: never in the way of the user's job
            )

    def _on_trimmed(self, mesh, got: dict) -> None:
        if self.ctx.loaded is None or mesh is not self.ctx.loaded.mesh:
            return  # another mesh since
        self._drawn.update(got)
        self.draw()
        self.ctx.scene.render()
