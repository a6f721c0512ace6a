"""The heat map of the distance to the simplified model, and the error figures of Table I.

After every edit the job "error" measures the current result as a reader of the written
file gets it (the simplified OBJ decoded): the distance of the ORIGINAL vertices to it (the
"error" layer) and ``houghcore.assess.error.compare_meshes`` (the Table I panel's Hausdorff
and RMS), the figures ``table --error`` prints.

The job function has no Qt; :class:`ErrorMap` is a collaborator of
:class:`app.controllers.controller.Controller`.
"""

from __future__ import annotations

import numpy as np
from qtpy.QtCore import QTimer

from app.controllers.surfaces import BACKGROUND_MS
from app.controllers.workers import JobKind


# -- the job (worker thread, no Qt) ----------------------------------------------------------
def error_map(mesh, primitives):
    """``(distances (n_vertices,), ErrorReport)`` of the mesh with ``primitives`` substituted,
    measured on what a reader of the written file gets, as ``table --error`` measures it:
    the simplified OBJ rebuilt from its lines and loops (``houghcore.model.decode.decoded_model``).

    A generator (a job): it yields between its stages, where a job made stale by a newer
    edit stops (on a CAD part the decoded model alone takes seconds) instead of holding the
    worker that the edit's candidates wait for."""
    from app.controllers.workers import report
    from houghcore.assess.error import compare_meshes
    from houghcore.closest import point_to_mesh_distance
    from houghcore.io.decoded import decoded_model
    from houghcore.pipeline import simplify

    report(f"decoding {len(primitives)} primitive(s)", 1, 3)
    dv, df = decoded_model(mesh, simplify(mesh, list(primitives)))
    yield None
    report(f"distances of {len(mesh.vertices):,} vertices", 2, 3)
    d = point_to_mesh_distance(mesh.vertices, dv, df)
    yield None
    report("sampling both surfaces", 3, 3)
    return d, compare_meshes(mesh, dv, df)


# -- the controller's part --------------------------------------------------------------------
class ErrorMap:
    """Measures the accepted substitutions in the background: after an edit, once the edits
    pause for :data:`~app.controllers.surfaces.BACKGROUND_MS` (at once when synchronous), and
    an edit stops the measuring at its next stage, so the edit's candidates (the user's job)
    never wait behind seconds of it."""

    def __init__(self, ctx, *, parent=None) -> None:
        self.ctx = ctx
        self.distances = None  # (n_vertices,) distances of the last error job
        self._wanted = False  # an error map is due
        self.timer = QTimer(parent)  # the measuring waits for a pause in the edits
        self.timer.setSingleShot(True)
        self.timer.setInterval(BACKGROUND_MS)
        self.timer.timeout.connect(self._start)
        ctx.opening.connect(lambda opened: self.clear())
        ctx.showing.connect(lambda opened: ctx.scene.set_error_map(None, None, None))

    def clear(self) -> None:
        self.timer.stop()
        self._wanted = False
        self.distances = None

    def request(self) -> None:
        """The substitutions changed: measure them once the edits pause."""
        self._wanted = True
        if self.ctx.runner.synchronous:
            return self._start()
        self.ctx.runner.cancel(JobKind.ERROR)  # stale now: it stops at its next stage
        self.timer.start()  # (again: the work waits for the edits to pause)

    def _start(self) -> None:
        loaded = self.ctx.loaded
        if loaded is None or self.ctx.shut or not self._wanted:
            return
        self._wanted = False
        self.ctx.runner.submit(
            JobKind.ERROR,
            error_map,
            loaded.mesh,
            [s.primitive for s in self.ctx.state.accepted],
            label="Measuring the error",
            on_done=self._on_done,
            on_error=self.ctx.fail,
            lane="side",
        )

    def _on_done(self, result) -> None:
        d, report = result
        self.distances = d
        self.ctx.state.error_report = report
        m = self.ctx.loaded.mesh
        # in % of the diagonal, as Table I's errors (the layer's bar says so)
        self.ctx.scene.set_error_map(m.vertices, m.faces, 100.0 * np.asarray(d) / (m.diagonal or 1.0))
        self.ctx.scene.render()
