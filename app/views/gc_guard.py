"""Garbage collection on the GUI thread only.

Python's cyclic collector runs in whichever thread allocates when a threshold is crossed:
in a worker thread it may free a Qt object (a widget, a timer, a VTK-backed view) that lives
on the GUI thread, and Qt aborts the process ("Fatal Python error: Aborted", seen when
scipy started a thread pool inside a sphere fit). The viewer therefore turns automatic
collection off and collects from a timer on the GUI thread, by generation, as the
interpreter would (objects freed by reference counting are unaffected).
"""

from __future__ import annotations

import gc

from PySide6.QtCore import QObject, QTimer

#: How often the GUI thread checks the collector's counts.
INTERVAL_MS = 500


class GuiThreadCollector(QObject):
    """Disables automatic collection and collects on the GUI thread every
    :data:`INTERVAL_MS` when the counts pass the interpreter's thresholds."""

    def __init__(self, parent=None, *, interval_ms: int = INTERVAL_MS) -> None:
        super().__init__(parent)
        self.thresholds = gc.get_threshold()
        self.collections = 0
        self._timer = QTimer(self)
        self._timer.setInterval(int(interval_ms))
        self._timer.timeout.connect(self.check)
        self.start()

    def start(self) -> None:
        """Turn automatic collection off and collect from the timer (again, after :meth:`stop`)."""
        gc.disable()
        self._timer.start()

    def check(self) -> None:
        """Collect the oldest generation whose count passed its threshold."""
        counts = gc.get_count()
        for gen in (2, 1, 0):
            if counts[gen] > self.thresholds[gen]:
                gc.collect(gen)
                self.collections += 1
                return

    def stop(self) -> None:
        """Stop the timer and give collection back to the interpreter."""
        self._timer.stop()
        gc.enable()


def install(app) -> GuiThreadCollector:
    """Install the collector on the QApplication ``app`` (kept as ``app.gc_guard``).

    Installing again (a second window in the same process) keeps the one collector, started."""
    guard = getattr(app, "gc_guard", None)
    if guard is None:
        guard = app.gc_guard = GuiThreadCollector(app)
    else:
        guard.start()
    return guard


__all__ = ["GuiThreadCollector", "install"]
