"""Array type aliases used across houghcore (in the spirit of ``trimesh/typed.py``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Float = NDArray[np.float64]
Int = NDArray[np.int64]
Bool = NDArray[np.bool_]
#: ``(n, 3)`` float64 points or vectors
Points = NDArray[np.float64]
#: ``(m, 3)`` int64 triangle vertex indices
Faces = NDArray[np.int64]

__all__ = ["Float", "Int", "Bool", "Points", "Faces"]
