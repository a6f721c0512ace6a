"""What is left flat: the patches of faces that no plane Hough peak explains but that lie within the
budget of their mean plane (the plane detector's ``rest`` under the objective ``coverage``), and
the mean normal direction of faces about a direction."""

from __future__ import annotations

import numpy as np

from houghcore.detectors.directions import fold
from houghcore.kinds import Plane
from houghcore.typed import Bool, Float, Int
from houghcore.vote.normals import FaceFrames


def mean_direction(frames: FaceFrames, faces: Int, d0: Float, radius: float) -> Float | None:
    """Area-weighted mean of the normals (or their opposites) within ``radius`` of ``+-d0``."""
    near = faces[np.abs(frames.normals[faces] @ d0) >= np.cos(radius)]
    if len(near) == 0:
        return None
    folded = frames.normals[near] * np.sign(frames.normals[near] @ d0)[:, None]
    n = (folded * frames.areas[near, None]).sum(axis=0)
    norm = np.linalg.norm(n)
    return fold(n / norm) if norm > 0 else None


def flat_patches(
    frames: FaceFrames, adjacency, free: Bool, *, max_turn: float = 5.0, min_faces: int = 2
) -> list[Plane]:
    """Planes of the flat patches among the ``free`` faces, largest area first.

    A flat patch is a connected set of faces (across shared edges, ``adjacency`` of
    :func:`houghcore.detectors.regions.face_adjacency`) whose neighbours' normals turn by at most
    ``max_turn`` degrees: a wall of a machined part, two triangles or two hundred. Each
    becomes a :class:`Plane` through its area-weighted centroid with its area-weighted
    normal; the engine then trims and grows it to the error budget, within the spread of its
    faces' normals (:class:`houghcore.detectors.plane.Agreement`: the walls of a CAD part leave
    the first facet rows of their fillets to the fillets). These are the planes
    too small for a peak of the direction Hough (a pocket's short walls), proposed when
    the objective is coverage (:data:`houghcore.parameters.OBJECTIVES`).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = len(free)
    rows = np.repeat(np.arange(m), np.diff(adjacency.indptr))
    cols = adjacency.indices
    n = frames.normals
    keep = (
        free[rows]
        & free[cols]
        & frames.valid[rows]
        & frames.valid[cols]
        & (np.einsum("ij,ij->i", n[rows], n[cols]) >= np.cos(np.radians(max_turn)))
    )
    graph = coo_matrix((np.ones(int(keep.sum())), (rows[keep], cols[keep])), shape=(m, m))
    _, label = connected_components(graph, directed=False)
    idx = np.flatnonzero(free & frames.valid)
    if not len(idx):
        return []
    lab = label[idx]
    counts = np.bincount(lab, minlength=label.max() + 1)
    idx, lab = idx[counts[lab] >= min_faces], lab[counts[lab] >= min_faces]
    if not len(idx):
        return []
    order = np.argsort(lab, kind="stable")
    idx, lab = idx[order], lab[order]
    cuts = np.flatnonzero(np.diff(lab)) + 1
    out = []
    for part in np.split(idx, cuts):
        w = frames.areas[part]
        normal = (n[part] * w[:, None]).sum(axis=0)
        if not np.linalg.norm(normal) > 0:
            continue
        normal = normal / np.linalg.norm(normal)
        centre = (frames.centroids[part] * w[:, None]).sum(axis=0) / max(w.sum(), 1e-300)
        out.append(
            (
                float(w.sum()),
                Plane(
                    normal,
                    float(normal @ centre),
                    faces=np.sort(part),
                    info={"seed": "flat patch", "seed_faces": int(len(part))},
                ),
            )
        )
    out.sort(key=lambda t: -t[0])
    return [p for _, p in out]
