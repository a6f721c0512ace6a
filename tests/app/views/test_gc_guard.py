"""The viewer's collector: automatic collection off, cyclic garbage freed on the GUI thread."""

import gc
import threading
import weakref

from PySide6.QtWidgets import QApplication

from app.views.gc_guard import GuiThreadCollector, install


class _Node:
    pass


def test_cycles_are_freed_by_the_gui_thread_timer_not_by_workers(qtbot):
    # a viewer started in this process (tests of app.__main__) left its collector on the
    # application: it runs on the GUI thread too, so either may be the one that frees
    installed = getattr(QApplication.instance(), "gc_guard", None)
    guard = GuiThreadCollector(interval_ms=20)
    collectors = [guard] + ([installed] if installed is not None else [])
    before = sum(c.collections for c in collectors)
    try:
        assert not gc.isenabled()
        freed_in = []
        a, b = _Node(), _Node()
        a.b, b.a = b, a  # a cycle: only the collector frees it
        weakref.finalize(a, lambda: freed_in.append(threading.current_thread().name))
        del a, b
        worker = threading.Thread(target=lambda: [[0] * 10 for _ in range(50_000)], name="worker")
        worker.start()  # allocates past every threshold
        worker.join()
        assert freed_in == []  # the worker did not collect
        keep: list = []

        def allocated_and_freed():
            # past the threshold, on this thread, at every poll: the events processed while
            # waiting (deferred deletes of earlier tests' widgets) free objects by reference
            # counting, and each such free takes one off the count the collector reads
            keep.extend([] for _ in range(2 * gc.get_threshold()[0]))
            return bool(freed_in)

        qtbot.waitUntil(allocated_and_freed, timeout=5000)
        assert freed_in == [threading.main_thread().name]
        assert sum(c.collections for c in collectors) > before  # by a collector's timer
        keep.clear()
    finally:
        guard.stop()
    assert gc.isenabled()
    if installed is not None:
        installed.start()  # the viewer's collector runs on, as it did before


def test_installing_twice_keeps_one_collector(qapp):
    had = getattr(qapp, "gc_guard", None)
    first = install(qapp)
    try:
        assert install(qapp) is first and qapp.gc_guard is first
        assert not gc.isenabled()
    finally:
        if had is None:
            first.stop()
            del qapp.gc_guard
