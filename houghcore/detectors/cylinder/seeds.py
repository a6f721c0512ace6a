"""From a circle-Hough peak to the seeds of cylinders: the peak refined to the point of its lines,
the radii its faces vote for (several for coaxial walls), the seed patches; the cheap test that
a peak can hold a cylinder at all, and the circle accumulator's grid across an axis."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._common.assign import connected_patches
from houghcore.detectors._common.hough2d import LineIndex, line_distances_2d, radius_histogram, robust_centre_2d
from houghcore.detectors.cylinder.circle import RadiusHistogram
from houghcore.typed import Bool, Faces, Float, Int
from houghcore.vote.normals import FaceFrames


@dataclass(frozen=True)
class Band:
    """The faces about one axis peak whose normals lie across it, projected on the plane across
    the axis (local units): what the circle Hough and its seeds read.

    Attributes
    ----------
    frames : FaceFrames
        The mesh's face frames (local units).
    faces : (m, 3) int64
        The mesh's faces.
    n_vertices : int
        The mesh's vertex count.
    alive : (m,) bool
        The detector's mask of faces still free: the same array, so faces a cylinder takes
        while seeds are drawn are seen as taken.
    members : (k,) int64
        The band: indices of its faces.
    axis, u, v : (3,) float64
        The refined axis and an orthonormal pair across it.
    points, directions : (k, 2) float64
        The band faces' centroids and unit normal directions in ``(x . u, x . v)``.
    weights : (k,) float64
        The faces' areas (the coarse pass's votes).
    lines : LineIndex
        The index of the lines ``(points, directions)``.
    """

    frames: FaceFrames = field(repr=False)
    faces: Faces = field(repr=False)
    n_vertices: int
    alive: Bool = field(repr=False)
    members: Int = field(repr=False)
    axis: Float
    u: Float
    v: Float
    points: Float = field(repr=False)
    directions: Float = field(repr=False)
    weights: Float = field(repr=False)
    lines: LineIndex = field(repr=False)


@dataclass(frozen=True)
class CircleSeed:
    """A seed of a cylinder about a circle-Hough peak (local units).

    Attributes
    ----------
    point : (3,) float64
        A point on the axis: the refined circle centre at the seed faces' median height.
    radius : float
        The radius the seed faces' distances vote for (a histogram peak).
    faces : (s,) int64
        The seed faces: one connected patch at that radius.
    radii : RadiusHistogram
        The histogram of distances about the centre.
    """

    point: Float
    radius: float
    faces: Int = field(repr=False)
    radii: RadiusHistogram = field(repr=False)


def radius_seeds(band: Band, c2: Float, *, cell: float, options) -> Iterator[CircleSeed]:
    """Seeds about one circle-Hough peak ``c2`` of ``band``, cells of size ``cell``.

    The peak is refined to the least-squares point of the lines through it; the distances to
    it of those lines' faces vote in a radius histogram, whose peaks (coaxial walls) seed.
    ``band.lines`` finds the lines near a point without measuring every line (the same lines).
    ``options`` is the :class:`~houghcore.detectors.cylinder.detector.CylinderOptions`.
    """
    loc, alive, p2, d2, w2 = band.frames, band.alive, band.points, band.directions, band.weights
    a, u, w_, ff, opt, index = band.axis, band.u, band.v, band.faces, options, band.lines
    near = index.near(c2, 4 * cell)
    if len(near) < 2:
        return
    c3 = robust_centre_2d(p2[near], d2[near], c2, scale=2 * cell)
    if np.linalg.norm(c3 - c2) > 1.5 * cell:  # moved off: the lines near it are others
        hit = index.near(c3, 2.5 * cell)
    else:
        hit = near[line_distances_2d(p2[near], d2[near], c3) <= 2.5 * cell]
    rho = np.linalg.norm(p2[hit] - c3[:2], axis=1)
    bin_size = 0.25 * cell  # distances are precise: coaxial walls stay apart
    centers, votes, peaks = radius_histogram(rho, w2[hit], bin_size=bin_size)
    for k in peaks[:3]:
        seed = band.members[hit[np.abs(rho - centers[k]) <= 2.0 * bin_size]]
        seed = seed[alive[seed]]
        if len(seed) < opt.min_faces:
            continue
        # lines of faces far apart meet at one centre too (a grid of pockets, holes in a row,
        # the two ends of a bore): each connected patch of the seed is a seed of its own
        label = connected_patches(ff[seed], band.n_vertices)  # labelled in the faces' order: as on their own vertices
        sizes = np.bincount(label)
        for p in np.argsort(-sizes, kind="stable")[:2]:
            if sizes[p] < opt.min_faces:
                break
            part = seed[label == p]
            if not turns(loc.normals[part] @ u, loc.normals[part] @ w_, opt):
                continue  # a flat patch: its lines only cross here
            x0 = c3[0] * u + c3[1] * w_ + float(np.median(loc.centroids[part] @ a)) * a
            yield CircleSeed(x0, float(centers[k]), part, RadiusHistogram(centers, votes))


def turns(du, dv, opt) -> bool:
    """Whether 2-D directions ``(du, dv)`` turn by at least ``min_arc`` in three directions
    or more (a cylinder's normals do; the lines of two flat walls meet in two)."""
    phi = np.sort(np.arctan2(dv, du))
    if len(phi) < 3:
        return False
    gaps = np.diff(np.concatenate([phi, phi[:1] + 2 * np.pi]))
    return float(np.degrees(2 * np.pi - gaps.max())) >= opt.min_arc and int((gaps > np.radians(0.5)).sum()) >= 3


def may_hold(p2, d2, alive, c2, cell, opt, index=None) -> bool:
    """Whether a circle peak can seed a cylinder at all, before any fit: at least
    ``min_faces`` live lines pass within 2.5 cells of it, and they turn (:func:`turns`).
    ``index``, the :class:`~houghcore.detectors._common.hough2d.LineIndex` of ``(p2, d2)``, finds
    the lines near it without measuring every line (the same lines)."""
    near = (LineIndex(p2, d2) if index is None else index).near(c2, 2.5 * cell)
    near = near[alive[near]]
    return len(near) >= opt.min_faces and turns(d2[near, 0], d2[near, 1], opt)


def circle_grid(loc, live, band_p2, u, w_, opt):
    """``(lo, cell, shape)`` of the circle accumulator of a band: its centroids' box across the
    axis padded by ``max_radius_ratio`` of the part's extent (centres of partial cylinders lie
    outside), with cells fine enough that the smallest radius the step looks for
    (``min_radius_ratio`` of the part's extent) spans ``cells_per_radius`` of them."""
    part = np.stack([loc.centroids[live] @ u, loc.centroids[live] @ w_], 1)
    part_ext = float(max(np.ptp(part, axis=0))) or 1.0
    lo, hi = band_p2.min(axis=0), band_p2.max(axis=0)
    ext = float(max(hi - lo)) or 1.0
    pad = max(0.5 * ext, opt.max_radius_ratio * part_ext)
    lo, hi = lo - pad, hi + pad
    span = float(max(hi - lo))
    cell = min(span / opt.resolution, opt.min_radius_ratio * part_ext / opt.cells_per_radius)
    cell = max(cell, span / opt.max_cells)
    shape = tuple(int(x) for x in np.maximum(np.ceil((hi - lo) / cell), 1))
    return lo, cell, shape
