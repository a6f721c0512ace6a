"""Cones by two Hough transforms of the face normals: the axis direction on the direction
sphere, then the apex from the normal lines; a robust refit of the vertices closes it.

The axis Hough lives in :mod:`houghcore.detectors.cone.axis`, the surface and its refit in
:mod:`houghcore.detectors.cone.fit` (their public names are importable from here); this module holds
the options, the apex Hough, the gates and the rounds (:func:`find_cones`). Steps:

1. **Axis Hough** (:func:`cone_axis_hough`): a cone's normals make the constant angle
   ``90 deg - half_angle`` with its axis, so they lie on a small circle of the direction
   sphere (a cylinder's great circle is the special case). Three normals on a circle span its
   plane, whose normal is the axis: a triple votes for ``(n_j - n_i) x (n_k - n_i)``, weighed
   by the squared area of the triangle of normals times the faces' areas (coplanar faces, a
   plane, cast no vote). Triples are drawn inside cubes of several sizes, so each face meets
   partners at every scale; votes land on the shared direction grid
   (:mod:`houghcore.detectors.directions`), are smoothed and their peaks tried.
2. **Circle of normals**: about an axis peak, the faces are first split by where their normal
   lines cross the plane across it (coaxial surfaces apart in space, step 3's line Hough);
   for each place a histogram of ``n . a`` over its faces gives
   the circles' heights ``c = +-sin(half_angle)`` (cylinders at 0 and planes at +-1 are left
   out); the faces of a circle refine the axis to the normal of the plane of their normals
   (smallest eigenvector of their covariance) and ``c`` to its offset (:func:`refine_cone_axis`).
3. **Apex Hough**: every normal line of a cone meets the axis. Across the axis the projected
   lines pass through its trace: the 2-D line Hough of :mod:`houghcore.detectors._common.hough2d` finds
   it. Along the axis, each face votes for the apex height ``t - s rho / tan(half_angle)``
   (its height ``t`` and distance ``rho`` from the axis; ``s`` the side the cone opens to,
   read from the face's normal) in a 1-D histogram.
4. **Refit** (:func:`fit_cone_points`): robust least squares (soft-L1) of the distance
   ``rho cos(alpha) - t sin(alpha)`` to the generators over apex, axis and half-angle.
5. **Assignment and gates**: faces within three robust sigmas of the cone and their normal
   within :attr:`ConeOptions.max_normal` of its normal, in connected patches; they must turn
   about the axis (centroids and normals alike span ``min_arc``), stay within
   ``max_tolerance`` of the radius (their vertices, and the middles of their facets: a
   hexagonal frustum is no cone), reach along the generators, and no sphere may explain them
   clearly better (a band of two rings, a short chamfer coarsely exported, both fit: the
   engine takes the one whose own error is smaller); they cover at least ``min_coverage`` of
   the frustum they claim.

Notes
-----
The work is in the detector's local frame (:mod:`houghcore.detectors._inputs`); results are in
world coordinates. A cone found twice (two peaks, two seeds) is merged by the engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._common.arc import angular_span, covered_share
from houghcore.detectors._common.assign import capped_areas, connected_patches, vertex_areas, weighted_median
from houghcore.detectors._common.hough2d import (
    circle_hough,
    circle_peaks,
    line_distances_2d,
    radius_histogram,
    robust_centre_2d,
)
from houghcore.detectors._common.sphere_fit import fit_sphere_points
from houghcore.detectors._inputs import local_inputs
from houghcore.detectors._options import AxialOptions, Fit
from houghcore.detectors.cone.axis import circle_heights, cone_axis_hough, refine_cone_axis
from houghcore.detectors.cone.fit import cone_residuals, fit_cone_points
from houghcore.detectors.cone.refine import Refined, refine_cone
from houghcore.detectors.directions import direction_grid, direction_peaks, fold, smooth_directions
from houghcore.kinds import Cone
from houghcore.model.frames import plane_basis
from houghcore.typed import Bool, Faces, Float, Int, Points
from houghcore.vote.normals import FaceFrames

__all__ = [
    "ConeFit",
    "ConeOptions",
    "cone_axis_hough",
    "cone_residuals",
    "find_cones",
    "fit_cone_points",
    "refine_cone_axis",
]


@dataclass(frozen=True)
class ConeOptions(AxialOptions):
    """Tuning of the cone step, beside :class:`~houghcore.detectors._options.AxialOptions`' (the
    mean radius of the faces is the radius ``max_tolerance`` scales).

    Parameters
    ----------
    levels, passes : int
        Triple scales (cubes of 1/2 .. 1/2**levels of the diagonal) and passes per scale.
    axis_candidates, axis_places : int
        Axis peaks tried per round; places (2-D line-Hough peaks across the axis) per peak.
    min_angle, max_angle : float
        Degrees: the half-angles a cone may have (nearer 0 it is a cylinder, nearer 90 a plane).
    band : float
        Degrees: faces whose normal is within this of the circle of normals are on it.
    max_lines : int
        Lines voting in the 2-D line Hough.
    min_slant : float
        Gate: length along the generators over the mean radius (the claimed surface is the
        frustum within the arc).
    """

    levels: int = 5
    passes: int = 2
    axis_candidates: int = 4
    axis_places: int = 3
    min_angle: float = 8.0
    max_angle: float = 80.0
    band: float = 3.0
    max_lines: int = 1000
    min_faces: int = 12
    min_slant: float = 0.1


@dataclass(frozen=True)
class ConeFit(Fit):
    """What the cone step found for one cone: the primitive and its evidence."""

    PRIMITIVE = "cone"

    cone: Cone
    seed_axis: Float
    seed_half_angle: float
    seed_apex: Float
    tolerance: float  # of the assignment, in mesh units
    rms: float  # of the refit, in mesh units
    arc: float  # degrees of turn covered


def _normal_arc(normals: Points, axis: Float) -> float:
    """Degrees of turn about the axis the normals cover."""
    u, v = plane_basis(axis)
    phi = np.sort(np.arctan2(normals @ v, normals @ u))
    if len(phi) < 2:
        return 0.0
    return float(np.degrees(2 * np.pi - np.diff(np.concatenate([phi, phi[:1] + 2 * np.pi])).max()))


@dataclass(frozen=True)
class Measures:
    """What the gates measured of faces that pass them all (local units).

    Attributes
    ----------
    t0, t1 : float
        The nearest and farthest height of their vertices' feet along the axis, from the apex.
    rms : float
        RMS distance of their vertices to the cone.
    arc : float
        Degrees of turn about the axis their centroids cover.
    """

    t0: float
    t1: float
    rms: float
    arc: float


@dataclass(frozen=True)
class ApexSeed:
    """A seed of a cone about a circle of normals (local units).

    Attributes
    ----------
    apex : (3,) float64
        The apex: the axis trace at the apex histogram's peak height.
    axis : (3,) float64
        Unit axis direction, opening to the seed faces' nappe.
    half_angle : float
        Radians, from the circle of normals' height.
    faces : (s,) int64
        The live faces whose apex votes are near the peak.
    """

    apex: Float
    axis: Float
    half_angle: float
    faces: Int = field(repr=False)


@dataclass(frozen=True)
class Found:
    """A cone that passed the gates (local units), as :func:`_about_axis` yields it.

    Attributes
    ----------
    fit : Refined
        The cone and its faces.
    measures : Measures
        What the gates measured of them.
    seed : ApexSeed
        The seed the fit started from.
    """

    fit: Refined
    measures: Measures
    seed: ApexSeed = field(repr=False)


def _gates(v, ff, loc, assigned, apex, a, alpha, tol, size, opt, facets: bool = False) -> Measures | None:
    """The :class:`Measures` of the faces ``assigned`` when they pass every gate, else None.

    ``facets``: the frames are facets' (:mod:`houghcore.detectors.facets`, the objective
    ``coverage``). A band of one row of faces from rim to rim (every corner on one of its two
    circles: a chamfer, however short) then reaches along its generators as far as it goes,
    and its faces' edges from rim to rim are generators (straight, on the cone): a sphere
    through its two rims fits its vertices and normals about as well, and the engine takes
    the one its faces lie closer to (a band of two rings)."""
    used = np.unique(ff[assigned].reshape(-1))
    c, s = np.cos(alpha), np.sin(alpha)
    p = v[used] - apex
    t = p @ a
    rho = np.linalg.norm(p - t[:, None] * a, axis=1)
    h = np.maximum(t * c + rho * s, 0) * c
    t0, t1 = float(h.min()), float(h.max())
    rims = facets and bool(np.all(np.minimum(h - t0, t1 - h) <= tol))  # one row of faces, rim to rim
    if ((t1 - t0) / c < opt.min_slant * size and not rims) or tol > opt.max_tolerance * size:
        return None
    arc = angular_span(loc, assigned, apex, a)
    ok = assigned[loc.valid[assigned]]
    if arc < opt.min_arc or _normal_arc(loc.normals[ok], a) < opt.min_arc:
        return None
    patch = connected_patches(ff[ok], len(v))
    for k in range(int(patch.max()) + 1) if patch.max() > 0 else ():  # patches apart: on a cone the
        mine = ok[patch == k]  # normals of each turn about the axis as its faces do (a flat side's do not)
        if _normal_arc(loc.normals[mine], a) < 0.5 * angular_span(loc, mine, apex, a):
            return None

    def slant(q):  # the corners' distance from the apex along the generators, times cos
        q = q - apex
        tq = q @ a
        return np.maximum(tq * c + np.linalg.norm(q - tq[:, None] * a, axis=1) * s, 0) * c

    covered = covered_share(
        loc, assigned, v, ff, apex, a, slant, lambda lo, hi: s / 2 * ((hi / c) ** 2 - (lo / c) ** 2)
    )
    if covered < opt.min_coverage:
        return None  # patches far apart are no cone between them
    off = cone_residuals(loc.centroids[assigned], apex, a, alpha)
    if float(np.median(np.abs(off))) > opt.max_tolerance * size:
        return None  # a few big facets (a hexagonal frustum): their middles are far off any cone
    pts = np.concatenate([v[used], loc.centroids[assigned]])  # centroids: faceted bands fit many surfaces
    res = cone_residuals(v[used], apex, a, alpha)
    rms = float(np.sqrt(np.mean(res**2)))
    both = float(np.sqrt(np.mean(np.concatenate([res, off]) ** 2)))
    try:
        _, _, sphere_rms = fit_sphere_points(pts)
    except ValueError:
        sphere_rms = np.inf
    if 1.25 * sphere_rms <= both and not rims:
        return None  # a sphere's zone (the sphere step's); a band of two rings, which both fit, is left to the engine
    return Measures(t0, t1, rms, arc)


def _traces(loc, faces: Int, a: Float, opt, num: int = 2, *, min_ratio: float = 0.1, weight: float = 1.0):
    """Where the axis (direction ``a``) crosses the plane across it: the normal lines of
    ``faces`` projected on that plane meet there (2-D line Hough, lines weighing
    ``area ** weight``, peaks of at least ``min_ratio`` of the highest refined to the lines'
    least-squares point). Yields ``(point on the axis, mask of the faces whose lines pass
    it, cell)``."""
    u, w_ = plane_basis(a)
    p2 = np.stack([loc.centroids[faces] @ u, loc.centroids[faces] @ w_], 1)
    d2 = np.stack([loc.normals[faces] @ u, loc.normals[faces] @ w_], 1)
    d2 /= np.maximum(np.linalg.norm(d2, axis=1, keepdims=True), 1e-300)
    wts = capped_areas(loc.areas[faces]) ** weight  # long facets weigh no more than a face
    lo, hi = p2.min(axis=0), p2.max(axis=0)
    ext = float(max(hi - lo)) or 1.0
    lo, hi = lo - 0.5 * ext, hi + 0.5 * ext
    cell = float(max(hi - lo)) / opt.resolution
    nx, ny = (int(x) for x in np.maximum(np.ceil((hi - lo) / cell), 1))
    shape = (nx, ny)
    step = int(np.ceil(len(faces) / opt.max_lines))
    acc = circle_hough(p2[::step], d2[::step], wts[::step], origin=lo, cell=cell, shape=shape)
    for c2 in lo + cell * (circle_peaks(acc, num_peaks=num, min_ratio=min_ratio) + 0.5):
        near = line_distances_2d(p2, d2, c2) <= 4 * cell
        if near.sum() < opt.min_faces:
            continue
        c3 = robust_centre_2d(p2[near], d2[near], c2, scale=2 * cell)
        yield c3[0] * u + c3[1] * w_, line_distances_2d(p2, d2, c3) <= 2.5 * cell, cell


def _apex_seeds(loc, alive, live, a, h, opt):
    """Yields the :class:`ApexSeed` seeds about the circle ``n . a = h``, from the line Hough
    across the axis and the apex histogram along it."""
    ang = np.abs(np.arcsin(np.clip(loc.normals[live] @ a, -1, 1)) - np.arcsin(np.clip(h, -1, 1)))
    band = live[ang < np.radians(opt.band)]
    if len(band) < opt.min_faces:
        return
    alpha = float(np.arcsin(min(abs(h), 1.0)))
    wts = loc.areas[band]
    for x0, hit, cell in _traces(loc, band, a, opt):
        rel = loc.centroids[band] - x0
        t = rel @ a
        radial = rel - t[:, None] * a
        rho = np.linalg.norm(radial, axis=1)
        outward = np.einsum("ij,ij->i", loc.normals[band], radial) >= 0
        opens = -np.sign(loc.normals[band] @ a) * np.where(outward, 1.0, -1.0)  # +1: opens along +a
        apex_t = t - opens * rho / np.tan(alpha)
        base = float(apex_t[hit].min()) if hit.any() else 0.0
        centres, _, peaks = radius_histogram(apex_t[hit] - base, wts[hit], bin_size=cell)
        for k in peaks[:2]:
            top = centres[k] + base
            seed_mask = hit & (np.abs(apex_t - top) <= 2 * cell)
            if not seed_mask.any():
                continue
            top = weighted_median(apex_t[seed_mask], wts[seed_mask])  # the peak, finer than its bin
            seed = band[seed_mask]
            seed = seed[alive[seed]]
            if len(seed) < opt.min_faces:
                continue
            side = 1.0 if opens[seed_mask].mean() >= 0 else -1.0
            yield ApexSeed(x0 + top * a, side * a, alpha, seed)


def _circles(loc, alive, a0, opt):
    """The circles of normals about axis peak ``a0``, per place the axis may be (coaxial
    surfaces apart in space are read apart): ``(faces about that place, axis, height)``."""
    live = np.flatnonzero(alive & loc.valid)
    lo, hi = np.sin(np.radians(opt.min_angle)), np.sin(np.radians(opt.max_angle))
    k = np.abs(loc.normals[live] @ a0)
    sel = live[(k >= lo) & (k <= hi)]
    if len(sel) < opt.min_faces:
        return
    for _, hit, _ in _traces(loc, sel, a0, opt, num=opt.axis_places, min_ratio=0.03, weight=0.5):  # small beside big
        here = sel[hit]
        for h0 in circle_heights(loc.normals[here] @ a0, loc.areas[here], lo, hi):
            a, h = refine_cone_axis(loc.normals[here], loc.areas[here], a0, h0, band=opt.band)
            if lo <= abs(h) <= hi:
                yield here, a, h


def _about_axis(v, ff, loc, alive, a0, opt, facets=False):
    """Cones about axis peak ``a0`` (local units), taking faces from ``alive`` as found: yields
    a :class:`Found` per accepted cone."""
    for here, a, h in _circles(loc, alive, a0, opt):
        for start in _apex_seeds(loc, alive, here[alive[here]], a, h, opt):
            apex, axis, alpha, seed = start.apex, start.axis, start.half_angle, start.faces
            if _normal_arc(loc.normals[seed], axis) < opt.min_arc or angular_span(loc, seed, apex, axis) < opt.min_arc:
                continue  # no turn about the axis: a plane, an edge
            used, vw = vertex_areas(ff, seed, loc.areas, len(v))
            try:  # fitted first: the seed's apex is only a bin
                ap1, a1, al1, _ = fit_cone_points(v[used], init=(apex, axis, alpha), weights=vw, max_points=2000)
                t = (v[used] - ap1) @ a1
                size = float(np.average(np.abs(t), weights=vw)) * np.tan(al1)
                if not size > 0 or np.median(np.abs(cone_residuals(v[used], ap1, a1, al1))) > opt.max_tolerance * size:
                    continue  # the seed's vertices are on no cone
                got = refine_cone(v, ff, loc, alive, ap1, a1, al1, opt)
            except (ValueError, np.linalg.LinAlgError):
                continue
            if got is None:
                continue
            gates = _gates(
                v, ff, loc, got.faces, got.apex, got.axis, got.half_angle, got.tolerance, got.size, opt, facets
            )
            if gates is not None:
                alive[got.faces] = False
                yield Found(got, gates, start)


def find_cones(
    vertices: Points,
    faces: Faces,
    frames: FaceFrames,
    *,
    active: Bool | None = None,
    options: ConeOptions | None = None,
    facets: bool = False,
) -> list[ConeFit]:
    """Cones of the mesh by the axis and apex Hough transforms (see the module notes).

    Parameters
    ----------
    vertices, faces, frames, active
        The mesh, its face frames and the faces that may be taken, as
        :func:`houghcore.detectors._inputs.local_inputs` checks them.
    options : ConeOptions, optional
    facets : bool
        ``frames`` are facets' (:func:`houghcore.detectors.facets.facet_frames`, the objective
        ``coverage``): see :func:`_gates`.

    Returns
    -------
    list of ConeFit
        In the order found (strongest axis peaks first); no two share a face.
    """
    opt = options or ConeOptions()
    inp = local_inputs(vertices, faces, frames, active)
    v, ff, loc, alive = inp.vertices, inp.faces, inp.frames, inp.alive
    origin, scale = inp.origin, inp.scale
    grid = direction_grid(opt.directions)
    fits: list[ConeFit] = []
    failed: list[Float] = []
    for _ in range(opt.max_rounds):
        voting = np.flatnonzero(alive & loc.valid)
        if len(voting) < opt.min_faces:
            break
        raw = cone_axis_hough(
            loc.centroids[voting], loc.normals[voting], loc.areas[voting], grid, levels=opt.levels, passes=opt.passes
        )
        votes = smooth_directions(raw, grid, sigma=opt.smoothing * grid.spacing)
        peaks = direction_peaks(votes, grid, min_separation=opt.peak_separation, num_peaks=opt.axis_candidates)
        found = 0
        for a0, nv in zip(peaks.directions, peaks.votes):
            if any(abs(a0 @ b) > np.cos(np.radians(opt.peak_separation)) for b in failed):
                continue
            before = len(fits)
            for got in _about_axis(v, ff, loc, alive, a0, opt, facets):
                ap, a, alpha, assigned, tol = (
                    got.fit.apex,
                    got.fit.axis,
                    got.fit.half_angle,
                    got.fit.faces,
                    got.fit.tolerance,
                )
                t0, t1, rms, arc = got.measures.t0, got.measures.t1, got.measures.rms, got.measures.arc
                seed = got.seed
                info = {
                    "tolerance": float(tol * scale),
                    "rms": float(rms * scale),
                    "arc": float(arc),
                    "axis_votes": float(nv),
                    "seed_half_angle": float(seed.half_angle),
                }
                cone = Cone(ap * scale + origin, a, alpha, t0 * scale, t1 * scale, assigned, info=info)
                fits.append(
                    ConeFit(
                        cone,
                        fold(seed.axis),
                        float(seed.half_angle),
                        seed.apex * scale + origin,
                        tol * scale,
                        rms * scale,
                        arc,
                    )
                )
                found += 1
            if len(fits) == before:
                failed.append(a0)
        if not found:
            break
    return fits
