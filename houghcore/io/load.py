"""Load and validate triangle meshes; count vertices, edges and faces (the paper's Table I).

Vertex order, face order and counts are exactly those of the file: nothing is merged,
reordered or removed (degenerate and duplicate faces stay; an STL gives 3 vertices per
facet). Polygons with more than 3 corners become a fan ``(a, b, c), (a, c, d), ...`` whose
triangles take the polygon's place in the face order. Table I counts and writes a triangle
soup welded by position (:attr:`Mesh.soup_weld`, :data:`WELD_TOLERANCE`).

Notes
-----
The file formats are parsed in :mod:`houghcore.io.readers` (which says why not by trimesh)
and :mod:`houghcore.io.obj`; this module owns the :class:`Mesh` model, its validation,
the counts and the dispatch by file extension.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from houghcore.io._parse import FORMAT_SAMPLE, ParseError, detect_number_format
from houghcore.io._validate import validated_arrays, validated_corners
from houghcore.io.errors import MeshError
from houghcore.io.obj import read_obj
from houghcore.io.readers import READERS
from houghcore.typed import Faces, Float, Points

#: File extensions :func:`load_mesh` reads, mapped to their ``source_format``.
FORMATS = {".obj": "obj", ".ply": "ply", ".stl": "stl", ".off": "off", ".glb": "glb", ".gltf": "gltf"}


#: Table I welds a triangle soup's vertices closer than this fraction of the bounding-box
#: diagonal (:func:`weld_by_position`). CAD exporters write a shared corner as the same
#: float32, except for noise around zero (1e-17, -0.0): the six STL parts in
#: shared/models/cad have such noise up to 1.3e-15 of the diagonal and no two distinct corners
#: closer than 1.2e-5 of it. Exact equality leaves angle_block and octagonal_pocket unwelded
#: at those corners (398 V instead of 352).
WELD_TOLERANCE = 1e-9


_BOM = b"\xef\xbb\xbf"


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh as read from a file (arrays are read-only copies).

    Parameters
    ----------
    vertices : (n, 3) float64
    faces : (m, 3) int64
        0-based vertex indices, in file order.
    path : str or None
        Source file.
    file_bytes : int or None
        Size of the source file in bytes.
    triangulated : int
        Number of polygons with more than 3 corners that were split into triangles.
    number_format : str
        printf format that reproduces the source's coordinate style, e.g. ``"%.6f"``.
    source_format : str or None
        ``"obj"``, ``"ply"``, ``"stl"``, ``"off"``, ``"glb"`` or ``"gltf"``.
    texcoords : (t, k) float64 or None
        Texture coordinates (OBJ ``vt``, ``k`` = 1, 2 or 3 as in the file), in file order.
    face_texcoords : (m, 3) int64 or None
        0-based index into ``texcoords`` of each face corner, ``-1`` for a corner without one.
    file_normals : (q, 3) float64 or None
        Normals stored in the file (OBJ ``vn``), as written: not normalised, and not the
        face normals the detection computes.
    face_file_normals : (m, 3) int64 or None
        0-based index into ``file_normals`` of each face corner, ``-1`` for none.
    texcoord_format, normal_format : str
        printf formats reproducing the source's ``vt`` and ``vn`` numbers.
    header_lines : tuple of str
        The comment lines at the top of an OBJ file (``#`` included), before its first
        record; the simplified OBJ starts with them again.

    Notes
    -----
    The corner attributes come in pairs (values and per-corner indices), both ``None`` when
    the file has none; only OBJ files carry them.
    """

    vertices: Points
    faces: Faces
    path: str | None = None
    file_bytes: int | None = None
    triangulated: int = 0
    number_format: str = "%.6f"
    source_format: str | None = None
    texcoords: Float | None = None
    face_texcoords: Faces | None = None
    file_normals: Points | None = None
    face_file_normals: Faces | None = None
    texcoord_format: str = "%.6f"
    normal_format: str = "%.6f"
    header_lines: tuple = ()

    def __post_init__(self) -> None:
        v, f = validated_arrays(self.vertices, self.faces, self.path)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "header_lines", tuple(str(h) for h in (self.header_lines or ())))
        for name, widths in (("texcoords", (1, 2, 3)), ("file_normals", (3,))):
            values, index = validated_corners(
                getattr(self, name), getattr(self, "face_" + name), len(f), name=name, widths=widths, path=self.path
            )
            object.__setattr__(self, name, values)
            object.__setattr__(self, "face_" + name, index)

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    @cached_property
    def bounds(self) -> Float:
        """(2, 3) float64, read-only: min and max corner of the bounding box (zeros when
        empty). Computed once per mesh (the arrays of a Mesh are not changed in place)."""
        b = (
            np.zeros((2, 3))
            if not len(self.vertices)
            else np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])
        )
        b.setflags(write=False)
        return b

    @property
    def diagonal(self) -> float:
        """Length of the bounding-box diagonal."""
        lo, hi = self.bounds
        return float(np.linalg.norm(hi - lo))

    @cached_property
    def is_soup(self) -> bool:
        """A triangle soup: faces, and no vertex used by two face corners (every STL)."""
        return bool(len(self.faces)) and int(np.bincount(self.faces.ravel()).max()) == 1

    @cached_property
    def soup_weld(self) -> tuple[np.ndarray, Points] | None:
        """``(index, vertices)`` of :func:`weld_by_position` when :attr:`is_soup`, else None.

        Table I counts and writes a soup welded (the file's own V is reported beside it); an
        indexed mesh is left as its author indexed it (a vertex split at a texture seam is a
        real vertex of the OBJ). Computed once per mesh.
        """
        return weld_by_position(self.vertices, WELD_TOLERANCE * self.diagonal) if self.is_soup else None


@dataclass(frozen=True)
class MeshStats:
    """The counts the paper reports per mesh (Table I)."""

    vertices: int
    edges: int
    faces: int
    bytes: int | None

    def as_dict(self) -> dict:
        return {"vertices": self.vertices, "edges": self.edges, "faces": self.faces, "bytes": self.bytes}


def from_arrays(
    vertices,
    faces,
    *,
    path=None,
    number_format: str = "%.9g",
    texcoords=None,
    face_texcoords=None,
    file_normals=None,
    face_file_normals=None,
    header_lines=(),
) -> Mesh:
    """A validated :class:`Mesh` from arrays (copied; the inputs are not touched).

    Parameters
    ----------
    vertices : (n, 3) array_like of float
    faces : (m, 3) array_like of int
        0-based indices; may be empty.
    path : str, optional
        Name used in error messages and stored on the mesh.
    number_format : str
        printf format for writing coordinates (texture coordinates and normals too).
    texcoords, face_texcoords, file_normals, face_file_normals : array_like, optional
        Corner attributes, in pairs (see :class:`Mesh`).
    header_lines : sequence of str
        Comment lines the simplified OBJ starts with.

    Raises
    ------
    MeshError
        Wrong shapes, non-finite coordinates, or face indices out of range.

    Examples
    --------
    >>> import houghcore as hc
    >>> mesh = hc.from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> mesh.n_vertices, mesh.n_faces
    (3, 1)
    """
    return Mesh(
        vertices,
        faces,
        path=None if path is None else str(path),
        number_format=number_format,
        texcoords=texcoords,
        face_texcoords=face_texcoords,
        file_normals=file_normals,
        face_file_normals=face_file_normals,
        texcoord_format=number_format,
        normal_format=number_format,
        header_lines=tuple(header_lines),
    )


def count_edges(faces) -> int:
    """Number of unique undirected edges of triangles ``faces`` ((m, 3) int).

    Self-loops of degenerate faces (a corner repeated) are not edges.
    """
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    a = f[:, [0, 1, 2]].reshape(-1)
    b = f[:, [1, 2, 0]].reshape(-1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keep = lo != hi
    if not keep.any():
        return 0
    key = lo[keep] * (int(hi.max()) + 1) + hi[keep]
    key.sort()  # a sort and a diff: numpy's hash unique is 10x slower here
    return int(np.count_nonzero(key[1:] != key[:-1]) + 1)


def weld_by_position(vertices, tolerance: float = 0.0) -> tuple[np.ndarray, Points]:
    """Merge coincident vertices: those at most ``tolerance`` apart (Euclidean), transitively.

    Parameters
    ----------
    vertices : (n, 3) float
    tolerance : float
        0: exactly equal coordinates only (``-0.0`` equals ``0.0``).

    Returns
    -------
    index : (n,) int64
        The welded vertex of each input vertex; welded vertices are numbered in the order
        of their first input vertex, so the result does not depend on anything but the order
        of ``vertices``.
    welded : (k, 3) float64
        The position of each welded vertex: that of its first input vertex (a position the
        file holds, not an average).
    """
    v = np.ascontiguousarray(np.asarray(vertices, np.float64).reshape(-1, 3) + 0.0)  # -0.0 -> 0.0
    if not len(v):
        return np.zeros(0, np.int64), v
    _, first, inverse = np.unique(v.view(np.dtype((np.void, 24))).ravel(), return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    if tolerance > 0 and len(first) > 1:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        from scipy.spatial import cKDTree

        pairs = cKDTree(v[first]).query_pairs(tolerance, output_type="ndarray")
        if len(pairs):
            k = len(first)
            graph = coo_matrix((np.ones(len(pairs), np.int8), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
            _, label = connected_components(graph, directed=False)
            group_first = np.full(label.max() + 1, len(v), np.int64)
            np.minimum.at(group_first, label, first)
            first, inverse = group_first, label[inverse]
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(first), np.int64)
    rank[order] = np.arange(len(first))
    welded = v[first[order]]
    welded.setflags(write=False)
    return rank[inverse], welded


def mesh_stats(mesh: Mesh) -> MeshStats:
    """#V, #E, #F and the source file size in bytes of ``mesh``."""
    return MeshStats(mesh.n_vertices, count_edges(mesh.faces), mesh.n_faces, mesh.file_bytes)


# -- loading -----------------------------------------------------------------------------
def load_mesh(path) -> Mesh:
    """Read a triangle mesh from an OBJ, PLY, STL, OFF, GLB or glTF file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Mesh
        Vertices and faces in file order; polygons fan-triangulated (counted in
        ``triangulated``); glTF scenes flattened with node transforms applied, in
        depth-first node order.

    Raises
    ------
    MeshError
        The file is missing, unreadable, empty, of an unknown type, malformed or
        truncated, has no faces, non-finite coordinates or out-of-range indices.

    Examples
    --------
    >>> import houghcore as hc
    >>> hc.load_mesh("no/such/part.stl")
    Traceback (most recent call last):
    ...
    houghcore.io.errors.MeshError: no/such/part.stl: no such file
    """
    p, name = Path(path), os.fsdecode(path)  # errors name the path as given, not as normalised
    try:  # a folder on the way that may not be searched makes even exists() fail
        if not p.exists():
            raise MeshError(name, "no such file")
        if p.is_dir():
            raise MeshError(name, "is a directory, not a mesh file")
        fmt = FORMATS.get(p.suffix.lower())
        if fmt is None:
            raise MeshError(
                name, f"unsupported file type {p.suffix or '(no extension)'!r}; expected one of " + ", ".join(FORMATS)
            )
        if not p.is_file():  # reading a pipe waits for a writer; a device may never end
            raise MeshError(name, "is not a regular file (a device, pipe or socket)")
        data = p.read_bytes()
    except PermissionError as exc:
        raise MeshError(name, "cannot be read (permission denied)") from exc
    except OSError as exc:
        raise MeshError(name, f"cannot be read ({exc.strerror or exc})") from exc
    if not data or data.isspace():
        raise MeshError(name, "the file is empty")
    size = len(data)
    if data.startswith(_BOM) and (fmt != "stl" or data[3:].lstrip()[:5].lower() == b"solid"):
        data = data[3:]  # a UTF-8 byte order mark before a text format (Windows editors)
    try:  # overflow in a reader (a glTF transform chain) gives non-finite vertices, reported below
        with np.errstate(over="ignore", invalid="ignore"):
            fields = _READERS[fmt](data, p)
    except ParseError as exc:
        raise MeshError(name, str(exc) + _content_hint(data, fmt)) from exc
    except MemoryError as exc:
        raise MeshError(name, f"too large to load into memory ({size:,} bytes)") from exc
    except Exception as exc:  # a parser failure of any kind is a bad file, never a crash
        reason = str(exc).strip().splitlines()[0][:120] if str(exc).strip() else ""
        raise MeshError(
            name, f"not a valid {fmt.upper()} file ({type(exc).__name__}: {reason})" + _content_hint(data, fmt)
        ) from exc
    if not len(fields["faces"]):
        raise MeshError(name, "the file has no faces (only points or lines)")
    try:
        return Mesh(**fields, path=str(p), file_bytes=size, source_format=fmt)
    except MeshError as exc:
        raise MeshError(name, exc.problem) from None


#: What each format's content starts with (matched at the start of the first 4 KB).
_SNIFF = [
    ("glb", re.compile(rb"glTF")),
    ("ply", re.compile(rb"ply\r?\n")),
    ("off", re.compile(rb"\s*(ST)?C?N?OFF\s")),
    ("stl", re.compile(rb"\s*solid\b[^\0]*?\bfacet\b", re.I)),
    ("gltf", re.compile(rb'\s*\{[^\0]*?"asset"')),
    ("obj", re.compile(rb"(?:#[^\n]*\n|\s)*(?:[a-z_]+[ \t][^\n]*\n\s*)*v[ \t]+[-+.\d]")),
]


_NAMES = {"obj": "OBJ", "ply": "PLY", "off": "OFF", "stl": "STL", "glb": "GLB", "gltf": "glTF (JSON)"}


def _content_hint(data: bytes, fmt: str) -> str:
    """``"; the content looks like PLY: ..."`` when ``data`` evidently is another format than
    ``fmt`` (a misnamed file), else ``""``."""
    head = data[:4096]
    like = next((kind for kind, rx in _SNIFF if rx.match(head)), None)
    if like is None and len(data) >= 84 and len(data) == 84 + 50 * int.from_bytes(data[80:84], "little"):
        like = "stl"  # the size a binary STL's header declares
    if like is None or like == fmt or (fmt, like) == ("gltf", "glb"):  # the glTF reader reads GLB too
        return ""
    return f"; the content looks like {_NAMES[like]}: is the file extension wrong?"


_READERS = {"obj": read_obj, **READERS}


__all__ = [
    "FORMATS",
    "FORMAT_SAMPLE",
    "Mesh",
    "MeshError",
    "MeshStats",
    "WELD_TOLERANCE",
    "count_edges",
    "detect_number_format",
    "from_arrays",
    "load_mesh",
    "mesh_stats",
    "weld_by_position",
]
