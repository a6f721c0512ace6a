"""A finder on the faces still in the mesh: the sub-mesh of the active faces when they are few
(:func:`on_active`), which the cylinder's, plane's, cone's and torus's detectors of
:mod:`houghcore.detectors.registry` run their finders on."""

from __future__ import annotations

import numpy as np

#: A finder runs on the sub-mesh of the faces still in the mesh when they are fewer than this
#: fraction of it (:func:`on_active`).
COMPACT = 0.75


def on_active(find, ctx, active, frames=None) -> list:
    """The primitives ``find(vertices, faces, frames, active=...)`` returns, run on the
    sub-mesh of the ``active`` faces (their vertices, ascending, and their frames) when they
    are fewer than :data:`COMPACT` of the mesh, their faces numbered in the mesh again.

    The finders read only the active faces (they vote, are fitted and assigned; the local
    frame is their bounding box), in ascending order: on the sub-mesh they see the same
    numbers in the same order and find the same primitives, without the passes over the
    whole mesh each fit and assignment makes (a part's last few hundred faces cost as much
    as its first hundred thousand).

    ``frames`` are the face frames the finder reads (default the mesh's, ``ctx.frames``).
    """
    from houghcore.detectors._common.assign import compact_faces
    from houghcore.model.frames import frozen_faces
    from houghcore.vote.normals import FaceFrames

    active = np.array(active, bool)
    k = int(active.sum())
    fr = ctx.frames if frames is None else frames
    if k == 0 or k >= COMPACT * len(active):
        return find(ctx.vertices, ctx.faces, fr, active=active)
    idx = np.flatnonzero(active)
    used, ff = compact_faces(ctx.faces[idx], len(ctx.vertices))
    sub = FaceFrames(fr.centroids[idx], fr.normals[idx], fr.areas[idx], fr.valid[idx])
    out = find(ctx.vertices[used], ff, sub, active=np.ones(len(idx), bool))
    for prim in out:
        object.__setattr__(prim, "faces", frozen_faces(idx[np.asarray(prim.faces, np.int64)]))
    return out


__all__ = ["COMPACT", "on_active"]
