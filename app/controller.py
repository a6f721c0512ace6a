"""The one controller: reacts to the state, runs houghcore off the GUI thread, drives the 3-D view.

It builds no widgets. It listens to the state's input fields (cube size, current peak,
substitutions, layer styles, ...), runs the analysis through :class:`app.workers.Runner`,
writes the results back into the state (the panels redraw from there) and draws the 3-D
view only through :class:`app.scene_view.SceneView`'s methods, with one ``render()`` per
change. It owns the caches (votes per cube size and active faces, fits per peak cell) and
the undo history. Its state handlers connect with a low priority, so the views have seen
a value before the controller corrects it (a refused cube size snaps back everywhere).
"""
from __future__ import annotations

import os
from collections import OrderedDict
from dataclasses import replace

import numpy as np
from qtpy.QtCore import QObject, QTimer

from . import jobs
from . import workspace as wsio
from .edits import EditCommands
from .files import FileCommands
from .history import History
from .kinds import KindCommands
from .state import TOP_PEAKS, AppState, MeshInfo, PeakRow

LOW = -100          # connection priority of the controller's state handlers
CACHE = 8           # vote arrays kept (cube size x active faces)
COLORMAPPED = ("volume", "peaks")   # layers drawn through a colormap when their colour is None
DRAW_MS = 40        # display knobs (threshold, normals length, styles) coalesce for this long


def message(exc: BaseException) -> str:
    """One line for the status bar."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, MemoryError):
        text = "not enough memory for this grid (use a larger cube size)"
    return text


def _style_kwargs(layer: str, style) -> dict:
    """``set_layer_style`` keywords; a colour of None means the layer's colormap."""
    color = style.color if style.color is not None else ("colormap" if layer in COLORMAPPED else None)
    return {"visible": style.visible, "color": color, "opacity": style.opacity}


def _row_with(row: PeakRow, fit) -> PeakRow:
    """The peak row once its fit is known."""
    if fit is None:
        return replace(row, status="none")
    return replace(row, radius=float(fit.sphere.radius), faces=len(fit.faces), status="sphere")


class Controller(KindCommands, EditCommands, FileCommands, QObject):
    """Wires :class:`AppState` to houghcore and to a ``SceneView``."""

    def __init__(self, state: AppState, scene, *, synchronous: bool = False, debounce_ms: int = 150,
                 params=None, top: int = TOP_PEAKS, parent=None) -> None:
        super().__init__(parent)
        from houghcore.pipeline import Parameters

        from .workers import Runner

        self.state, self.scene, self.top = state, scene, int(top)
        self.base_params = params or Parameters()
        self.params = self.base_params
        self.runner = Runner(synchronous=synchronous, parent=self)
        self.runner.activity.connect(self._on_activity)
        self.history = History()
        self.loaded: jobs.Loaded | None = None
        self.analysis: jobs.Analysis | None = None
        self._votes: OrderedDict = OrderedDict()   # (cell_size, active_key) -> votes
        self._fits: dict = {}                      # (cell_size, active_key, cell) -> SphereFit|None
        self._good_cell_size = 0.0                 # cube size of the analysis shown
        self._quiet = 0                            # > 0: input handlers ignore events
        self._restore: wsio.Workspace | None = None
        self._timer = QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(int(debounce_ms))
        self._timer.timeout.connect(self._request_analysis)
        self.debounce = not synchronous and debounce_ms > 0
        self._pending: dict = {}                   # display redraws waiting for _draw_timer
        self._draw_timer = QTimer(self)
        self._draw_timer.setSingleShot(True)
        self._draw_timer.setInterval(DRAW_MS)
        self._draw_timer.timeout.connect(self._flush_draws)
        ev = state.events
        for name, cb in (("cell_size", self._on_cell_size), ("peak_index", self._on_peak_index),
                         ("accepted", self._on_substitutions), ("rejected", self._on_substitutions),
                         ("layers", self._on_layers), ("normals_length", self._on_normals),
                         ("volume_threshold", self._on_volume), ("show_scalar_bar", self._on_scalar_bar)):
            getattr(ev, name).connect(cb, priority=LOW)
        self._init_kinds()                         # state.kind: cylinder / plane candidates

    # == opening ===========================================================================
    def open(self, path, *, restore: wsio.Workspace | None = None) -> None:
        """Load a mesh file in the worker; ``restore`` a workspace once it is loaded."""
        self._restore = restore
        self.runner.submit("load", jobs.load, os.fspath(path), label=f"Loading {os.path.basename(path)}",
                           on_done=self._on_loaded, on_error=self._fail)

    def open_mesh(self, mesh, *, sha256: str = "") -> None:
        """Show an in-memory :class:`houghcore.mesh.Mesh` (tests, synthetic meshes)."""
        self._restore = None
        self.runner.submit("load", jobs.prepare, mesh, sha256=sha256, label="Preparing mesh",
                           on_done=self._on_loaded, on_error=self._fail)

    def show_loaded(self, loaded: jobs.Loaded, *, restore: wsio.Workspace | None = None) -> None:
        """Show a mesh already read with :func:`app.jobs.load` (headless figure mode)."""
        self._restore = restore
        self._on_loaded(loaded)

    def _on_loaded(self, loaded: jobs.Loaded) -> None:
        from houghcore.pipeline import make_grid

        ws, self._restore = self._restore, None
        if ws is not None:
            try:
                wsio.check_faces(ws, loaded.mesh.n_faces)
            except wsio.WorkspaceError as exc:
                return self._fail(exc)
        self.runner.cancel("analysis")
        self.params = wsio.parameters(ws, self.base_params) if ws is not None else self.base_params
        self.loaded, self.analysis = loaded, None
        self._votes.clear()
        self._fits.clear()
        self._clear_kinds()
        self.history.clear()
        mesh, st = loaded.mesh, self.state
        lo, hi = mesh.bounds
        longest = float(np.max(hi - lo)) or 1.0
        default = make_grid(mesh.bounds, replace(self.params, cell_size=None)).cell_size
        name = os.path.basename(mesh.path) if mesh.path else "mesh"
        self._quiet += 1
        try:
            st.mesh_path = mesh.path or ""
            st.mesh = MeshInfo(name, mesh.n_vertices, mesh.n_faces, mesh.diagonal, loaded.sha256)
            st.cell_size_range = (longest / 400.0, longest / 6.0)
            st.accepted, st.rejected, st.peaks, st.candidate, st.table = (), (), (), None, None
            st.error_report = None
            st.peak_index, st.grid_shape, st.error = 0, (), ""
            st.cell_size = default
            if ws is not None:
                self._apply_workspace_fields(ws)
            st.can_undo = st.can_redo = False
        finally:
            self._quiet -= 1
        self.scene.set_mesh(mesh.vertices, mesh.faces)
        for layer in st.layers:
            self.scene.set_layer_style(layer, **_style_kwargs(layer, st.layers[layer]))
        self.scene.set_show_scalar_bar(st.show_scalar_bar)
        self.scene.set_error_map(None, None, None)
        self._draw_substitutions()
        if ws is not None and ws.camera:
            self.scene.restore_camera(ws.camera)
        self.scene.render()
        note = ""
        if ws is not None and ws.sha256 and loaded.sha256 and ws.sha256 != loaded.sha256:
            st.error = (f"{name} has changed since the workspace was saved (sha256 mismatch); "
                        "substitutions may not fit it")
            note = " (sha256 mismatch)"
        st.status = f"Opened {name}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces{note}"
        self._set_cell_size(st.cell_size, immediate=True)
        self._request_table()

    # == cube size and the analysis ========================================================
    def grid_for(self, cell_size: float):
        """The accumulator grid of cube size ``cell_size`` (memory-checked), as the CLI makes it."""
        from houghcore.pipeline import make_grid

        grid = make_grid(self.loaded.mesh.bounds, replace(self.params, cell_size=float(cell_size)))
        grid.check_memory(8 if self.params.area_weighted else 4)
        return grid

    def _on_cell_size(self, value, old=None) -> None:
        if not self._quiet:
            self._set_cell_size(value)

    def _set_cell_size(self, value: float, *, immediate: bool = False) -> None:
        if self.loaded is None:
            return
        try:
            grid = self.grid_for(value)
        except ValueError as exc:              # GridTooLargeError is a ValueError
            self.state.error = f"cube size {value:.6g} refused: {message(exc)}"
            self._revert_cell_size()
            return
        self.state.grid_shape = tuple(grid.shape)
        if self.debounce and not immediate:
            self._timer.start()
        else:
            self._timer.stop()
            self._request_analysis()

    def _revert_cell_size(self) -> None:
        if self._good_cell_size and self.state.cell_size != self._good_cell_size:
            self._quiet += 1
            try:
                self.state.cell_size = self._good_cell_size
            finally:
                self._quiet -= 1
            if self.analysis is not None:
                self.state.grid_shape = tuple(self.analysis.grid.shape)

    def analysis_key(self, cell_size: float):
        """((cube size, removed faces), excluded cells): what an analysis depends on."""
        st = self.state
        exclude = tuple(sorted(s.cell for s in st.rejected if np.isclose(s.cell_size, cell_size, rtol=1e-9)))
        return (float(cell_size), st.removed_faces().tobytes()), exclude

    def active_mask(self) -> np.ndarray:
        active = np.ones(self.loaded.mesh.n_faces, bool)
        active[self.state.removed_faces()] = False
        return active

    def _request_analysis(self) -> None:
        if self.loaded is None:
            return
        st = self.state
        if st.kind != "sphere":
            return self._request_primitives()
        try:
            grid = self.grid_for(st.cell_size)
        except ValueError as exc:
            return self._fail(exc)
        akey, exclude = self.analysis_key(grid.cell_size)
        active = self.active_mask()
        known = {k[2]: f for k, f in self._fits.items() if k[:2] == akey}
        votes = self._votes.get(akey)
        label = "Voting" if votes is None else "Fitting spheres"
        ctx = (grid, akey, exclude, active)
        self.runner.submit("analysis", jobs.analyse, self.loaded.mesh, self.loaded.frames, grid, active,
                           exclude, params=self.params, top=self.top, first=st.peak_index, votes=votes,
                           known=known, label=label, on_yield=lambda part: self._on_part(ctx, part),
                           on_error=self._on_analysis_error)

    def _on_part(self, ctx, part) -> None:
        grid, akey, exclude, active = ctx
        st = self.state
        if part[0] == "peaks":
            _, votes, peaks, first = part
            self._votes[akey] = votes
            self._votes.move_to_end(akey)
            while len(self._votes) > CACHE:
                self._votes.popitem(last=False)
            if st.kind != "sphere":                      # the kind changed meanwhile
                return
            self.analysis = jobs.Analysis(grid, votes, peaks, akey, exclude, active, [jobs.PENDING] * len(peaks))
            self._good_cell_size = float(grid.cell_size)
            rows = [PeakRow(i + 1, tuple(int(v) for v in peaks.cells[i]), float(peaks.votes[i]),
                            tuple(float(v) for v in peaks.centers[i])) for i in range(len(peaks))]
            for i, fit in first.items():
                self._store_fit(akey, i, fit)
                rows[i] = _row_with(rows[i], fit)
            rows = tuple(rows)
            self._quiet += 1
            try:
                if st.cell_size == grid.cell_size:      # else a newer size is pending
                    st.grid_shape = tuple(grid.shape)
                st.peaks = rows
                st.max_votes = float(votes.max()) if votes.size else 0.0
                st.peak_index = min(st.peak_index, max(len(rows) - 1, 0))
                st.candidate = None
            finally:
                self._quiet -= 1
            shape = "x".join(map(str, grid.shape))
            st.status = f"s = {grid.cell_size:.4g} ({shape}): {len(peaks)} peaks, max {int(votes.max())} votes"
            if st.error.startswith(("cube size", "analysis failed")):
                st.error = ""
            self._draw_volume()
            self.scene.set_peaks(peaks.centers if len(peaks) else None, np.arange(len(peaks)) if len(peaks) else None)
            self._draw_current_peak()
            self.scene.render()
        else:
            _, i, fit = part
            if st.kind != "sphere" or self.analysis is None or self.analysis.active_key != akey:
                return
            self._store_fit(akey, i, fit)
            st.peaks = st.peaks[:i] + (_row_with(st.peaks[i], fit),) + st.peaks[i + 1:]
            if i == st.peak_index:
                self._draw_current_peak()
                self.scene.render()

    def _store_fit(self, akey, i: int, fit) -> None:
        a = self.analysis
        self._fits[(*akey, tuple(int(v) for v in a.peaks.cells[i]))] = fit
        a.fits[i] = fit

    def _on_analysis_error(self, exc) -> None:
        """Keep what is shown; peaks still waiting for their fit are marked failed."""
        st = self.state
        st.error = f"analysis failed: {message(exc)}"
        if any(r.status == "pending" for r in st.peaks):
            st.peaks = tuple(replace(r, status="failed") if r.status == "pending" else r for r in st.peaks)
        self._revert_cell_size()

    # == the current peak ==================================================================
    def _on_peak_index(self, value, old=None) -> None:
        if self._quiet or (self.analysis is None and self.state.kind == "sphere"):
            return
        self._draw_current_peak()
        self.scene.render()

    def current_fit(self):
        if self.state.kind != "sphere":
            return self.current_primitive_fit()
        a, i = self.analysis, self.state.peak_index
        if a is None or not (0 <= i < len(a.fits)) or not a.fitted(i):
            return None
        return a.fits[i]

    def _draw_current_peak(self) -> None:
        from houghcore.accumulator import lines_through_cell

        a, st = self.analysis, self.state
        if st.kind != "sphere":
            return self._draw_current_primitive()
        i = st.peak_index
        has_peak = a is not None and 0 <= i < len(a.peaks)
        fit = self.current_fit()
        st.candidate = fit
        self.scene.set_peak_cell(a.grid if has_peak else None, tuple(a.peaks.cells[i]) if has_peak else None)
        if fit is not None:
            self.scene.set_candidate_sphere(fit.sphere.center, fit.sphere.radius)
        else:
            self.scene.set_candidate_sphere(None, None)
        self.scene.set_face_state(hidden=st.removed_faces(), highlighted=fit.faces if fit is not None else None)
        if has_peak and st.layers["lines"].visible:
            fr = self.loaded.frames
            idx = lines_through_cell(fr.centroids, fr.normals, a.grid, a.peaks.cells[i], mask=a.active & fr.valid)
            idx = idx[jobs.subsample(len(idx))]
            self.scene.set_voting_lines(fr.centroids[idx], fr.normals[idx], length=self.loaded.mesh.diagonal)
        else:
            self.scene.set_voting_lines(None, None, length=0.0)

    # == display settings (coalesced: a dragged slider redraws at most every DRAW_MS) ==========
    def _later(self, key: str, fn) -> None:
        if self._quiet:
            return
        if not self.debounce:
            fn()
            self.scene.render()
            return
        self._pending[key] = fn
        if not self._draw_timer.isActive():
            self._draw_timer.start()

    def _flush_draws(self) -> None:
        pending, self._pending = self._pending, {}
        for fn in pending.values():
            fn()
        if pending:
            self.scene.render()

    def _on_layers(self, new, old=None) -> None:
        old = old or {}
        for name in [k for k, v in new.items() if old.get(k) != v]:
            self._later(f"style:{name}", lambda n=name: self._apply_style(n))

    def _apply_style(self, name: str) -> None:
        s = self.state.layers[name]
        self.scene.set_layer_style(name, **_style_kwargs(name, s))
        if self.loaded is not None and s.visible:
            if name == "normals":
                self._draw_normals()
            elif name == "lines" and self.analysis is not None:
                self._draw_current_peak()

    def _draw_normals(self) -> None:
        st, L = self.state, self.loaded
        if L is None or not st.layers["normals"].visible:
            return
        fr = L.frames
        idx = np.flatnonzero(fr.valid & self.active_mask())
        idx = idx[jobs.subsample(len(idx))]
        self.scene.set_normals(fr.centroids[idx], fr.normals[idx], length=st.normals_length * L.mesh.diagonal)

    def _on_normals(self, value=None, old=None) -> None:
        self._later("normals", self._draw_normals)

    def _draw_volume(self) -> None:
        a = self.analysis
        if a is None:
            return self.scene.set_volume(None, None, threshold=0.0)
        top = float(a.votes.max()) if a.votes.size else 0.0
        self.scene.set_volume(a.votes, a.grid, threshold=self.state.volume_threshold * top)

    def _on_volume(self, value=None, old=None) -> None:
        self._later("volume", self._draw_volume)

    def _on_scalar_bar(self, value, old=None) -> None:
        self._later("scalar_bar", lambda: self.scene.set_show_scalar_bar(bool(self.state.show_scalar_bar)))

    def camera_preset(self, name: str) -> None:
        self.scene.set_camera_preset(name)
        self.scene.render()

    # == busy, cancel, errors ==============================================================
    def _on_activity(self, text: str) -> None:
        self.state.busy = text

    def cancel(self) -> None:
        """Stop the running work; the last good result stays on screen."""
        kinds = self.runner.cancel()
        self._timer.stop()
        if "analysis" in kinds or self.state.cell_size != self._good_cell_size:
            self._revert_cell_size()
        if kinds:
            self.state.status = "Cancelled; showing the previous result"

    def _fail(self, exc) -> None:
        self.state.error = message(exc)

    def shutdown(self) -> None:
        self._timer.stop()
        self.runner.shutdown()
