"""Rows of the candidate list, candidate surfaces, and the heat map of the distance to the
simplified model.

The candidates of every kind are the engine's (:mod:`houghcore.detectors.engine`, see
:mod:`app.controllers.controller`); the selected kind ``state.kind`` picks the engine run whose
ranking is listed. After every edit the job "error" measures the current result as a
reader of the written file gets it (the simplified OBJ decoded): the distance of the
ORIGINAL vertices to it (the "error" layer) and ``houghcore.assess.error.compare_meshes`` (the
Table I panel's Hausdorff and RMS), the figures ``table --error`` prints.

The job function has no Qt; :class:`Kinds` is a collaborator of
:class:`app.controllers.controller.Controller`.
"""

from __future__ import annotations

import numpy as np
from qtpy.QtCore import QTimer

from app.model.primitives import center_of, summary, surface, trimmed_surface
from app.model.state import PeakRow

BACKGROUND_MS = 700  # trimming and the error map start after this long without an edit


# -- jobs (worker thread, no Qt) -----------------------------------------------------------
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
    from houghcore.model.decode import decoded_model
    from houghcore.pipeline import simplify

    report(f"decoding {len(primitives)} primitive(s)", 1, 3)
    dv, df = decoded_model(mesh, simplify(mesh, list(primitives)))
    yield None
    report(f"distances of {len(mesh.vertices):,} vertices", 2, 3)
    d = point_to_mesh_distance(mesh.vertices, dv, df)
    yield None
    report("sampling both surfaces", 3, 3)
    return d, compare_meshes(mesh, dv, df)


def trimmed_surfaces(mesh, substitutions):
    """Yield ``{substitution: (vertices, faces)}`` for each accepted primitive in turn: its
    surface inside its region's loops (:func:`app.model.primitives.trimmed_surface`), on the
    mesh's working vertices and faces (a job that stops between two primitives when stale)."""
    from app.controllers.workers import report
    from houghcore.io.objsize import working_parts

    vertices, faces = working_parts(mesh)
    for i, s in enumerate(substitutions):
        report("primitive", i + 1, len(substitutions))
        yield {s: trimmed_surface(s.primitive(), vertices, faces)}


# -- list rows ----------------------------------------------------------------------------
def row_of(rank: int, cand) -> PeakRow:
    """The list row of an engine ``Candidate``: kind, faces, error, bytes saved; a sphere's
    votes and cube size too."""
    prim, prov = cand.primitive, cand.provenance
    sphere = prim.kind == "sphere"
    return PeakRow(
        rank,
        tuple(int(v) for v in prov.get("cell", (0, 0, 0))) if sphere else (0, 0, 0),
        float(prov.get("votes", 0.0)) if sphere else float(len(prim.faces)),
        center_of(prim),
        float(prim.radius) if prim.kind in ("sphere", "cylinder") else None,
        len(prim.faces),
        status=prim.kind,
        kind=prim.kind,
        summary=summary(prim),
        error=float(cand.error),
        bytes_saved=int(cand.bytes_saved),
        cell_size=float(prov["cell_size"]) if sphere and "cell_size" in prov else None,
    )


# -- the controller's part --------------------------------------------------------------------
class Kinds:
    """The kind selector and the error map; a collaborator of the controller.

    Trimming and the error map are background work: after an edit they start once the edits
    pause for :data:`BACKGROUND_MS` (at once when synchronous), and an edit stops them at
    their next stage, so the edit's candidates (the user's job, :data:`app.controllers.workers.USER`)
    never wait behind seconds of measuring."""

    def __init__(self, ctx, analysis, *, parent=None) -> None:
        self.ctx, self.analysis = ctx, analysis
        self.error_distances = None  # (n_vertices,) distances of the last error job
        self._drawn: dict = {}  # substitution -> its trimmed surface, for the mesh loaded
        self._drawn_mesh = None  # the mesh they were trimmed on
        self._want_error = False  # an error map is due
        self.timer = QTimer(parent)  # background work waits for a pause in the edits
        self.timer.setSingleShot(True)
        self.timer.setInterval(BACKGROUND_MS)
        self.timer.timeout.connect(self._start_background)

    def clear(self) -> None:
        self.timer.stop()
        self._want_error = False
        self.error_distances = None
        self._drawn.clear()
        self._drawn_mesh = None

    def on_kind(self, value, old=None) -> None:
        """Another kind's engine run: listed at once when cached, else computed in the worker."""
        ctx, an = self.ctx, self.analysis
        if ctx.quiet or ctx.loaded is None:
            return
        ctx.clear_error()
        an.timer.stop()
        with ctx.quietly():
            ctx.state.peaks, ctx.state.peak_index, ctx.state.candidate = (), 0, None
        an.view = None
        if an.engine_key() not in an.states:
            ctx.scene.set_peaks(None, None)
            an.draw_current_peak()
            ctx.scene.render()
        an.request_analysis()

    # -- accepted primitives and the error map ----------------------------------------------
    def draw_accepted(self) -> None:
        """Spheres whole; the other kinds inside their regions' loops (as the file holds
        them), trimmed in the worker once per substitution: until then the whole surface."""
        acc = self.ctx.state.accepted
        mesh = self.ctx.loaded.mesh if self.ctx.loaded is not None else None
        if self._drawn_mesh is not mesh:
            self._drawn.clear()
            self._drawn_mesh = mesh
        others = [s for s in acc if s.kind != "sphere"]
        self.ctx.scene.set_accepted_spheres(
            [(np.asarray(s.center), s.radius) for s in acc if s.kind == "sphere"],
            surfaces=[self._drawn.get(s) or surface(s.primitive()) for s in others],
            surface_kinds=[s.kind for s in others],
        )
        if any(s not in self._drawn for s in others) and mesh is not None:
            self._schedule()

    def request_error(self) -> None:
        self._want_error = True
        self._schedule()

    def _schedule(self) -> None:
        if self.ctx.runner.synchronous:
            return self._start_background()
        for kind in ("trim", "error"):  # stale now: they stop at their next stage
            self.ctx.runner.cancel(kind)
        self.timer.start()  # (again: the work waits for the edits to pause)

    def _start_background(self) -> None:
        loaded = self.ctx.loaded
        if loaded is None or self.ctx.shut:
            return
        mesh, acc = loaded.mesh, self.ctx.state.accepted
        missing = [s for s in acc if s.kind != "sphere" and s not in self._drawn]
        if missing:
            self.ctx.runner.submit(
                "trim",
                trimmed_surfaces,
                mesh,
                missing,
                label="Trimming the primitives",
                on_yield=lambda got: self._on_trimmed(mesh, got),
                on_error=self.ctx.fail,
                lane="side",  # arrays in, arrays out: never in the way of the user's job
            )
        if self._want_error:
            self._want_error = False
            self.ctx.runner.submit(
                "error",
                error_map,
                mesh,
                [s.primitive() for s in acc],
                label="Measuring the error",
                on_done=self._on_error_map,
                on_error=self.ctx.fail,
                lane="side",
            )

    def _on_trimmed(self, mesh, got: dict) -> None:
        if self.ctx.loaded is None or mesh is not self.ctx.loaded.mesh:
            return  # another mesh since
        self._drawn.update(got)
        self.draw_accepted()
        self.ctx.scene.render()

    def _on_error_map(self, result) -> None:
        d, report = result
        self.error_distances = d
        self.ctx.state.error_report = report
        m = self.ctx.loaded.mesh
        # in % of the diagonal, as Table I's errors (the layer's bar says so)
        self.ctx.scene.set_error_map(m.vertices, m.faces, 100.0 * np.asarray(d) / (m.diagonal or 1.0))
        self.ctx.scene.render()
