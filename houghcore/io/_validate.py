"""Validation of a mesh's arrays: real coordinates, integer indices in range, per-corner attributes;
each refusal a one-line :class:`houghcore.io.errors.MeshError` naming the file."""

from __future__ import annotations

import numpy as np

from houghcore.io.errors import MAX_COORDINATE, MeshError
from houghcore.typed import Faces, Points


def real_array(values, name: str) -> np.ndarray:
    """float64 copy of ``values``; complex, dates and times are refused (a cast would drop the
    imaginary part or the unit), and a value too large for float64 becomes inf (reported later)."""
    a = np.asarray(values)
    if a.dtype.kind in "cmMV":
        raise ValueError(f"{name} must be real numbers, got dtype {a.dtype}")
    with np.errstate(over="ignore", invalid="ignore"):
        return np.array(a, dtype=np.float64)


def index_array(values, name: str) -> np.ndarray:
    """int64 copy of index array ``values``: integers, or floats holding whole numbers."""
    a = np.asarray(values)
    if not a.size:
        return np.zeros(a.shape, np.int64)
    if a.dtype.kind == "f":
        with np.errstate(all="ignore"):
            f = a.astype(np.float64)
            whole = bool(np.isfinite(f).all() and np.abs(f).max() < 2**63 and np.array_equal(f, np.round(f)))
        if not whole:
            raise ValueError(f"{name} must be integers")
    elif a.dtype.kind not in "iub":
        raise ValueError(f"{name} must be integers")
    if a.dtype.kind == "u" and a.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name} must be integers in int64 range, got {a.max()}")
    return np.array(a, dtype=np.int64)


def validated_arrays(vertices, faces, path) -> tuple[Points, Faces]:
    try:
        v = real_array(vertices, "vertices")
        f = index_array(faces, "face indices")
    except (TypeError, ValueError, OverflowError) as exc:
        raise MeshError(path, f"vertices and faces must be numeric arrays ({exc})") from exc
    if v.size == 0:
        v = v.reshape(0, 3)
    if f.size == 0:
        f = f.reshape(0, 3)
    if v.ndim != 2 or v.shape[1] != 3:
        raise MeshError(path, f"vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise MeshError(path, f"faces must have shape (m, 3), got {f.shape}")
    bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if len(bad):
        raise MeshError(path, f"vertex {bad[0]} has a non-finite coordinate {tuple(v[bad[0]].tolist())}")
    bad = np.flatnonzero((np.abs(v) > MAX_COORDINATE).any(axis=1))
    if len(bad):
        raise MeshError(
            path,
            f"vertex {bad[0]} has a coordinate too large to compute with "
            f"{tuple(v[bad[0]].tolist())}; at most {MAX_COORDINATE:g} in magnitude",
        )
    if len(f):
        out = (f < 0) | (f >= len(v))
        if out.any():
            k = int(np.flatnonzero(out.any(axis=1))[0])
            raise MeshError(
                path, f"face {k} refers to vertex {f[k][out[k]][0]}, but there are {len(v)} vertices (0-based indices)"
            )
    v.setflags(write=False)
    f.setflags(write=False)
    return v, f


def validated_corners(values, index, n_faces: int, *, name: str, widths=(3,), path=None):
    """Read-only float64 ``values`` (t, k) and int64 per-corner ``index`` (n_faces, 3), or (None, None).

    ``index`` holds 0-based rows of ``values`` or ``-1`` (no value at that corner); ``name``
    (e.g. ``"texcoords"``) is used in the messages; ``k`` must be one of ``widths``. The values
    are carried, never computed with, so NaN and infinity (some exporters write ``vn nan nan
    nan`` for degenerate faces) are kept as they are.

    Raises
    ------
    MeshError
        Only one of the pair given, wrong shapes, indices out of range.
    """
    if values is None and index is None:
        return None, None
    if values is None or index is None:
        raise MeshError(path, f"{name} and face_{name} must be given together")
    try:
        v = real_array(values, name)
        i = np.asarray(index)
        if i.size and i.dtype.kind not in "iu":
            raise ValueError(f"face_{name} must be integers")
        i = index_array(i, f"face_{name}")
        i = i.reshape(-1, 3) if i.size == 0 else i
    except (TypeError, ValueError, OverflowError) as exc:
        raise MeshError(path, f"{name} and face_{name} must be numeric arrays ({exc})") from exc
    if v.size == 0:
        v = v.reshape(0, v.shape[-1] if v.ndim == 2 else widths[-1])
    if v.ndim != 2 or v.shape[1] not in widths:
        raise MeshError(path, f"{name} must have shape (t, {' or '.join(map(str, widths))}), got {v.shape}")
    if i.shape != (n_faces, 3):
        raise MeshError(path, f"face_{name} must have shape ({n_faces}, 3) like faces, got {i.shape}")
    out = (i < -1) | (i >= len(v))
    if out.any():
        k = int(np.flatnonzero(out.any(axis=1))[0])
        raise MeshError(
            path,
            f"face {k} refers to {name} row {i[k][out[k]][0]}, but there are {len(v)} (0-based indices, -1 for none)",
        )
    v.setflags(write=False)
    i.setflags(write=False)
    return v, i
