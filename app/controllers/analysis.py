"""The analysis: the cube size, the engine states (cached), the candidates listed and the current one drawn.

The candidate list of kind K is ``state.ranking()`` of the engine run with
``Parameters(kinds=(K,), cell_size=<the user's s, or None: the engine's scales>)``; the
engine state is the one reached from ``engine.start`` by ``state.accept`` of each accepted
substitution in turn (one that is not a candidate of that run, e.g. of another kind, is
imposed on it). States are cached per (kind, cube size, accepted substitutions), so undo,
redo and switching the kind are a lookup. The other kinds' states of the shown cube size are
computed in the background once the user is idle ("prefetch").

:class:`Analysis` is a collaborator of :class:`app.controllers.controller.Controller`: it holds
the shared :class:`~app.controllers._context.Context` and the level-of-detail switch
(:class:`app.controllers.display.Lod`), which it tells of input that changes the frame.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import replace

import numpy as np
from qtpy.QtCore import QTimer

from app.controllers import jobs
from app.controllers._context import message
from app.controllers.kinds import row_of
from app.controllers.listing import EngineKey, Shown
from app.controllers.workers import BACKGROUND, USER, JobKind
from app.model.primitives import ball, center_of, from_peaks, surface
from app.model.state import KINDS, TOP_PEAKS, kind_words, kinds_of

CACHE = 64  # engine states kept (kind x cube size x accepted substitutions)
DEBOUNCE_MS = 60  # a cube-size change this soon after the last (a held key) waits for the burst's end
DRAG_MS = 250  # while the slider is held, a position is voted once it rests this long
PREVIEW_FACES = 200_000  # meshes with more faces show a new cube size's votes before its candidates
PREFETCH_FACES = 200_000  # meshes with more faces compute the other kinds only when asked
PREFETCH_MS = 600  # the other kinds' states are computed after this long without input
BOX_SHARE = 0.125  # the cube-size box goes down to grids of this share of the memory budget


class Analysis:
    """Cube size -> engine state -> candidate list, and the current candidate on screen."""

    def __init__(
        self, ctx, lod, *, params=None, top: int = TOP_PEAKS, debounce_ms: int = DEBOUNCE_MS, parent=None
    ) -> None:
        self.ctx, self.lod, self.top = ctx, lod, int(top)
        self._base_params = params  # None: Parameters(), made when first read
        self._params = None  # None: the base parameters
        self.states: OrderedDict = OrderedDict()  # engine_key() -> (EngineState, sphere evidence)
        self.view: Shown | None = None  # the list on screen
        self.fixed_cell: float | None = None  # the user's cube size; None: the engine's scales
        self.volume_shown = None  # the votes array drawn as heat volume
        self.prefetching: EngineKey | None = None  # the engine key a "prefetch" job computes
        self.prefetch_failed: set = set()  # keys whose prefetch raised: not retried
        self.good_cell_size = 0.0  # cube size of the grid shown
        self.note = ""  # said with the next analysis status (a clamp)
        self.preview_faces, self.prefetch_faces = PREVIEW_FACES, PREFETCH_FACES
        self.debounce = not ctx.runner.synchronous and debounce_ms > 0
        self._debounce_ms = int(debounce_ms)
        self._last_change = float("-inf")  # perf_counter() of the last cube-size change (set_cell_size)
        self.timer = QTimer(parent)  # the cube size's debounce
        self.timer.setSingleShot(True)
        self.timer.setInterval(int(debounce_ms))
        self.timer.timeout.connect(self.request_analysis)
        self.prefetch_timer = QTimer(parent)  # background work waits for a quiet moment
        self.prefetch_timer.setSingleShot(True)
        self.prefetch_timer.setInterval(PREFETCH_MS)
        self.prefetch_timer.timeout.connect(self.prefetch)
        self.on_shown: Callable[[], None] | None = None  # once the list of the current key is shown (queued edits)
        self.on_failed: Callable[[], None] | None = None  # when the analysis of the current key failed
        ctx.opening.connect(self._on_opening)
        ctx.opened.connect(self._on_opened)

    # houghcore.pipeline (numba with it) is imported once the first frame is drawn, not before
    @property
    def base_params(self):
        """The parameters every engine run starts from (``Parameters()`` unless given)."""
        if self._base_params is None:
            from houghcore.parameters import Parameters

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

    def reset(self, params) -> None:
        """A new mesh: nothing cached, nothing shown, the engine's scales (``params``: a
        workspace's parameters, None: the base ones)."""
        self.ctx.runner.cancel(JobKind.ANALYSIS)
        self.ctx.runner.cancel(JobKind.PREFETCH)
        self.prefetching = None
        self.prefetch_failed = set()
        self.params = params
        self.view, self.volume_shown = None, None
        self.states.clear()
        self.fixed_cell = None

    def _on_opening(self, opened) -> None:
        """A new mesh: nothing cached, the workspace's parameters (else the base ones); a
        guessed up axis is said with the first candidates' line."""
        from app.model import workspace as wsio

        ws = opened.workspace
        self.reset(wsio.parameters(ws, self.base_params) if ws is not None else None)  # None: the base
        if opened.guess:
            self.note = opened.guess_note

    def _on_opened(self, opened) -> None:
        """The cube sizes this mesh offers (none whose grid is refused), the engine's default
        scale unless a workspace fixed one, then its candidates."""
        st = self.ctx.state
        lo_s, hi_s = st.cell_size_range
        floor = jobs.smallest_cell(
            self.ctx.loaded.mesh.bounds, self.params, lo_s / 10.0, hi_s, share=BOX_SHARE
        )  # what the cube-size box may go down to
        with self.ctx.quietly():
            st.cell_size_floor = floor if floor > lo_s / 10.0 else 0.0
            if floor > lo_s:  # the slider never offers a size that is refused
                st.cell_size_range = (floor, max(hi_s, floor))
        if self.fixed_cell is None:  # the engine's default scale (a workspace may fix s)
            from houghcore.detectors.registry import sphere_grids

            grids = sphere_grids(opened.loaded.mesh, replace(self.params, cell_size=None, resolution=None))
            with self.ctx.quietly():
                st.cell_size = grids[-1].cell_size
        if self.fixed_cell is not None:
            self.set_cell_size(self.fixed_cell, immediate=True)
        else:
            self.request_analysis()

    def busy(self) -> bool:
        """Input or an analysis under way (the full mesh waits for it)."""
        return bool(self.ctx.state.dragging or self.timer.isActive() or self.ctx.runner.running(JobKind.ANALYSIS))

    def on_dragging(self, value, old=None) -> None:
        if self.ctx.quiet or self.ctx.loaded is None:
            return
        if value:
            return self.lod.interact()
        if self.timer.isActive():  # released: the last position at once
            self.timer.stop()
            self.request_analysis()
        self.lod.timer.start()

    # == cube size and the engine ==========================================================
    def grid_for(self, cell_size: float):
        """The accumulator grid of cube size ``cell_size`` (memory-checked), as the CLI makes it."""
        from houghcore.parameters import make_grid

        grid = make_grid(self.ctx.loaded.mesh.bounds, replace(self.params, cell_size=float(cell_size)))
        grid.check_memory(8 if self.params.area_weighted else 4)
        return grid

    def on_cell_size(self, value, old=None) -> None:
        if not self.ctx.quiet:  # the user's new cube size: an earlier error is stale (a refusal sets its own)
            self.ctx.clear_error()
            self.set_cell_size(value)

    def set_cell_size(self, value: float, *, immediate: bool = False) -> None:
        """Fix the cube size (``Parameters(cell_size=s)``, the CLI's ``--cell-size``)."""
        if self.ctx.loaded is None:
            return
        try:
            grid = self.grid_for(value)
        except ValueError as exc:  # GridTooLargeError is a ValueError
            note, self.note = self.note, ""
            floor = self.ctx.state.cell_size_floor
            least = f", the smallest that fits is {floor:.6g}" if floor > 0 else ""
            self.ctx.state.error = (
                f"{note}; " if note else ""
            ) + f"cube size {value:.6g} refused{least}: {message(exc)}"
            self.revert_cell_size()
            return
        self.fixed_cell = float(grid.cell_size)
        self.ctx.state.grid_shape = tuple(grid.shape)
        now, last = time.perf_counter(), self._last_change
        self._last_change = now  # the first change after a pause (a key press) is asked for at once:
        lead = not self.ctx.state.dragging and not self.timer.isActive() and now - last > self._debounce_ms / 1000
        if self.debounce and not immediate:
            self.lod.interact()
        if self.debounce and not immediate and not lead:
            self.timer.setInterval(max(DRAG_MS, self._debounce_ms) if self.ctx.state.dragging else self._debounce_ms)
            self.timer.start()
        else:
            self.timer.stop()
            self.request_analysis()

    def note_clamped(self, typed: float, used: float) -> None:
        """A typed cube size out of range was clamped: say so now and with the next result."""
        bound = "smallest" if used > typed else "largest"
        self.note = f"s = {typed:.6g} is beyond the {bound} cube size; clamped to {used:.6g}"
        self.ctx.report(self.note)

    def revert_cell_size(self) -> None:
        if self.good_cell_size and self.ctx.state.cell_size != self.good_cell_size:
            with self.ctx.quietly():
                self.ctx.state.cell_size = self.good_cell_size

    def engine_params(self, kind: str | None = None):
        """The engine's parameters for the candidate list of ``kind``: that kind alone, the
        cube size fixed by the user (None: the engine's multi-scale default), every cap open."""
        return replace(
            self.params,
            kinds=kinds_of(kind or self.ctx.state.kind),
            cell_size=self.fixed_cell,
            resolution=None,
            spheres=0,
            cylinders=0,
            planes=0,
        )

    def engine_key(self, kind: str | None = None) -> EngineKey:
        """What the engine state of ``kind`` (default: the selector's) depends on now."""
        return EngineKey(kind or self.ctx.state.kind, self.fixed_cell, tuple(self.ctx.state.accepted))

    def engine_state(self, key=None):
        """The cached ``EngineState`` of ``key`` (default: the current one), or None."""
        hit = self.states.get(key or self.engine_key())
        return None if hit is None else hit[0]

    def is_current(self) -> bool:
        """True when the list shown is the engine state of the current kind, cube size and
        substitutions."""
        return self.view is not None and self.view.key == self.engine_key()

    def active_mask(self) -> np.ndarray:
        active = np.ones(self.ctx.loaded.mesh.n_faces, bool)
        active[self.ctx.state.removed_faces()] = False
        return active

    def request_analysis(self) -> None:
        """Show the engine state of the current key: from the cache, else computed in the worker
        from the longest cached prefix of the accepted substitutions (``state.accept`` of each)."""
        if self.ctx.loaded is None:
            return
        key = self.engine_key()
        if key in self.states:
            self.ctx.runner.cancel(JobKind.ANALYSIS)
            return self.show_engine(key)
        if self.prefetching == key and self.ctx.runner.running(JobKind.PREFETCH):
            return  # being computed in the background: shown when done
        if self.ctx.runner.cancel(JobKind.PREFETCH):  # another key's: queued, it never starts
            self.prefetching = None
        self._submit_states(JobKind.ANALYSIS, key)

    def _submit_states(self, job: JobKind, key: EngineKey) -> None:
        kind, cell, acc = key
        loaded = self.ctx.loaded
        n = next((n for n in range(len(acc), -1, -1) if (kind, cell, acc[:n]) in self.states), None)
        base = None if n is None else self.states[(kind, cell, acc[:n])][0]
        n = n or 0
        label = f"Finding {kind_words(kind, 2)}" if base is None else f"Accepting ({kind_words(kind, 2)})"
        asked = job is JobKind.ANALYSIS  # the user's (else a prefetch)
        if not asked:
            self.prefetching = key
        # a large mesh at a fixed cube size: its exact votes are shown before the engine's fits
        early = (
            asked
            and base is None
            and cell is not None
            and from_peaks(kind)
            and loaded.mesh.n_faces > self.preview_faces
        )
        self.ctx.runner.submit(
            job,
            jobs.votes_then_states if early else jobs.engine_states,
            loaded.mesh,
            loaded.frames,
            self.engine_params(kind),
            base,
            acc[n:],
            label=label,
            on_yield=(lambda gv: self._on_votes(key, *gv)) if early else None,
            on_done=lambda out: self._on_states(key, n, base is None, out),
            on_error=self.on_analysis_error
            if job is JobKind.ANALYSIS
            else (lambda exc: self._on_prefetch_error(key, exc)),
            # the next kind once this one is done; after the user's own, once idle (a prefetch cannot
            # be stopped midway: started at once, the next key press waited for it)
            on_finished=self.prefetch_timer.start if asked else self.prefetch,
            priority=USER if asked else BACKGROUND,  # before the queued background work
        )

    def _on_prefetch_error(self, key, exc) -> None:
        """A background state the user never asked for failed: say nothing (the error of the
        user's own action stays in the status bar) and do not try that key again; asking for
        it (switching to its kind) runs it as an analysis, which reports its own error."""
        self.prefetch_failed.add(key)
        if self.prefetching == key:
            self.prefetching = None

    def prefetch(self) -> None:
        """Off the GUI thread and only when idle: the other kinds' engine states of the same cube
        size and substitutions, one job each, so switching the kind is a cache lookup."""
        runner = self.ctx.runner
        if (
            runner.synchronous
            or self.ctx.loaded is None
            or self.ctx.shut
            or runner.running(JobKind.ANALYSIS)
            or runner.running(JobKind.PREFETCH)
            or self.engine_key() not in self.states
        ):
            return  # (nothing shown for this key: nothing to go with)
        if self.ctx.loaded.mesh.n_faces > self.prefetch_faces:
            return  # minutes of work that a new cube size would queue behind
        if self.ctx.state.dragging or self.timer.isActive():  # input under way: later
            return self.prefetch_timer.start()
        missing = [
            k for k in KINDS if self.engine_key(k) not in self.states and self.engine_key(k) not in self.prefetch_failed
        ]
        if missing:
            self._submit_states(JobKind.PREFETCH, self.engine_key(missing[0]))

    def _on_states(self, key, n: int, fresh: bool, out) -> None:
        kind, cell, acc = key
        keys = [(kind, cell, acc[:i]) for i in range(0 if fresh else n + 1, len(acc) + 1)]
        for k, v in zip(keys, out):
            self.states[k] = v
            self.states.move_to_end(k)
        while len(self.states) > CACHE:
            self.states.popitem(last=False)
        if self.prefetching == key:
            self.prefetching = None
        if key == self.engine_key():
            self.show_engine(key)

    def _on_votes(self, key, grid, votes) -> None:
        """The exact votes of a new cube size, before its candidates: the heat volume of the new
        grid at once (the peak cube and voting lines of the previous grid go; the candidates
        follow with the engine's state, :meth:`_on_states`)."""
        if key != self.engine_key() or self.ctx.loaded is None:
            return
        st, scene = self.ctx.state, self.ctx.scene
        top = float(votes.max()) if votes.size else 0.0
        with self.ctx.quietly():
            st.max_votes = top
        self.volume_shown = votes
        scene.set_peak_cell(None, None)
        scene.set_voting_lines(None, None, length=0.0)
        scene.set_volume(votes, grid, threshold=st.volume_threshold * top, mode=st.volume_mode)
        st.status = f"s = {float(grid.cell_size):.4g}: votes shown; finding {kind_words(key[0], 2)}…"
        scene.render()

    def show_engine(self, key) -> None:
        """List the ranking of the engine state of ``key`` (rejected candidates left out)."""
        st, scene = self.ctx.state, self.ctx.scene
        state, evidence = self.states[key]
        rejected = st.rejected
        cands = tuple(c for c in state.ranking() if not any(jobs.same(r, c) for r in rejected))[: self.top]
        self.view = Shown(key, state, evidence, cands)
        with self.ctx.quietly():
            st.budget = float(state.context.budget)
            st.own_errors = tuple(float(c.error) for c in state.taken)
            st.peaks = tuple(row_of(i + 1, c) for i, c in enumerate(cands))
            st.peak_index = min(st.peak_index, max(len(cands) - 1, 0))
            st.candidate = None
        scale = "multi-scale" if key[1] is None else f"s = {key[1]:.4g}"
        note, self.note = self.note, ""
        st.status = (
            (f"{note}; " if note else "")
            + f"{len(cands)} {kind_words(key[0])} candidate(s), {scale}, budget {100 * state.context.budget:g} % "
            f"of the diagonal, {len(state.taken)} taken"
        )
        if st.error.startswith(("cube size", "analysis failed")):
            st.error = ""
        peaks = [c for c in cands if from_peaks(c.kind)]
        scene.set_peaks(
            np.array([center_of(c.primitive) for c in peaks]) if peaks else None,
            np.arange(len(peaks)) if peaks else None,
        )
        self.draw_current_peak()
        scene.render()
        if not self.ctx.runner.synchronous and not self.ctx.runner.running(JobKind.ANALYSIS):
            self.prefetch_timer.start()  # shown from the cache: no job to finish first
        if self.on_shown is not None and key == self.engine_key():
            self.on_shown()

    def on_analysis_error(self, exc) -> None:
        """Keep what is shown (and its cube size: fixed, or the engine's scales)."""
        self.ctx.state.error = f"analysis failed: {message(exc)}"
        if self.on_failed is not None:
            self.on_failed()
        if self.view is not None:
            self.fixed_cell = self.view.key.cell_size
        self.revert_cell_size()

    # == the current candidate ===============================================================
    def on_peak_index(self, value, old=None) -> None:
        if self.ctx.quiet or self.view is None:
            return
        self.ctx.clear_error()
        self.draw_current_peak()
        self.ctx.scene.render()

    def current_fit(self):
        """The engine ``Candidate`` of the current row (None when none is shown)."""
        v, i = self.view, self.ctx.state.peak_index
        if v is None or v.key != self.engine_key() or not 0 <= i < len(v.candidates):
            return None
        return v.candidates[i]

    def curve_of(self, cand):
        """The radius criterion of a peak's candidate (a sphere's): the curve of its detector's fit
        at its peak (kept in the detector's memory), or None."""
        if cand is None or not from_peaks(cand.kind) or self.view is None:
            return None
        prov = cand.provenance
        fits = self.view.state.memory.get(cand.kind, {}).get("fits", {})
        hit = fits.get((prov.get("scale"), tuple(int(v) for v in prov.get("cell", ()))))
        return getattr(hit[1], "curve", None) if hit is not None else None

    def shown_grid(self):
        """``(grid, votes)`` of the sphere evidence shown: the current candidate's scale, else the
        finest grid; (None, None) without sphere votes."""
        if self.view is None or not self.view.evidence:
            return None, None
        ev = self.view.evidence
        cand = self.current_fit()
        gi = max(ev)
        if cand is not None and from_peaks(cand.kind):
            cs = cand.provenance.get("cell_size")
            gi = next((g for g in ev if np.isclose(ev[g][0].cell_size, cs, rtol=1e-9)), gi)
        grid, votes, _ = ev[gi]
        return grid, votes

    def draw_current_peak(self) -> None:
        from houghcore.vote.dense import lines_through_cell

        st, scene = self.ctx.state, self.ctx.scene
        cand = self.current_fit()
        st.curve = self.curve_of(cand)
        st.candidate = cand
        grid, votes = self.shown_grid()
        self._show_grid(grid, votes)
        peak = cand is not None and from_peaks(cand.kind)
        cell = tuple(int(v) for v in cand.provenance.get("cell", ())) if peak else ()
        has_cell = peak and grid is not None and len(cell) == 3
        scene.set_peak_cell(grid if has_cell else None, cell if has_cell else None)
        glyph = ball(cand.primitive) if cand is not None else None
        if glyph is not None:
            scene.set_candidate_sphere(*glyph)
        elif cand is not None:
            scene.set_candidate_surface(*surface(cand.primitive), kind=cand.kind)
        else:
            scene.set_candidate_sphere(None, None)
        scene.set_face_state(hidden=st.removed_faces(), highlighted=cand.faces if cand is not None else None)
        if has_cell and st.layers["lines"].visible:
            assert self.view is not None  # the candidate is one of its list (current_fit)
            loaded = self.ctx.loaded
            fr = loaded.frames
            active = np.asarray(self.view.state.active)
            idx = lines_through_cell(fr.centroids, fr.normals, grid, cell, mask=active & fr.valid)
            idx = idx[jobs.subsample(len(idx))]
            scene.set_voting_lines(fr.centroids[idx], fr.normals[idx], length=loaded.mesh.diagonal)
        else:
            scene.set_voting_lines(None, None, length=0.0)

    def _show_grid(self, grid, votes) -> None:
        """The heat volume, grid shape and (quietly, unless fixed) the cube size of the grid shown."""
        st = self.ctx.state
        if grid is None:
            if self.volume_shown is not None:
                self.volume_shown = None
                self.ctx.scene.set_volume(None, None, threshold=0.0)
            return
        self.good_cell_size = float(grid.cell_size)
        with self.ctx.quietly():
            if self.fixed_cell is None or np.isclose(st.cell_size, grid.cell_size, rtol=1e-9):
                st.cell_size = float(grid.cell_size)
                st.grid_shape = tuple(grid.shape)
            st.max_votes = float(votes.max()) if isinstance(votes, np.ndarray) and votes.size else 0.0
        if self.volume_shown is not votes:
            self.volume_shown = votes
            self.draw_volume()

    def draw_volume(self) -> None:
        grid, votes = self.shown_grid()
        if grid is None or not isinstance(votes, np.ndarray):  # a sparse grid is not drawn
            return self.ctx.scene.set_volume(None, None, threshold=0.0)
        top = float(votes.max()) if votes.size else 0.0
        cand = self.current_fit()
        cell = cand.provenance.get("cell") if cand is not None and from_peaks(cand.kind) else None
        self.ctx.scene.set_volume(
            votes, grid, threshold=self.ctx.state.volume_threshold * top, mode=self.ctx.state.volume_mode, cell=cell
        )
