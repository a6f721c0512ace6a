"""The one controller: reacts to the state, runs houghcore off the GUI thread, drives the 3-D view.

It builds no widgets. It listens to the state's input fields (cube size, current peak,
substitutions, layer styles, ...), runs the one detection engine (:mod:`houghcore.detectors.engine`)
through :class:`app.controllers.workers.Runner`, writes the results back into the state (the panels
redraw from there) and draws the 3-D view only through :class:`app.views.scene.view.SceneView`'s
methods, with one ``render()`` per change.

The candidate list of kind K is ``state.ranking()`` of the engine run with
``Parameters(kinds=(K,), cell_size=<the user's s, or None: the engine's scales>)``; the
engine state is the one reached from ``engine.start`` by ``state.accept`` of each accepted
substitution in turn (one that is not a candidate of that run, e.g. of another kind, is
imposed on it). States are cached per (kind, cube size, accepted substitutions), so undo,
redo and switching the kind are a lookup. It owns that cache and the undo history. Its state handlers connect with a low priority, so the views have seen
a value before the controller corrects it (a refused cube size snaps back everywhere).
"""
from __future__ import annotations

import os
from collections import OrderedDict
from dataclasses import replace

import numpy as np
from qtpy.QtCore import QObject, QTimer

from app.controllers import jobs
from app.controllers.edits import EditCommands
from app.controllers.files import FileCommands
from app.controllers.kinds import KindCommands
from app.model import workspace as wsio
from app.model.history import History
from app.model.state import KINDS, TOP_PEAKS, AppState, MeshInfo

LOW = -100          # connection priority of the controller's state handlers
CACHE = 64          # engine states kept (kind x cube size x accepted substitutions)
COLORMAPPED = ("volume", "peaks", "error", "accepted")   # drawn through a colormap (or by kind) when colour is None
DRAW_MS = 40        # display knobs (threshold, normals length, styles) coalesce for this long
DEBOUNCE_MS = 60    # cube-size changes coalesce for this long (key repeat, slider moves); a release is at once
LOD_FACES = 200_000  # meshes with more faces get a level-of-detail copy, drawn while interacting
LOD_TARGET = 100_000  # faces of that copy
PREVIEW_FACES = 200_000  # meshes with more faces show a new cube size's votes before its candidates
PREFETCH_FACES = 200_000  # meshes with more faces compute the other kinds only when asked
IDLE_MS = 400       # the full mesh is drawn again after this long without input or work
DRAG_MS = 250       # while the slider is held, a position is voted once it rests this long
PREFETCH_MS = 600   # the other kinds' states are computed after this long without input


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


class Controller(KindCommands, EditCommands, FileCommands, QObject):
    """Wires :class:`AppState` to houghcore and to a ``SceneView``."""

    def __init__(self, state: AppState, scene, *, synchronous: bool = False, debounce_ms: int = DEBOUNCE_MS,
                 params=None, top: int = TOP_PEAKS, parent=None) -> None:
        super().__init__(parent)
        from app.controllers.workers import Runner

        self.state, self.scene, self.top = state, scene, int(top)
        self._base_params = params                 # None: Parameters(), made when first read
        self._params = None                        # None: the base parameters
        self.runner = Runner(synchronous=synchronous, parent=self)
        self.runner.activity.connect(self._on_activity)
        self.history = History()
        self.loaded: jobs.Loaded | None = None
        self._states: OrderedDict = OrderedDict()  # engine_key() -> (EngineState, sphere evidence)
        self.view = None                           # (key, EngineState, evidence, candidates listed)
        self.fixed_cell: float | None = None       # the user's cube size; None: the engine's scales
        self._volume_shown = None                  # the votes array drawn as heat volume
        self._prefetching = None                   # the engine key a "prefetch" job computes
        self._prefetch_failed: set = set()         # keys whose prefetch raised: not retried
        self._shut = False
        self._good_cell_size = 0.0                 # cube size of the grid shown
        self._quiet = 0                            # > 0: input handlers ignore events
        self._restore: wsio.Workspace | None = None
        self._clean_accepted: tuple = ()           # the accepted substitutions last opened or saved
        self._note = ""                            # said with the next analysis status (a clamp)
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
        self.lod_faces, self.lod_target = LOD_FACES, LOD_TARGET
        self.preview_faces, self.prefetch_faces = PREVIEW_FACES, PREFETCH_FACES
        self._lod_timer = QTimer(self)              # back to the full mesh once idle
        self._lod_timer.setSingleShot(True)
        self._lod_timer.setInterval(IDLE_MS)
        self._lod_timer.timeout.connect(self._settle)
        self._prefetch_timer = QTimer(self)         # background work waits for a quiet moment
        self._prefetch_timer.setSingleShot(True)
        self._prefetch_timer.setInterval(PREFETCH_MS)
        self._prefetch_timer.timeout.connect(self._prefetch)
        self._debounce_ms = int(debounce_ms)
        ev = state.events
        for name, cb in (("cell_size", self._on_cell_size), ("peak_index", self._on_peak_index),
                         ("accepted", self._on_substitutions), ("rejected", self._on_substitutions),
                         ("layers", self._on_layers), ("normals_length", self._on_normals),
                         ("volume_threshold", self._on_volume), ("volume_mode", self._on_volume),
                         ("show_scalar_bar", self._on_scalar_bar), ("up_axis", self._on_up_axis),
                         ("dragging", self._on_dragging)):
            getattr(ev, name).connect(cb, priority=LOW)
        self._init_kinds()                         # state.kind: cylinder / plane candidates

    # houghcore.pipeline (numba with it) is imported once the first frame is drawn, not before
    @property
    def base_params(self):
        """The parameters every engine run starts from (``Parameters()`` unless given)."""
        if self._base_params is None:
            from houghcore.pipeline import Parameters

            self._base_params = Parameters()
        return self._base_params

    @base_params.setter
    def base_params(self, value) -> None:
        self._base_params = value

    @property
    def params(self):
        """The parameters of the mesh shown: a workspace's, else :attr:`base_params`."""
        return self._params if self._params is not None else self.base_params

    @params.setter
    def params(self, value) -> None:
        self._params = value

    # == opening ===========================================================================
    def open(self, path, *, restore: wsio.Workspace | None = None) -> None:
        """Load a mesh file in the worker; ``restore`` a workspace once it is loaded."""
        self._restore = restore
        self.runner.submit("load", jobs.load, os.fspath(path), label=f"Loading {os.path.basename(path)}",
                           on_done=self._on_loaded, on_error=self._fail)

    def open_mesh(self, mesh, *, sha256: str = "") -> None:
        """Show an in-memory :class:`houghcore.io.load.Mesh` (tests, synthetic meshes)."""
        self._restore = None
        self.runner.submit("load", jobs.prepare, mesh, sha256=sha256, label="Preparing mesh",
                           on_done=self._on_loaded, on_error=self._fail)

    def show_loaded(self, loaded: jobs.Loaded, *, restore: wsio.Workspace | None = None) -> None:
        """Show a mesh already read with :func:`app.controllers.jobs.load` (headless figure mode)."""
        self._restore = restore
        self._on_loaded(loaded)

    def _on_loaded(self, loaded: jobs.Loaded) -> None:
        ws, self._restore = self._restore, None
        if ws is not None:
            try:
                wsio.check_faces(ws, loaded.mesh.n_faces)
            except wsio.WorkspaceError as exc:
                return self._fail(exc)
        self.runner.cancel("analysis")
        self.runner.cancel("prefetch")
        self._prefetching = None
        self._prefetch_failed = set()
        self.params = wsio.parameters(ws, self.base_params) if ws is not None else None   # None: the base
        self.loaded, self.view, self._volume_shown = loaded, None, None
        self._states.clear()
        self.fixed_cell = None
        self._clear_kinds()
        self.history.clear()
        mesh, st = loaded.mesh, self.state
        lo, hi = mesh.bounds
        longest = float(np.max(hi - lo)) or 1.0
        name = os.path.basename(mesh.path) if mesh.path else "mesh"
        self._quiet += 1
        try:
            st.mesh_path = mesh.path or ""
            st.mesh = MeshInfo(name, mesh.n_vertices, mesh.n_faces, mesh.diagonal, loaded.sha256)
            st.cell_size_range = (longest / 400.0, longest / 6.0)
            st.accepted, st.rejected, st.peaks, st.candidate, st.table = (), (), (), None, None
            st.error_report = None
            st.peak_index, st.grid_shape, st.error = 0, (), ""
            if ws is not None:
                self._apply_workspace_fields(ws)
            st.can_undo = st.can_redo = False
        finally:
            self._quiet -= 1
        self.mark_saved()
        self._clear_layers()
        self.scene.set_up_axis(st.up_axis)
        self._lod_timer.stop()
        self.scene.set_mesh(mesh.vertices, mesh.faces)      # fits the camera to this mesh
        for layer in st.layers:
            self.scene.set_layer_style(layer, **_style_kwargs(layer, st.layers[layer]))
        self.scene.set_show_scalar_bar(st.show_scalar_bar)
        self.scene.set_error_map(None, None, None)
        self._draw_substitutions()
        if ws is not None and ws.camera:
            self.scene.restore_camera(ws.camera)
        self.scene.render()                      # the first frame: the mesh alone, at once
        if self.fixed_cell is None:              # the engine's default scale (a workspace may fix s)
            from houghcore.detectors.registry import sphere_grids

            grids = sphere_grids(mesh, replace(self.params, cell_size=None, resolution=None))
            self._quiet += 1
            try:
                st.cell_size = grids[-1].cell_size
            finally:
                self._quiet -= 1
        note = ""
        if ws is not None and ws.sha256 and loaded.sha256 and ws.sha256 != loaded.sha256:
            st.error = (f"{name} has changed since the workspace was saved (sha256 mismatch); "
                        "substitutions may not fit it")
            note = " (sha256 mismatch)"
        st.status = f"Opened {name}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces{note}"
        if self.fixed_cell is not None:
            self._set_cell_size(self.fixed_cell, immediate=True)
        else:
            self._request_analysis()
        self._request_table()
        if mesh.n_faces > self.lod_faces:
            self.runner.submit("lod", jobs.lod_mesh, mesh.vertices, mesh.faces, self.lod_target,
                               label="Simplifying the display copy",
                               on_done=lambda vf, m=mesh: self._on_lod(m, vf), on_error=self._fail)

    # == level of detail: a reduced copy of a large mesh drawn while the user interacts ======
    def _on_lod(self, mesh, vf) -> None:
        if self.loaded is not None and self.loaded.mesh is mesh:
            self.scene.set_lod_mesh(*vf)

    def _interact(self) -> None:
        """Input that will change the frame: draw the level-of-detail copy until idle."""
        if self.scene.show_lod(True):
            self.scene.render()
        self._lod_timer.start()

    def _settle(self) -> None:
        """Idle: the full mesh again (after the input and the work it started are done)."""
        if self.state.dragging or self._timer.isActive() or self.runner.running("analysis"):
            self._lod_timer.start()
        elif self.scene.show_lod(False):
            self.scene.render()

    def _on_dragging(self, value, old=None) -> None:
        if self._quiet or self.loaded is None:
            return
        if value:
            return self._interact()
        if self._timer.isActive():            # released: the last position at once
            self._timer.stop()
            self._request_analysis()
        self._lod_timer.start()

    # == cube size and the engine ==========================================================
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
        """Fix the cube size (``Parameters(cell_size=s)``, the CLI's ``--cell-size``)."""
        if self.loaded is None:
            return
        try:
            grid = self.grid_for(value)
        except ValueError as exc:              # GridTooLargeError is a ValueError
            note, self._note = self._note, ""
            self.state.error = (f"{note}; " if note else "") + f"cube size {value:.6g} refused: {message(exc)}"
            self._revert_cell_size()
            return
        self.fixed_cell = float(grid.cell_size)
        self.state.grid_shape = tuple(grid.shape)
        if self.debounce and not immediate:
            self._interact()
            self._timer.setInterval(max(DRAG_MS, self._debounce_ms) if self.state.dragging else self._debounce_ms)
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

    def engine_params(self, kind: str | None = None):
        """The engine's parameters for the candidate list of ``kind``: that kind alone, the
        cube size fixed by the user (None: the engine's multi-scale default), every cap open."""
        return replace(self.params, kinds=(kind or self.state.kind,), cell_size=self.fixed_cell, resolution=None,
                       spheres=0, cylinders=0, planes=0)

    def engine_key(self, kind: str | None = None) -> tuple:
        """(kind, fixed cube size or None, accepted substitutions): what an engine state depends on."""
        return (kind or self.state.kind, self.fixed_cell, tuple(self.state.accepted))

    def engine_state(self, key=None):
        """The cached ``EngineState`` of ``key`` (default: the current one), or None."""
        hit = self._states.get(key or self.engine_key())
        return None if hit is None else hit[0]

    def active_mask(self) -> np.ndarray:
        active = np.ones(self.loaded.mesh.n_faces, bool)
        active[self.state.removed_faces()] = False
        return active

    def _request_analysis(self) -> None:
        """Show the engine state of the current key: from the cache, else computed in the worker
        from the longest cached prefix of the accepted substitutions (``state.accept`` of each)."""
        if self.loaded is None:
            return
        key = self.engine_key()
        if key in self._states:
            self.runner.cancel("analysis")
            return self._show_engine(key)
        if self._prefetching == key and self.runner.running("prefetch"):
            return                              # being computed in the background: shown when done
        self._submit_states("analysis", key)

    def _submit_states(self, job: str, key) -> None:
        kind, cell, acc = key
        n = next((n for n in range(len(acc), -1, -1) if (kind, cell, acc[:n]) in self._states), None)
        base = None if n is None else self._states[(kind, cell, acc[:n])][0]
        n = n or 0
        label = (f"Finding {kind}s" if base is None else f"Accepting ({kind}s)")
        if job == "prefetch":
            self._prefetching = key
        # a large mesh at a fixed cube size: its exact votes are shown before the engine's fits
        early = (job == "analysis" and base is None and cell is not None and kind == "sphere"
                 and self.loaded.mesh.n_faces > self.preview_faces)
        self.runner.submit(job, jobs.votes_then_states if early else jobs.engine_states, self.loaded.mesh,
                           self.loaded.frames, self.engine_params(kind), base, acc[n:], label=label,
                           on_yield=(lambda gv: self._on_votes(key, *gv)) if early else None,
                           on_done=lambda out: self._on_states(key, n, base is None, out),
                           on_error=self._on_analysis_error if job == "analysis" else
                           (lambda exc: self._on_prefetch_error(key, exc)),
                           on_finished=self._prefetch)          # the next kind, once this one is done

    def _on_prefetch_error(self, key, exc) -> None:
        """A background state the user never asked for failed: say nothing (the error of the
        user's own action stays in the status bar) and do not try that key again; asking for
        it (switching to its kind) runs it as an analysis, which reports its own error."""
        self._prefetch_failed.add(key)
        if self._prefetching == key:
            self._prefetching = None

    def _prefetch(self) -> None:
        """Off the GUI thread and only when idle: the other kinds' engine states of the same cube
        size and substitutions, one job each, so switching the kind is a cache lookup."""
        if self.runner.synchronous or self.loaded is None or self._shut or self.runner.running("analysis") \
                or self.runner.running("prefetch") or self.engine_key() not in self._states:
            return                                # (nothing shown for this key: nothing to go with)
        if self.loaded.mesh.n_faces > self.prefetch_faces:
            return                                # minutes of work that a new cube size would queue behind
        if self.state.dragging or self._timer.isActive():   # input under way: later
            return self._prefetch_timer.start()
        missing = [k for k in KINDS if self.engine_key(k) not in self._states
                   and self.engine_key(k) not in self._prefetch_failed]
        if missing:
            self._submit_states("prefetch", self.engine_key(missing[0]))

    def _on_states(self, key, n: int, fresh: bool, out) -> None:
        kind, cell, acc = key
        keys = [(kind, cell, acc[:i]) for i in range(0 if fresh else n + 1, len(acc) + 1)]
        for k, v in zip(keys, out):
            self._states[k] = v
            self._states.move_to_end(k)
        while len(self._states) > CACHE:
            self._states.popitem(last=False)
        if self._prefetching == key:
            self._prefetching = None
        if key == self.engine_key():
            self._show_engine(key)

    def _on_votes(self, key, grid, votes) -> None:
        """The exact votes of a new cube size, before its candidates: the heat volume of the new
        grid at once (the peak cube and voting lines of the previous grid go; the candidates
        follow with the engine's state, :meth:`_on_states`)."""
        if key != self.engine_key() or self.loaded is None:
            return
        st = self.state
        top = float(votes.max()) if votes.size else 0.0
        self._quiet += 1
        try:
            st.max_votes = top
        finally:
            self._quiet -= 1
        self._volume_shown = votes
        self.scene.set_peak_cell(None, None)
        self.scene.set_voting_lines(None, None, length=0.0)
        self.scene.set_volume(votes, grid, threshold=st.volume_threshold * top, mode=st.volume_mode)
        st.status = f"s = {float(grid.cell_size):.4g}: votes shown; finding {key[0]}s…"
        self.scene.render()

    def _show_engine(self, key) -> None:
        """List the ranking of the engine state of ``key`` (rejected candidates left out)."""
        from app.controllers.kinds import row_of

        st = self.state
        state, evidence = self._states[key]
        rejected = st.rejected
        cands = tuple(c for c in state.ranking() if not any(jobs.same(r, c) for r in rejected))[:self.top]
        self.view = (key, state, evidence, cands)
        self._quiet += 1
        try:
            st.peaks = tuple(row_of(i + 1, c) for i, c in enumerate(cands))
            st.peak_index = min(st.peak_index, max(len(cands) - 1, 0))
            st.candidate = None
        finally:
            self._quiet -= 1
        scale = "multi-scale" if key[1] is None else f"s = {key[1]:.4g}"
        note, self._note = self._note, ""
        st.status = ((f"{note}; " if note else "")
                     + f"{len(cands)} {key[0]} candidate(s), {scale}, budget {100 * state.context.budget:g} % "
                     f"of the diagonal, {len(state.taken)} taken")
        if st.error.startswith(("cube size", "analysis failed")):
            st.error = ""
        spheres = [c for c in cands if c.kind == "sphere"]
        self.scene.set_peaks(np.array([c.primitive.center for c in spheres]) if spheres else None,
                             np.arange(len(spheres)) if spheres else None)
        self._draw_current_peak()
        self.scene.render()
        if not self.runner.synchronous and not self.runner.running("analysis"):
            self._prefetch_timer.start()          # shown from the cache: no job to finish first

    def _on_analysis_error(self, exc) -> None:
        """Keep what is shown (and its cube size: fixed, or the engine's scales)."""
        self.state.error = f"analysis failed: {message(exc)}"
        if self.view is not None:
            self.fixed_cell = self.view[0][1]
        self._revert_cell_size()

    # == the current candidate ===============================================================
    def _on_peak_index(self, value, old=None) -> None:
        if self._quiet or self.view is None:
            return
        self._draw_current_peak()
        self.scene.render()

    def current_fit(self):
        """The engine ``Candidate`` of the current row (None when none is shown)."""
        v, i = self.view, self.state.peak_index
        if v is None or v[0] != self.engine_key() or not 0 <= i < len(v[3]):
            return None
        return v[3][i]

    def curve_of(self, cand):
        """The radius criterion of a sphere candidate: the curve of the sphere detector's fit at
        its peak (kept in the detector's memory), or None."""
        if cand is None or cand.kind != "sphere" or self.view is None:
            return None
        prov = cand.provenance
        fits = self.view[1].context.memory.get("sphere", {}).get("fits", {})
        hit = fits.get((prov.get("scale"), tuple(int(v) for v in prov.get("cell", ()))))
        return getattr(hit[1], "curve", None) if hit is not None else None

    def shown_grid(self):
        """``(grid, votes)`` of the sphere evidence shown: the current candidate's scale, else the
        finest grid; (None, None) without sphere votes."""
        if self.view is None or not self.view[2]:
            return None, None
        ev = self.view[2]
        cand = self.current_fit()
        gi = max(ev)
        if cand is not None and cand.kind == "sphere":
            cs = cand.provenance.get("cell_size")
            gi = next((g for g in ev if np.isclose(ev[g][0].cell_size, cs, rtol=1e-9)), gi)
        grid, votes, _ = ev[gi]
        return grid, votes

    def _draw_current_peak(self) -> None:
        from app.controllers.kinds import surface
        from houghcore.vote.dense import lines_through_cell

        st = self.state
        cand = self.current_fit()
        st.curve = self.curve_of(cand)
        st.candidate = cand
        grid, votes = self.shown_grid()
        self._show_grid(grid, votes)
        sphere = cand is not None and cand.kind == "sphere"
        cell = tuple(int(v) for v in cand.provenance.get("cell", ())) if sphere else ()
        has_cell = sphere and grid is not None and len(cell) == 3
        self.scene.set_peak_cell(grid if has_cell else None, cell if has_cell else None)
        if sphere:
            self.scene.set_candidate_sphere(cand.primitive.center, cand.primitive.radius)
        elif cand is not None:
            self.scene.set_candidate_surface(*surface(cand.primitive), kind=cand.kind)
        else:
            self.scene.set_candidate_sphere(None, None)
        self.scene.set_face_state(hidden=st.removed_faces(), highlighted=cand.faces if cand is not None else None)
        if has_cell and st.layers["lines"].visible:
            fr = self.loaded.frames
            active = np.asarray(self.view[1].active)
            idx = lines_through_cell(fr.centroids, fr.normals, grid, cell, mask=active & fr.valid)
            idx = idx[jobs.subsample(len(idx))]
            self.scene.set_voting_lines(fr.centroids[idx], fr.normals[idx], length=self.loaded.mesh.diagonal)
        else:
            self.scene.set_voting_lines(None, None, length=0.0)

    def _show_grid(self, grid, votes) -> None:
        """The heat volume, grid shape and (quietly, unless fixed) the cube size of the grid shown."""
        st = self.state
        if grid is None:
            if self._volume_shown is not None:
                self._volume_shown = None
                self.scene.set_volume(None, None, threshold=0.0)
            return
        self._good_cell_size = float(grid.cell_size)
        self._quiet += 1
        try:
            if self.fixed_cell is None or np.isclose(st.cell_size, grid.cell_size, rtol=1e-9):
                st.cell_size = float(grid.cell_size)
                st.grid_shape = tuple(grid.shape)
            st.max_votes = float(votes.max()) if isinstance(votes, np.ndarray) and votes.size else 0.0
        finally:
            self._quiet -= 1
        if self._volume_shown is not votes:
            self._volume_shown = votes
            self._draw_volume()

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
            elif name == "lines" and self.view is not None:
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
        grid, votes = self.shown_grid()
        if grid is None or not isinstance(votes, np.ndarray):      # a sparse grid is not drawn
            return self.scene.set_volume(None, None, threshold=0.0)
        top = float(votes.max()) if votes.size else 0.0
        cand = self.current_fit()
        cell = cand.provenance.get("cell") if cand is not None and cand.kind == "sphere" else None
        self.scene.set_volume(votes, grid, threshold=self.state.volume_threshold * top,
                              mode=self.state.volume_mode, cell=cell)

    def _on_volume(self, value=None, old=None) -> None:
        self._later("volume", self._draw_volume)

    def _on_scalar_bar(self, value, old=None) -> None:
        self._later("scalar_bar", lambda: self.scene.set_show_scalar_bar(bool(self.state.show_scalar_bar)))

    def _clear_layers(self) -> None:
        """Drop the previous mesh's layers (their bounds would enlarge the new camera fit)."""
        sc = self.scene
        sc.set_volume(None, None, threshold=0.0)
        sc.set_peaks(None, None)
        sc.set_peak_cell(None, None)
        sc.set_candidate_sphere(None, None)
        sc.set_voting_lines(None, None, length=0.0)
        sc.set_normals(None, None, length=0.0)
        sc.set_accepted_spheres([])

    def _on_up_axis(self, value, old=None) -> None:
        if self._quiet:
            return
        self.scene.set_up_axis(value)
        self.scene.fit_camera()
        self.scene.render()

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
            self.report("Cancelled; showing the previous result")

    def note_clamped(self, typed: float, used: float) -> None:
        """A typed cube size out of range was clamped: say so now and with the next result."""
        bound = "smallest" if used > typed else "largest"
        self._note = f"s = {typed:.6g} is beyond the {bound} cube size; clamped to {used:.6g}"
        self.report(self._note)

    def mark_saved(self) -> None:
        """The accepted substitutions are in the user's file now (opened, exported, saved)."""
        self._clean_accepted = tuple(self.state.accepted)

    def unsaved_edits(self) -> bool:
        """Accepted substitutions neither exported nor saved in a workspace since the open
        (the autosave does not count: it is not the user's file)."""
        return self.loaded is not None and tuple(self.state.accepted) != self._clean_accepted

    def report(self, text: str) -> None:
        """A command succeeded: its message in the status bar, and any earlier error, now
        stale, cleared (it would still be shown, and grabbed into a window image)."""
        self.state.error = ""
        self.state.status = text

    def _fail(self, exc) -> None:
        self.state.error = message(exc)

    def shutdown(self, *, wait: bool = True) -> None:
        """Stop the work; ``wait=False`` (closing the window) waits for nothing: a running
        vote is abandoned (:meth:`app.controllers.workers.Runner.abandon`)."""
        self._timer.stop()
        self._draw_timer.stop()
        self._shut = True                          # no background job starts after this
        self._lod_timer.stop()
        self._prefetch_timer.stop()
        if wait:
            self.runner.shutdown()
        else:
            self.runner.abandon()
