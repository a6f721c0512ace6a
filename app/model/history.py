"""Undo/redo of edits: every accept, reject, removal or clear of a substitution.

An edit is recorded as the (accepted, rejected) pair before and after it. Both are tuples
of frozen :class:`app.model.state.Substitution` records, so a snapshot is cheap and can never be
mutated behind the history's back. Parameter changes (the cube size) are not edits: they
re-run the analysis on the same substitutions.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Snapshot:
    accepted: tuple = ()
    rejected: tuple = ()


@dataclass(frozen=True)
class Edit:
    label: str
    before: Snapshot
    after: Snapshot


class History:
    """A linear undo stack; pushing after an undo drops the redo branch."""

    def __init__(self, limit: int = 500) -> None:
        self.limit = int(limit)
        self._done: list[Edit] = []
        self._undone: list[Edit] = []

    def push(self, label: str, before: Snapshot, after: Snapshot) -> None:
        if before == after:
            return
        self._done.append(Edit(label, before, after))
        del self._done[: -self.limit]
        self._undone.clear()

    def undo(self) -> Edit | None:
        """The edit undone (apply its ``before``), or None when there is nothing to undo."""
        if not self._done:
            return None
        edit = self._done.pop()
        self._undone.append(edit)
        return edit

    def redo(self) -> Edit | None:
        """The edit redone (apply its ``after``), or None."""
        if not self._undone:
            return None
        edit = self._undone.pop()
        self._done.append(edit)
        return edit

    def clear(self) -> None:
        self._done.clear()
        self._undone.clear()

    @property
    def can_undo(self) -> bool:
        return bool(self._done)

    @property
    def can_redo(self) -> bool:
        return bool(self._undone)

    @property
    def undo_label(self) -> str:
        return self._done[-1].label if self._done else ""

    @property
    def redo_label(self) -> str:
        return self._undone[-1].label if self._undone else ""
