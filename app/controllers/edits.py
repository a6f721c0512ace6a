"""The controller's undoable edit commands: accept, reject, remove, clear, undo, redo.

Each edit replaces ``state.accepted`` / ``state.rejected`` with new tuples and is recorded
in :class:`app.model.history.History`. After an edit the controller shows the engine state of the
new substitutions: an accept is ``EngineState.accept`` of the candidate (the step
``houghcore.detectors.engine.run`` takes), an undo the previous state (cached); the live Table I row
is recomputed too. :class:`Edits` is a collaborator of :class:`app.controllers.controller.Controller`.
"""

from __future__ import annotations

from app.controllers import jobs
from app.model.history import Snapshot
from app.model.state import Substitution


class Edits:
    """The edit commands, over the shared context, the analysis (what is listed), the kinds
    (the accepted layer, the error map) and the display (the normals of the faces left)."""

    def __init__(self, ctx, analysis, kinds, display) -> None:
        self.ctx, self.analysis, self.kinds, self.display = ctx, analysis, kinds, display

    def accept(self) -> bool:
        """Accept the current candidate (any kind): recorded as a substitution; the worker steps
        the engine (``EngineState.accept`` of that candidate) and lists the next ranking."""
        st = self.ctx.state
        if not self.analysis.is_current():
            st.error = self._not_current("accept")
            return False
        cand = self.analysis.current_fit()
        if cand is None:
            st.error = f"no {st.kind} candidate to accept"
            return False
        sub = Substitution.from_candidate(cand)
        what = f"sphere r={sub.radius:.4g}" if sub.kind == "sphere" else f"{sub.kind} ({len(sub.faces):,} faces)"
        return self._edit(f"Accept {what}", accepted=st.accepted + (sub,), peak_index=0)

    def reject(self) -> bool:
        """Reject the current candidate: it is left out of the lists from now on (the engine's
        states do not change)."""
        st = self.ctx.state
        if not self.analysis.is_current():
            st.error = self._not_current("reject")
            return False
        cand = self.analysis.current_fit()
        if cand is None:
            st.error = "no candidate to reject"
            return False
        sub = Substitution.from_candidate(cand)
        return self._edit(f"Reject {st.kind} {st.peak_index + 1}", rejected=st.rejected + (sub,))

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
            self._apply(edit.before, f"Undid: {edit.label}")
        return edit is not None

    def redo(self) -> bool:
        edit = self.ctx.history.redo()
        if edit is not None:
            self._apply(edit.after, f"Redid: {edit.label}")
        return edit is not None

    def _not_current(self, verb: str) -> str:
        runner = self.ctx.runner
        if runner.running("analysis") or runner.running("load") or self.analysis.timer.isActive():
            return f"the candidates are being recomputed; {verb} again when they are shown"
        return (
            f"the peaks shown are out of date (the last analysis failed); change the cube size "
            f"or undo, then {verb} again"
        )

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
        if self.ctx.loaded is None:
            return
        self.draw_substitutions()
        self.ctx.scene.render()
        self.analysis.timer.stop()
        self.analysis.request_analysis()
        self.request_table()

    def draw_substitutions(self) -> None:
        st = self.ctx.state
        self.kinds.draw_accepted()
        fit = self.analysis.current_fit()
        self.ctx.scene.set_face_state(hidden=st.removed_faces(), highlighted=fit.faces if fit is not None else None)
        self.display.draw_normals()

    def request_table(self) -> None:
        from houghcore.detectors.protocol import budget_of

        prims = [s.primitive() for s in self.ctx.state.accepted]
        self.ctx.runner.submit(
            "table",
            jobs.table,
            self.ctx.loaded.mesh,
            prims,
            budget_of(self.analysis.params),  # the export's record
            label="Counting",
            on_done=lambda row: setattr(self.ctx.state, "table", row),
            on_error=self.ctx.fail,
        )
        self.kinds.request_error()
