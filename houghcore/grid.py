"""The voxel grid of accumulator cubes: origin, cube edge ``s``, shape, world <-> index.

Notes
-----
Cube ``(i, j, k)`` covers the half-open box ``origin + s * [i, i+1) x [j, j+1) x [k, k+1)``;
its centre is ``origin + s * (ijk + 0.5)``. Index order is ``[i, j, k]`` along x, y, z.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .typed import Float, Int

#: Fraction of the currently available memory one dense grid may take.
MEMORY_FRACTION = 0.5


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
        Number of cubes along x, y, z.
    """

    origin: tuple[float, float, float]
    cell_size: float
    shape: tuple[int, int, int]

    def __post_init__(self) -> None:
        origin = tuple(float(v) for v in self.origin)
        shape = tuple(int(v) for v in self.shape)
        if len(origin) != 3 or not all(math.isfinite(v) for v in origin):
            raise ValueError(f"grid origin must be 3 finite numbers, got {self.origin!r}")
        if not (math.isfinite(self.cell_size) and self.cell_size > 0):
            raise ValueError(f"cube size must be a positive finite number, got {self.cell_size!r}")
        if len(shape) != 3 or min(shape) < 1:
            raise ValueError(f"grid shape must be 3 positive integers, got {self.shape!r}")
        object.__setattr__(self, "origin", origin)
        object.__setattr__(self, "shape", shape)
        object.__setattr__(self, "cell_size", float(self.cell_size))

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_cell_size(cls, bounds: Float, cell_size: float, *, origin=None, shape=None) -> "VoxelGrid":
        """Grid of cube edge ``cell_size`` covering ``bounds`` ((2, 3): min, max).

        The origin defaults to the bounding-box minimum and the shape to
        ``ceil(extent / s)`` per axis (at least 1). Either can be given explicitly.
        """
        bounds = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
        s = float(cell_size)
        if not (math.isfinite(s) and s > 0):
            raise ValueError(f"cube size must be a positive finite number, got {cell_size!r}")
        lo = bounds[0] if origin is None else np.asarray(origin, dtype=np.float64).reshape(3)
        if shape is None:
            extent = np.maximum(bounds[1] - lo, 0.0)
            n = np.ceil(extent / s - 1e-9)
            if not np.all(np.isfinite(n)) or n.max() > 2**31:
                raise GridTooLargeError(f"cube size {s:g} gives a grid too large to index")
            shape = np.maximum(n.astype(np.int64), 1)
        return cls(tuple(lo), s, tuple(int(v) for v in np.asarray(shape).reshape(3)))

    @classmethod
    def from_resolution(cls, bounds: Float, resolution: int, *, origin=None) -> "VoxelGrid":
        """Grid with ``resolution`` cubes along the longest bounding-box edge."""
        if int(resolution) != resolution or resolution < 1:
            raise ValueError(f"resolution must be a positive integer, got {resolution!r}")
        bounds = np.asarray(bounds, dtype=np.float64).reshape(2, 3)
        longest = float(np.max(bounds[1] - bounds[0]))
        if not longest > 0:
            raise ValueError("the mesh has no extent: all vertices coincide")
        return cls.from_cell_size(bounds, longest / int(resolution), origin=origin)

    # -- geometry -------------------------------------------------------------------
    @property
    def n_cells(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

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
