"""Compiled kernels of the face patches the plane and cylinder steps share, each replacing a numpy
loop that was all interpreter overhead (the cylinder's own are :mod:`houghcore.detectors.cylinder._kernels`).

- :func:`patch_labels`: connected components of faces sharing a vertex, labelled in the order
  of each component's first face, as :func:`scipy.sparse.csgraph.connected_components` labels
  the face-vertex graph (:func:`houghcore.detectors._common.assign.connected_patches`).
- :func:`follow_patch`: one assignment of the plane refit (``houghcore.detectors.plane._refine_plane``):
  the faces on the plane, their patches and the one holding most of the current faces, with
  :func:`houghcore.detectors.plane.assign_plane_faces`' tests and order (exact: only comparisons
  and counts).
- :func:`touching_faces`: the plane patch grown by the faces touching it whose centroid and
  normal pass (the end of ``_refine_plane``; exact).

Notes
-----
Inputs are small (a band of faces, a seed's vertices): the kernels run on the calling thread.
``fastmath=False`` keeps LLVM from fusing or reordering the floating-point operations.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from houghcore._kernel_args import readonly
from houghcore.typed import Faces, Float, Int


@njit(cache=True)
def find_root(parent, v):
    """The root of ``v`` in the union-find forest ``parent``, the path to it compressed."""
    r = v
    while parent[r] != r:
        r = parent[r]
    while parent[v] != r:
        parent[v], v = r, parent[v]
    return r


@njit(cache=True)
def union_faces(faces, idx, n_vertices):
    """The union-find forest of the vertices, each face of ``idx`` joining its three (of two
    roots, the smaller stays the root)."""
    parent = np.arange(n_vertices)
    for f in idx:
        a = find_root(parent, faces[f, 0])
        for k in (1, 2):
            b = find_root(parent, faces[f, k])
            if a != b:
                if b < a:
                    a, b = b, a
                parent[b] = a
    return parent


@njit(cache=True)
def _patch_labels_kernel(faces, n_vertices):
    parent = union_faces(faces, np.arange(faces.shape[0]), n_vertices)
    label_of_root = np.full(n_vertices, -1, np.int64)
    labels = np.empty(faces.shape[0], np.int64)
    count = 0
    for f in range(faces.shape[0]):
        root = find_root(parent, faces[f, 0])
        if label_of_root[root] < 0:
            label_of_root[root] = count
            count += 1
        labels[f] = label_of_root[root]
    return labels


def patch_labels(faces: Faces, n_vertices: int) -> Int:
    """Connected-component label of each face (faces sharing a vertex are connected),
    numbered in the order of each component's first face."""
    return _patch_labels_kernel(np.ascontiguousarray(faces, np.int64), int(n_vertices))


@njit(cache=True)
def _follow_patch_kernel(res, faces, valid, cos, tol, cmin, allowed, current, min_faces):
    n_vertices = res.shape[0]
    on = np.zeros(faces.shape[0], np.bool_)
    count = 0
    for i in range(faces.shape[0]):
        if not allowed[i]:
            continue
        if not (abs(res[faces[i, 0]]) <= tol and abs(res[faces[i, 1]]) <= tol and abs(res[faces[i, 2]]) <= tol):
            continue
        if valid[i] and not cos[i] >= cmin:
            continue
        on[i] = True
        count += 1
    idx = np.flatnonzero(on)
    if count == 0:
        return idx
    parent = union_faces(faces, idx, n_vertices)
    label_of_root = np.full(n_vertices, -1, np.int64)
    labels = np.empty(count, np.int64)
    n_labels = 0
    for j in range(count):
        root = find_root(parent, faces[idx[j], 0])
        if label_of_root[root] < 0:
            label_of_root[root] = n_labels
            n_labels += 1
        labels[j] = label_of_root[root]
    size = np.zeros(n_labels, np.int64)
    overlap = np.zeros(n_labels, np.int64)
    for j in range(count):
        size[labels[j]] += 1
        if current[idx[j]]:
            overlap[labels[j]] += 1
    best = -1  # most overlap, then largest, then first labelled
    for k in range(n_labels):
        if size[k] < min_faces:
            continue
        if best < 0 or overlap[k] > overlap[best] or (overlap[k] == overlap[best] and size[k] > size[best]):
            best = k
    if best < 0:
        return idx[:0]
    return idx[labels == best]


def follow_patch(
    vertex_residual: Float,
    faces: Faces,
    valid,
    cosines: Float,
    *,
    tolerance: float,
    cmin: float,
    allowed,
    current,
    min_faces: int,
) -> Int:
    """The patch of :func:`houghcore.detectors.plane.assign_plane_faces` (same tests, ``cmin`` the cosine
    of the angle) holding most faces of the mask ``current``, ties to the earlier patch in its
    order (largest first); empty when no patch has ``min_faces``."""
    c = readonly
    return _follow_patch_kernel(
        c(vertex_residual, np.float64),
        c(faces, np.int64),
        c(valid, np.bool_),
        c(cosines, np.float64),
        float(tolerance),
        float(cmin),
        c(allowed, np.bool_),
        c(current, np.bool_),
        int(min_faces),
    )


@njit(cache=True)
def _touching_faces_kernel(faces, assigned, n_vertices, alive, valid, dist, cos, tol, cmin):
    touch = np.zeros(n_vertices, np.bool_)
    for f in assigned:
        touch[faces[f, 0]] = touch[faces[f, 1]] = touch[faces[f, 2]] = True
    near = np.zeros(faces.shape[0], np.bool_)
    for i in range(faces.shape[0]):
        near[i] = (
            alive[i]
            and (touch[faces[i, 0]] or touch[faces[i, 1]] or touch[faces[i, 2]])
            and dist[i] <= tol
            and valid[i]
            and cos[i] >= cmin
        )
    for f in assigned:
        near[f] = True
    return np.flatnonzero(near)


def touching_faces(
    faces: Faces,
    assigned: Int,
    n_vertices: int,
    alive,
    valid,
    centroid_distance: Float,
    cosines: Float,
    *,
    tolerance: float,
    cmin: float,
) -> Int:
    """``assigned`` and the faces sharing a vertex with it that are ``alive`` and ``valid``,
    with ``centroid_distance <= tolerance`` and ``cosines >= cmin``, ascending."""
    c = readonly
    return _touching_faces_kernel(
        c(faces, np.int64),
        c(assigned, np.int64),
        int(n_vertices),
        c(alive, np.bool_),
        c(valid, np.bool_),
        c(centroid_distance, np.float64),
        c(cosines, np.float64),
        float(tolerance),
        float(cmin),
    )


__all__ = ["follow_patch", "patch_labels", "touching_faces"]
