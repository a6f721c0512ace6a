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
  (``display``, ``lod``): display settings and the level-of-detail copy of a large mesh;
* :class:`~app.controllers.kinds.Kinds` (``kinds``): the kind selector and the error map;
* :class:`~app.controllers.edits.Edits` (``edits``): accept, reject, remove, clear, undo, redo;
* :class:`~app.controllers.files.Files` (``files``): export, Table I, workspaces, images.

The controller itself opens meshes and exposes the commands. Its state handlers connect with
a low priority, so the views have seen a value before the controller corrects it (a refused
cube size snaps back everywhere).
"""

from __future__ import annotations

import os
from dataclasses import replace

import numpy as np
from qtpy.QtCore import QObject

from app.controllers import jobs
from app.controllers._context import Context, message
from app.controllers.analysis import DEBOUNCE_MS, Analysis
from app.controllers.display import Display, Lod
from app.controllers.edits import Edits
from app.controllers.files import Files
from app.controllers.kinds import Kinds
from app.controllers.workers import USER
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
        self.lod = Lod(ctx, busy=lambda: self.analysis.busy(), parent=self)
        self.analysis = Analysis(ctx, self.lod, params=params, top=top, debounce_ms=debounce_ms, parent=self)
        self.display = Display(ctx, self.analysis, parent=self)
        self.kinds = Kinds(ctx, self.analysis, parent=self)
        self.edits = Edits(ctx, self.analysis, self.kinds, self.display)
        self.analysis.on_shown, self.analysis.on_failed = self.edits.run_queued, self.edits.on_analysis_failed
        self.files = Files(ctx, self.analysis, open=self.open)
        self._restore: wsio.Workspace | None = None
        self._recovered = False  # the workspace being restored is an autosave
        self.lod_faces, self.lod_target = LOD_FACES, LOD_TARGET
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
            ("kind", self.kinds.on_kind),
        ):
            getattr(ev, name).connect(cb, priority=LOW)

    # == what the collaborators hold, as the controller's =====================================
    loaded = property(lambda self: self.ctx.loaded, doc="The mesh shown (:class:`app.controllers.jobs.Loaded`).")
    view = property(lambda self: self.analysis.view, doc="(key, EngineState, evidence, candidates listed) or None.")
    fixed_cell = property(lambda self: self.analysis.fixed_cell, doc="The user's cube size; None: the engine's scales.")
    top = property(lambda self: self.analysis.top, doc="How many candidates are listed.")
    debounce = property(lambda self: self.analysis.debounce, doc="Whether cube sizes and display knobs coalesce.")
    error_distances = property(lambda self: self.kinds.error_distances, doc="Distances of the last error map.")

    @property
    def base_params(self):
        """The parameters every engine run starts from (``Parameters()`` unless given)."""
        return self.analysis.base_params

    @base_params.setter
    def base_params(self, value) -> None:
        self.analysis.base_params = value

    @property
    def params(self):
        """The parameters of the mesh shown: a workspace's, else :attr:`base_params`."""
        return self.analysis.params

    @params.setter
    def params(self, value) -> None:
        self.analysis.params = value

    @property
    def figure(self) -> dict:
        """Figure settings saved with a workspace (the CLI's ``--size``, ``--scale``, ...)."""
        return self.files.figure

    @figure.setter
    def figure(self, value) -> None:
        self.files.figure = value

    @property
    def _show_engine(self):
        """(For benchmarks/bench_viewer.py, which wraps it.) :meth:`Analysis.show_engine`."""
        return self.analysis.show_engine

    @_show_engine.setter
    def _show_engine(self, fn) -> None:
        self.analysis.show_engine = fn

    # == opening ===========================================================================
    def open(self, path, *, restore: wsio.Workspace | None = None, recovered: bool = False) -> None:
        """Load a mesh file in the worker; ``restore`` a workspace once it is loaded.

        ``recovered``: the workspace is an autosave (crash recovery), not the user's file:
        its substitutions count as unsaved (:meth:`unsaved_edits`) until exported or saved."""
        self._restore, self._recovered = restore, bool(recovered and restore is not None)
        self.runner.submit(
            "load",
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
            "load",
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
        ws, self._restore = self._restore, None
        recovered, self._recovered = self._recovered, False
        if ws is not None:
            try:
                wsio.check_faces(ws, loaded.mesh.n_faces)
            except wsio.WorkspaceError as exc:
                return self.ctx.fail(exc)
        an, scene = self.analysis, self.scene
        an.reset(wsio.parameters(ws, an.base_params) if ws is not None else None)  # None: the base
        self.ctx.loaded = loaded
        self.kinds.clear()
        self.history.clear()
        mesh, st = loaded.mesh, self.state
        lo, hi = mesh.bounds
        longest = float(np.max(hi - lo)) or 1.0
        name = os.path.basename(mesh.path) if mesh.path else "mesh"
        with self.ctx.quietly():
            st.mesh_path = mesh.path or ""
            st.mesh = MeshInfo(name, mesh.n_vertices, mesh.n_faces, mesh.diagonal, loaded.sha256)
            st.cell_size_range = (longest / 400.0, longest / 6.0)
            st.accepted, st.rejected, st.peaks, st.candidate, st.table = (), (), (), None, None
            st.error_report, st.own_errors = None, ()
            st.peak_index, st.grid_shape, st.error = 0, (), ""
            if ws is not None:
                self.files.apply_workspace_fields(ws)
            guess = jobs.guess_up(mesh) if ws is None and not self.ctx.up_chosen else None
            st.up_axis = guess[0] if guess else (st.up_axis if ws is not None or self.ctx.up_chosen else "z")
            st.can_undo = st.can_redo = False
        if recovered:  # an autosave's work is in no file of the user's yet
            self.files.mark_unsaved()
        else:
            self.files.mark_saved()
        self.display.clear_layers()
        scene.set_up_axis(st.up_axis)
        self.lod.timer.stop()
        scene.set_mesh(mesh.vertices, mesh.faces)  # fits the camera to this mesh
        self.display.show_all_styles()
        scene.set_error_map(None, None, None)
        self.edits.draw_substitutions()
        if ws is not None and ws.camera:
            scene.restore_camera(ws.camera)
        scene.render()  # the first frame: the mesh alone, at once
        if guess:  # said now, and before the candidates' line when they come
            an.note = f"shown {guess[0].upper()} up ({guess[1]}; View > Up axis to change)"
            self.ctx.report(f"{name}: {an.note}")
        lo_s, hi_s = st.cell_size_range
        floor = an.smallest_cell(lo_s / 10.0, hi_s)  # what the cube-size box may go down to
        with self.ctx.quietly():
            st.cell_size_floor = floor if floor > lo_s / 10.0 else 0.0
            if floor > lo_s:  # the slider never offers a size that is refused
                st.cell_size_range = (floor, max(hi_s, floor))
        if an.fixed_cell is None:  # the engine's default scale (a workspace may fix s)
            from houghcore.detectors.registry import sphere_grids

            grids = sphere_grids(mesh, replace(an.params, cell_size=None, resolution=None))
            with self.ctx.quietly():
                st.cell_size = grids[-1].cell_size
        note = self.edits.drop_queued("another mesh was opened")
        if ws is not None and ws.sha256 and loaded.sha256 and ws.sha256 != loaded.sha256:
            st.error = (
                f"{name} has changed since the workspace was saved (sha256 mismatch); substitutions may not fit it"
            )
            note += " (sha256 mismatch)"
        st.status = f"Opened {name}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces{note}"
        if an.fixed_cell is not None:
            an.set_cell_size(an.fixed_cell, immediate=True)
        else:
            an.request_analysis()
        self.edits.request_table()
        if mesh.n_faces > self.lod_faces:
            self.runner.submit(
                "lod",
                jobs.lod_mesh,
                mesh.vertices,
                mesh.faces,
                self.lod_target,
                label="Simplifying the display copy",
                on_done=lambda vf, m=mesh: self.lod.on_lod(m, vf),
                on_error=self.ctx.fail,
            )

    # == the analysis ==========================================================================
    def grid_for(self, cell_size: float):
        """The accumulator grid of cube size ``cell_size`` (memory-checked), as the CLI makes it."""
        return self.analysis.grid_for(cell_size)

    def engine_params(self, kind: str | None = None):
        return self.analysis.engine_params(kind)

    def engine_key(self, kind: str | None = None) -> tuple:
        return self.analysis.engine_key(kind)

    def engine_state(self, key=None):
        return self.analysis.engine_state(key)

    def active_mask(self) -> np.ndarray:
        return self.analysis.active_mask()

    def current_fit(self):
        """The engine ``Candidate`` of the current row (None when none is shown)."""
        return self.analysis.current_fit()

    def curve_of(self, cand):
        return self.analysis.curve_of(cand)

    def shown_grid(self):
        return self.analysis.shown_grid()

    def analysis_is_current(self) -> bool:
        """True when the list shown is the engine state of the current kind, cube size and
        substitutions."""
        return self.analysis.is_current()

    def camera_preset(self, name: str) -> None:
        self.scene.set_camera_preset(name)
        self.scene.render()

    # == edits ===============================================================================
    def accept(self) -> bool:
        return self.edits.accept()

    def reject(self) -> bool:
        return self.edits.reject()

    def remove(self, kind: str, index: int) -> bool:
        return self.edits.remove(kind, index)

    def clear(self) -> bool:
        return self.edits.clear()

    def undo(self) -> bool:
        return self.edits.undo()

    def redo(self) -> bool:
        return self.edits.redo()

    # == files ===============================================================================
    def export(self, out, *, preview=None) -> list[str]:
        return self.files.export(out, preview=preview)

    def export_params(self, prims):
        return self.files.export_params(prims)

    def accepted_primitives(self) -> list:
        return self.files.accepted_primitives()

    def save_table(self, path) -> None:
        self.files.save_table(path)

    def workspace(self) -> wsio.Workspace:
        return self.files.workspace()

    def save_workspace(self, path) -> None:
        self.files.save_workspace(path)

    def load_workspace(self, path) -> None:
        self.files.load_workspace(path)

    def screenshot(self, path, *, scale: int = 1, transparent: bool = False, scalar_bar: bool = True, **kw):
        """See :meth:`app.controllers.files.Files.screenshot` (``legend``, ``width``, ``dpi``)."""
        return self.files.screenshot(path, scale=scale, transparent=transparent, scalar_bar=scalar_bar, **kw)

    def grab_window(self, window, path):
        return self.files.grab_window(window, path)

    def mark_saved(self) -> None:
        self.files.mark_saved()

    def unsaved_edits(self) -> bool:
        return self.files.unsaved_edits()

    # == busy, cancel, errors ==============================================================
    def _on_activity(self, text: str) -> None:
        self.state.busy_counts = self.runner.counts() if text else ()
        self.state.busy = text

    def cancel(self) -> None:
        """Stop the running work; the last good result stays on screen."""
        kinds = self.runner.cancel()
        self.analysis.timer.stop()
        note = self.edits.drop_queued("cancelled")
        if "analysis" in kinds or self.state.cell_size != self.analysis.good_cell_size:
            self.analysis.revert_cell_size()
        if kinds or note:
            self.report("Cancelled; showing the previous result" + note)

    def note_clamped(self, typed: float, used: float) -> None:
        """A typed cube size out of range was clamped: say so now and with the next result."""
        bound = "smallest" if used > typed else "largest"
        self.analysis.note = f"s = {typed:.6g} is beyond the {bound} cube size; clamped to {used:.6g}"
        self.report(self.analysis.note)

    def report(self, text: str) -> None:
        """A command succeeded: its message in the status bar, and any earlier error cleared."""
        self.ctx.report(text)

    def shutdown(self, *, wait: bool = True) -> None:
        """Stop the work; ``wait=False`` (closing the window) waits for nothing: a running
        vote is abandoned (:meth:`app.controllers.workers.Runner.abandon`)."""
        self.analysis.timer.stop()
        self.display.timer.stop()
        self.ctx.shut = True  # no background job starts after this
        self.lod.timer.stop()
        self.analysis.prefetch_timer.stop()
        self.kinds.timer.stop()
        if wait:
            self.runner.shutdown()
        else:
            self.runner.abandon()
