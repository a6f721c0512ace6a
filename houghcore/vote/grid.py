"""The voxel grid of accumulator cubes: origin, cube edge ``s``, shape, world <-> index.

Notes
-----
Cube ``(i, j, k)`` covers the half-open box ``origin + s * [i, i+1) x [j, j+1) x [k, k+1)``;
its centre is ``origin + s * (ijk + 0.5)``. Index order is ``[i, j, k]`` along x, y, z.
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass

import numpy as np

from houghcore.typed import Float, Int

#: Fraction of the currently available memory one dense grid may take.
MEMORY_FRACTION = 0.5
#: Most cubes along one axis: an index must fit in int64.
MAX_CUBES = 2**63 - 1


class GridTooLargeError(ValueError):
    """A dense grid would not fit in memory; the message says what fits."""


@dataclass(frozen=True)
class VoxelGrid:
    """A regular grid of cubes.

    Parameters
    ----------
    origin : (3,) float
        World position of the corner of cube ``(0, 0, 0)``.
    cell_size : float
        Cube edge ``s`` in mesh units.
    shape : (3,) int
        Number of cubes along x, y, z (integral floats are accepted).

    Raises
    ------
    ValueError
        An argument that is not of this form (naming it and the value given).
    """

    origin: tuple[float, float, float]
    cell_size: float
    shape: tuple[int, int, int]

    def __post_init__(self) -> None:
        origin = _items(self.origin, real_number)
        if origin is None or len(origin) != 3 or not all(math.isfinite(v) for v in origin):
            raise ValueError(f"grid origin must be 3 finite numbers, got {shown_value(self.origin)}")
        cell = real_number(self.cell_size)
        if cell is None or not (math.isfinite(cell) and cell > 0):
            raise ValueError(f"cube size must be a positive finite number, got {shown_value(self.cell_size)}")
        shape = _items(self.shape, whole_number)
        if shape is None or len(shape) != 3 or not all(1 <= v <= MAX_CUBES for v in shape):
            raise ValueError(
                f"grid shape must be 3 positive integers (at most 2**63 - 1), got {shown_value(self.shape)}"
            )
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "cell_size", cell)

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_cell_size(cls, bounds: Float, cell_size: float, *, origin=None, shape=None) -> VoxelGrid:
        """Grid of cube edge ``cell_size`` covering ``bounds`` ((2, 3): min, max).

        The origin defaults to the bounding-box minimum and the shape to
        ``ceil(extent / s)`` per axis (at least 1). Either can be given explicitly.
        """
        bounds = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
        s = real_number(cell_size)
        if s is None or not (math.isfinite(s) and s > 0):
            raise ValueError(f"cube size must be a positive finite number, got {cell_size!r}")
        lo = bounds[0] if origin is None else np.asarray(origin, dtype=np.float64).reshape(3)
        if shape is None:
            extent = np.maximum(bounds[1] - lo, 0.0)
            n = np.ceil(extent / s - 1e-9)
            if not np.all(np.isfinite(n)) or n.max() > 2**31:
                raise GridTooLargeError(f"cube size {s:g} gives a grid too large to index")
            shape = tuple(int(v) for v in np.maximum(n.astype(np.int64), 1))
        return cls(tuple(lo), s, shape)  # an explicit shape is validated, not truncated

    @classmethod
    def from_resolution(cls, bounds: Float, resolution: int, *, origin=None) -> VoxelGrid:
        """Grid with ``resolution`` cubes along the longest bounding-box edge."""
        n = whole_number(resolution)
        if n is None or n < 1:
            raise ValueError(f"resolution must be a positive integer, got {shown_value(resolution)}")
        bounds = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
        longest = float(np.max(bounds[1] - bounds[0]))
        if not longest > 0:
            raise ValueError("the mesh has no extent: all vertices coincide")
        return cls.from_cell_size(bounds, longest / n, origin=origin)

    # -- geometry -------------------------------------------------------------------
    @property
    def n_cells(self) -> int:
        return math.prod(self.shape)  # a Python int: no int64 wrap-around

    @property
    def bounds(self) -> Float:
        """(2, 3) world box covered by the grid."""
        lo = np.asarray(self.origin)
        return np.stack([lo, lo + self.cell_size * np.asarray(self.shape)])

    def cell_center(self, ijk) -> Float:
        """World centre of cube(s) ``ijk`` ((3,) or (n, 3))."""
        return np.asarray(self.origin) + self.cell_size * (np.asarray(ijk, dtype=np.float64) + 0.5)

    def world_to_index(self, points) -> Int:
        """Index of the cube holding each point (may lie outside ``shape``)."""
        p = (np.asarray(points, dtype=np.float64) - np.asarray(self.origin)) / self.cell_size
        return np.floor(p).astype(np.int64)

    def to_local(self, points) -> Float:
        """Points in grid units: the cube ``(i, j, k)`` is ``[i, i+1) x [j, j+1) x [k, k+1)``."""
        return (np.asarray(points, dtype=np.float64) - np.asarray(self.origin)) / self.cell_size

    def as_dict(self) -> dict:
        return {"origin": list(self.origin), "cell_size": self.cell_size, "shape": list(self.shape)}

    # -- memory ---------------------------------------------------------------------
    def nbytes(self, itemsize: int = 4) -> int:
        return self.n_cells * int(itemsize)

    def check_memory(self, itemsize: int = 4, *, budget: int | None = None) -> None:
        """Raise :class:`GridTooLargeError` when a dense grid would not fit in memory."""
        budget = memory_budget() if budget is None else int(budget)
        need = self.nbytes(itemsize)
        if need > budget:
            fits = int((budget / itemsize) ** (1 / 3))
            raise GridTooLargeError(
                f"a {self.shape[0]}x{self.shape[1]}x{self.shape[2]} grid needs "
                f"{need / 2**30:.1f} GiB, more than the {budget / 2**30:.1f} GiB available; "
                f"about {fits} cubes along each axis fit (use a larger cube size)"
            )


def real_number(value) -> float | None:
    """``value`` as a float when it is a real number (not a bool, str or complex), else None."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    try:
        return float(value)
    except OverflowError:  # an int beyond float range
        return math.inf


def whole_number(value) -> int | None:
    """``value`` as an int when it is an integer or an integral float, else None."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        return None
    if isinstance(value, numbers.Integral):
        return int(value)
    v = float(value)
    return int(v) if math.isfinite(v) and v.is_integer() else None


def _items(values, convert) -> tuple | None:
    """``convert`` of each item of the sequence ``values``; None when it is not one or an
    item does not convert."""
    if isinstance(values, (str, bytes)):
        return None
    try:
        items = tuple(convert(v) for v in values)
    except TypeError:  # not iterable
        return None
    return None if any(v is None for v in items) else items


def shown_value(value) -> str:
    """``repr(value)`` on one line, shortened."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 80 else text[:77] + "..."


def available_memory() -> int:
    """Bytes of memory available now (MemAvailable on Linux, physical memory elsewhere)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 4 * 2**30


def memory_budget() -> int:
    """Bytes one dense grid may take: a fraction of the available memory."""
    return int(available_memory() * MEMORY_FRACTION)
