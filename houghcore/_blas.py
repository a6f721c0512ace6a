"""OpenBLAS on the calling thread alone while the engine runs.

Imports neither numba nor scipy at import time (``houghcore --help`` stays fast); the
context manager loads numpy's and scipy's OpenBLAS when it is first entered.
"""

from __future__ import annotations

import ctypes
import functools
from contextlib import contextmanager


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


__all__ = ["one_blas_thread", "with_one_blas_thread"]
