"""The controller's undoable edit commands: accept, reject, remove, clear, undo, redo.

Each edit replaces ``state.accepted`` / ``state.rejected`` with new tuples and is recorded
in :class:`app.model.history.History`. After an edit the controller shows the engine state of the
new substitutions: an accept is ``EngineState.accept`` of the candidate (the step
``houghcore.detectors.engine.run`` takes), an undo the previous state (cached); the live Table I row
is recomputed too. :class:`Edits` is a collaborator of :class:`app.controllers.controller.Controller`.
"""

from __future__ import annotations

from qtpy.QtCore import QTimer

from app.controllers import jobs
from app.controllers.workers import JobKind
from app.model.history import Snapshot
from app.model.state import Substitution, kind_words
from houghcore.kinds import kind_of

#: An edit's own frame (the substitution drawn, its faces hidden) waits this long for the new
#: ranking, which usually comes sooner: then one render shows both. A frame of the window on
#: software Mesa is about 90 ms, and the two in a row made an accept's ranking wait for both.
#: An accept's ranking takes 50-250 ms of the worker on a CAD part: at 50 ms the edit's frame
#: (Mesa's threads, and the GIL the engine needs) ran beside it on two shared cores, and
#: plate_holes' accepts took 0.51 s (median of 12 at load 4-7) instead of 0.35 s at 250 ms.
EDIT_FRAME_MS = 250


class Edits:
    """The edit commands, over the shared context, the analysis (what is listed), the accepted
    surfaces and the error map (redrawn and remeasured after an edit) and the display (the
    normals of the faces left)."""

    def __init__(self, ctx, analysis, surfaces, error_map, display, *, parent=None) -> None:
        self.ctx, self.analysis, self.display = ctx, analysis, display
        self.frame_timer = QTimer(parent)  # the edit's own frame, unless the ranking's comes first
        self.frame_timer.setSingleShot(True)
        self.frame_timer.setInterval(EDIT_FRAME_MS)
        self.frame_timer.timeout.connect(lambda: self.ctx.scene.render())
        self.surfaces, self.error_map = surfaces, error_map
        self.queued: list[str] = []  # "accept" / "reject" asked while the candidates were recomputed
        self._running_queue = False
        self._table_due = False  # Table I of the mesh opened waits for its first candidates
        ctx.opening.connect(self._on_opening)
        ctx.showing.connect(lambda opened: self.draw_substitutions())
        ctx.opened.connect(self._on_opened)

    def accept(self) -> bool:
        """Accept the current candidate (any kind): recorded as a substitution; the worker steps
        the engine (``EngineState.accept`` of that candidate) and lists the next ranking.

        While the candidates are being recomputed (after an edit, a new cube size or kind),
        the accept is queued and applied to the list once it is shown (:meth:`run_queued`),
        to its current row: the first after an accept, as the engine takes them. Returns
        whether the accept was applied or queued."""
        st = self.ctx.state
        if not self.analysis.is_current():
            return self._queue("accept")
        cand = self.analysis.current_fit()
        if cand is None:
            st.error = f"no {kind_words(st.kind)} candidate to accept"
            return False
        sub = Substitution.from_candidate(cand)
        prim = sub.primitive
        what = kind_of(prim).short_description(prim)
        return self._edit(f"Accept {what}", accepted=st.accepted + (sub,), peak_index=0)

    def reject(self) -> bool:
        """Reject the current candidate: it is left out of the lists from now on (the engine's
        states do not change)."""
        st = self.ctx.state
        if not self.analysis.is_current():
            return self._queue("reject")
        cand = self.analysis.current_fit()
        if cand is None:
            st.error = "no candidate to reject"
            return False
        sub = Substitution.from_candidate(cand)
        return self._edit(f"Reject {kind_words(st.kind)} {st.peak_index + 1}", rejected=st.rejected + (sub,))

    def remove(self, kind: str, index: int) -> bool:
        """Remove accepted (``kind="accepted"``) or rejected substitution ``index``."""
        subs = getattr(self.ctx.state, kind)
        if not 0 <= index < len(subs):
            return False
        rest = subs[:index] + subs[index + 1 :]
        return self._edit(f"Remove {kind} substitution {index + 1}", **{kind: rest})

    def clear(self) -> bool:
        return self._edit("Clear substitutions", accepted=(), rejected=(), peak_index=0)

    def undo(self) -> bool:
        edit = self.ctx.history.undo()
        if edit is not None:
            self._apply(edit.before, f"Undid: {edit.label}" + self.drop_queued("undone before they applied"))
        return edit is not None

    def redo(self) -> bool:
        edit = self.ctx.history.redo()
        if edit is not None:
            self._apply(edit.after, f"Redid: {edit.label}" + self.drop_queued("redone before they applied"))
        return edit is not None

    # -- edits asked for while the candidates are recomputed -------------------------------
    def recomputing(self) -> bool:
        """Whether the list of the current kind, cube size and substitutions is on its way."""
        runner = self.ctx.runner
        return bool(runner.running(JobKind.ANALYSIS) or runner.running(JobKind.LOAD) or self.analysis.timer.isActive())

    def _queue(self, verb: str) -> bool:
        st = self.ctx.state
        if not self.recomputing():
            st.error = (
                f"the peaks shown are out of date (the last analysis failed); change the cube size "
                f"or undo, then {verb} again"
            )
            return False
        self.queued.append(verb)
        n = len(self.queued)
        self.ctx.report(
            f"{verb.capitalize()} queued ({n} waiting): applied to the {kind_words(st.kind)} candidates being "
            "computed, as soon as they are shown"
        )
        return True

    def run_queued(self) -> None:
        """The list of the current key is shown: apply the queued accepts and rejects, in
        order, while the list stays current (an accept changes it: the rest waits again)."""
        self.frame_timer.stop()  # the ranking's frame showed the edit too
        self._request_due_table()
        if self._running_queue:
            return
        self._running_queue = True
        try:
            while self.queued and self.analysis.is_current():
                verb = self.queued.pop(0)
                if not (self.accept() if verb == "accept" else self.reject()):  # no candidate: said
                    if self.queued:
                        self.ctx.state.error += self.drop_queued("no candidate left")
                    break
        finally:
            self._running_queue = False

    def _on_opening(self, opened) -> None:
        """A new mesh: no undo history, and the queued edits (of the last mesh) dropped."""
        self._table_due = False
        self.ctx.history.clear()
        note = self.drop_queued("another mesh was opened")
        if note:
            opened.notes.append(note)

    def drop_queued(self, why: str) -> str:
        """Forget the queued edits; a note for the status line ("" when there were none)."""
        n, self.queued = len(self.queued), []
        return f"; {n} queued accept/reject not applied ({why})" if n else ""

    def on_analysis_failed(self) -> None:
        """The analysis's ``on_failed``: the queued edits are dropped, and the error says so."""
        self.ctx.state.error += self.drop_queued("the candidates could not be computed")
        self._request_due_table()

    def _on_opened(self, opened) -> None:
        """Table I and the error map of the mesh as opened: once its first candidates are
        shown (or have failed) when they are being computed. Queued behind them, the two jobs
        started as the candidates arrived and took the CPU from drawing them (houghcore.pipeline's
        imports, the counting, the decoding: drawing the demo's first candidates took 0.5 s
        instead of 0.2)."""
        self._table_due = self.ctx.runner.running(JobKind.ANALYSIS)
        if not self._table_due:
            self.request_table()

    def _request_due_table(self) -> None:
        if self._table_due:
            self._table_due = False
            self.request_table()

    def _edit(self, label: str, *, accepted=None, rejected=None, peak_index=None) -> bool:
        if self.ctx.loaded is None:
            return False
        st = self.ctx.state
        before = Snapshot(st.accepted, st.rejected)
        after = Snapshot(
            before.accepted if accepted is None else tuple(accepted),
            before.rejected if rejected is None else tuple(rejected),
        )
        if after == before:
            return False
        self.ctx.history.push(label, before, after)
        self._apply(after, label, peak_index=peak_index)
        return True

    def _apply(self, snap: Snapshot, label: str, *, peak_index=None) -> None:
        st, history = self.ctx.state, self.ctx.history
        with self.ctx.quietly():
            st.accepted, st.rejected = snap.accepted, snap.rejected
            if peak_index is not None:
                st.peak_index = peak_index
            st.can_undo, st.can_redo = history.can_undo, history.can_redo
        st.status, st.error = label, ""
        self._substitutions_changed()

    def on_substitutions(self, value=None, old=None) -> None:
        if not self.ctx.quiet:  # assigned from outside the edit commands
            self._substitutions_changed()

    def _substitutions_changed(self) -> None:
        """The substitution drawn and the next ranking asked for. A ranking to compute is asked
        for first: the worker steps the engine while this thread draws the substitution (25 to
        50 ms of surfaces on a CAD part, which the ranking waited for). One at hand (an undo,
        a redo) is shown at once, so the substitution is drawn before it, into its frame.
        Table I and the error map are asked for once the ranking is shown (:meth:`run_queued`):
        started beside it, they took the CPU and the GIL from its drawing."""
        if self.ctx.loaded is None:
            return
        self._table_due = True
        self.analysis.timer.stop()
        if self.ctx.runner.synchronous or self.analysis.engine_key() in self.analysis.states:
            self.draw_substitutions()
            if self.ctx.runner.synchronous:
                self.ctx.scene.render()
            else:
                self.frame_timer.start()  # see EDIT_FRAME_MS (the ranking's frame stops it)
            self.analysis.request_analysis()
        else:
            self.frame_timer.start()
            self.analysis.request_analysis()  # the worker starts on it now
            self.draw_substitutions()  # meanwhile; its result is delivered after this returns

    def draw_substitutions(self) -> None:
        st = self.ctx.state
        self.surfaces.draw()
        fit = self.analysis.current_fit()
        self.ctx.scene.set_face_state(hidden=st.removed_faces(), highlighted=fit.faces if fit is not None else None)
        self.display.draw_normals()

    def request_table(self) -> None:
        from houghcore.parameters import budget_of

        prims = [s.primitive for s in self.ctx.state.accepted]
        self.ctx.runner.submit(
            JobKind.TABLE,
            jobs.table,
            self.ctx.loaded.mesh,
            prims,
            budget_of(self.analysis.params),  # the export's record
            label="Counting",
            on_done=lambda row: setattr(self.ctx.state, "table", row),
            on_error=self.ctx.fail,
        )
        self.error_map.request()
