"""The controller's undoable edit commands: accept, reject, remove, clear, undo, redo.

Each edit replaces ``state.accepted`` / ``state.rejected`` with new tuples and is recorded
in :class:`app.model.history.History`. After an edit the controller shows the engine state of the
new substitutions: an accept is ``EngineState.accept`` of the candidate (the step
``houghcore.detectors.engine.run`` takes), an undo the previous state (cached); the live Table I row
is recomputed too. Mixed into :class:`app.controllers.controller.Controller`.
"""
from __future__ import annotations

from app.controllers import jobs
from app.model.history import Snapshot
from app.model.state import Substitution


class EditCommands:
    def accept(self) -> bool:
        """Accept the current candidate (any kind): recorded as a substitution; the worker steps
        the engine (``EngineState.accept`` of that candidate) and lists the next ranking."""
        if not self.analysis_is_current():
            self.state.error = self._not_current("accept")
            return False
        cand = self.current_fit()
        if cand is None:
            self.state.error = f"no {self.state.kind} candidate to accept"
            return False
        sub = Substitution.from_candidate(cand)
        what = f"sphere r={sub.radius:.4g}" if sub.kind == "sphere" else f"{sub.kind} ({len(sub.faces):,} faces)"
        return self._edit(f"Accept {what}", accepted=self.state.accepted + (sub,), peak_index=0)

    def reject(self) -> bool:
        """Reject the current candidate: it is left out of the lists from now on (the engine's
        states do not change)."""
        st = self.state
        if not self.analysis_is_current():
            self.state.error = self._not_current("reject")
            return False
        cand = self.current_fit()
        if cand is None:
            self.state.error = "no candidate to reject"
            return False
        sub = Substitution.from_candidate(cand)
        return self._edit(f"Reject {st.kind} {st.peak_index + 1}", rejected=st.rejected + (sub,))

    def remove(self, kind: str, index: int) -> bool:
        """Remove accepted (``kind="accepted"``) or rejected substitution ``index``."""
        subs = getattr(self.state, kind)
        if not 0 <= index < len(subs):
            return False
        rest = subs[:index] + subs[index + 1:]
        return self._edit(f"Remove {kind} substitution {index + 1}", **{kind: rest})

    def clear(self) -> bool:
        return self._edit("Clear substitutions", accepted=(), rejected=(), peak_index=0)

    def undo(self) -> bool:
        edit = self.history.undo()
        if edit is not None:
            self._apply(edit.before, f"Undid: {edit.label}")
        return edit is not None

    def redo(self) -> bool:
        edit = self.history.redo()
        if edit is not None:
            self._apply(edit.after, f"Redid: {edit.label}")
        return edit is not None

    def _not_current(self, verb: str) -> str:
        if self.runner.running("analysis") or self.runner.running("load") or self._timer.isActive():
            return f"the candidates are being recomputed; {verb} again when they are shown"
        return (f"the peaks shown are out of date (the last analysis failed); change the cube size "
                f"or undo, then {verb} again")

    def analysis_is_current(self) -> bool:
        """True when the list shown is the engine state of the current kind, cube size and
        substitutions."""
        return self.view is not None and self.view[0] == self.engine_key()

    def _edit(self, label: str, *, accepted=None, rejected=None, peak_index=None) -> bool:
        if self.loaded is None:
            return False
        st = self.state
        before = Snapshot(st.accepted, st.rejected)
        after = Snapshot(before.accepted if accepted is None else tuple(accepted),
                         before.rejected if rejected is None else tuple(rejected))
        if after == before:
            return False
        self.history.push(label, before, after)
        self._apply(after, label, peak_index=peak_index)
        return True

    def _apply(self, snap: Snapshot, label: str, *, peak_index=None) -> None:
        st = self.state
        self._quiet += 1
        try:
            st.accepted, st.rejected = snap.accepted, snap.rejected
            if peak_index is not None:
                st.peak_index = peak_index
            st.can_undo, st.can_redo = self.history.can_undo, self.history.can_redo
        finally:
            self._quiet -= 1
        st.status, st.error = label, ""
        self._substitutions_changed()

    def _on_substitutions(self, value=None, old=None) -> None:
        if not self._quiet:                 # assigned from outside the edit commands
            self._substitutions_changed()

    def _substitutions_changed(self) -> None:
        if self.loaded is None:
            return
        self._draw_substitutions()
        self.scene.render()
        self._timer.stop()
        self._request_analysis()
        self._request_table()

    def _draw_substitutions(self) -> None:
        st = self.state
        self._draw_accepted()
        fit = self.current_fit()
        self.scene.set_face_state(hidden=st.removed_faces(), highlighted=fit.faces if fit is not None else None)
        self._draw_normals()

    def _request_table(self) -> None:
        prims = [s.primitive() for s in self.state.accepted]
        self.runner.submit("table", jobs.table, self.loaded.mesh, prims, label="Counting",
                           on_done=lambda row: setattr(self.state, "table", row), on_error=self._fail)
        self._request_error()

