"""numba's thread pool, and when not to wake it.

A parallel kernel on a small input costs more in waking and joining the pool than in work:
with the OpenMP layer about 50 us when the cores are idle, and milliseconds when other
processes hold them (a thread the region waits for is not running). A sphere fit on a
3,000-point patch spent 3.8 ms a Gauss-Newton round on two busy cores, 86 us on one thread.
Small jobs therefore run on the calling thread alone. ``numba.set_num_threads`` is
per-thread, so this is safe from the viewer's worker thread.

A light kernel (a few flops per item) on 100 k items takes about 0.8 ms of CPU on one thread;
on two busy cores the OpenMP pool took 19 ms of wall and 4.7 ms of CPU for it (its threads
spin while they wait for each other), and a 100 k-face part makes thousands of such passes.
The pool is woken for a light kernel from half a million items on, where its saving on idle
cores outweighs that risk.

Work the engine needs later but not now runs :func:`in_background`: on a thread of its own
with one numba thread and one OpenBLAS thread (each setting is the thread's own), so it takes
the core the engine's Python leaves idle and its results are those of the calling thread.
Only work that releases the GIL for most of its time gains (numba kernels compiled
``nogil``, the quadric decimation's C++).
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager

import numba

#: Items below which a light per-item kernel (a few flops per item) runs on one thread.
PARALLEL_MIN_ITEMS = 500_000


@contextmanager
def threads_for(n_items: int, minimum: int = PARALLEL_MIN_ITEMS):
    """All of numba's threads for ``n_items >= minimum``, else only the calling one."""
    before = numba.get_num_threads()
    if n_items >= minimum or before == 1:
        yield
        return
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def in_background(func, *args, **kwargs) -> Future:
    """``func(*args, **kwargs)`` started on a thread of its own (one numba thread, one OpenBLAS
    thread); its :class:`~concurrent.futures.Future` gives the result or raises what it raised.
    The thread is not a daemon: the process waits for it before it exits."""
    from houghcore._blas import one_blas_thread

    def job():
        numba.set_num_threads(1)
        with one_blas_thread():
            return func(*args, **kwargs)

    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="houghcore-background")
    try:
        return pool.submit(job)
    finally:
        pool.shutdown(wait=False)  # the thread ends with its job


__all__ = ["PARALLEL_MIN_ITEMS", "in_background", "threads_for"]
