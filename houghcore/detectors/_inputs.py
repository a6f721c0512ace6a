"""The boundary the plane and cylinder detectors share: validation of the mesh, the mask of
active faces and the options dataclasses, and the local frame the detectors work in.

Notes
-----
Local coordinates are ``(x - origin) / scale`` with ``origin`` the centre and ``scale`` the
diagonal of the bounding box of the active faces' vertices (:func:`local_frame`), so the
detectors' defaults hold in any unit and far from the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.detectors._common.assign import used_vertices
from houghcore.typed import Bool, Faces, Float, Points
from houghcore.vote.normals import FaceFrames


def local_frame(vertices: Points, faces: Faces, alive: Bool) -> tuple[Float, float]:
    """``(origin, scale)``: the centre and diagonal of the bounding box of the live faces'
    vertices (all vertices when none is live); local coordinates are ``(x - origin) / scale``."""
    used = used_vertices(faces, np.flatnonzero(alive), len(vertices)) if alive.any() else np.arange(len(vertices))
    p = vertices[used]
    lo, hi = p.min(axis=0), p.max(axis=0)
    scale = float(np.linalg.norm(hi - lo))
    return 0.5 * (lo + hi), (scale if scale > 0 else 1.0)


def check_inputs(vertices, faces, frames: FaceFrames, active) -> tuple[Points, Faces, Bool]:
    """Validate the public inputs of the detectors; return float vertices, int faces, alive mask."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise ValueError(f"vertices must be a finite (n, 3) array, got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or (len(f) and (f.min() < 0 or f.max() >= len(v))):
        raise ValueError(f"faces must be an (m, 3) array of indices into {len(v)} vertices")
    if len(frames.centroids) != len(f):
        raise ValueError(f"frames describe {len(frames.centroids)} faces, the mesh has {len(f)}")
    alive = np.ones(len(f), bool) if active is None else np.asarray(active, bool).copy()
    if alive.shape != (len(f),):
        raise ValueError(f"active must be a boolean mask of {len(f)} faces, got shape {alive.shape}")
    return v, f.astype(np.int64, copy=False), alive


@dataclass(frozen=True)
class LocalInputs:
    """A detector's checked inputs in its local frame.

    Attributes
    ----------
    vertices : (n, 3) float64
        The mesh's vertices in local coordinates.
    faces : (m, 3) int64
    frames : FaceFrames
        The faces' centroids and areas in local coordinates (normals unchanged).
    alive : (m,) bool
        The faces the detector may take: a copy, which it clears as it takes them.
    origin : (3,) float64
    scale : float
        ``x = local * scale + origin`` maps a local point back to the world.
    """

    vertices: Points
    faces: Faces
    frames: FaceFrames
    alive: Bool
    origin: Float
    scale: float


def local_inputs(vertices, faces, frames: FaceFrames, active) -> LocalInputs:
    """:func:`check_inputs`, then everything in the :func:`local_frame` of the live faces."""
    v, f, alive = check_inputs(vertices, faces, frames, active)
    origin, scale = local_frame(v, f, alive)
    local = FaceFrames((frames.centroids - origin) / scale, frames.normals, frames.areas / scale**2, frames.valid)
    return LocalInputs((v - origin) / scale, f, local, alive, origin, scale)


def check_options(options) -> None:
    """Options dataclasses: every field a finite number, positive (``min_*`` fields may be 0),
    counts whole, ``min_angle <= max_angle``; ``ValueError`` naming the field otherwise."""
    from dataclasses import fields

    for f in fields(options):
        value = getattr(options, f.name)
        low_ok = f.name.startswith("min_") and f.type not in ("int", int)
        if not (isinstance(value, (int, float)) and np.isfinite(value) and (value > 0 or (low_ok and value == 0))):
            raise ValueError(f"{type(options).__name__}.{f.name} must be a finite positive number, got {value!r}")
        if f.type in ("int", int) and value != int(value):
            raise ValueError(f"{type(options).__name__}.{f.name} must be a whole number, got {value!r}")
    if options.min_angle > options.max_angle:
        raise ValueError(f"min_angle {options.min_angle} exceeds max_angle {options.max_angle}")
