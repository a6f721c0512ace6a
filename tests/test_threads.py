"""Work started in the background (:func:`houghcore._threads.in_background`): its result and
its exception come back to the caller, it runs on one numba thread and one OpenBLAS thread of
its own, and the caller's settings are untouched."""

import threading

import numba
import pytest

from houghcore._threads import in_background


def test_background_work_runs_on_its_own_thread_with_one_numba_thread_and_gives_its_result():
    before = numba.get_num_threads()
    seen = {}

    def job(x, *, y):
        seen["thread"] = threading.current_thread()
        seen["numba"] = numba.get_num_threads()
        return x + y

    assert in_background(job, 2, y=3).result(timeout=30) == 5
    assert seen["thread"] is not threading.current_thread() and seen["numba"] == 1
    assert numba.get_num_threads() == before  # the setting is the thread's own


def test_what_background_work_raises_is_raised_to_the_caller():
    def job():
        raise ValueError("the pricing's own error")

    with pytest.raises(ValueError, match="the pricing's own error"):
        in_background(job).result(timeout=30)
