"""The readers of every format but OBJ, by ``source_format``; each format's reader in its own module.

Each reader maps the file's bytes to a dict of :class:`houghcore.io.load.Mesh` fields
(``vertices``, ``faces``, ``triangulated``, ``number_format``; OBJ adds texture coordinates
and normals) and raises :class:`houghcore.io._parse.ParseError` with a user-readable, one-line
description of what is wrong; :func:`houghcore.io.load.load_mesh` turns that into a ``MeshError``
naming the file.

Notes
-----
Vertex order, face order and counts are exactly those of the file: nothing is merged,
reordered or removed. Binary STL is read by trimesh, once the file size has shown it is
binary (an 80-byte header may start with ``solid``). The other readers are ours, because
trimesh 5.2 does not keep the file's order or counts: it regroups OBJ faces by ``usemtl``,
silently drops 2-corner OBJ faces and reads index 0, moves PLY polygons after all triangles,
rejects binary PLY with mixed polygon sizes, fails on OFF under numpy 2, logs tracebacks and
returns partial data for bad ASCII STL, and walks glTF nodes in reverse (its scene order is
not the file's).
"""

from __future__ import annotations

from houghcore.io.gltf import read_gltf
from houghcore.io.off import read_off
from houghcore.io.ply import read_ply
from houghcore.io.stl import read_stl

#: ``source_format`` -> reader ``(data: bytes, path) -> dict``, OBJ aside (:mod:`houghcore.io.obj`).
READERS = {"off": read_off, "ply": read_ply, "stl": read_stl, "glb": read_gltf, "gltf": read_gltf}


__all__ = ["READERS"]
