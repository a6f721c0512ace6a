"""Array helpers of the primitives: frozen (read-only, checked) arrays and face lists, orthonormal
bases across a normal, axial coordinates, and the faces between rings of vertices."""

from __future__ import annotations

import numpy as np

from houghcore.typed import Float, Int


# --------------------------------------------------------------------------- cylinder
def frozen(a, shape, what: str) -> Float:
    x = np.array(a, dtype=np.float64).reshape(shape)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{what} must be finite, got {x}")
    x.setflags(write=False)
    return x


def frozen_faces(faces) -> Int:
    """``faces`` as a read-only, ascending, duplicate-free int64 array (no copy or sort when it
    already is one: face lists of a million come straight from ``np.flatnonzero``)."""
    f = np.asarray(faces, dtype=np.int64).reshape(-1)
    if len(f) > 1 and not bool(np.all(f[1:] > f[:-1])):
        f = np.unique(f)
    elif f.flags.writeable:
        f = f.copy()
    f.setflags(write=False)
    return f


def plane_basis(normal) -> tuple[Float, Float]:
    """Two unit vectors ``u, v`` with ``(u, v, normal)`` right-handed and orthonormal.

    Deterministic: ``u`` is ``normal x e`` normalised, for the coordinate axis ``e`` least
    aligned with ``normal``.
    """
    n = np.asarray(normal, dtype=np.float64)
    e = np.zeros(3)
    e[int(np.argmin(np.abs(n)))] = 1.0
    u = cross3(n, e)
    u /= np.linalg.norm(u)
    return u, cross3(n, u)


def cross3(a, b):
    """``np.cross`` of two 3-vectors (the same products and differences, without its
    broadcasting machinery: plane_basis runs in the detectors' inner loops)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


# --------------------------------------------------------------------------- cone, torus
def unit_axis(a, what: str) -> Float:
    a = np.array(a, dtype=np.float64).reshape(3)
    na = float(np.linalg.norm(a))
    if not (np.isfinite(na) and na > 0):
        raise ValueError(f"{what} needs a non-zero finite axis, got {a}")
    return frozen(a / na, 3, what + "'s axis")


def axial(points, origin: Float, axis: Float) -> tuple[Float, Float]:
    """Height along ``axis`` from ``origin`` and distance from the axis of each point."""
    p = np.asarray(points, dtype=np.float64) - origin
    t = p @ axis
    return t, np.linalg.norm(p - t[..., None] * axis, axis=-1)


def ring_mesh(rings: Float, sections: int, closed_rows: bool = False) -> Int:
    """Faces between consecutive rows of ``sections`` vertices (``rings`` rows; the last row
    joins the first when ``closed_rows``)."""
    n = len(rings)
    i = np.arange(n if closed_rows else n - 1)[:, None]
    j = np.arange(sections)[None, :]
    a, b = i * sections + j, i * sections + (j + 1) % sections
    c, d = ((i + 1) % n) * sections + (j + 1) % sections, ((i + 1) % n) * sections + j
    return np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]).astype(
        np.int64
    )
