"""The arrays a numba kernel is called with: C-contiguous, of the kernel's dtype, and read-only
where the kernel only reads them, so that a kernel has one specialisation whoever calls it.

numba compiles, and with ``cache=True`` loads from its cache, one machine-code specialisation
per type of the arguments, and an array's type includes whether it is writeable: a kernel
called once with a mesh's read-only faces and once with a fresh array of the same faces loads
two (4 to 6 ms of CPU each at start-up on two busy cores, and compiles two on a cold cache).
"""

from __future__ import annotations

import numpy as np


def readonly(a, dtype=np.float64) -> np.ndarray:
    """``a`` as a C-contiguous read-only view of ``dtype`` (a copy only when it is not one)."""
    a = np.ascontiguousarray(a, dtype=dtype).view()
    a.flags.writeable = False
    return a


#: The empty index that tells a kernel "every row", read-only like any other index.
NO_INDEX = readonly(np.zeros(0, np.int64), np.int64)


__all__ = ["NO_INDEX", "readonly"]
