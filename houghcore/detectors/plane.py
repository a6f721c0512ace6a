"""Planes by a Hough transform of face normals and offsets.

Steps, each kept visible in :class:`PlaneFit`:

1. **Direction Hough**: every face votes, with its area, for the cell of the direction grid
   nearest its normal (:func:`direction_grid`: a deterministic Fibonacci hemisphere; ``n``
   and ``-n`` are one direction). The votes are smoothed on the sphere and the peaks taken
   with angular non-maximum suppression (:func:`direction_peaks`).
2. **Offset Hough**: for a peak direction ``n`` (refined to the area-weighted mean of the
   normals near it), the faces whose normal is within ``band`` of ``+-n`` vote, with their
   area, for their offset ``d = n . c`` in a 1-D histogram (:func:`offset_histogram`);
   its peaks are planes.
3. **Refit**: principal component analysis of the vertices of the faces near the offset peak
   (:func:`fit_plane_points`), then alternating assignment and refit.
4. **Assignment**: a face is on the plane when all its vertices are within a tolerance
   (three robust standard deviations of the residuals, at least ``min_tolerance`` of the
   scene's bounding-box diagonal) and its normal within an angle of the plane's normal, on
   the side most faces face; each connected patch is its own plane
   (:func:`assign_plane_faces`). Faces touching the patch whose centroid (rather than every
   vertex) is within the tolerance then join it, so noise leaves no slivers behind. A patch
   that a quadric height field fits much better than the plane (a sphere cap) is no plane
   (:func:`plane_flatness`).
5. **Outline**: the convex hull of the patch's vertices projected on the plane
   (:func:`plane_outline`). A concave patch (an L-shaped face) gets its convex hull, so the
   primitive's :meth:`~houghcore.kinds.plane.Plane.distance` is exact only for convex patches.
6. **Agreement** (the engine's region, :mod:`houghcore.detectors.regions`, through the plane's
   kind): the budget alone lets a plane take the first facet row of the fillet or round beside
   it (its vertices are within the budget, its normal turned by the row's angle, 5 to 10
   degrees on a CAD export), and a least-squares fit over them leaves the true face. A face
   stays on the plane only when its normal is within its bound of the plane's (:class:`Agreement`):
   :data:`SPREAD_FACTOR` times the angular spread of the plane's own faces (their area-weighted
   median angle to its normal: about 0 on a CAD face, degrees on a scan), at least the tilt the
   measured noise of their vertices gives the face (by its width) and :data:`MIN_AGREEMENT`; the
   plane is fitted again on the faces that agree (:func:`fit_agreeing`). The curved neighbour
   keeps its whole surface; on a noisy scan the spread is wide and next to nothing is dropped.

Notes
-----
All the work is done in local coordinates: the bounding box of the active faces is moved to
the origin and scaled to unit diagonal, so defaults hold in any unit and far from the origin.
The direction sphere (grid, lookup, smoothing, peaks) is :mod:`houghcore.detectors.directions`, shared
with the cylinder detector; input validation and the local frame are
:mod:`houghcore.detectors._inputs`; vertex sets, patches and weights are :mod:`houghcore.detectors._common.assign`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._common.assign import (
    MAD_TO_SIGMA,
    compact_faces,
    connected_patches,
    quantile,
    used_vertices,
    vertex_areas,
    weighted_median,
)
from houghcore.detectors._common.plane_fit import (
    MIN_AGREEMENT,
    SPREAD_FACTOR,
    Agreement,
    fit_agreeing,
    fit_plane_points,
    plane_agreement,
    plane_outline,
)
from houghcore.detectors._inputs import local_inputs
from houghcore.detectors._kernels import follow_patch, touching_faces
from houghcore.detectors._options import DirectionOptions, Fit
from houghcore.detectors.directions import DirectionGrid, direction_grid, direction_peaks, smooth_directions
from houghcore.detectors.flat import flat_patches, mean_direction
from houghcore.kinds import Plane
from houghcore.model.frames import plane_basis
from houghcore.typed import Bool, Faces, Float, Int, Points
from houghcore.vote.normals import FaceFrames

__all__ = [
    "PlaneOptions",
    "OffsetHistogram",
    "PlaneFit",
    "offset_histogram",
    "offset_peaks",
    "fit_plane_points",
    "plane_flatness",
    "plane_outline",
    "assign_plane_faces",
    "Agreement",
    "plane_agreement",
    "fit_agreeing",
    "MIN_AGREEMENT",
    "SPREAD_FACTOR",
    "find_planes",
    "flat_patches",
]


@dataclass(frozen=True)
class PlaneOptions(DirectionOptions):
    """Tuning of the plane step, beside :class:`~houghcore.detectors._options.DirectionOptions`'s;
    lengths are fractions of the scene's bounding-box diagonal.

    Parameters
    ----------
    direction_candidates : int
        Direction peaks tried per round.
    band : float
        Degrees: faces within this angle of a peak direction vote for offsets.
    offset_bin : float
        Width of the offset histogram's bins.
    tolerance_sigmas, min_tolerance : float
        Distance tolerance: this many robust standard deviations, at least ``min_tolerance``.
    min_angle, max_angle : float
        Degrees, bounds of the allowed angle between a face normal and the plane's normal.
    iterations, max_rounds : int
        Assignment / refit rounds per plane; voting rounds (faces taken are removed).
    max_flatness : float
        Gate: a quadric height field may fit the patch at most this much better than the plane
        (:func:`plane_flatness`).
    """

    direction_candidates: int = 16
    band: float = 15.0
    offset_bin: float = 1e-3
    min_tolerance: float = 1e-4
    min_angle: float = 3.0
    max_angle: float = 20.0
    iterations: int = 5
    max_rounds: int = 16
    max_flatness: float = 2.0


@dataclass(frozen=True)
class OffsetHistogram:
    """The 1-D offset Hough along one direction: bin centres (world units) and votes."""

    direction: Float
    centers: Float
    votes: Float


@dataclass(frozen=True)
class PlaneFit(Fit):
    """Everything the plane step found for one plane."""

    PRIMITIVE = "plane"

    plane: Plane
    direction: Float  # the direction peak (refined), folded to z >= 0
    direction_votes: Float = field(repr=False)  # (N,) smoothed votes on ``grid``
    grid: DirectionGrid = field(repr=False)
    offsets: OffsetHistogram = field(repr=False)
    tolerance: float = 0.0  # world units
    max_angle: float = 0.0  # degrees
    rms: float = 0.0  # world units
    area: float = 0.0


def offset_histogram(offsets: Float, weights: Float, *, bin_size: float) -> tuple[Float, Float]:
    """Weighted histogram of ``offsets`` with bins of ``bin_size``: ``(centres, votes)``."""
    d = np.asarray(offsets, np.float64)
    if len(d) == 0:
        return np.zeros(0), np.zeros(0)
    lo = np.floor(d.min() / bin_size) - 2
    k = np.floor(d / bin_size - lo).astype(np.int64)
    votes = np.asarray(np.bincount(k, weights=weights, minlength=int(k.max()) + 3), np.float64)  # weighted: float64
    return (lo + np.arange(len(votes)) + 0.5) * bin_size, votes


def offset_peaks(votes: Float, *, min_separation: int = 3) -> Int:
    """Indices of the local maxima of a smoothed 1-D histogram, most votes first, at least
    ``min_separation`` bins apart (:func:`houghcore.vote.peaks.rank_and_suppress`)."""
    from scipy import ndimage

    from houghcore.vote.peaks import rank_and_suppress

    s = ndimage.gaussian_filter1d(np.asarray(votes, np.float64), 1.0, mode="constant")
    return rank_and_suppress(s, min_distance=min_separation, threshold=0.0)[0].astype(np.int64)


def plane_flatness(points: Points, normal: Float, offset: float) -> float:
    """RMS distance of points to the plane over their RMS distance to the best quadric height
    field over it: about 1 on a (noisy) plane, large on a curved patch; 1 for fewer than
    12 points (too few to tell)."""
    if len(points) < 12:
        return 1.0
    u, v = plane_basis(normal)
    x, y = points @ u, points @ v
    x, y = x - x.mean(), y - y.mean()
    s = max(float(np.sqrt(np.mean(x * x + y * y))), 1e-300)
    x, y = x / s, y / s
    h = points @ normal - offset
    A = np.column_stack([x * x, x * y, y * y, x, y, np.ones_like(x)])
    coef, *_ = np.linalg.lstsq(A, h, rcond=None)
    rms_plane = float(np.sqrt(np.mean(h**2)))
    rms_quad = float(np.sqrt(np.mean((h - A @ coef) ** 2)))
    return rms_plane / max(rms_quad, 1e-12 * s)


def assign_plane_faces(
    vertex_residual: Float,
    faces: Faces,
    frames: FaceFrames,
    cosines: Float,
    *,
    allowed: Bool,
    tolerance: float,
    max_angle: float,
    min_faces: int = 1,
) -> list[Int]:
    """Connected patches of faces on the plane, largest first.

    A face is on it when all its vertices have ``|residual| <= tolerance`` and
    ``cosines >= cos(max_angle)`` (the cosine of its normal with the oriented plane normal;
    zero-area faces need only the distance test).
    """
    on = np.all(np.abs(vertex_residual[faces]) <= tolerance, axis=1) & allowed
    on &= (cosines >= np.cos(np.radians(max_angle))) | ~frames.valid
    idx = np.flatnonzero(on)
    if len(idx) == 0:
        return []
    _, local = compact_faces(faces[idx], len(vertex_residual))
    labels = connected_patches(local, int(local.max()) + 1)
    sizes = np.bincount(labels)
    order = np.lexsort((np.arange(len(sizes)), -sizes))
    return [idx[labels == k] for k in order if sizes[k] >= min_faces]


@dataclass(frozen=True)
class Refined:
    """A plane and its faces after the refit / assignment rounds (local units).

    Attributes
    ----------
    normal : (3,) float64
        Unit normal, on the side most of the faces' area faces.
    offset : float
        ``normal . x = offset`` on the plane.
    faces : (k,) int64
        The faces assigned to it (one connected patch).
    tolerance : float
        The last round's distance tolerance.
    max_angle : float
        The last round's normal angle bound, degrees.
    rms : float
        RMS distance of the faces' vertices to the plane.
    """

    normal: Float
    offset: float
    faces: Int = field(repr=False)
    tolerance: float
    max_angle: float
    rms: float


def _refine_plane(v, faces, frames, alive, seed, opt, min_tol):
    """Alternate PCA refit and assignment from ``seed`` faces; follows the largest patch.

    Returns a :class:`Refined`, or None.
    """
    assigned = seed
    tol = angle = 0.0
    for it in range(opt.iterations):
        used, vw = vertex_areas(faces, assigned, frames.areas, len(v))
        if len(used) < 3:
            return None
        n_fit, d, _ = fit_plane_points(v[used], weights=vw)
        ok = assigned[frames.valid[assigned]]
        cos = frames.normals[ok] @ n_fit
        w = frames.areas[ok]
        if w.sum() > 0 and (w * np.sign(cos)).sum() < 0:
            n_fit, d = -n_fit, -d  # face the side the faces face
            cos = -cos
        if it == 0 and plane_flatness(v[used], n_fit, d) > opt.max_flatness:
            return None  # a curved seed (a ring of a sphere)
        res = v @ n_fit - d
        sigma = MAD_TO_SIGMA * weighted_median(np.abs(res[used]), vw)
        tol = max(opt.tolerance_sigmas * sigma, min_tol)
        ang = np.degrees(np.arccos(np.clip(cos, -1, 1)))
        angle = float(np.clip(1.5 * quantile(ang, 0.9), opt.min_angle, opt.max_angle)) if len(ang) else opt.max_angle
        # assign_plane_faces, following the patch holding most of the current faces (numba)
        current = np.zeros(len(faces), bool)
        current[assigned] = True
        cos_all = frames.normals @ n_fit
        new = follow_patch(
            res,
            faces,
            frames.valid,
            cos_all,
            tolerance=tol,
            cmin=np.cos(np.radians(angle)),
            allowed=alive,
            current=current,
            min_faces=opt.min_faces,
        )
        if len(new) == 0:
            return None
        if np.array_equal(new, assigned) or it == opt.iterations - 1:
            assigned = new
            break
        assigned = new
    # faces noise pushed out of the patch (one vertex beyond the tolerance): touching it, with
    # the centroid within the tolerance and the normal within the angle
    # (n_fit, d, tol, angle and cos_all are the last round's; numba, exact)
    assigned = touching_faces(
        faces,
        assigned,
        len(v),
        alive,
        frames.valid,
        np.abs(frames.centroids @ n_fit - d),
        cos_all,
        tolerance=tol,
        cmin=np.cos(np.radians(angle)),
    )
    used, vw = vertex_areas(faces, assigned, frames.areas, len(v))
    n_fit, d, rms = fit_plane_points(v[used], weights=vw)
    if (frames.areas[assigned] * np.sign(frames.normals[assigned] @ n_fit)).sum() < 0:
        n_fit, d = -n_fit, -d
    if plane_flatness(v[used], n_fit, d) > opt.max_flatness:
        return None  # a curved patch (a sphere cap) is no plane
    return Refined(n_fit, d, assigned, tol, angle, rms)


def find_planes(
    vertices: Points,
    faces: Faces,
    frames: FaceFrames,
    *,
    active: Bool | None = None,
    max_count: int | None = None,
    options: PlaneOptions | None = None,
) -> list[PlaneFit]:
    """Planar patches of the mesh, found by the normal-direction and offset Hough transforms.

    Parameters
    ----------
    vertices, faces, frames, active
        The mesh, its face frames and the faces that may be taken, as
        :func:`houghcore.detectors._inputs.local_inputs` checks them.
    max_count : int, optional
        Stop after this many planes; default no limit.
    options : PlaneOptions, optional

    Returns
    -------
    list of PlaneFit
        In the order found (biggest direction peaks first); no two share a face.
    """
    opt = options or PlaneOptions()
    inp = local_inputs(vertices, faces, frames, active)
    q, f, local, alive = inp.vertices, inp.faces, inp.frames, inp.alive
    origin, scale = inp.origin, inp.scale
    if max_count is not None and max_count < 1:
        return []
    grid = direction_grid(opt.directions)
    fits: list[PlaneFit] = []
    failed: list[tuple[Float, list[float]]] = []  # (direction, its offset peaks that gave nothing)
    for _ in range(opt.max_rounds):
        voting = np.flatnonzero(alive & local.valid)
        if len(voting) < opt.min_faces:
            break
        raw = np.asarray(
            np.bincount(grid.nearest(local.normals[voting]), weights=local.areas[voting], minlength=len(grid)),
            np.float64,
        )  # weighted: float64 already
        votes = smooth_directions(raw, grid, sigma=opt.smoothing * grid.spacing)
        peaks = direction_peaks(votes, grid, min_separation=opt.peak_separation, num_peaks=opt.direction_candidates)
        found = 0
        for d0, peak_votes in zip(peaks.directions, peaks.votes):
            n0 = mean_direction(local, voting, d0, np.radians(2 * opt.peak_separation))
            if n0 is None:
                continue
            cand = voting[np.abs(local.normals[voting] @ n0) >= np.cos(np.radians(opt.band))]
            centers, hist = offset_histogram(local.centroids[cand] @ n0, local.areas[cand], bin_size=opt.offset_bin)
            offsets = OffsetHistogram(n0, centers * scale + n0 @ origin, hist)
            dc = local.centroids[cand] @ n0
            cos_sep = np.cos(np.radians(opt.peak_separation))
            prior = [d1 for n1, d1 in failed if d1 and abs(n0 @ n1) > cos_sep]  # offsets failed along ~n0
            tried = np.concatenate(prior) if prior else np.zeros(0)
            mine: list[float] = []  # and those failing along n0 now
            failed.append((n0, mine))
            for k in offset_peaks(hist):
                if (len(tried) and np.min(np.abs(centers[k] - tried)) <= 3 * opt.offset_bin) or (
                    mine and np.min(np.abs(centers[k] - np.asarray(mine))) <= 3 * opt.offset_bin
                ):
                    continue  # tried in an earlier round, nothing there
                before = len(fits)
                while True:  # every patch of this offset, largest first
                    seed = cand[(np.abs(dc - centers[k]) <= 3 * opt.offset_bin) & alive[cand]]
                    if len(seed) < opt.min_faces:
                        break
                    got = _refine_plane(q, f, local, alive, seed, opt, opt.min_tolerance)
                    if got is None:
                        break
                    n, d, assigned = got.normal, got.offset, got.faces
                    tol, angle, rms = got.tolerance, got.max_angle, got.rms
                    outline = plane_outline(q[used_vertices(f, assigned, len(q))], n, d)
                    plane = Plane(
                        n,
                        d * scale + n @ origin,
                        outline * scale + origin if len(outline) else outline,
                        assigned,
                        info={
                            "tolerance": tol * scale,
                            "max_angle": angle,
                            "rms": rms * scale,
                            "direction_votes": float(peak_votes),
                        },
                    )
                    fits.append(
                        PlaneFit(
                            plane,
                            n0,
                            votes,
                            grid,
                            offsets,
                            tol * scale,
                            angle,
                            rms * scale,
                            float(frames.areas[assigned].sum()),
                        )
                    )
                    alive[assigned] = False
                    found += 1
                    if max_count is not None and len(fits) >= max_count:
                        return fits
                if len(fits) == before:
                    mine.append(float(centers[k]))
        if not found:
            break
    return fits
