"""From a circle-Hough peak to the seeds of cylinders: the peak refined to the point of its lines,
the radii its faces vote for (several for coaxial walls), the seed patches; the cheap test that
a peak can hold a cylinder at all, and the circle accumulator's grid across an axis."""

from __future__ import annotations

import numpy as np

from houghcore.detectors._assign import connected_patches
from houghcore.detectors.cylinder.circle import (
    LineIndex,
    RadiusHistogram,
    line_distances_2d,
    radius_histogram,
    robust_centre_2d,
)


def radius_seeds(loc, alive, band, p2, d2, w2, c2, a, u, w_, cell, opt, ff, index=None, n_vertices=None):
    """Seeds about one circle-Hough peak ``c2``: yields ``(x0, r0, seed faces, radii)``.

    The peak is refined to the least-squares point of the lines through it; the distances to
    it of those lines' faces vote in a radius histogram, whose peaks (coaxial walls) seed.
    ``index``, the :class:`~houghcore.detectors.cylinder.circle.LineIndex` of ``(p2, d2)``, finds the
    lines near a point without measuring every line (the same lines); ``n_vertices`` is the
    mesh's (default: the faces' largest vertex index + 1).
    """
    n_vertices = int(ff.max()) + 1 if n_vertices is None else n_vertices
    index = LineIndex(p2, d2) if index is None else index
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
        seed = band[hit[np.abs(rho - centers[k]) <= 2.0 * bin_size]]
        seed = seed[alive[seed]]
        if len(seed) < opt.min_faces:
            continue
        # lines of faces far apart meet at one centre too (a grid of pockets, holes in a row,
        # the two ends of a bore): each connected patch of the seed is a seed of its own
        label = connected_patches(ff[seed], n_vertices)  # labelled in the faces' order: as on their own vertices
        sizes = np.bincount(label)
        for p in np.argsort(-sizes, kind="stable")[:2]:
            if sizes[p] < opt.min_faces:
                break
            part = seed[label == p]
            if not turns(loc.normals[part] @ u, loc.normals[part] @ w_, opt):
                continue  # a flat patch: its lines only cross here
            x0 = c3[0] * u + c3[1] * w_ + float(np.median(loc.centroids[part] @ a)) * a
            yield x0, float(centers[k]), part, RadiusHistogram(centers, votes)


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
    ``index`` as in :func:`radius_seeds`."""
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
