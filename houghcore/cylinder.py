"""Cylinders by two Hough transforms: the axis direction on the normals' Gaussian sphere, then
the axis position as a circle centre across the axis.

Steps, each kept visible in :class:`CylinderFit`:

1. **Axis Hough** (:func:`direction_hough`): a cylinder's normals lie on the great circle whose
   pole is its axis, so the great circles of any two of its normals meet at the axis: the pair
   votes for ``n_i x n_j``. Pairs are drawn inside cubes of six sizes (half the scene down to
   1/64), so each face meets partners at every scale; a pair's vote weighs
   ``sqrt(A_i A_j) |n_i x n_j|^2`` (the inverse variance of its direction under normal
   noise). Coplanar faces therefore cast no vote: planes leave no great-circle ridges to
   hide cylinders (they would if every normal voted for its whole band ``|a . n| < eps``).
   Votes land on the direction grid shared with the plane step, are smoothed, and the peaks
   (angular non-maximum suppression) are refined to the smallest eigenvector of
   ``sum w n n^T`` over the faces in the band (:func:`refine_axis`).
2. **Circle Hough** (:func:`circle_hough`): the band's faces are projected on the plane across
   the axis; there their normal lines pass through the circle centre, so each line votes
   along its length in a 2-D accumulator. Peaks are refined to the least-squares point of
   the lines through them (:func:`robust_centre_2d`), and a 1-D histogram of the distances
   of those lines' faces to the centre gives the radii (several for coaxial walls,
   :func:`radius_histogram`); the histogram's peak stands in for the paper's F_A - F_B rule.
3. **Refit** (:func:`fit_cylinder_points`): robust Gauss-Newton (soft-L1 IRLS) of
   ``|(p - x0) x a| - r`` over the seed faces' vertices, each weighted by the area it stands
   for (:func:`~houghcore.plane.vertex_areas`), alternating with the assignment.
4. **Assignment** (:func:`assign_cylinder_faces`): vertices within three robust sigmas of the
   surface (area-weighted, at least ``min_tolerance * r``), normal within an angle of the
   radial direction on the side most faces face, connected patches (as for spheres). The
   extent ``h0..h1`` is that of the assigned vertices along the axis.
5. **Gates**: the tolerance stays below ``max_tolerance * r``; the faces turn about the axis
   (angular span >= ``min_arc``; normals turning at the rate ``1 / r`` with position across
   the axis, :func:`cylinder_curvature`: planes fail); they cover at least ``min_coverage`` of
   the surface the primitive claims (two rings far apart are no cylinder between them); they
   are at least ``min_height * r`` long; and no sphere explains them as well (spheres are the
   sphere step's).

Notes
-----
All the work is in local coordinates (bounding box of the active faces at the origin, unit
diagonal); results are in world coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .normals import FaceFrames
from .plane import (DirectionGrid, DirectionPeaks, check_inputs, check_options, direction_grid, direction_peaks,
                    fold, local_frame, smooth_directions, vertex_areas, weighted_median)
from .primitives import Cylinder, plane_basis
from .sphere import MAD_TO_SIGMA, _used, assign_faces, fit_sphere_points, orientation
from .typed import Bool, Faces, Float, Int, Points


@dataclass(frozen=True)
class CylinderOptions:
    """Tuning of the cylinder step; the defaults hold for every mesh the tests build.

    Parameters
    ----------
    directions, smoothing, peak_separation : int, float, float
        Direction grid size, Gaussian width of its votes (grid spacings), degrees between peaks.
    levels, pairs : int
        Pair scales (cubes of 1/2 .. 1/2**levels of the diagonal) and pairing passes per scale.
    axis_candidates : int
        Axis peaks tried per round.
    band : float
        Degrees: faces whose normal is within this of perpendicular to the axis are around it.
    resolution, max_centres, max_lines : int
        Circle accumulator cells along its longer side; circle peaks tried per axis; lines
        voting in it (a regular subset of the band's faces beyond that).
    min_faces : int
        A cylinder must replace at least this many faces.
    tolerance_sigmas, min_tolerance : float
        Distance tolerance: robust sigmas, at least ``min_tolerance * r``.
    min_angle, max_angle : float
        Degrees, bounds of the allowed angle between a face normal and the radial direction.
    min_patch : float
        Connected patches smaller than this fraction of the largest are dropped.
    iterations, max_rounds : int
        Assignment / refit rounds; voting rounds (faces taken are removed between rounds).
    min_arc, min_height, min_curvature, max_radius : float
        Gates: angular span (degrees), length / r, the curvature ratio (1 on a cylinder, 0 on a
        plane), radius / scene diagonal.
    max_tolerance, min_coverage : float
        Gates: the distance tolerance / r (noise up to about a third of it is accepted), and the
        assigned area over the area ``arc * r * (h1 - h0)`` the primitive claims.
    """

    directions: int = 4096
    smoothing: float = 1.0
    peak_separation: float = 6.0
    levels: int = 6
    pairs: int = 2
    axis_candidates: int = 12
    band: float = 10.0
    resolution: int = 128
    max_centres: int = 4
    max_lines: int = 3000
    min_faces: int = 12
    tolerance_sigmas: float = 3.0
    min_tolerance: float = 2e-3
    min_angle: float = 15.0
    max_angle: float = 45.0
    min_patch: float = 0.05
    iterations: int = 6
    max_rounds: int = 8
    min_arc: float = 60.0
    min_height: float = 0.1
    min_curvature: float = 0.4
    max_radius: float = 1.0
    max_tolerance: float = 0.08
    min_coverage: float = 0.5

    def __post_init__(self) -> None:
        check_options(self)


@dataclass(frozen=True)
class AxisVotes:
    """The axis Hough of one round: smoothed pair votes on ``grid`` and the peaks tried."""

    grid: DirectionGrid
    votes: Float = field(repr=False)
    peaks: DirectionPeaks = field(repr=False)


@dataclass(frozen=True)
class CircleVotes:
    """The circle Hough across one axis, in world units.

    Cell ``(i, j)`` has its centre at ``origin + cell * (i + 0.5, j + 0.5)`` in the
    coordinates ``(x . u, x . v)`` of a world point ``x``; ``centers`` are the peaks tried
    (cell centres, in the same coordinates).
    """

    axis: Float
    u: Float
    v: Float
    origin: Float
    cell: float
    votes: Float = field(repr=False)
    centers: Float = field(default_factory=lambda: np.zeros((0, 2)))


@dataclass(frozen=True)
class RadiusHistogram:
    """Distances to one circle centre of the faces whose lines pass through it (world units)."""

    centers: Float
    votes: Float


@dataclass(frozen=True)
class CylinderFit:
    """Everything the cylinder step found for one cylinder."""

    cylinder: Cylinder
    axis_votes: AxisVotes = field(repr=False)
    circle: CircleVotes = field(repr=False)
    radii: RadiusHistogram = field(repr=False)
    seed_axis: Float
    seed_point: Float
    seed_radius: float
    tolerance: float               # world units
    max_angle: float               # degrees
    rms: float                     # world units
    arc: float                     # degrees of turn covered
    curvature: float

    @property
    def faces(self) -> Int:
        return self.cylinder.faces


# --------------------------------------------------------------------------- 1. axis
def direction_hough(centroids: Points, normals: Points, weights: Float, grid: DirectionGrid, *,
                    levels: int = 6, pairs: int = 2, rng=0) -> Float:
    """Votes of face pairs for their normals' cross product on ``grid`` (not smoothed).

    Parameters
    ----------
    centroids : (m, 3) float64
        In local units (the scene's diagonal about 1): pairs are drawn within cubes of edge
        ``2**-l`` for ``l = 1..levels``, each cube grid shifted by a random offset.
    normals : (m, 3) float64
        Unit normals.
    weights : (m,) float64
        Face areas.
    rng : seed
        Pairing is random but seeded: the result is deterministic for a given seed.

    Returns
    -------
    (N,) float64
        ``sum sqrt(w_i w_j) |n_i x n_j|^2`` over the pairs whose cross product is nearest
        each grid direction.
    """
    if not 1 <= levels <= 20:
        raise ValueError(f"levels must be between 1 and 20, got {levels}")
    rng = np.random.default_rng(rng)
    m = len(normals)
    votes = np.zeros(len(grid))
    if m < 2:
        return votes
    c = centroids - centroids.min(axis=0)
    for level in range(1, levels + 1):
        h = 2.0 ** -level
        cube = np.floor((c + rng.uniform(0, h, 3)) / h).astype(np.int64)
        key = (cube[:, 0] * (2 ** 21) + cube[:, 1]) * (2 ** 21) + cube[:, 2]
        for _ in range(pairs):
            order = np.lexsort((rng.permutation(m), key))
            a, b = order[:-1], order[1:]
            same = key[a] == key[b]
            a, b = a[same], b[same]
            x = np.cross(normals[a], normals[b])
            s2 = np.einsum("ij,ij->i", x, x)
            ok = s2 > 1e-12
            w = np.sqrt(weights[a[ok]] * weights[b[ok]]) * s2[ok]
            votes += np.bincount(grid.nearest(x[ok]), weights=w, minlength=len(grid))
    return votes


def refine_axis(normals: Points, weights: Float, axis: Float, *, band: float, iterations: int = 3) -> Float:
    """The direction least aligned with the normals within ``band`` degrees of perpendicular to
    ``axis``: the smallest eigenvector of ``sum w n n^T`` over them, iterated."""
    a = np.asarray(axis, np.float64)
    sin_band = np.sin(np.radians(band))
    for _ in range(iterations):
        inl = np.abs(normals @ a) < sin_band
        if inl.sum() < 3:
            break
        n = normals[inl]
        _, vecs = np.linalg.eigh((n * weights[inl, None]).T @ n)
        a = fold(vecs[:, 0])
    return a


# --------------------------------------------------------------------------- 2. position, radius
def circle_hough(points: Float, directions: Float, weights: Float, *, origin: Float, cell: float,
                 shape: tuple[int, int]) -> Float:
    """2-D accumulator of lines ``p_i + t d_i``: each line adds ``w_i`` to every cell it passes
    (sampled every 0.8 cell), both ways from ``p_i``. ``points``, ``directions``: (k, 2)."""
    votes = np.zeros(shape[0] * shape[1])
    reach = cell * float(np.hypot(*shape))
    t = np.arange(-reach, reach + 0.4 * cell, 0.8 * cell)
    for s in range(0, len(points), 1024):
        p, d, w = points[s:s + 1024], directions[s:s + 1024], weights[s:s + 1024]
        ij = np.floor((p[:, None, :] + t[None, :, None] * d[:, None, :] - origin) / cell).astype(np.int64)
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < shape[0]) & (ij[..., 1] >= 0) & (ij[..., 1] < shape[1])
        flat = ij[..., 0] * shape[1] + ij[..., 1]
        votes += np.bincount(flat[inside], weights=np.broadcast_to(w[:, None], inside.shape)[inside],
                             minlength=len(votes))
    return votes.reshape(shape)


def circle_peaks(votes: Float, *, num_peaks: int, min_distance: int = 3, min_ratio: float = 0.1) -> Int:
    """``(k, 2)`` cell indices of the smoothed accumulator's local maxima, most votes first;
    at least ``min_ratio`` of the highest."""
    from scipy import ndimage

    s = ndimage.gaussian_filter(votes, 1.0, mode="constant")
    mx = ndimage.maximum_filter(s, size=2 * min_distance + 1, mode="constant")
    flat = np.flatnonzero((s >= mx) & (s > 0) & (s >= min_ratio * s.max()))
    flat = flat[np.lexsort((flat, -s.reshape(-1)[flat]))]
    cells: list[np.ndarray] = []
    for f in flat:
        ij = np.array(np.unravel_index(f, s.shape))
        if all(np.max(np.abs(ij - c)) > min_distance for c in cells):
            cells.append(ij)
        if len(cells) >= num_peaks:
            break
    return np.asarray(cells, np.int64).reshape(-1, 2)


def _line_distances_2d(points: Float, directions: Float, c: Float) -> Float:
    """Distance of ``c`` to each 2-D line ``p_i + t d_i`` (unit ``d_i``)."""
    return np.abs((points[:, 0] - c[0]) * directions[:, 1] - (points[:, 1] - c[1]) * directions[:, 0])


def robust_centre_2d(points: Float, directions: Float, start: Float, *, scale: float,
                     iterations: int = 8) -> Float:
    """Reweighted least-squares point of 2-D lines (unit ``directions``), from ``start``.

    Each round solves ``sum w_i n_i n_i^T x = sum w_i n_i n_i^T p_i`` (``n_i`` normal to line
    ``i``) about the current point; lines farther than ``max(2.5 sigma, scale)`` get no weight
    (sigma from the median distance), as :func:`houghcore.sphere.robust_line_center` in 3-D.
    """
    c = np.asarray(start, np.float64)
    n = np.stack([-directions[:, 1], directions[:, 0]], axis=1)
    for _ in range(iterations):
        dist = _line_distances_2d(points, directions, c)
        w = (dist <= max(2.5 * MAD_TO_SIGMA * float(np.median(dist)), scale)).astype(np.float64)
        A = (n * w[:, None]).T @ n
        if w.sum() < 2 or np.linalg.eigvalsh(A)[0] <= 1e-9 * np.trace(A):
            break                                     # (nearly) parallel lines: no point
        x = np.linalg.solve(A, (n * (w * np.einsum("ij,ij->i", n, points - c))[:, None]).sum(axis=0))
        c = c + x
        if np.linalg.norm(x) < 1e-9 * scale:
            break
    return c


def radius_histogram(distances: Float, weights: Float, *, bin_size: float) -> tuple[Float, Float, Int]:
    """Histogram of distances: ``(bin centres, votes, peak bins most votes first)``."""
    from scipy import ndimage

    k = np.floor(distances / bin_size).astype(np.int64)
    votes = np.bincount(k, weights=weights, minlength=int(k.max()) + 2) if len(k) else np.zeros(1)
    s = ndimage.gaussian_filter1d(votes, 1.0, mode="constant")
    mx = ndimage.maximum_filter1d(s, 5, mode="constant")
    peaks = np.flatnonzero((s >= mx) & (s > 0))
    return (np.arange(len(votes)) + 0.5) * bin_size, votes, peaks[np.lexsort((peaks, -s[peaks]))]


# --------------------------------------------------------------------------- 3. refit
def _basis(a: Float) -> tuple[Float, Float]:
    """A cheap orthonormal pair across the unit vector ``a`` (inner loops)."""
    e = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.6 else np.array([0.0, 1.0, 0.0])
    u = e - (e @ a) * a
    u /= np.sqrt(u @ u)
    return u, np.array([a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]])


def cylinder_residuals(points: Points, axis_point: Float, axis: Float, radius: float) -> Float:
    """Signed distance of points to the infinite cylinder surface (positive outside)."""
    p = points - axis_point
    radial = p - (p @ axis)[:, None] * axis
    return np.linalg.norm(radial, axis=1) - radius


def fit_cylinder_points(points: Points, *, init: tuple[Float, Float, float], weights: Float | None = None,
                        f_scale: float | None = None, max_points: int = 200_000,
                        iterations: int = 50) -> tuple[Float, Float, float, float]:
    """Geometric least-squares cylinder through points: ``(axis_point, axis, radius, rms)``.

    Gauss-Newton on the distances ``|(p - x0) x a| - r`` from ``init = (x0, a, r)``,
    iteratively reweighted with the soft-L1 loss of scale ``f_scale`` (default 1 % of r) and
    multiplied by ``weights`` (e.g. the surface area each vertex stands for). Each
    step moves ``x0`` across the axis (2), tilts ``a`` (2) and changes ``r`` (1); ``x0`` is
    kept at the foot of the points' mean. Coordinates are centred and scaled first, so the fit
    is the same in any unit and far from the origin.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 5:
        raise ValueError(f"a cylinder fit needs at least 5 points, got {len(p)}")
    pw = np.ones(len(p)) if weights is None else np.asarray(weights, np.float64)
    if pw.shape != (len(p),) or not np.all(pw >= 0) or pw.sum() <= 0:
        raise ValueError(f"weights must be {len(p)} non-negative numbers, not all zero")
    if len(p) > max_points:
        stride = int(np.ceil(len(p) / max_points))
        p, pw = p[::stride], pw[::stride]
    mid = p.mean(axis=0)
    q = p - mid
    unit = float(np.sqrt((q * q).sum(axis=1).mean())) or 1.0
    q /= unit
    x0 = (np.asarray(init[0], np.float64) - mid) / unit
    a = np.asarray(init[1], np.float64) / np.linalg.norm(init[1])
    r = float(init[2]) / unit
    fs = 1e-2 * r if f_scale is None else max(f_scale / unit, 1e-9 * r)
    ones = np.ones(len(q))
    for _ in range(iterations):
        x0 = x0 - (x0 @ a) * a
        u, v = _basis(a)
        d = q - x0
        h = d @ a
        radial = d - h[:, None] * a
        rho = np.linalg.norm(radial, axis=1)
        rho[rho == 0] = 1e-300
        res = rho - r
        ru, rv = (radial @ u) / rho, (radial @ v) / rho
        J = np.stack([ru, rv, h * ru, h * rv, ones], axis=1)       # minus the Jacobian
        w = pw / np.sqrt(1.0 + (res / fs) ** 2)
        JW = J * w[:, None]
        try:
            step = np.linalg.solve(JW.T @ J, JW.T @ res)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(JW.T @ J, JW.T @ res, rcond=None)[0]
        x0 = x0 + step[0] * u + step[1] * v
        a = a + step[2] * u + step[3] * v
        a /= np.linalg.norm(a)
        r += float(step[4])
        if np.abs(step).max() < 1e-9 * max(abs(r), 1.0):
            break
    x0 = x0 - (x0 @ a) * a
    r = abs(r)
    rms = float(np.sqrt(np.average(cylinder_residuals(q, x0, a, r) ** 2, weights=pw))) * unit
    return x0 * unit + mid, a, r * unit, rms


# --------------------------------------------------------------------------- 4-5. faces, gates
def cylinder_cosines(frames: FaceFrames, axis_point: Float, axis: Float, which: Int | None = None) -> Float:
    """Cosine between each face normal (of ``which``, default all) and the direction from the
    axis to its centroid."""
    c = frames.centroids if which is None else frames.centroids[which]
    n = frames.normals if which is None else frames.normals[which]
    p = c - axis_point
    radial = p - (p @ axis)[:, None] * axis
    length = np.linalg.norm(radial, axis=1)
    length[length == 0] = 1.0
    return np.einsum("ij,ij->i", n, radial) / length


def assign_cylinder_faces(vertices: Points, faces: Faces, frames: FaceFrames, *, axis_point: Float,
                          axis: Float, radius: float, tolerance: float, max_angle: float, sign: int = 0,
                          allowed: Bool | None = None, min_patch: float = 0.05) -> Int:
    """Faces on the cylinder: all vertices within ``tolerance`` of the surface and the normal
    within ``max_angle`` degrees of the radial direction (outwards for ``sign = 1``, inwards
    for -1, either for 0); patches smaller than ``min_patch`` of the largest are dropped."""
    res = cylinder_residuals(vertices, axis_point, axis, radius)
    ok = np.ones(len(faces), bool) if allowed is None else allowed
    return assign_faces(res, faces, frames, cylinder_cosines(frames, axis_point, axis), tolerance=tolerance,
                        max_angle=max_angle, sign=sign, allowed=ok, min_patch=min_patch)


def angular_span(frames: FaceFrames, faces: Int, axis_point: Float, axis: Float) -> float:
    """Degrees of turn about the axis the faces' centroids cover (360 minus the largest gap)."""
    u, v = plane_basis(axis)
    p = frames.centroids[faces] - axis_point
    phi = np.sort(np.arctan2(p @ v, p @ u))
    if len(phi) < 2:
        return 0.0
    gaps = np.diff(np.concatenate([phi, phi[:1] + 2 * np.pi]))
    return float(np.degrees(2 * np.pi - gaps.max()))


def cylinder_curvature(frames: FaceFrames, faces: Int, axis_point: Float, axis: Float, radius: float, *,
                       neighbours: int = 6) -> float:
    """``r`` times the least-squares rate at which normals turn with position across the axis.

    Over each face and its nearest faces (by centroid), ``|r sum dn_perp . dc_perp| /
    sum |dc_perp|^2`` with ``perp`` the components across the axis. On a cylinder the
    normal field is ``+-(c - axis) / r``, so ``dn_perp = +-dc_perp / r`` and the ratio is 1
    (faceted or not); on a plane it is 0. Normal noise, uncorrelated with the offsets, averages
    out instead of adding up.
    """
    from scipy.spatial import cKDTree

    idx = np.asarray(faces)[frames.valid[faces]]
    if len(idx) < 2:
        return 0.0
    c = frames.centroids[idx]
    n = frames.normals[idx]
    k = min(neighbours + 1, len(idx))
    _, j = cKDTree(c).query(c, k=k)
    dc = c[j[:, 1:]] - c[:, None]
    dn = n[j[:, 1:]] - n[:, None]
    dc -= (dc @ axis)[..., None] * axis
    dn -= (dn @ axis)[..., None] * axis
    return float(abs(radius * np.einsum("ijk,ijk->", dn, dc)) / max(np.einsum("ijk,ijk->", dc, dc), 1e-300))


def _refine(v, f, frames, alive, seed, x0, a, r, opt, max_r):
    """Alternate assignment and refit (local units); ``None`` when the fit leaves the scene."""
    assigned, tol, angle, sign = seed, 0.0, opt.max_angle, 0
    for it in range(opt.iterations):
        if not (np.all(np.isfinite(x0)) and np.isfinite(r) and 0 < r <= max_r):
            return None
        res = cylinder_residuals(v, x0, a, r)
        cos = cylinder_cosines(frames, x0, a)
        used, vw = vertex_areas(f, assigned, frames.areas, len(v))
        sigma = MAD_TO_SIGMA * weighted_median(np.abs(res[used]), vw)
        tol = max(opt.tolerance_sigmas * sigma, opt.min_tolerance * r)
        if tol > opt.max_tolerance * r:
            return None                               # the faces are no cylinder of this radius
        ok = assigned[frames.valid[assigned]]
        sign = orientation(cos[ok])
        ang = np.degrees(np.arccos(np.clip(sign * cos[ok] if sign else np.abs(cos[ok]), -1, 1)))
        angle = float(np.clip(1.5 * np.quantile(ang, 0.9), opt.min_angle, opt.max_angle)) if len(ang) else opt.max_angle
        new = assign_faces(res, f, frames, cos, tolerance=tol, max_angle=angle, sign=sign, allowed=alive,
                           min_patch=opt.min_patch)
        if len(new) < opt.min_faces:
            return None
        converged = np.array_equal(new, assigned)
        assigned = new
        if converged or it == opt.iterations - 1:
            break
        try:
            used, vw = vertex_areas(f, assigned, frames.areas, len(v))
            x0, a, r, _ = fit_cylinder_points(v[used], init=(x0, a, r), weights=vw, f_scale=max(tol, 1e-12))
        except ValueError:
            return None
    return x0, a, r, assigned, tol, angle, sign


def _radius_seeds(loc, alive, band, p2, d2, w2, c2, a, u, w_, cell, opt):
    """Seeds about one circle-Hough peak ``c2``: yields ``(x0, r0, seed faces, radii)``.

    The peak is refined to the least-squares point of the lines through it; the distances to
    it of those lines' faces vote in a radius histogram, whose peaks (coaxial walls) seed.
    """
    near = _line_distances_2d(p2, d2, c2) <= 4 * cell
    if near.sum() < 2:
        return
    c3 = robust_centre_2d(p2[near], d2[near], c2, scale=2 * cell)
    hit = _line_distances_2d(p2, d2, c3) <= 2.5 * cell
    rho = np.linalg.norm(p2 - c3[:2], axis=1)
    bin_size = 0.25 * cell                            # distances are precise: coaxial walls stay apart
    centers, votes, peaks = radius_histogram(rho[hit], w2[hit], bin_size=bin_size)
    for k in peaks[:3]:
        seed = band[hit & (np.abs(rho - centers[k]) <= 2.0 * bin_size)]
        seed = seed[alive[seed]]
        if len(seed) >= opt.min_faces:
            x0 = c3[0] * u + c3[1] * w_ + float(np.median(loc.centroids[seed] @ a)) * a
            yield x0, float(centers[k]), seed, RadiusHistogram(centers, votes)


def _about_axis(v, ff, loc, alive, a0, opt):
    """Cylinders about axis peak ``a0`` (local units), taking faces from ``alive`` as found.

    Yields ``(cylinder parameters, seed, circle evidence)`` per accepted cylinder.
    """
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
    lo, hi = p2.min(axis=0), p2.max(axis=0)
    ext = float(max(hi - lo)) or 1.0
    lo, hi = lo - 0.5 * ext, hi + 0.5 * ext          # centres of partial cylinders lie outside
    cell = float(max(hi - lo)) / opt.resolution
    shape = tuple(int(x) for x in np.maximum(np.ceil((hi - lo) / cell), 1))
    step = int(np.ceil(len(band) / opt.max_lines))    # enough lines to find the centres
    acc = circle_hough(p2[::step], d2[::step], w2[::step], origin=lo, cell=cell, shape=shape)
    centres = lo + cell * (circle_peaks(acc, num_peaks=opt.max_centres) + 0.5)
    circle = (a, u, w_, lo, cell, acc, centres)
    for c2 in centres:
        for x0, r0, seed, radii in _radius_seeds(loc, alive, band, p2, d2, w2, c2, a, u, w_, cell, opt):
            used, vw = vertex_areas(ff, seed, loc.areas, len(v))
            try:
                x1, a1, r1, rms0 = fit_cylinder_points(v[used], init=(x0, a, r0), weights=vw, f_scale=0.05 * r0,
                                                       iterations=15)
            except ValueError:
                continue
            if not 0 < r1 <= opt.max_radius or rms0 > opt.max_tolerance * r1:
                continue                              # the seed is no cylinder: do not refine it
            got = _refine(v, ff, loc, alive, seed, x1, a1, r1, opt, opt.max_radius)
            if got is None:
                continue
            x1, a1, r1, assigned, tol, angle, sign = got
            gates = _gates(v, ff, loc, assigned, x1, a1, r1, tol, opt)
            if gates is not None:
                alive[assigned] = False
                yield (x1, a1, r1, assigned, tol, angle, sign, *gates), (a, x0, r0), circle, radii


def find_cylinders(vertices: Points, faces: Faces, frames: FaceFrames, *, active: Bool | None = None,
                   max_count: int | None = None, options: CylinderOptions | None = None) -> list[CylinderFit]:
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

    Returns
    -------
    list of CylinderFit
        In the order found (strongest axis peaks first); no two share a face.
    """
    opt = options or CylinderOptions()
    vv, ff, alive = check_inputs(vertices, faces, frames, active)
    if max_count is not None and max_count < 1:
        return []
    origin, scale = local_frame(vv, ff, alive)
    v = (vv - origin) / scale
    loc = FaceFrames((frames.centroids - origin) / scale, frames.normals, frames.areas / scale ** 2, frames.valid)
    grid = direction_grid(opt.directions)
    fits: list[CylinderFit] = []
    failed: list[Float] = []                          # axis peaks that gave no cylinder
    for _ in range(opt.max_rounds):
        voting = np.flatnonzero(alive & loc.valid)
        if len(voting) < opt.min_faces:
            break
        raw = direction_hough(loc.centroids[voting], loc.normals[voting], loc.areas[voting], grid,
                              levels=opt.levels, pairs=opt.pairs)
        votes = smooth_directions(raw, grid, sigma=opt.smoothing * grid.spacing)
        peaks = direction_peaks(votes, grid, min_separation=opt.peak_separation, num_peaks=opt.axis_candidates)
        evidence = AxisVotes(grid, votes, peaks)
        found = 0
        for a0 in peaks.directions:
            if any(abs(a0 @ b) > np.cos(np.radians(opt.peak_separation)) for b in failed):
                continue                              # tried in an earlier round, nothing there
            before = len(fits)
            for params, seed, circle, radii in _about_axis(v, ff, loc, alive, a0, opt):
                fits.append(_world_fit(params, seed, circle, radii, evidence, origin, scale))
                found += 1
                if max_count is not None and len(fits) >= max_count:
                    return fits
            if len(fits) == before:
                failed.append(a0)
        if not found:
            break
    return fits


def _world_fit(params, seed, circle, radii, evidence, origin, scale) -> CylinderFit:
    """A :class:`CylinderFit` in world units from the local-unit results."""
    x0, a, r, assigned, tol, angle, sign, h0, h1, rms, arc, kappa = params
    mid = x0 + 0.5 * (h0 + h1) * a                    # heights symmetric about the axis point
    half = 0.5 * (h1 - h0) * scale
    info = {"tolerance": tol * scale, "max_angle": angle, "rms": rms * scale, "orientation": sign,
            "arc": arc, "curvature": kappa, "seed_radius": seed[2] * scale}
    cyl = Cylinder(mid * scale + origin, fold(a), r * scale, -half, half, assigned, info=info)
    ca, u, w_, lo, cell, acc, centres = circle
    shift = np.array([origin @ u, origin @ w_])
    evidence_2d = CircleVotes(ca, u, w_, lo * scale + shift, cell * scale, acc, centres * scale + shift)
    return CylinderFit(cyl, evidence, evidence_2d, RadiusHistogram(radii.centers * scale, radii.votes),
                       seed[0], seed[1] * scale + origin, seed[2] * scale, tol * scale, angle, rms * scale, arc, kappa)


def _sphere_like(points, loc, assigned, x0, a, r) -> bool:
    """Does a sphere explain the faces as well: vertices and centroids about as close and
    normals about as radial (a quarter more misfit allowed: it has one parameter fewer)?

    Centroids join the vertices because the two rims of a one-ring cylinder lie on a sphere.
    """
    pts = np.concatenate([points, loc.centroids[assigned]])
    try:
        c, _, sphere_rms = fit_sphere_points(pts)
    except ValueError:
        return False
    cyl_rms = float(np.sqrt(np.mean(cylinder_residuals(pts, x0, a, r) ** 2)))
    if sphere_rms > 1.25 * cyl_rms:
        return False
    ok = assigned[loc.valid[assigned]]
    d = loc.centroids[ok] - c
    cos_sph = np.einsum("ij,ij->i", loc.normals[ok], d) / np.maximum(np.linalg.norm(d, axis=1), 1e-300)
    off_sph = np.mean(1 - np.abs(cos_sph))
    off_cyl = np.mean(1 - np.abs(cylinder_cosines(loc, x0, a, ok)))
    return bool(off_sph <= 1.25 * off_cyl + 1e-12)


def _gates(v, ff, loc, assigned, x0, a, r, tol, opt):
    """``(h0, h1, rms, arc, curvature)`` in local units when the faces pass every gate, else None."""
    used = _used(ff, assigned, len(v))
    h = (v[used] - x0) @ a
    h0, h1 = float(h.min()), float(h.max())
    if h1 - h0 < opt.min_height * r or tol > opt.max_tolerance * r:
        return None
    arc = angular_span(loc, assigned, x0, a)
    if arc < opt.min_arc or loc.areas[assigned].sum() < opt.min_coverage * np.radians(arc) * r * (h1 - h0):
        return None
    kappa = cylinder_curvature(loc, assigned, x0, a, r)
    if kappa < opt.min_curvature or _sphere_like(v[used], loc, assigned, x0, a, r):
        return None
    rms = float(np.sqrt(np.mean(cylinder_residuals(v[used], x0, a, r) ** 2)))
    return h0, h1, rms, arc, kappa
