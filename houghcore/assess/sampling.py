"""Area-uniform samples of a triangle surface for the error measures, seeded: how many by default,
stratified over the pieces of a model (at least :data:`MIN_PRIMITIVE_SAMPLES` each)."""

from __future__ import annotations

import numpy as np

from houghcore.closest import as_mesh
from houghcore.model.patches import draw_samples, face_areas, sample_count
from houghcore.typed import Int, Points

#: Default samples per direction: ``clip(SAMPLES_PER_FACE * faces, MIN_SAMPLES, MAX_SAMPLES)``.
MIN_SAMPLES, MAX_SAMPLES, SAMPLES_PER_FACE = 20_000, 500_000, 4


#: Fewest samples a primitive's stratum gets (when the total allows).
MIN_PRIMITIVE_SAMPLES = 1_000


# -- sampling ---------------------------------------------------------------------------------
def default_samples(n_faces: int) -> int:
    """Samples per direction for a mesh of ``n_faces`` faces."""
    return int(min(MAX_SAMPLES, max(MIN_SAMPLES, SAMPLES_PER_FACE * int(n_faces))))


def surface_samples(vertices, faces, n: int, rng=None) -> tuple[Points, Int]:
    """Area-weighted uniform random points on a triangle mesh.

    Parameters
    ----------
    vertices : (v, 3) float
    faces : (m, 3) int
    n : int
        Number of points.
    rng : None, int or numpy.random.Generator
        Seed (``numpy.random.default_rng(rng)``); the same seed gives the same points.

    Returns
    -------
    points : (n, 3) float64
    face_index : (n,) int64
        The face each point lies on (zero-area faces are never chosen).

    Raises
    ------
    ValueError
        Bad shapes, ``n < 1``, or a surface of zero area.
    """
    v, f = as_mesh(vertices, faces)
    return draw_samples(v, f, face_areas(v, f), sample_count(n), np.random.default_rng(rng))


def allocate_samples(areas, n: int) -> list[int]:
    """Stratified sample counts: by area, at least ``MIN_PRIMITIVE_SAMPLES`` (0 for no area)."""
    areas = np.asarray(areas, float)
    total = areas.sum()
    if not total > 0:
        return [0] * len(areas)
    floor = min(MIN_PRIMITIVE_SAMPLES, n)
    return [int(max(floor, round(n * a / total))) if a > 0 else 0 for a in areas]


def sample_rng(rng):
    return int(rng) if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) else None


def samples_for(samples, n_faces: int) -> int:
    return default_samples(n_faces) if samples is None else sample_count(samples)
