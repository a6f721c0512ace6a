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
"""
from __future__ import annotations

import ctypes
import functools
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


@functools.lru_cache(maxsize=1)
def _blas_setters() -> tuple:
    """``openblas_set_num_threads_local`` of every OpenBLAS loaded in the process (numpy's and
    scipy's each bundle one); none when there is none or the platform has no /proc maps."""
    found = []
    try:
        with open("/proc/self/maps") as maps:
            paths = dict.fromkeys(line.split()[-1] for line in maps if "openblas" in line.lower())
    except OSError:
        return ()
    for path in paths:
        try:
            fn = getattr(ctypes.CDLL(path), "openblas_set_num_threads_local", None)
        except OSError:
            continue
        if fn is not None:
            fn.restype, fn.argtypes = ctypes.c_int, [ctypes.c_int]
            found.append(fn)
    return tuple(found)


@contextmanager
def one_blas_thread():
    """OpenBLAS on the calling thread alone (its thread-local setting, restored after).

    The detectors' linear algebra is small (a 5,000 x 6 Jacobian's SVD, 3 x 3 normal
    equations of a band): on two busy cores OpenBLAS's pool took 7.7 ms of CPU for an SVD
    that takes 0.38 ms on one thread (and 46 ms against 1.1 ms for two, under heavier load).
    One thread also makes the sums the same on any machine. A no-op without OpenBLAS.
    """
    import numpy  # noqa: F401  (loads numpy's OpenBLAS)
    import scipy.linalg  # noqa: F401  (and scipy's)

    setters = _blas_setters()
    before = [fn(1) for fn in setters]
    try:
        yield
    finally:
        for fn, n in zip(setters, before):
            fn(n)


def with_one_blas_thread(func):
    """``func`` run inside :func:`one_blas_thread`."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with one_blas_thread():
            return func(*args, **kwargs)
    return wrapper


__all__ = ["PARALLEL_MIN_ITEMS", "one_blas_thread", "threads_for", "with_one_blas_thread"]
