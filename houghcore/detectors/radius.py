"""The paper's sphere steps about a peak: the point nearest the normal lines (the sub-cube centre,
reweighted so that lines far from it stop pulling) and the radius rule: grow a sphere about the
centre C; F_A(r) counts the inside faces whose normal line hits C, F_B(r) those whose line
misses; the radius is the smallest r where F_A - F_B is largest."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.detectors import _sphere_kernels as K
from houghcore.detectors._common.assign import MAD_TO_SIGMA
from houghcore.typed import Bool, Float, Int, Points


@dataclass(frozen=True)
class RadiusCurve:
    """The paper's radius criterion about a centre: F_A(r), F_B(r) sampled for plotting.

    ``radius`` is the exact arg-max over all face distances, not over the samples.
    """

    radii: Float
    fa: Int
    fb: Int
    radius: float
    hit_radius: float
    best_score: int

    @property
    def score(self) -> Int:
        return self.fa - self.fb


# --------------------------------------------------------------------------- centre
def nearest_point_to_lines(points: Points, directions: Points, *, weights: Float | None = None) -> Float | None:
    """Least-squares point nearest the lines ``p_i + t d_i`` (unit ``d_i``); None if degenerate.

    Solves ``sum w_i (I - d_i d_i^T) x = sum w_i (I - d_i d_i^T) p_i``.
    """
    d = np.asarray(directions, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    w = np.ones(len(d)) if weights is None else np.asarray(weights, dtype=np.float64)
    if len(d) < 2 or w.sum() <= 0:
        return None
    return solve_lines(p, d, w)


def solve_lines(p: Points, d: Points, w: Float, origin=(0.0, 0.0, 0.0)) -> Float | None:
    """The nearest point to the lines, relative to ``origin``; None if degenerate."""
    A, b = K.line_system(p, d, origin, w)
    ev = np.linalg.eigvalsh(A)
    if ev[0] <= 1e-6 * max(ev[-1], 1e-300):
        return None  # (nearly) parallel lines: no point
    return np.linalg.solve(A, b)


def robust_line_center(points: Points, directions: Points, start: Float, *, scale: float, iterations: int = 8) -> Float:
    """Reweighted least-squares point of the lines, starting near ``start``.

    Lines farther than ``max(2.5 sigma, scale)`` from the current point get no weight
    (sigma from the median line distance), so clutter crossing the block stops pulling.
    """
    p = np.asarray(points, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or d.shape != p.shape:
        raise ValueError(f"points and directions must both be (n, 3), got {p.shape}, {d.shape}")
    c = np.asarray(start, dtype=np.float64)
    for it in range(iterations):
        dist = K.line_distances(p, d, c)
        if it == 0 and not np.isfinite(dist).all() and np.any(np.linalg.norm(d, axis=1) == 0):
            raise ValueError("a line has a zero direction")
        sigma = MAD_TO_SIGMA * np.median(dist) if len(dist) else 0.0
        w = (dist <= max(2.5 * sigma, scale)).astype(np.float64)
        # local coordinates about c keep precision far from the origin
        x = None if len(d) < 2 or w.sum() <= 0 else solve_lines(p, d, w, c)
        if x is None:
            break
        c = c + x
        if np.linalg.norm(x) < 1e-9 * scale:
            break
    return c


# --------------------------------------------------------------------------- radius
def radius_curve(
    centroids: Points,
    line_dist: Float,
    center: Float,
    *,
    cell_size: float,
    hit_radius: float,
    active: Bool,
    samples: int = 256,
) -> RadiusCurve:
    """The paper's rule: the smallest r >= s where F_A(r) - F_B(r) is largest."""
    active = np.asarray(active, bool)
    d = K.distances(np.asarray(centroids)[active], center)
    return radius_criterion(
        d, np.asarray(line_dist)[active] <= hit_radius, cell_size=cell_size, hit_radius=hit_radius, samples=samples
    )


def radius_criterion(d: Float, hit: Bool, *, cell_size: float, hit_radius: float, samples: int = 256) -> RadiusCurve:
    """:func:`radius_curve` from the faces' distances ``d`` to C and whether their line hits C.

    Notes
    -----
    F_A(r) - F_B(r) only rises at the distance of a hit face, so its first maximum over the
    face distances ``>= s`` is at the smallest of them or at a hit distance: two sorts (hit
    and miss distances) and a binary search of those candidates give the arg-max exactly,
    without ordering all faces together.
    """
    s = float(cell_size)
    dh, dm = np.sort(d[hit]), np.sort(d[~hit])
    hits_from_s = dh[np.searchsorted(dh, s, side="left") :]
    misses_from_s = dm[np.searchsorted(dm, s, side="left") :]
    if len(hits_from_s) or len(misses_from_s):
        smallest = min(hits_from_s[:1].tolist() + misses_from_s[:1].tolist())
        cand = hits_from_s if len(hits_from_s) and hits_from_s[0] == smallest else np.r_[smallest, hits_from_s]
        score = np.searchsorted(dh, cand, side="right") - np.searchsorted(dm, cand, side="right")
        best = int(np.argmax(score))
        radius, best_score = float(cand[best]), int(score[best])
        if best_score <= 0:
            radius = s
    else:
        radius, best_score = s, 0
    rmax = max(dh[-1:].tolist() + dm[-1:].tolist()) if len(d) else s
    radii = np.linspace(s, max(rmax, s), samples)
    fa = np.searchsorted(dh, radii, side="right").astype(np.int64)
    fb = np.searchsorted(dm, radii, side="right").astype(np.int64)
    return RadiusCurve(radii, fa, fb, radius, float(hit_radius), best_score)
