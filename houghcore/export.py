"""Write results: the simplified OBJ with one comment line per primitive, the JSON provenance
sidecar, a tessellated preview. Every write is atomic (temporary file, fsync, rename), so a
crash or an error never leaves a half-written or clobbered output.

Notes
-----
The OBJ layout is ``# header`` lines, ``v x y z`` lines in the given printf number format,
one ``#sphere cx cy cz r`` line per primitive, then ``f a b c`` lines with 1-based indices.
The primitive lines are comments, so any OBJ reader loads the remaining mesh unchanged.
"""
from __future__ import annotations

import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from .primitives import Sphere, parse_primitive_line

#: Preview formats :func:`write_preview` writes (trimesh picks the writer by extension).
PREVIEW_FORMATS = (".glb", ".ply", ".obj", ".stl")
#: Preview colours, RGBA: the kept mesh and the tessellated primitives.
MESH_COLOR = (190, 190, 190, 255)
PRIMITIVE_COLOR = (230, 120, 40, 255)

_UMASK = None


def _new_file_mode() -> int:
    global _UMASK
    if _UMASK is None:  # read once; os.umask can only be read by setting it
        _UMASK = os.umask(0o022)
        os.umask(_UMASK)
    return 0o666 & ~_UMASK


def atomic_write_bytes(path, data: bytes) -> int:
    """Write ``data`` to ``path`` atomically; return the number of bytes written.

    The bytes go to a temporary file in the same directory, are fsynced, and the file is
    renamed over ``path`` (``os.replace``). On any error the temporary file is removed and
    an existing ``path`` is left untouched. A replaced file keeps its permission bits.

    Raises
    ------
    FileNotFoundError
        The parent directory does not exist.
    IsADirectoryError
        ``path`` is a directory.
    """
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        raise FileNotFoundError(f"cannot write {path}: the directory {parent} does not exist")
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {path}: it is a directory")
    mode = path.stat().st_mode & 0o7777 if path.exists() else _new_file_mode()
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:  # make the rename itself durable; not possible everywhere
        dfd = os.open(parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass
    return len(data)


def atomic_write_text(path, text: str, *, encoding: str = "utf-8") -> int:
    """:func:`atomic_write_bytes` of ``text`` encoded (newlines are written as given)."""
    return atomic_write_bytes(path, text.encode(encoding))


def atomic_write_npy(path, array) -> int:
    """Save ``array`` in ``.npy`` format to exactly ``path``, atomically."""
    buf = io.BytesIO()
    np.save(buf, np.asarray(array), allow_pickle=False)
    return atomic_write_bytes(path, buf.getvalue())


def _check_number_format(number_format: str) -> None:
    try:
        ok = isinstance(number_format % 1.5, str) and "\n" not in number_format % 1.5
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"number_format must be a printf format for one number, e.g. '%.6f', got {number_format!r}")


def obj_text(vertices, faces, *, primitives=(), number_format: str = "%.6f", header_lines=()) -> str:
    """The OBJ text of a triangle mesh plus primitive comment lines.

    Parameters
    ----------
    vertices : (n, 3) float
    faces : (m, 3) int
        0-based indices into ``vertices``; written 1-based.
    primitives : sequence of Sphere
        Each written as its ``obj_line(number_format)`` comment, between the ``v`` and
        ``f`` lines.
    number_format : str
        printf format of one coordinate, e.g. the source's (``Mesh.number_format``).
    header_lines : sequence of str
        Comment lines at the top (``"# "`` is prepended unless a line starts with ``#``).

    Returns
    -------
    str
        Ends with a newline; vectorised, about a second per million faces.

    Raises
    ------
    ValueError
        Bad shapes, non-finite coordinates, indices out of range, or a bad number format.
    """
    v = np.asarray(vertices, dtype=np.float64) if np.size(vertices) else np.zeros((0, 3))
    f = np.asarray(faces, dtype=np.int64) if np.size(faces) else np.zeros((0, 3), np.int64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices must have shape (n, 3), got {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces must have shape (m, 3), got {f.shape}")
    if not np.isfinite(v).all():
        raise ValueError(f"vertex {int(np.flatnonzero(~np.isfinite(v).all(axis=1))[0])} has a non-finite coordinate")
    if len(f) and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"face indices must lie in 0..{len(v) - 1}, got {f.min()}..{f.max()}")
    _check_number_format(number_format)
    head = [h if h.startswith("#") else "# " + h for h in (" ".join(str(x).splitlines()) for x in header_lines)]
    prims = [p.obj_line(number_format) for p in primitives]
    vtext = (f"v {number_format} {number_format} {number_format}\n" * len(v)) % tuple(v.ravel().tolist())
    ftext = ("f %d %d %d\n" * len(f)) % tuple((f + 1).ravel().tolist())
    return "".join(line + "\n" for line in head) + vtext + "".join(p + "\n" for p in prims) + ftext


def write_obj(path, vertices, faces, *, primitives=(), number_format: str = "%.6f", header_lines=()) -> int:
    """Write :func:`obj_text` to ``path`` atomically; return the file size in bytes."""
    text = obj_text(vertices, faces, primitives=primitives, number_format=number_format, header_lines=header_lines)
    return atomic_write_bytes(path, text.encode("utf-8"))


def read_obj_primitives(path) -> list[Sphere]:
    """The primitives stored as ``#sphere ...`` comment lines in an OBJ, in file order.

    Raises
    ------
    OSError
        The file cannot be read.
    """
    text = Path(path).read_bytes().decode("utf-8", errors="replace")
    found = (parse_primitive_line(line) for line in text.splitlines() if line.lstrip().startswith("#sphere"))
    return [p for p in found if p is not None]


def sidecar_path(obj_path) -> Path:
    """``OUT.obj`` -> ``OUT.primitives.json`` (the sidecar beside the simplified OBJ)."""
    p = Path(obj_path)
    return p.with_name((p.stem if p.suffix else p.name) + ".primitives.json")


def _jsonable(x):
    """Plain JSON values: numpy scalars and arrays unwrapped, paths as strings, NaN/inf -> None."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in (x.tolist() if isinstance(x, np.ndarray) else x)]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if x is None or isinstance(x, (bool, int, str)):
        return x
    if isinstance(x, os.PathLike):
        return os.fspath(x)
    raise TypeError(f"cannot write a {type(x).__name__} to the sidecar JSON: {x!r}")


def sidecar_text(*, source, parameters: dict, primitives) -> str:
    """The sidecar JSON text: source, parameters (indented), one primitive per line."""
    params = json.dumps(_jsonable(dict(parameters)), indent=2, allow_nan=False).replace("\n", "\n  ")
    prims = ",\n".join("    " + json.dumps(_jsonable(p.as_dict()), allow_nan=False) for p in primitives)
    return (f'{{\n  "source": {json.dumps(_jsonable(source))},\n  "parameters": {params},\n'
            f'  "primitives": [' + (f"\n{prims}\n  " if prims else "") + "]\n}\n")


def write_sidecar(path, *, source, parameters: dict, primitives) -> None:
    """Write the provenance JSON ``{"source", "parameters", "primitives"}`` atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Usually ``sidecar_path(out_obj)``.
    source : str or os.PathLike
        The input mesh.
    parameters : dict
        The detection parameters; numpy values become plain numbers.
    primitives : sequence of Sphere
        Written with ``as_dict()`` (centre, radius, replaced input faces, provenance).

    Notes
    -----
    Non-finite floats (JSON has none) are written as ``null``.
    """
    atomic_write_text(path, sidecar_text(source=source, parameters=parameters, primitives=primitives))


def write_preview(path, vertices, faces, primitives, *, subdivisions: int = 3) -> int:
    """Write the kept mesh plus every primitive tessellated, as one coloured mesh.

    The format follows the extension (one of :data:`PREVIEW_FORMATS`); vertices are grey,
    primitives orange (colours are dropped by STL). The faces are the kept faces followed
    by each primitive's icosphere, in order. Returns the number of bytes written.
    """
    import trimesh

    ext = Path(path).suffix.lower()
    if ext not in PREVIEW_FORMATS:
        raise ValueError(f"preview format must be one of {', '.join(PREVIEW_FORMATS)}, got {ext or 'no extension'!r}")
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    vs, fs, cs, n = [v], [f], [np.tile(MESH_COLOR, (len(v), 1))], len(v)
    for p in primitives:
        pv, pf = p.tessellate(subdivisions)
        vs.append(pv)
        fs.append(pf + n)
        cs.append(np.tile(PRIMITIVE_COLOR, (len(pv), 1)))
        n += len(pv)
    if not sum(len(x) for x in fs):
        raise ValueError("nothing to preview: no faces and no primitives")
    mesh = trimesh.Trimesh(np.concatenate(vs), np.concatenate(fs),
                           vertex_colors=np.concatenate(cs).astype(np.uint8), process=False)
    data = mesh.export(file_type=ext[1:])
    return atomic_write_bytes(path, data.encode("utf-8") if isinstance(data, str) else data)


def ensure_not_input(out_path, input_path) -> None:
    """Raise ``ValueError`` if writing ``out_path`` would overwrite the input mesh.

    Both existing: ``os.path.samefile`` (catches symlinks and hard links); otherwise the
    resolved paths are compared.
    """
    try:
        same = os.path.samefile(out_path, input_path)
    except OSError:
        same = Path(out_path).resolve() == Path(input_path).resolve()
    if same:
        raise ValueError(f"refusing to overwrite the input mesh {input_path}")


__all__ = ["PREVIEW_FORMATS", "atomic_write_bytes", "atomic_write_npy", "atomic_write_text",
           "ensure_not_input", "obj_text", "read_obj_primitives", "sidecar_path", "sidecar_text",
           "write_obj", "write_preview", "write_sidecar"]
