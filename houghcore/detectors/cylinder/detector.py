"""Cylinders by two Hough transforms: the axis direction on the normals' Gaussian sphere, then
the axis position as a circle centre across the axis. This module ties the steps together:
the options, the result and the voting rounds (:func:`find_cylinders`); each step lives in
its own module.

Steps, each kept visible in :class:`CylinderFit`:

1. **Axis Hough** (:mod:`houghcore.detectors.cylinder.axis`): a cylinder's normals lie on the great
   circle whose pole is its axis, so the great circles of any two of its normals meet at the
   axis: the pair votes for ``n_i x n_j``. Pairs are drawn inside cubes of six sizes (half
   the scene down to 1/64), so each face meets partners at every scale; a pair's vote weighs
   ``sqrt(A_i A_j) |n_i x n_j|^2`` (the inverse variance of its direction under normal
   noise). Coplanar faces therefore cast no vote: planes leave no great-circle ridges to
   hide cylinders (they would if every normal voted for its whole band ``|a . n| < eps``).
   Votes land on the direction grid shared with the plane step
   (:mod:`houghcore.detectors.directions`), are smoothed, and the peaks (angular non-maximum
   suppression) are refined to the smallest eigenvector of ``sum w n n^T`` over the faces in
   the band (:func:`~houghcore.detectors.cylinder.axis.refine_axis`).
2. **Circle Hough** (:mod:`houghcore.detectors._common.hough2d`): the band's faces are projected on the
   plane across the axis; there their normal lines pass through the circle centre, so each
   line votes along its length in a 2-D accumulator. Peaks are refined to the least-squares
   point of the lines through them (:func:`~houghcore.detectors._common.hough2d.robust_centre_2d`), and a
   1-D histogram of the distances of those lines' faces to the centre gives the radii
   (several for coaxial walls, :func:`~houghcore.detectors._common.hough2d.radius_histogram`); the
   histogram's peak stands in for the paper's F_A - F_B rule.
3. **Refit** (:func:`~houghcore.detectors.cylinder.fit.fit_cylinder_points`): robust Gauss-Newton
   (soft-L1 IRLS) of ``|(p - x0) x a| - r`` over the seed faces' vertices, each weighted by
   the area it stands for (:func:`~houghcore.detectors._common.assign.vertex_areas`), alternating with the
   assignment.
4. **Assignment** (:func:`~houghcore.detectors.cylinder.fit.assign_cylinder_faces`): vertices within
   three robust sigmas of the surface (area-weighted, at least ``min_tolerance * r``), normal
   within an angle of the radial direction on the side most faces face, connected patches
   (as for spheres). The extent ``h0..h1`` is that of the assigned vertices along the axis.
5. **Gates** (:mod:`houghcore.detectors.cylinder.gates`): the tolerance stays below
   ``max_tolerance * r``; the faces turn about the axis (angular span >= ``min_arc``;
   normals turning at the rate ``1 / r`` with position across the axis,
   :func:`~houghcore.detectors.cylinder.gates.cylinder_curvature`: planes fail); they cover at least
   ``min_coverage`` of the surface the primitive claims (two rings far apart are no cylinder
   between them); they are at least ``min_height * r`` long or go ``band_arc`` round; and no
   sphere explains them as well (spheres are the sphere step's).

Notes
-----
All the work is in local coordinates (bounding box of the active faces at the origin, unit
diagonal, :mod:`houghcore.detectors._inputs`); results are in world coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from houghcore.detectors._common.assign import connected_patches, vertex_areas
from houghcore.detectors._common.axis_hough import direction_hough
from houghcore.detectors._common.hough2d import LineIndex, circle_hough, circle_peaks
from houghcore.detectors._inputs import local_inputs
from houghcore.detectors._options import Fit, SurfaceOptions
from houghcore.detectors.cylinder.axis import AxisVotes, refine_axis
from houghcore.detectors.cylinder.circle import CircleVotes, RadiusHistogram, coincident_weights
from houghcore.detectors.cylinder.fit import fit_cylinder_points
from houghcore.detectors.cylinder.gates import Measures, passes_gates
from houghcore.detectors.cylinder.refine import Refined, refine_cylinder
from houghcore.detectors.cylinder.seeds import Band, CircleSeed, circle_grid, may_hold, radius_seeds
from houghcore.detectors.directions import direction_grid, direction_peaks, fold, smooth_directions
from houghcore.kinds import Cylinder
from houghcore.model.frames import plane_basis
from houghcore.typed import Bool, Faces, Float, Points
from houghcore.vote.normals import FaceFrames

__all__ = ["CylinderOptions", "CylinderFit", "find_cylinders"]


@dataclass(frozen=True)
class CylinderOptions(SurfaceOptions):
    """Tuning of the cylinder step, beside :class:`~houghcore.detectors._options.SurfaceOptions`'s;
    the defaults hold for every mesh the tests build.

    Parameters
    ----------
    levels, pairs : int
        Pair scales (cubes of 1/2 .. 1/2**levels of the diagonal) and pairing passes per scale.
    axis_candidates : int
        Axis peaks tried per round.
    band : float
        Degrees: faces whose normal is within this of perpendicular to the axis are around it.
    resolution, max_centres, max_empty, max_lines : int
        Circle accumulator cells along its longer side (at least; finer when the smallest
        radius needs it); circle peaks in a row that were fitted and hold no cylinder before
        an axis is left; peaks in a row that cannot hold one (too few lines, or lines of too
        few directions, :func:`may_hold`) before an axis is left; lines voting in it (a
        regular subset of the band's faces beyond that).
    min_radius_ratio, max_radius_ratio, cells_per_radius, max_cells : float, float, float, int
        Radii looked for, as fractions of the part's extent across the axis: the accumulator
        reaches ``max_radius_ratio`` of it beyond the band, and its cells are fine enough that
        ``min_radius_ratio`` of it spans ``cells_per_radius`` cells (at most ``max_cells``
        along a side).
    min_ratio : float
        Circle peaks below this fraction of the band's first peak are not tried.
    min_angle, max_angle : float
        Degrees, bounds of the allowed angle between a face normal and the radial direction.
    iterations : int
        Assignment / refit rounds.
    min_height, band_arc, min_curvature, max_radius : float
        Gates: length / r, unless the faces go at least ``band_arc`` degrees round (a band
        however short, a flange's raised face 2 high on r 54, a washer's rim, is a cylinder
        when its normals say so: it bends not along its axis, and no sphere is as good at its
        corners; the engine takes the kind its faces lie closer to); the curvature ratio (1 on
        a cylinder, 0 on a plane); radius / scene diagonal.
    max_bend : float
        Gate: the rate at which the normals turn along the axis, times r, at most this
        (:func:`~houghcore.detectors.cylinder.gates.axial_bend`; spheres' bands fail, whatever their arc).
    max_tolerance : float
        Noise up to about a third of it is accepted; the claimed area is ``arc * r * (h1 - h0)``.
    """

    levels: int = 6
    pairs: int = 2
    axis_candidates: int = 12
    band: float = 10.0
    resolution: int = 128
    min_radius_ratio: float = 0.01
    max_radius_ratio: float = 0.5
    cells_per_radius: float = 2.5
    max_cells: int = 1024
    min_ratio: float = 0.05
    max_centres: int = 8
    max_empty: int = 64
    max_lines: int = 3000
    min_faces: int = 6
    min_angle: float = 15.0
    max_angle: float = 45.0
    iterations: int = 6
    max_rounds: int = 8
    min_arc: float = 30.0
    max_bend: float = 0.15
    min_height: float = 0.1
    band_arc: float = 180.0
    min_curvature: float = 0.4
    max_radius: float = 1.0
    max_tolerance: float = 0.08


@dataclass(frozen=True)
class CylinderFit(Fit):
    """Everything the cylinder step found for one cylinder."""

    PRIMITIVE = "cylinder"

    cylinder: Cylinder
    axis_votes: AxisVotes = field(repr=False)
    circle: CircleVotes = field(repr=False)
    radii: RadiusHistogram = field(repr=False)
    seed_axis: Float
    seed_point: Float
    seed_radius: float
    tolerance: float  # world units
    max_angle: float  # degrees
    rms: float  # world units
    arc: float  # degrees of turn covered
    curvature: float


@dataclass(frozen=True)
class Found:
    """A cylinder that passed the gates, with its evidence (local units), as
    :func:`_about_axis` yields it and :func:`_world_fit` maps it to the world.

    Attributes
    ----------
    fit : Refined
        The cylinder and its faces.
    measures : Measures
        What the gates measured of them.
    seed_axis : (3,) float64
        The refined axis of the band the seed came from.
    seed : CircleSeed
        The seed the fit started from (its point, radius and radius histogram).
    circle : CircleVotes
        The circle Hough about the band (local units).
    """

    fit: Refined
    measures: Measures
    seed_axis: Float
    seed: CircleSeed = field(repr=False)
    circle: CircleVotes = field(repr=False)


def _about_axis(v, ff, loc, alive, a0, opt, facets=False):
    """Cylinders about axis peak ``a0`` (local units), taking faces from ``alive`` as found.

    Two passes over the band's circle Hough. First the coarse one (``resolution`` cells along
    the band's padded box, lines weighted by area): its ``max_centres`` best peaks are tried.
    Then every circle centre left comes out of a fine one (:func:`circle_grid`, a vote per
    line, lines that coincide across connected patches one vote together:
    :func:`~houghcore.detectors.cylinder.circle.coincident_weights`): its best peak is tried
    (radii, fit, refit, gates); a cylinder found takes its faces out of the band and their
    lines out of the accumulator, a peak that holds none is masked; then the next best,
    until no peak is left above ``min_ratio`` of the first, ``max_centres`` peaks in a row
    held nothing, or the band's faces are used up.

    Yields a :class:`Found` per accepted cylinder.
    """
    from scipy import ndimage

    live = np.flatnonzero(alive & loc.valid)
    a = refine_axis(loc.normals[live], loc.areas[live], a0, band=opt.band)
    band = live[np.abs(loc.normals[live] @ a) < np.sin(np.radians(opt.band))]
    if len(band) < opt.min_faces:
        return
    u, w_ = plane_basis(a)
    p2 = np.stack([loc.centroids[band] @ u, loc.centroids[band] @ w_], 1)
    d2 = np.stack([loc.normals[band] @ u, loc.normals[band] @ w_], 1)
    d2 /= np.maximum(np.linalg.norm(d2, axis=1, keepdims=True), 1e-300)
    w2 = loc.areas[band]
    index = LineIndex(p2, d2)  # the lines near a peak, without all of them
    lines = Band(loc, ff, len(v), alive, band, a, u, w_, p2, d2, w2, index)
    step = int(np.ceil(len(band) / opt.max_lines))  # enough lines to find the centres
    voting = np.zeros(len(band), bool)
    voting[::step] = True

    fitted = [False]  # whether the last peak got to a fit

    def centre(c2, cell):
        for seed in radius_seeds(lines, c2, cell=cell, options=opt):
            fitted[0] = True
            x0, r0 = seed.point, seed.radius
            used, vw = vertex_areas(ff, seed.faces, loc.areas, len(v))
            try:
                x1, a1, r1, rms0 = fit_cylinder_points(
                    v[used], init=(x0, a, r0), weights=vw, f_scale=0.05 * r0, iterations=15
                )
            except ValueError:
                continue
            if not 0 < r1 <= opt.max_radius or rms0 > opt.max_tolerance * r1:
                continue  # the seed is no cylinder: do not refine it
            got = refine_cylinder(v, ff, loc, alive, seed.faces, x1, a1, r1, opt, opt.max_radius, a)
            if got is None:
                continue
            if abs(float(got.axis @ a)) < np.cos(np.radians(opt.peak_separation)):
                continue  # drifted off this axis peak: not about it
            gates = passes_gates(
                v, ff, loc, got.faces, got.point, got.axis, got.radius, got.tolerance, opt, facets=facets
            )
            passed = [(got, gates)] if gates is not None else _parts_passing(v, ff, loc, got, opt) if facets else []
            for part, measured in passed:
                alive[part.faces] = False
                yield part, measured, seed

    # the coarse pass: area-weighted votes, the best few peaks
    lo, hi = p2.min(axis=0), p2.max(axis=0)
    ext = float(max(hi - lo)) or 1.0
    lo, hi = lo - 0.5 * ext, hi + 0.5 * ext  # centres of partial cylinders lie outside
    cell = float(max(hi - lo)) / opt.resolution
    nx, ny = (int(x) for x in np.maximum(np.ceil((hi - lo) / cell), 1))
    shape = (nx, ny)
    acc = circle_hough(p2[voting], d2[voting], w2[voting], origin=lo, cell=cell, shape=shape)
    centres = lo + cell * (circle_peaks(acc, num_peaks=opt.max_centres) + 0.5)
    circle = CircleVotes(a, u, w_, lo, cell, acc, centres)
    for c2 in centres:
        for got, gates, seed in centre(c2, cell):
            yield Found(got, gates, a, seed, circle)
    if alive[band].sum() < opt.min_faces:
        return

    # the fine pass: a vote per line, every centre in turn
    voting &= alive[band]
    if not voting.any():
        return
    lo, cell, shape = circle_grid(loc, live, p2, u, w_, opt)
    # a vote per line; lines that coincide across patches (coplanar walls in a row) one together
    ones = np.zeros(len(band))
    ones[voting] = coincident_weights(p2[voting], d2[voting], connected_patches(ff[band], len(v))[voting], cell)

    def votes(sel):
        return circle_hough(p2[sel], d2[sel], ones[sel], origin=lo, cell=cell, shape=shape)

    acc = votes(voting)
    sm = ndimage.gaussian_filter(acc, 1.0, mode="constant")  # linear: kept up to date below
    blocked = np.zeros(shape, bool)
    yy, xx = np.ogrid[-3:4, -3:4]
    disk = yy**2 + xx**2 <= 9
    tried: list = []
    first, misses, empty = None, 0, 0
    masked = np.where(blocked, 0.0, sm)  # the votes of the peaks not yet masked
    alive_band = alive[band]  # changes only when a cylinder takes faces
    for _ in range(len(band) // opt.min_faces + opt.max_centres + opt.max_empty):
        k = int(np.argmax(masked))
        top = float(sm.flat[k])
        first = top if first is None else first
        if not top > opt.min_ratio * first:
            break
        ij = np.array(np.unravel_index(k, shape))
        c2 = lo + cell * (ij + 0.5)
        hit, fitted[0] = False, False
        if may_hold(p2, d2, alive_band, c2, cell, opt, index):
            tried.append(c2)
            circle = CircleVotes(a, u, w_, lo, cell, acc, np.array(tried))
            for got, gates, seed in centre(c2, cell):
                hit = True
                yield Found(got, gates, a, seed, circle)
            if hit:
                alive_band = alive[band]
            gone = voting & ~alive_band
            if gone.any():  # the faces taken stop voting
                acc = acc - votes(gone)
                sm = sm - ndimage.gaussian_filter(votes(gone), 1.0, mode="constant")
                masked = np.where(blocked, 0.0, sm)
                voting &= ~gone
        if hit:
            misses = empty = 0
        elif fitted[0]:
            misses += 1
        else:  # too few lines, of one direction, or flat
            empty += 1
        if not hit:  # nothing there: mask the peak
            if misses >= opt.max_centres or empty >= opt.max_empty:
                break
            i0, j0 = ij - 3
            sl = (slice(max(i0, 0), i0 + 7), slice(max(j0, 0), j0 + 7))
            blocked[sl] |= disk[max(-i0, 0) :, max(-j0, 0) :][: blocked[sl].shape[0], : blocked[sl].shape[1]]
            masked[sl][blocked[sl]] = 0.0
        if not voting.any() or alive_band.sum() < opt.min_faces:
            break


def _parts_passing(v, ff, loc, got, opt) -> list:
    """Each connected part of a fitted cylinder's faces (faces sharing a vertex) that passes
    the gates alone, with its :class:`~houghcore.detectors.cylinder.gates.Measures`, the
    largest first; none when the faces are one part. Under ``coverage`` (a primitive is one
    connected region): a bore cut in two by a groove is two bands of one cylinder, which
    together cover too little of the height they span to pass, and alone are short bands,
    which a sphere through their rims would take. Only parts that go ``band_arc`` round count:
    the scraps of a freeform surface a cylinder once fitted are no bands of it."""
    label = connected_patches(ff[got.faces], len(v))
    if not len(label) or label.max() == 0:
        return []
    out = []
    for k in np.argsort(-np.bincount(label), kind="stable"):
        part = got.faces[label == k]
        if len(part) < opt.min_faces:
            break
        measured = passes_gates(v, ff, loc, part, got.point, got.axis, got.radius, got.tolerance, opt, facets=True)
        if measured is not None and measured.arc >= opt.band_arc:  # a band that goes round (not a scrap of a freeform)
            out.append((replace(got, faces=part), measured))
    return out


def find_cylinders(
    vertices: Points,
    faces: Faces,
    frames: FaceFrames,
    *,
    active: Bool | None = None,
    max_count: int | None = None,
    options: CylinderOptions | None = None,
    facets: bool = False,
) -> list[CylinderFit]:
    """Cylinders of the mesh by the axis and circle Hough transforms (see the module notes).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    frames : FaceFrames
        Centroids, normals and areas of ``faces``.
    active : (m,) bool, optional
        Faces that may be taken; default all.
    max_count : int, optional
        Stop after this many cylinders.
    options : CylinderOptions, optional
    facets : bool
        ``frames`` are facets' (:func:`houghcore.detectors.facets.facet_frames`, the objective
        ``coverage``): the sphere gate compares the normals at the faces' corners too
        (:func:`~houghcore.detectors.cylinder.gates.sphere_like`).

    Returns
    -------
    list of CylinderFit
        In the order found (strongest axis peaks first); no two share a face.
    """
    opt = options or CylinderOptions()
    inp = local_inputs(vertices, faces, frames, active)
    v, ff, loc, alive = inp.vertices, inp.faces, inp.frames, inp.alive
    origin, scale = inp.origin, inp.scale
    if max_count is not None and max_count < 1:
        return []
    grid = direction_grid(opt.directions)
    fits: list[CylinderFit] = []
    failed: list[Float] = []  # axis peaks that gave no cylinder
    for _ in range(opt.max_rounds):
        voting = np.flatnonzero(alive & loc.valid)
        if len(voting) < opt.min_faces:
            break
        raw = direction_hough(
            loc.centroids[voting], loc.normals[voting], loc.areas[voting], grid, levels=opt.levels, pairs=opt.pairs
        )
        votes = smooth_directions(raw, grid, sigma=opt.smoothing * grid.spacing)
        peaks = direction_peaks(votes, grid, min_separation=opt.peak_separation, num_peaks=opt.axis_candidates)
        evidence = AxisVotes(grid, votes, peaks)
        found = 0
        for a0 in peaks.directions:
            if any(abs(a0 @ b) > np.cos(np.radians(opt.peak_separation)) for b in failed):
                continue  # tried in an earlier round, nothing there
            before = len(fits)
            for got in _about_axis(v, ff, loc, alive, a0, opt, facets):
                fits.append(_world_fit(got, evidence, origin, scale))
                found += 1
                if max_count is not None and len(fits) >= max_count:
                    return fits
            if len(fits) == before:
                failed.append(a0)
        if not found:
            break
    return fits


def _world_fit(found: Found, evidence: AxisVotes, origin: Float, scale: float) -> CylinderFit:
    """A :class:`CylinderFit` in world units from the local-unit results."""
    fit, m, seed = found.fit, found.measures, found.seed
    x0, a, r, assigned = fit.point, fit.axis, fit.radius, fit.faces
    tol, angle, sign = fit.tolerance, fit.max_angle, fit.orientation
    h0, h1, rms, arc, kappa = m.h0, m.h1, m.rms, m.arc, m.curvature
    mid = x0 + 0.5 * (h0 + h1) * a  # heights symmetric about the axis point
    half = 0.5 * (h1 - h0) * scale
    info = {
        "tolerance": tol * scale,
        "max_angle": angle,
        "rms": rms * scale,
        "orientation": sign,
        "arc": arc,
        "curvature": kappa,
        "seed_radius": seed.radius * scale,
    }
    cyl = Cylinder(mid * scale + origin, fold(a), r * scale, -half, half, assigned, info=info)
    circle = found.circle
    ca, u, w_, lo, cell, acc, centres = (
        circle.axis,
        circle.u,
        circle.v,
        circle.origin,
        circle.cell,
        circle.votes,
        circle.centers,
    )
    shift = np.array([origin @ u, origin @ w_])
    evidence_2d = CircleVotes(ca, u, w_, lo * scale + shift, cell * scale, acc, centres * scale + shift)
    return CylinderFit(
        cyl,
        evidence,
        evidence_2d,
        RadiusHistogram(seed.radii.centers * scale, seed.radii.votes),
        found.seed_axis,
        seed.point * scale + origin,
        seed.radius * scale,
        tol * scale,
        angle,
        rms * scale,
        arc,
        kappa,
    )
