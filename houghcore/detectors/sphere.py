"""The sphere detector: a sphere for an accumulator peak (sub-cube centre, the paper's radius rule,
refit, faces), and the engine's rounds of votes and fits.

Steps, each kept visible in :class:`SphereFit`:

1. **Candidates**: the faces whose normal lines pass within ``candidate_pad`` cubes of the
   peak cube's centre (votes split across neighbouring cubes are gathered again).
2. **Sub-cube centre**: the least-squares point nearest the candidate lines, reweighted so
   that lines far from it stop pulling (:func:`~houghcore.detectors.radius.nearest_point_to_lines`).
3. **The paper's radius rule**: grow a sphere about that centre C from radius ``s``; F_A(r)
   counts the inside faces (centroid within r) whose normal line hits C (passes within the
   cube's circumradius of it), F_B(r) those whose line misses; the radius is the smallest r
   where F_A - F_B is largest (:func:`~houghcore.detectors.radius.radius_curve`). When noise leaves F_A - F_B <= 0
   everywhere, the hit ball is doubled (up to 8 times the cube) and the rule applied again.
4. **Refit**: a robust geometric least-squares sphere through the vertices of the F_A faces,
   then alternating assignment and refit (:func:`~houghcore.detectors._common.sphere_fit.fit_sphere_points`).
5. **Assignment**: a face belongs to the sphere when all its vertices lie within a tolerance
   of the surface (three robust standard deviations of the inliers' residuals, at least
   ``min_tolerance * r``) and its normal is within an angle of the radial direction with the
   sphere's orientation (zero-area faces need only the vertex test); connected patches that
   are tiny beside the largest one are dropped
   (:func:`~houghcore.detectors._common.assign.assign_faces`).

Steps 1 to 3 read each facet (connected coplanar faces, :mod:`houghcore.detectors.facets`) once,
at its line: on a mesh whose neighbouring faces all turn, as the paper's, that is each face;
on the same surface cut finer (a midpoint subdivision, an exporter's strips) it is the uncut
mesh's lines and counts. Steps 4 and 5 read the faces themselves, or on a mesh cut finer the
uncut triangles (:class:`~houghcore.detectors.facets.Coarse`): their corners, not the midpoints
a cut adds on the chords, which lie inside the sphere by the chord's sagitta and would pull
the fit in, their residuals, rings and counts; the faces assigned are the cut faces of the
triangles assigned.

The engine's rounds (:func:`propose_spheres`, which the registered detector runs): the votes of
the faces still in the mesh on every grid, their top peaks fitted. Peaks that hold no sphere are
remembered and excluded from later rounds; after each accepted sphere the detector votes again
without the faces taken (the votes updated, the fits of unchanged peaks reused).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from houghcore.detectors import _sphere_kernels as K
from houghcore.detectors._common.assign import MAD_TO_SIGMA, assign_valid, orientation
from houghcore.detectors._common.sphere_fit import fit_sphere_points
from houghcore.detectors._options import Fit, Options
from houghcore.detectors.facets import FacetLines
from houghcore.detectors.radius import RadiusCurve, radius_criterion, robust_line_center
from houghcore.kinds import Sphere
from houghcore.typed import Bool, Faces, Float, Int, Points
from houghcore.vote.grid import VoxelGrid
from houghcore.vote.normals import FaceFrames


@dataclass(frozen=True)
class SphereOptions(Options):
    """Tuning of the sphere step, beside :class:`~houghcore.detectors._options.Options`'s; the
    defaults hold for every kind of mesh the tests build.

    Parameters
    ----------
    candidate_pad : float
        Lines within this many cubes of the peak cube's centre are candidates.
    min_tolerance : float
        The distance tolerance is at least this fraction of the radius.
    min_angle, max_angle : float
        Bounds, in degrees, of the allowed angle between a face normal and the radial direction.
    min_patch : float
        Connected patches with fewer faces than this fraction of the largest patch are dropped.
    iterations : int
        Assignment / refit rounds. (No more: each round's distance tolerance comes from the
        last round's faces, so extra rounds let a sphere creep over a rounded body.)
    min_curvature : float
        Least median of ``r |n_i - n_j| / |c_i - c_j|`` over neighbouring faces (1 on a
        sphere, 0 on a plane): flat clutter that happens to lie near a sphere is no sphere.
    """

    candidate_pad: float = 2.0
    min_angle: float = 20.0
    max_angle: float = 60.0
    min_patch: float = 0.05
    iterations: int = 4
    min_curvature: float = 0.4


@dataclass(frozen=True)
class SphereFit(Fit):
    """Everything the sphere step found for one peak."""

    PRIMITIVE = "sphere"

    sphere: Sphere
    cell: tuple[int, int, int]
    votes: float
    seed_center: Float  # the sub-cube centre (least-squares point of the lines)
    curve: RadiusCurve
    tolerance: float  # distance tolerance used for the assignment
    max_angle: float  # degrees
    rms: float  # RMS distance of the assigned vertices to the sphere
    candidates: Int = field(repr=False, default_factory=lambda: np.zeros(0, np.int64))


@dataclass(frozen=True)
class Refined:
    """A sphere and its faces after the assignment / refit rounds (:func:`_refine`).

    Attributes
    ----------
    center : (3,) float64
    radius : float
    faces : (k,) int64
        The faces assigned to it.
    tolerance : float
        The last round's distance tolerance.
    max_angle : float
        The last round's normal angle bound, degrees.
    orientation : int
        +1 the faces face outwards, -1 inwards, 0 mixed.
    """

    center: Float
    radius: float
    faces: Int = field(repr=False)
    tolerance: float
    max_angle: float
    orientation: int


# --------------------------------------------------------------------------- assignment
def radial_cosines(frames: FaceFrames, center: Float) -> Float:
    """Cosine between each face normal and the direction from ``center`` to its centroid."""
    return K.radial_cosines(frames.centroids, frames.normals, center)


def fit_sphere_at_peak(
    vertices: Points,
    faces: Faces,
    frames: FaceFrames,
    grid: VoxelGrid,
    cell,
    *,
    votes: float = 0.0,
    active: Bool | None = None,
    options: SphereOptions | None = None,
    facets: FacetLines | None = None,
) -> SphereFit | None:
    """The sphere of the peak cube ``cell``, or None when no sphere of enough faces is there.

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    frames : FaceFrames
        Centroids and normals of ``faces``.
    grid : VoxelGrid
    cell : (3,) int
    votes : float
        The peak's votes (kept for the record).
    active : (m,) bool, optional
        Faces still in the mesh (not yet replaced); default all.
    facets : FacetLines, optional
        The facets' lines the votes were cast from (:func:`houghcore.detectors.facets.facet_lines`):
        steps 1 to 3 read each facet once, at its line; default each face its own facet.
    """
    opt = options or SphereOptions()
    s = grid.cell_size
    m = len(faces)
    alive = np.ones(m, bool) if active is None else np.asarray(active, bool)
    lines = frames if facets is None else facets.frames
    voting = alive & frames.valid if facets is None else facets.voters(alive)
    cell = tuple(int(v) for v in cell)
    peak_center = grid.cell_center(cell)

    # 1-2. candidates and the sub-cube centre (line distances are inf for faces that do not vote)
    dist0 = K.line_distances(lines.centroids, lines.normals, peak_center, voting)
    cand = np.flatnonzero(dist0 <= opt.candidate_pad * s)
    if len(cand) < opt.min_faces:
        return None
    center = robust_line_center(lines.centroids[cand], lines.normals[cand], peak_center, scale=s)
    if np.linalg.norm(center - peak_center) > 2 * opt.candidate_pad * s:
        center = peak_center  # the lines do not meet near this cube

    # 3. the paper's radius rule about C
    line_dist = K.line_distances(lines.centroids, lines.normals, center, voting)
    dc = K.distances(lines.centroids, center)
    dc_voting, line_dist_voting = dc[voting], line_dist[voting]
    hit_radius = 0.5 * np.sqrt(3.0) * s
    for _ in range(4):
        curve = radius_criterion(dc_voting, line_dist_voting <= hit_radius, cell_size=s, hit_radius=hit_radius)
        if curve.best_score >= opt.min_faces:  # noisy normals miss C: widen the hit radius
            break
        hit_radius *= 2.0
    if curve.best_score <= 0:
        return None

    # 4. refit, seeded by the F_A faces at the chosen radius
    seed_faces = np.flatnonzero(voting & (line_dist <= curve.hit_radius) & (dc <= curve.radius))
    if len(seed_faces) < opt.min_faces:
        return None
    if facets is not None:
        seed_faces = facets.faces_of(seed_faces, alive)  # every face of the F_A facets
    # 4-5 read the uncut triangles of a mesh cut finer (facets.coarse): their corners, counts,
    # rings and residuals, not the midpoints a cut adds on its chords
    coarse = None if facets is None else facets.coarse
    fit_faces, fit_frames, fit_alive = faces, frames, alive
    if coarse is not None:
        fit_faces, fit_frames, fit_alive = coarse.faces, coarse.frames, coarse.alive(alive)
        seed_faces = coarse.of(seed_faces)
        seed_faces = seed_faces[fit_alive[seed_faces]]
        if len(seed_faces) < opt.min_faces:
            return None
    pts = vertices[_used(fit_faces, seed_faces, len(vertices))]
    r_seed = float(np.median(np.linalg.norm(pts - center, axis=1)))
    try:
        c, r, _ = fit_sphere_points(pts, init=(center, r_seed), f_scale=0.05 * r_seed)
    except ValueError:
        return None
    # the sphere must stay where the lines meet, and no larger than the grid
    limits = (
        center,
        max(2 * opt.candidate_pad * s, 0.5 * r_seed),
        float(np.linalg.norm(grid.bounds[1] - grid.bounds[0])),
    )
    fit = _refine(vertices, fit_faces, fit_frames, fit_alive, seed_faces, c, r, opt, limits)
    if fit is None:
        return None
    c, r, assigned = fit.center, fit.radius, fit.faces
    vres = np.linalg.norm(vertices[_used(fit_faces, assigned, len(vertices))] - c, axis=1) - r
    if coarse is not None:
        assigned = coarse.fine(assigned, alive)
    tol, angle, sign = fit.tolerance, fit.max_angle, fit.orientation
    if facets is None:
        kappa = curvature_consistency(frames, assigned, c, r)
    else:  # each facet once: the triangles of one facet do not turn
        taken = np.zeros(m, bool)
        taken[assigned] = True
        kappa = curvature_consistency(lines, np.flatnonzero(facets.voters(taken)), c, r)
    if kappa < opt.min_curvature:
        return None
    rms = float(np.sqrt(np.mean(vres**2)))
    sphere = Sphere(
        c,
        r,
        assigned,
        info={
            "votes": float(votes),
            "cell": list(cell),
            "paper_radius": curve.radius,
            "seed_center": [float(v) for v in center],
            "tolerance": tol,
            "max_angle": angle,
            "rms": rms,
            "orientation": sign,
            "curvature": kappa,
        },
    )
    return SphereFit(
        sphere=sphere,
        cell=cell,
        votes=float(votes),
        seed_center=center,
        curve=curve,
        tolerance=tol,
        max_angle=angle,
        rms=rms,
        candidates=cand,
    )


#: Faces whose neighbours the curvature test looks at, at most (evenly spread over the sphere).
CURVATURE_QUERIES = 20_000


def curvature_consistency(
    frames: FaceFrames, faces: Int, center: Float, radius: float, *, neighbours: int = 3
) -> float:
    """Median of ``r |n_i - n_j| / |c_i - c_j|`` over each face (up to
    :data:`CURVATURE_QUERIES`, evenly spread) and its nearest faces.

    On a sphere of radius r the normals turn as fast as the centroids move, so the ratio is
    about 1 (more under noise); on planes it is 0. Neighbours are found by centroid
    (a KD-tree), so unwelded meshes work too. Normals are first turned to face away from
    ``center``, so orientation does not matter.
    """
    from scipy.spatial import cKDTree

    idx = np.asarray(faces)[frames.valid[faces]]
    if len(idx) < 2:
        return 0.0
    c = frames.centroids[idx]
    n = frames.normals[idx] * np.where(np.einsum("ij,ij->i", frames.normals[idx], c - center) < 0, -1.0, 1.0)[:, None]
    k = min(neighbours + 1, len(idx))
    rows = np.arange(0, len(idx), -(-len(idx) // CURVATURE_QUERIES))  # evenly spread: a median needs no more
    dist, j = cKDTree(c).query(c[rows], k=k)  # one thread: no Python threads started from the core
    return float(np.median(K.neighbour_ratios(n, j.reshape(len(rows), k), dist.reshape(len(rows), k), radius, rows)))


def _compact(faces: Faces, n_vertices: int, index: Int | None = None) -> tuple[Int, Faces]:
    """The vertices ``faces[index]`` use (ascending) and those faces re-indexed into them."""
    used = K.used_vertices(faces, n_vertices, index)
    remap = np.full(n_vertices, -1, np.int64)
    remap[used] = np.arange(len(used))
    return used, remap[faces if index is None else faces[index]]


def _used(faces: Faces, which: Int, n_vertices: int) -> Int:
    """Indices of the vertices the faces ``which`` use, ascending."""
    which = np.asarray(which)
    return K.used_vertices(faces, n_vertices, np.flatnonzero(which) if which.dtype == bool else which)


def _refine(vertices, faces, frames, alive, assigned, c, r, opt, limits) -> Refined | None:
    """Alternate assignment and refit; faces are looked at only near the sphere.

    ``limits = (seed centre, max drift, max radius)``: a fit whose centre leaves the place
    where the normal lines meet, or that grows larger than the grid (a plane seen as a huge
    sphere), is no sphere of this peak. Returns a :class:`Refined`, or None.
    """
    tol, angle, sign = 0.0, opt.max_angle, 0
    region, region_c, region_r = None, c, 0.0
    seed_c, max_drift, max_r = limits
    for it in range(opt.iterations):
        if not (np.isfinite(r) and 0 < r <= max_r and np.linalg.norm(c - seed_c) <= max_drift):
            return None
        if region is None or np.linalg.norm(c - region_c) + r > region_r:
            # faces whose centroid can be on the sphere: within 2 r of its centre
            region_c, region_r = c.copy(), 2.0 * r
            region = np.flatnonzero(alive & (K.distances(frames.centroids, c) <= region_r))
            rverts, local = _compact(faces, len(vertices), region)
            in_region = np.full(len(faces), -1, np.int64)
            in_region[region] = np.arange(len(region))
            valid = frames.valid[region]
        vres = K.distances(vertices, c, rverts) - r
        raw = K.radial_cosines(frames.centroids, frames.normals, c, region)
        # the angle test sees normals averaged over each face's 1-ring: a fine noisy scan's
        # face normals scatter by tens of degrees, their ring average by a few. As oriented
        # in the file when that is consistent, else each turned away from c first.
        signed, unsigned = K.ring_cosines(
            local, len(rverts), frames.centroids, frames.normals, frames.areas, region, c, raw
        )
        pos = in_region[assigned]
        pos = pos[pos >= 0]
        if len(pos) < opt.min_faces:
            return None
        inl = _used(local, pos, len(rverts))
        sigma = MAD_TO_SIGMA * float(np.median(np.abs(vres[inl])))
        tol = max(opt.tolerance_sigmas * sigma, opt.min_tolerance * r)
        vpos = pos[valid[pos]]
        sign = orientation(signed[vpos], frames.areas[region[vpos]])
        cos = signed if sign else unsigned
        ang = np.degrees(np.arccos(np.clip(sign * cos[vpos] if sign else np.abs(cos[vpos]), -1, 1)))
        angle = float(np.clip(1.5 * np.quantile(ang, 0.9), opt.min_angle, opt.max_angle)) if len(ang) else opt.max_angle
        new = region[
            assign_valid(
                vres,
                local,
                valid,
                cos,
                tolerance=tol,
                max_angle=angle,
                sign=sign,
                allowed=np.ones(len(region), bool),
                min_patch=opt.min_patch,
            )
        ]
        if len(new) < opt.min_faces:
            return None
        converged = len(new) == len(assigned) and np.array_equal(new, assigned)
        assigned = new
        if converged or it == opt.iterations - 1:
            break  # (c, r) is the sphere these faces were assigned to
        try:
            c, r, _ = fit_sphere_points(
                vertices[_used(faces, assigned, len(vertices))], init=(c, r), f_scale=max(tol, 1e-12)
            )
        except ValueError:
            return None
    return Refined(c, r, assigned, tol, angle, sign)


# --------------------------------------------------------------------------- the engine's rounds
def _same_sphere(point, sphere, cell_size: float) -> bool:
    """Is a peak at ``point`` the centre of ``sphere`` seen again (within 3 cubes or r/10)?"""
    return bool(np.linalg.norm(point - sphere.center) <= max(3 * cell_size, 0.1 * sphere.radius))


def propose_spheres(ctx, active, mem: dict, grids) -> list:
    """The spheres of the top peaks of the votes of the ``active`` faces on each of ``grids``
    (an engine round of the sphere detector; ``ctx`` the engine's
    :class:`~houghcore.detectors.engine.Context`), their ``info`` giving the grid's cube size and
    its index ``scale``.

    ``mem`` is the detector's memory across the rounds of a run (the engine's
    ``ctx.memory["sphere"]``): each grid's votes, updated after an acceptance by taking away the
    faces taken (:func:`_round_votes`); the fits of its peaks, reused while the peak and the
    faces it read are unchanged (:func:`_cached_fit`); and the peaks that held no sphere,
    excluded from later rounds. A peak within 3 cubes or r/10 of a sphere already fitted on the
    same grid is its votes split, not fitted again.
    """
    params = ctx.params
    out = []
    evidence = mem.setdefault("votes", {})
    for gi, grid in enumerate(grids):
        failed = mem.setdefault(("failed", gi), [])
        excluded = np.array(failed, np.int64).reshape(-1, 3)
        votes = _round_votes(mem, gi, grid, ctx, active)
        peaks = votes.find_peaks(min_distance=params.min_distance, num_peaks=params.peaks_per_sphere, exclude=excluded)
        votes = votes.data  # the dense array, or the sparse votes
        evidence[gi] = (grid, votes, peaks)
        found: list[Sphere] = []
        for cell, v, centre in zip(peaks.cells, peaks.votes, peaks.centers):
            if any(_same_sphere(centre, s, grid.cell_size) for s in found):
                continue  # split votes of a sphere already fitted
            fit = _cached_fit(mem, gi, grid, cell, v, ctx, active)
            if fit is None:
                failed.append(tuple(int(x) for x in cell))
                continue
            s = fit.sphere
            found.append(s)
            out.append(replace(s, info={**s.info, "cell_size": float(grid.cell_size), "scale": gi}))
    return out


def _round_votes(mem, gi, grid, ctx, active):
    """The :class:`~houghcore.vote.votes.Votes` of the facets with ``active`` faces, one line
    each (:meth:`houghcore.detectors.engine.Context.facets`; sparse when the dense grid does
    not fit). Dense counts (not area weights) are updated from the last round's by taking away
    the lines that stopped voting since (and adding a facet's line again where another of its
    faces now stands for it): exact, and a round after an acceptance costs the lines it
    changes, not the whole mesh."""
    from houghcore.vote.votes import Votes, cast_votes

    weighted = ctx.params.area_weighted
    facets = ctx.facets()
    voters = facets.voters(active)
    last = mem.setdefault("cast", {}).get(gi)
    if last is not None and not weighted and not last[1].is_sparse and not (active & ~last[2]).any():
        gone, new = last[0] & ~voters, voters & ~last[0]
        votes = last[1]
        if gone.any() or new.any():
            data = votes.data - cast_votes(facets.frames, grid, active=gone, sparse=False).data
            if new.any():
                data += cast_votes(facets.frames, grid, active=new, sparse=False).data
            votes = Votes(grid, data)
    else:
        last = mem["cast"].pop(gi, None)  # let the last votes go before casting anew
        del last
        mem.get("votes", {}).pop(gi, None)  # (sparse votes of a huge grid are large)
        votes = cast_votes(facets.frames, grid, active=voters, area_weighted=weighted)
    mem["cast"][gi] = (voters, votes, np.array(active))
    return votes


def _cached_fit(mem, gi, grid, cell, votes, ctx, active):
    """The peak's sphere; a fit from an earlier round is reused while the peak has the same
    votes and every face it read (the lines near the cube, the faces it took) is still in
    the mesh, so it would come out the same."""
    key = (gi, tuple(int(x) for x in cell))
    cache = mem.setdefault("fits", {})
    hit = cache.get(key)
    if hit is not None and hit[0] == votes and active[hit[2]].all():
        return hit[1]
    fit = fit_sphere_at_peak(
        ctx.vertices,
        ctx.faces,
        ctx.frames,
        grid,
        cell,
        votes=votes,
        active=active,
        options=ctx.params.sphere,
        facets=ctx.facets(),
    )
    if fit is not None:
        cache[key] = (votes, fit, np.union1d(fit.candidates, fit.faces))
    return fit
