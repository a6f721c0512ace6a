"""Tori by Hough transforms of the normal lines: the tube radius from the principal
curvatures, the axis on the direction sphere, the circle of centres in the axial half-plane;
a robust refit of the vertices closes it.

A torus is a circle of radius ``r`` (the tube) swept about an axis at distance ``R``. Its
normal line at a point passes through the circle of centres (at distance ``r``: the focal
point of the meridian curvature) and so meets the axis. The curvatures live in
:mod:`houghcore.detectors._curvature`, the surface and its refit in :mod:`houghcore.detectors.torus.fit` (their
public names are importable from here); this module holds the options, the Hough steps, the
gates and the rounds (:func:`find_tori`). Steps:

1. **Principal curvatures** (:func:`principal_curvatures`): per face, the shape operator
   ``dn = S dp`` fitted over its nearest faces gives the two principal curvatures and
   directions. Umbilic faces (spheres, planes) are left out.
2. **Tube-radius Hough**: a histogram of the principal radii ``1 / |kappa|`` (log scale,
   area-weighted) peaks at the tube radius ``r`` (every face of a torus has it). The faces
   holding a radius of a peak give their focal points ``q = p - n / kappa`` (on the circle
   of centres) and their other principal direction ``f`` (along the parallel circle).
3. **Axis Hough**: the parallel directions of a torus are all perpendicular to its axis, so
   pairs of faces vote for ``f_i x f_j`` on the direction sphere
   (:func:`houghcore.detectors._common.axis_hough.direction_hough`, as the cylinder step does with normals; the
   parallel directions of a cylinder are one direction and cast no vote).
4. **Circle of centres**: across the axis the projected normal lines pass through its trace
   (the 2-D line Hough of :mod:`houghcore.detectors._common.hough2d`, cast by the faces bent
   along their parallel circle; each trace in turn, the Hough again on the faces left after
   a torus is taken: a part's rounded corners are several tori of one axis and tube); in the
   axial half-plane the focal points ``(rho, z)`` of the faces through the trace vote in a
   2-D histogram whose peak is ``(R, z_centre)``. Spheres, cylinders and cones have their
   focal points on the axis (``R = 0``) and fail here. A face weighs its area, at most the
   median face's (a CAD export's long strips would outvote everything), and when the
   candidates together give no torus each connected patch of them is searched alone.
5. **Refit** (:func:`fit_torus_points`): robust least squares of
   ``|(rho - R, z)| - r`` over centre, axis and both radii; then the faces within three
   robust sigmas whose normal agrees, in connected patches, and the gates (turn about the
   axis and about the tube, ``R >= min_major * r``, coverage of the patch claimed, no sphere
   as good).

Notes
-----
The work is in the detector's local frame (:mod:`houghcore.detectors._inputs`); results are in
world coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from houghcore.detectors._common.arc import angular_span
from houghcore.detectors._common.assign import capped_areas, connected_patches
from houghcore.detectors._common.axis_hough import direction_hough
from houghcore.detectors._common.hough2d import circle_hough, circle_peaks, line_distances_2d, robust_centre_2d
from houghcore.detectors._common.sphere_fit import fit_sphere_points
from houghcore.detectors._curvature import principal_curvatures
from houghcore.detectors._inputs import LocalInputs, local_inputs
from houghcore.detectors._options import AxialOptions, Fit
from houghcore.detectors.directions import DirectionGrid, direction_grid, direction_peaks, smooth_directions
from houghcore.detectors.torus.fit import fit_torus_points, torus_residuals
from houghcore.detectors.torus.refine import refine_torus
from houghcore.kinds import Torus
from houghcore.model.frames import plane_basis
from houghcore.typed import Bool, Faces, Float, Int, Points
from houghcore.vote.normals import FaceFrames

__all__ = ["TorusFit", "TorusOptions", "find_tori", "fit_torus_points", "principal_curvatures", "torus_residuals"]


@dataclass(frozen=True)
class TorusOptions(AxialOptions):
    """Tuning of the torus step, beside :class:`~houghcore.detectors._options.AxialOptions`' (the
    tube radius is the radius the tolerances scale).

    Parameters
    ----------
    neighbours : int
        Faces (nearest centroids) the shape operator of a face is fitted over.
    min_angle, max_angle : float
        Degrees: neighbours whose normal turns more than ``max_angle`` from the face's are left
        out of its shape operator; ``min_angle`` is unused (kept for the options' checks).
    min_anisotropy : float
        Faces whose principal curvatures differ by less than this fraction of the larger are
        umbilic (spheres, planes) and left out.
    radius_bin, num_radii : float, int
        Width of the tube-radius histogram's bins (natural log) and peaks tried.
    levels, pairs, axis_candidates : int
        The axis Hough's pair scales, pairing passes and peaks tried per round (as the cylinder's).
    max_lines : int
        Lines voting in the 2-D Hough across the axis.
    min_tube, min_major : float
        Gates: degrees of turn of the normals about the tube; ``R / r`` (the claimed surface is
        the torus patch over both spans).
    """

    neighbours: int = 8
    min_angle: float = 0.0
    max_angle: float = 40.0
    min_anisotropy: float = 0.3
    radius_bin: float = 0.06
    num_radii: int = 3
    levels: int = 5
    pairs: int = 2
    axis_candidates: int = 3
    max_lines: int = 2000
    min_faces: int = 16
    min_tolerance: float = 5e-3
    max_tolerance: float = 0.06
    min_arc: float = 45.0
    min_tube: float = 15.0
    min_major: float = 0.2


@dataclass(frozen=True)
class TorusFit(Fit):
    """What the torus step found for one torus."""

    PRIMITIVE = "torus"

    torus: Torus
    seed_axis: Float
    seed_center: Float
    seed_radii: tuple
    tolerance: float  # the assignment's distance tolerance (mesh units)
    rms: float  # the refit's RMS distance (mesh units)
    arc: float  # degrees about the axis the faces cover


@dataclass(frozen=True)
class RingSeed:
    """A seed of a torus about an axis, from the circle Hough across it (local units).

    Attributes
    ----------
    center : (3,) float64
        The torus centre: the axis trace at the height of the focal points' peak.
    major : float
        The radius of the circle of tube centres (the focal points' peak).
    faces : (s,) int64
        The live faces whose focal points are near that circle.
    cell : float
        The size of the Hough cells (how well the seed is known).
    """

    center: Float
    major: float
    faces: Int = field(repr=False)
    cell: float


@dataclass(frozen=True)
class TubeSearch:
    """What the search for the tori of one tube radius reads besides its candidate faces.

    Attributes
    ----------
    inputs : LocalInputs
        The detector's inputs in its local frame; their ``alive`` mask is cleared as tori
        take faces.
    kappa : (l, 2) float64
        The principal curvatures of the round's live faces (local units).
    directions : (l, 2, 3) float64
        Their principal directions.
    tube : float
        The tube radius looked for (local units).
    grid : DirectionGrid
        The direction grid of the axis Hough.
    tried : set
        Keys of the seeds refined before on the same faces left (filled as seeds are tried).
    options : TorusOptions
    """

    inputs: LocalInputs = field(repr=False)
    kappa: Float = field(repr=False)
    directions: Float = field(repr=False)
    tube: float
    grid: DirectionGrid = field(repr=False)
    tried: set = field(repr=False)
    options: TorusOptions = field(repr=False)


def _span(angles: Float) -> float:
    """Radians of the circle the angles cover (2 pi minus the largest gap)."""
    phi = np.sort(angles)
    if len(phi) < 2:
        return 0.0
    return float(2 * np.pi - np.diff(np.concatenate([phi, phi[:1] + 2 * np.pi])).max())


def _gates(v, ff, loc, assigned, c, a, big, small, tol, opt):
    """``(rms, arc)`` when the faces pass every gate, else None."""
    used = np.unique(ff[assigned].reshape(-1))
    if tol > opt.max_tolerance * small or big < opt.min_major * small:
        return None
    arc = angular_span(loc, assigned, c, a)
    if arc < opt.min_arc:
        return None
    ok = assigned[loc.valid[assigned]]
    p = loc.centroids[ok] - c
    t = p @ a
    radial = p - t[:, None] * a
    radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-300)
    tube = _span(np.arctan2(loc.normals[ok] @ a, np.einsum("ij,ij->i", loc.normals[ok], radial)))
    if np.degrees(tube) < opt.min_tube:
        return None  # the normals do not turn about the tube: a ring
    # the area of the patch the spans claim, at most (the tube span centred on the outer equator)
    claimed = np.radians(arc) * small * (big * tube + 2 * small * np.sin(min(tube, 2 * np.pi) / 2))
    if loc.areas[assigned].sum() < opt.min_coverage * claimed:
        return None  # patches far apart are no torus between them
    pts = np.concatenate([v[used], loc.centroids[assigned]])  # centroids: faceted bands fit many surfaces
    rms = float(np.sqrt(np.mean(torus_residuals(v[used], c, a, big, small) ** 2)))
    both = float(np.sqrt(np.mean(torus_residuals(pts, c, a, big, small) ** 2)))
    try:
        _, _, sphere_rms = fit_sphere_points(pts)
    except ValueError:
        sphere_rms = np.inf
    if sphere_rms <= 1.25 * both:
        return None  # a sphere: the sphere step's
    return rms, arc


def _circle_seeds(loc, alive, cand, q, a, bent, opt):
    """Yields the :class:`RingSeed` seeds about axis ``a`` (known to a ``cell``): the axis trace
    by the line Hough of the projected normals, then the peak of the focal points in the axial
    half-plane.

    Only the faces ``bent`` along their parallel direction (its curvature radius below the
    diagonal) cast lines: on a torus that is every face whose projected normal is long enough
    to be traced, while a cylinder of the same tube radius (a straight fillet beside a
    rounded corner) is straight there, and its long faces' lines, crossing in the middle of
    the part, would outvote the corners' axes."""
    if len(cand) < opt.min_faces:
        return
    u, w_ = plane_basis(a)
    p2_all = np.stack([loc.centroids[cand] @ u, loc.centroids[cand] @ w_], 1)
    d2_all = np.stack([loc.normals[cand] @ u, loc.normals[cand] @ w_], 1)
    lens = np.linalg.norm(d2_all, axis=1)
    traced = lens > 0.2  # near the top and bottom the lines lose their way
    d2_all[traced] /= lens[traced, None]
    keep = traced & bent
    area = capped_areas(loc.areas[cand])  # a straight fillet's strips weigh no more than a face
    p2, d2, wts = p2_all[keep], d2_all[keep], area[keep] * lens[keep]
    if len(p2) < opt.min_faces:
        return
    lo, hi = p2.min(axis=0), p2.max(axis=0)
    ext = float(max(hi - lo)) or 1.0
    lo, hi = lo - 0.25 * ext, hi + 0.25 * ext
    cell = float(max(hi - lo)) / opt.resolution
    nx, ny = (int(x) for x in np.maximum(np.ceil((hi - lo) / cell), 1))
    shape = (nx, ny)
    step = int(np.ceil(len(p2) / opt.max_lines))
    acc = circle_hough(p2[::step], d2[::step], wts[::step], origin=lo, cell=cell, shape=shape)
    for c2 in lo + cell * (circle_peaks(acc, num_peaks=2) + 0.5):
        near = line_distances_2d(p2, d2, c2) <= 4 * cell
        if near.sum() < opt.min_faces:
            continue
        c3 = robust_centre_2d(p2[near], d2[near], c2, scale=2 * cell)
        x0 = c3[0] * u + c3[1] * w_
        # the focal points of the faces whose lines pass this trace (or cannot be traced)
        # vote in the axial half-plane
        through = ~traced | (line_distances_2d(p2_all, d2_all, c3) <= 4 * cell)
        rel = q - x0
        z = rel @ a
        rho = np.linalg.norm(rel - z[:, None] * a, axis=1)
        zlo = float(z.min())
        ij = np.floor(np.stack([rho, z - zlo], 1) / cell).astype(np.int64)
        shape2 = tuple(int(x) + 1 for x in ij.max(axis=0))
        if shape2[0] * shape2[1] > 4_000_000:
            continue
        from scipy import ndimage

        hist = np.bincount(
            ij[:, 0] * shape2[1] + ij[:, 1], weights=area * through, minlength=shape2[0] * shape2[1]
        ).reshape(shape2)
        hist = ndimage.gaussian_filter(hist, 1.0, mode="constant")
        i, k = np.unravel_index(int(np.argmax(hist)), shape2)
        big, zc = (i + 0.5) * cell, (k + 0.5) * cell + zlo
        seed = cand[np.hypot(rho - big, z - zc) <= 3 * cell]
        seed = seed[alive[seed]]
        if len(seed) >= opt.min_faces and big > 2 * cell:
            yield RingSeed(x0 + zc * a, big, seed, cell)


def _search(cand, rows, which, search: TubeSearch) -> list[TorusFit]:
    """The tori of tube radius ``search.tube`` on the candidate faces ``cand`` (their curvature
    rows and which of the two principal radii is the tube's): the axis Hough of their parallel
    directions, then the circle seeds about each axis, refined and gated; every seed is tried
    (a part's rounded corners are several tori of one axis and one tube), once:
    ``search.tried`` holds the seeds refined before on the same faces left. Faces taken leave
    ``search.inputs.alive``."""
    inp, kap, dirs, r0 = search.inputs, search.kappa, search.directions, search.tube
    v, ff, loc, alive = inp.vertices, inp.faces, inp.frames, inp.alive
    grid, scale, origin, tried, opt = search.grid, inp.scale, inp.origin, search.tried, search.options
    q = loc.centroids[cand] - loc.normals[cand] / kap[rows, which][:, None]
    f = dirs[rows, 1 - which]
    bent = np.abs(kap[rows, 1 - which]) > 1.0  # along the parallel circle (local units)
    if bent.sum() < opt.min_faces:
        return []  # too few faces to trace a circle of centres (a cylinder's, a faceted band's)
    raw = direction_hough(loc.centroids[cand], f, loc.areas[cand], grid, levels=opt.levels, pairs=opt.pairs)
    votes = smooth_directions(raw, grid, sigma=opt.smoothing * grid.spacing)
    axes = direction_peaks(votes, grid, min_separation=opt.peak_separation, num_peaks=opt.axis_candidates)
    out: list[TorusFit] = []
    for a0 in axes.directions:
        more = True
        while more:  # again on the faces left: the circle Hough shows two traces at a time
            more = False
            left = alive[cand]
            for ring in _circle_seeds(loc, alive, cand[left], q[left], a0, bent[left], opt):
                c0, big0, seed, cell = ring.center, ring.major, ring.faces, ring.cell
                key = (seed.tobytes(), int(alive.sum()))  # the faces themselves: no hash to collide
                if key in tried:
                    continue  # refined before, on the same faces: it fails again
                tried.add(key)
                used = np.unique(ff[seed].reshape(-1))
                off = np.median(np.abs(torus_residuals(v[used], c0, a0, big0, r0)))
                if off > max(2 * opt.max_tolerance * r0, cell):
                    continue  # the seed's vertices are not on its torus (as far as its cell tells)
                try:
                    got = refine_torus(v, ff, loc, alive, seed, c0, a0, big0, r0, opt)
                except (ValueError, np.linalg.LinAlgError):
                    continue
                if got is None:
                    continue
                c, a, big, small, assigned, tol = got.center, got.axis, got.major, got.minor, got.faces, got.tolerance
                gates = _gates(v, ff, loc, assigned, c, a, big, small, tol, opt)
                if gates is None:
                    continue
                alive[assigned] = False
                info = {
                    "tolerance": float(tol * scale),
                    "rms": float(gates[0] * scale),
                    "arc": float(gates[1]),
                    "seed_minor_radius": float(r0 * scale),
                    "seed_major_radius": float(big0 * scale),
                }
                tor = Torus(c * scale + origin, a, big * scale, small * scale, assigned, info=info)
                out.append(
                    TorusFit(
                        tor,
                        a0,
                        c0 * scale + origin,
                        (big0 * scale, r0 * scale),
                        tol * scale,
                        gates[0] * scale,
                        gates[1],
                    )
                )
                more = True
    return out


def find_tori(
    vertices: Points,
    faces: Faces,
    frames: FaceFrames,
    *,
    active: Bool | None = None,
    options: TorusOptions | None = None,
) -> list[TorusFit]:
    """Tori of the mesh by the tube-radius, axis and circle Hough transforms (module notes).

    Parameters
    ----------
    vertices, faces, frames, active
        The mesh, its face frames and the faces that may be taken, as
        :func:`houghcore.detectors._inputs.local_inputs` checks them.
    options : TorusOptions, optional

    Returns
    -------
    list of TorusFit
        In the order found; no two share a face.
    """
    opt = options or TorusOptions()
    inp = local_inputs(vertices, faces, frames, active)
    v, ff, loc, alive = inp.vertices, inp.faces, inp.frames, inp.alive
    grid = direction_grid(opt.directions)
    fits: list[TorusFit] = []
    failed: set = set()
    tried: set = set()
    for _ in range(opt.max_rounds):
        live = np.flatnonzero(alive & loc.valid)
        if len(live) < opt.min_faces:
            break
        kap, dirs = principal_curvatures(
            loc.centroids[live], loc.normals[live], neighbours=opt.neighbours, max_angle=opt.max_angle
        )
        big_k = np.abs(kap).max(axis=1)
        aniso = np.abs(kap[:, 1] - kap[:, 0]) >= opt.min_anisotropy * np.maximum(big_k, 1e-300)
        curved = np.abs(kap) > 1.0  # radius below the diagonal
        use = aniso[:, None] & curved
        if use.sum() < opt.min_faces:
            break
        logr = -np.log(np.abs(kap[use]))
        w = np.broadcast_to(capped_areas(loc.areas[live])[:, None], kap.shape)[use]
        lo = float(logr.min())
        bins = np.floor((logr - lo) / opt.radius_bin).astype(np.int64)
        from scipy import ndimage

        hist = ndimage.gaussian_filter1d(np.bincount(bins, weights=w), 1.0, mode="constant")
        peaks = np.flatnonzero(
            (hist >= ndimage.maximum_filter1d(hist, 5, mode="constant")) & (hist > 0.05 * hist.max())
        )
        peaks = peaks[np.argsort(-hist[peaks], kind="stable")][: opt.num_radii]
        found = 0
        for pk in peaks:
            r0 = float(np.exp(lo + (pk + 0.5) * opt.radius_bin))
            if round(np.log(r0) / opt.radius_bin) in failed:
                continue
            before = len(fits)
            match = use & (np.abs(-np.log(np.maximum(np.abs(kap), 1e-300)) - np.log(r0)) <= 1.5 * opt.radius_bin)
            rows, which = np.nonzero(match)
            order = np.unique(rows, return_index=True)[1]
            rows, which = rows[order], which[order]
            cand = live[rows]
            cand_ok = alive[cand]
            rows, which, cand = rows[cand_ok], which[cand_ok], cand[cand_ok]
            if len(cand) < opt.min_faces:
                continue
            search = TubeSearch(inp, kap, dirs, r0, grid, tried, opt)
            fits += _search(cand, rows, which, search)
            if len(fits) == before:
                # clutter of the same tube radius (a part's chamfers, its straight fillets) can
                # hide a torus's circle: each connected patch of the candidates on its own
                label = connected_patches(ff[cand], len(v))
                by = np.argsort(label, kind="stable")
                groups = np.split(by, np.flatnonzero(np.diff(label[by])) + 1)
                groups = [g for g in groups if len(g) >= opt.min_faces]
                if len(groups) > 1:
                    for g in sorted(groups, key=lambda g: -loc.areas[cand[g]].sum()):
                        fits += _search(cand[g], rows[g], which[g], search)
            found += len(fits) - before
            if len(fits) == before:
                failed.add(round(np.log(r0) / opt.radius_bin))
        if not found:
            break
    return fits
