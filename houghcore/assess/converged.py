"""Hausdorff distance to convergence: the sampled means of :mod:`houghcore.assess.error`, and each
maximum refined by branch and bound over the source triangles (a triangle's distances cannot
exceed its centroid's plus its radius), until no triangle can beat the best distance found by
more than :data:`CONVERGED_RTOL`.

Sampled maxima tend to the Hausdorff distance slowly: a decimation's largest error sits in
narrow spots that even millions of uniform samples can miss by several %."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from houghcore.assess.error import (
    ErrorReport,
    check_simplified,
    compare_pieces,
    hausdorff,
    model_pieces,
    piece_distance,
)
from houghcore.closest import as_mesh
from houghcore.model.patches import sample_count

#: :func:`converged_compare`: the certified gap of the Hausdorff distance, relative ...
CONVERGED_RTOL = 0.01


#: ... and absolute, in diagonals (a model equal to the original, whose Hausdorff is 0).
CONVERGED_ATOL = 1e-6


#: Most distance evaluations of the refinement per source surface (the original, the other mesh,
#: each primitive's patch); past it the result is still a lower bound, just not certified.
CONVERGED_MAX_SAMPLES = 1_000_000


def _peak(
    piece, lower: float, rtol: float, atol: float, budget: int, below: float = -math.inf, above: float = math.inf
) -> tuple[float, float, int]:
    """``(lower, upper, evaluations)``: bounds of the largest distance over a piece, by
    branch and bound on its triangles (midpoint subdivision). A triangle whose bound is at
    most ``below`` is not split (all that is asked is whether the peak is past it); once a
    distance past ``above`` is found the search stops, ``upper`` infinite."""
    dx = piece_distance(piece, piece.extra)[0]
    if np.isfinite(dx).any():
        lower = max(lower, float(np.nanmax(dx)))
    live, used, upper = piece.v[piece.f], len(dx), -math.inf
    while len(live):
        if lower > above:
            return lower, math.inf, used
        c = live.mean(axis=1)
        d = piece_distance(piece, c)[0]
        corners = piece.position(live.reshape(-1, 3)).reshape(-1, 3, 3)
        e = corners - piece.position(c)[:, None]  # the largest corner gap: np.linalg.norm's
        radius = np.sqrt(np.add.reduce(e * e, axis=2).max(axis=1))  # sum, one root (monotone)
        ok = np.isfinite(d) & np.isfinite(radius)
        used += len(c)
        if ok.any():
            lower = max(lower, float(d[ok].max()))
        bound = d + radius  # distance is 1-Lipschitz on the model side
        split = ok & (bound > max(lower * (1 + rtol), lower + atol, below))
        if (ok & ~split).any():
            upper = max(upper, float(bound[ok & ~split].max()))
        live = live[split]
        if used + 4 * len(live) > budget:
            if len(live):
                upper = max(upper, float(bound[split].max()))
            break
        m = (live + np.roll(live, -1, axis=1)) / 2  # midpoints of edges 01, 12, 20
        live = np.concatenate(
            [
                np.stack([live[:, 0], m[:, 0], m[:, 2]], 1),
                np.stack([m[:, 0], live[:, 1], m[:, 1]], 1),
                np.stack([m[:, 2], m[:, 1], live[:, 2]], 1),
                m,
            ]
        )
    if lower > above:
        return lower, math.inf, used
    return lower, max(lower, upper), used


def _converged(report: ErrorReport, pieces, rtol: float, atol: float, budget: int) -> ErrorReport:
    if not (rtol > 0 and atol >= 0):
        raise ValueError(f"rtol must be positive and atol not negative, got {rtol!r}, {atol!r}")
    budget = sample_count(budget)
    sides = []
    for side, group in zip((report.original_to_model, report.model_to_original), pieces):
        lower = side.max if math.isfinite(side.max) else -math.inf
        for piece in group:
            lower = _peak(piece, lower, rtol, atol * report.diagonal, budget)[0]
        sides.append(replace(side, max=lower) if math.isfinite(lower) else side)
    return replace(report, original_to_model=sides[0], model_to_original=sides[1])


def converged_compare(
    original,
    vertices,
    faces,
    *,
    primitives=(),
    rng=0,
    rtol: float = CONVERGED_RTOL,
    atol: float = CONVERGED_ATOL,
    max_samples: int = CONVERGED_MAX_SAMPLES,
) -> ErrorReport:
    """:func:`compare_meshes` with its Hausdorff distance measured to convergence.

    The means and RMS are those of :func:`compare_meshes` at its default samples; each
    one-sided maximum is refined by branch and bound over the source triangles: a triangle
    whose image has centroid distance ``d`` and radius ``R`` cannot hold a distance above
    ``d + R`` (distance to a surface is 1-Lipschitz), so it is split in four while that bound
    exceeds the largest distance found so far by more than ``rtol`` of it (or ``atol``
    diagonals). Every evaluated distance is exact, so the result is a lower bound of the true
    Hausdorff distance and, unless ``max_samples`` evaluations per source run out, within
    ``rtol`` of it (for a primitive's patch the radius is that of its projected corners, close
    to the bound for triangles small against the primitive's curvature).

    Parameters
    ----------
    original, vertices, faces, primitives, rng
        As in :func:`compare_meshes`.
    rtol, atol : float
        Relative and absolute (in diagonals) gap at which a triangle stops being split.
    max_samples : int
        Most distance evaluations per source surface.
    """
    pieces = model_pieces(original, vertices, faces, primitives)
    return _converged(compare_pieces(original, pieces, None, rng), pieces, rtol, atol, max_samples)


def hausdorff_bounds(
    original,
    vertices,
    faces,
    *,
    below: float = 0.0,
    above: float = math.inf,
    rtol: float = CONVERGED_RTOL,
    atol: float = CONVERGED_ATOL,
    max_samples: int = CONVERGED_MAX_SAMPLES,
) -> tuple[float, float]:
    """``(lower, upper)``: bounds of the two-sided Hausdorff distance (mesh units) of the mesh
    ``vertices, faces`` to ``original``, told only as exactly as a decision needs.

    The branch and bound of :func:`converged_compare` (no sampled means), where a triangle
    whose bound is at most ``below`` is not split further and the search stops at the first
    distance past ``above``. So ``upper <= max(below, (1 + rtol) lower)`` unless
    ``max_samples`` ran out (``upper`` is then still a bound: a triangle's centroid distance
    plus its radius), and ``upper`` is infinite once ``lower > above``. With the defaults it
    is :func:`converged_compare`'s Hausdorff distance and its certified upper bound.
    """
    pieces = model_pieces(original, vertices, faces, ())
    budget = sample_count(max_samples)
    atol = atol * float(original.diagonal)
    lower, upper = -math.inf, -math.inf
    for group in pieces:
        for piece in group:
            lower, up, _ = _peak(piece, lower, rtol, atol, budget, below, above)
            upper = max(upper, up)
            if math.isinf(upper):
                return lower, math.inf
    return lower, max(lower, upper)


def converged_hausdorff(
    original,
    simplified,
    *,
    rng=0,
    rtol: float = CONVERGED_RTOL,
    atol: float = CONVERGED_ATOL,
    max_samples: int = CONVERGED_MAX_SAMPLES,
) -> ErrorReport:
    """:func:`hausdorff` (``region="faces"``) with its Hausdorff distance measured to
    convergence as in :func:`converged_compare`; the kept faces, at distance 0 both ways,
    are not refined."""
    report = hausdorff(original, simplified, rng=rng)
    kept = check_simplified(*as_mesh(original.vertices, original.faces), simplified)
    pieces = (
        model_pieces(original, simplified.vertices, simplified.faces, simplified.primitives, kept=kept)
        if len(simplified.faces) or len(simplified.primitives)
        else ([], [])
    )
    return _converged(report, pieces, rtol, atol, max_samples)
