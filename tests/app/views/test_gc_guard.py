"""The viewer's collector: automatic collection off, cyclic garbage freed on the GUI thread."""

import gc
import threading
import weakref

from app.views.gc_guard import GuiThreadCollector


class _Node:
    pass


def test_cycles_are_freed_by_the_gui_thread_timer_not_by_workers(qtbot):
    guard = GuiThreadCollector(interval_ms=20)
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
        keep = [[] for _ in range(2 * gc.get_threshold()[0])]  # past the threshold, on this thread
        qtbot.waitUntil(lambda: bool(freed_in), timeout=5000)
        assert freed_in == [threading.main_thread().name] and guard.collections >= 1
        del keep
    finally:
        guard.stop()
    assert gc.isenabled()
