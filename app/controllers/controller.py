"""The one controller: reacts to the state, runs houghcore off the GUI thread, drives the 3-D view.

It builds no widgets. It listens to the state's input fields (cube size, current peak,
substitutions, layer styles, ...), runs the one detection engine (:mod:`houghcore.detectors.engine`)
through :class:`app.controllers.workers.Runner`, writes the results back into the state (the panels
redraw from there) and draws the 3-D view only through :class:`app.views.scene.view.SceneView`'s
methods, with one ``render()`` per change.

:class:`Controller` is composed of one collaborator per concern, each holding the shared
:class:`~app.controllers._context.Context` (state, scene, runner, history, the mesh shown) and
the collaborators it uses, never another one's private attributes:

* :class:`~app.controllers.analysis.Analysis` (``analysis``): cube size, engine states (cached
  per kind, cube size and accepted substitutions, so undo, redo and switching the kind are a
  lookup), the candidate list and the current candidate;
* :class:`~app.controllers.display.Display` and :class:`~app.controllers.display.Lod`
  (``display``, ``lod``): display settings, camera presets and the level-of-detail copy of a
  large mesh;
* :class:`~app.controllers.kinds.KindSelector` (``selector``): the kind of the candidate list;
* :class:`~app.controllers.surfaces.AcceptedSurfaces` (``surfaces``): the accepted primitives
  drawn, trimmed to their loops in the background;
* :class:`~app.controllers.error_map.ErrorMap` (``error_map``): the distance to the simplified
  model (the "error" layer, Table I's errors), measured in the background;
* :class:`~app.controllers.edits.Edits` (``edits``): accept, reject, remove, clear, undo, redo;
* :class:`~app.controllers.files.Files` (``files``): export, Table I, workspaces, images.

Views and tests address the collaborators themselves (``controller.edits.accept()``,
``controller.files.save_workspace(path)``, ``controller.analysis.current_fit()``); the
controller forwards none of their commands. It opens meshes, writes the state of a new one and
tells each collaborator through the context's ``opening``, ``showing`` and ``opened`` signals,
to which each subscribes on its own; and it cancels and shuts down. Its state handlers connect
with a low priority, so the views have seen a value before the controller corrects it (a
refused cube size snaps back everywhere).
"""

from __future__ import annotations

import os

import numpy as np
from qtpy.QtCore import QObject

from app.controllers import jobs
from app.controllers._context import Context, Opened, message
from app.controllers.analysis import DEBOUNCE_MS, Analysis
from app.controllers.display import Display, Lod
from app.controllers.edits import Edits
from app.controllers.error_map import ErrorMap
from app.controllers.files import Files
from app.controllers.kinds import KindSelector
from app.controllers.surfaces import AcceptedSurfaces
from app.controllers.workers import USER, JobKind
from app.model import workspace as wsio
from app.model.history import History
from app.model.state import TOP_PEAKS, AppState, MeshInfo

__all__ = ["Controller", "message"]

LOW = -100  # connection priority of the controller's state handlers
LOD_FACES = 200_000  # meshes with more faces get a level-of-detail copy, drawn while interacting
LOD_TARGET = 100_000  # faces of that copy


class Controller(QObject):
    """Wires :class:`AppState` to houghcore and to a ``SceneView``."""

    def __init__(
        self,
        state: AppState,
        scene,
        *,
        synchronous: bool = False,
        debounce_ms: int = DEBOUNCE_MS,
        params=None,
        top: int = TOP_PEAKS,
        parent=None,
    ) -> None:
        super().__init__(parent)
        from app.controllers.workers import Runner

        self.state, self.scene = state, scene
        self.runner = Runner(synchronous=synchronous, parent=self)
        self.runner.activity.connect(self._on_activity)
        self.history = History()
        self.ctx = ctx = Context(state, scene, self.runner, self.history)
        self.lod = Lod(ctx, busy=lambda: self.analysis.busy(), faces=LOD_FACES, target=LOD_TARGET, parent=self)
        self.analysis: Analysis = Analysis(ctx, self.lod, params=params, top=top, debounce_ms=debounce_ms, parent=self)
        self.display = Display(ctx, self.analysis, parent=self)
        self.selector = KindSelector(ctx, self.analysis)
        self.surfaces = AcceptedSurfaces(ctx, parent=self)
        self.error_map = ErrorMap(ctx, parent=self)
        self.edits = Edits(ctx, self.analysis, self.surfaces, self.error_map, self.display, parent=self)
        self.analysis.on_shown, self.analysis.on_failed = self.edits.run_queued, self.edits.on_analysis_failed
        self.files = Files(ctx, self.analysis, open=self.open)
        self._restore: wsio.Workspace | None = None
        self._recovered = False  # the workspace being restored is an autosave
        an, dp = self.analysis, self.display
        ev = state.events
        for name, cb in (
            ("cell_size", an.on_cell_size),
            ("peak_index", an.on_peak_index),
            ("accepted", self.edits.on_substitutions),
            ("rejected", self.edits.on_substitutions),
            ("layers", dp.on_layers),
            ("normals_length", dp.on_normals),
            ("volume_threshold", dp.on_volume),
            ("volume_mode", dp.on_volume),
            ("show_scalar_bar", dp.on_scalar_bar),
            ("up_axis", dp.on_up_axis),
            ("dragging", an.on_dragging),
            ("kind", self.selector.on_kind),
        ):
            getattr(ev, name).connect(cb, priority=LOW)

    # == opening ===========================================================================
    def open(self, path, *, restore: wsio.Workspace | None = None, recovered: bool = False) -> None:
        """Load a mesh file in the worker; ``restore`` a workspace once it is loaded.

        ``recovered``: the workspace is an autosave (crash recovery), not the user's file:
        its substitutions count as unsaved (:meth:`unsaved_edits`) until exported or saved."""
        self._restore, self._recovered = restore, bool(recovered and restore is not None)
        self.runner.submit(
            JobKind.LOAD,
            jobs.load,
            os.fspath(path),
            label=f"Loading {os.path.basename(path)}",
            on_done=self._on_loaded,
            on_error=self.ctx.fail,
            priority=USER,
        )

    def open_mesh(self, mesh, *, sha256: str = "") -> None:
        """Show an in-memory :class:`houghcore.io.load.Mesh` (tests, synthetic meshes)."""
        self._restore, self._recovered = None, False
        self.runner.submit(
            JobKind.LOAD,
            jobs.prepare,
            mesh,
            sha256=sha256,
            label="Preparing mesh",
            on_done=self._on_loaded,
            on_error=self.ctx.fail,
        )

    def show_loaded(self, loaded: jobs.Loaded, *, restore: wsio.Workspace | None = None) -> None:
        """Show a mesh already read with :func:`app.controllers.jobs.load` (headless figure mode)."""
        self._restore, self._recovered = restore, False
        self._on_loaded(loaded)

    def _on_loaded(self, loaded: jobs.Loaded) -> None:
        """Show a mesh just loaded: the state written for it and each collaborator told
        (:class:`~app.controllers._context.Context`'s ``opening``, ``showing``, ``opened``)."""
        ws, self._restore = self._restore, None
        recovered, self._recovered = self._recovered, False
        if ws is not None:
            try:  # refused before anything of the mesh shown changes
                wsio.check_faces(ws, loaded.mesh.n_faces)
                wsio.parameters(ws, self.analysis.base_params)
            except wsio.WorkspaceError as exc:
                return self.ctx.fail(exc)
        ctx, scene, mesh, st = self.ctx, self.scene, loaded.mesh, self.state
        guess = jobs.guess_up(mesh) if ws is None and not ctx.up_chosen else None
        opened = Opened(loaded, ws, recovered, guess)
        ctx.loaded = loaded
        lo, hi = mesh.bounds
        longest = float(np.max(hi - lo)) or 1.0
        name = os.path.basename(mesh.path) if mesh.path else "mesh"
        with ctx.quietly():
            st.mesh_path = mesh.path or ""
            st.mesh = MeshInfo(name, mesh.n_vertices, mesh.n_faces, mesh.diagonal, loaded.sha256)
            st.cell_size_range = (longest / 400.0, longest / 6.0)
            st.accepted, st.rejected, st.peaks, st.candidate, st.table = (), (), (), None, None
            st.error_report, st.own_errors = None, ()
            st.peak_index, st.grid_shape, st.error = 0, (), ""
            ctx.opening.emit(opened)  # each forgets the last mesh; the workspace's fields
            st.up_axis = guess[0] if guess else (st.up_axis if ws is not None or ctx.up_chosen else "z")
            st.can_undo = st.can_redo = False
        scene.set_up_axis(st.up_axis)
        scene.set_mesh(mesh.vertices, mesh.faces)  # fits the camera to this mesh
        ctx.showing.emit(opened)  # what the state holds, drawn over it
        if ws is not None and ws.camera:
            scene.restore_camera(ws.camera)
        scene.render()  # the first frame: the mesh alone, at once
        if guess:  # said now, and before the candidates' line when they come
            ctx.report(f"{name}: {opened.guess_note}")
        if ws is not None and ws.sha256 and loaded.sha256 and ws.sha256 != loaded.sha256:
            st.error = (
                f"{name} has changed since the workspace was saved (sha256 mismatch); substitutions may not fit it"
            )
            opened.notes.append(" (sha256 mismatch)")
        note = "".join(opened.notes)
        st.status = f"Opened {name}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces{note}"
        ctx.opened.emit(opened)  # each starts its work

    # == busy, cancel, errors ==============================================================
    def _on_activity(self, text: str) -> None:
        self.state.busy_counts = self.runner.counts() if text else ()
        self.state.busy = text

    def cancel(self) -> None:
        """Stop the running work; the last good result stays on screen."""
        kinds = self.runner.cancel()
        self.analysis.timer.stop()
        note = self.edits.drop_queued("cancelled")
        if JobKind.ANALYSIS in kinds or self.state.cell_size != self.analysis.good_cell_size:
            self.analysis.revert_cell_size()
        if kinds or note:
            self.ctx.report("Cancelled; showing the previous result" + note)

    def shutdown(self, *, wait: bool = True) -> None:
        """Stop the work; ``wait=False`` (closing the window) waits for nothing: a running
        vote is abandoned (:meth:`app.controllers.workers.Runner.abandon`)."""
        self.analysis.timer.stop()
        self.display.timer.stop()
        self.ctx.shut = True  # no background job starts after this
        self.lod.timer.stop()
        self.analysis.prefetch_timer.stop()
        self.surfaces.timer.stop()
        self.error_map.timer.stop()
        self.edits.frame_timer.stop()
        if wait:
            self.runner.shutdown()
        else:
            self.runner.abandon()
