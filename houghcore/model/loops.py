"""Boundary loops of a primitive's region and their ``#loop`` records.

A region's boundary is the set of its edges used by one of its faces only, chained into
closed loops on the working (welded) vertices. Loops are oriented so that the region lies
on their left seen from the primitive's geometric outside (:func:`outward`: away from a
sphere's centre, a cylinder's or cone's axis, a torus's tube; along a plane's normal): an
outer loop turns counter-clockwise, a hole clockwise.

In the simplified OBJ each loop is one comment record after its primitive's line::

    #loop n i1 i2 ... in

each ``i`` a 1-based ``v`` line, like ``f``: a loop vertex no kept face uses is still written
as a ``v`` line (once, however many loops share it). A reader also takes a token ``x,y,z``
as a vertex of the loop's own.
"""

from __future__ import annotations

import numpy as np

from houghcore.kinds import kind_of
from houghcore.typed import Float


def boundary_loops(faces, region) -> list:
    """The closed boundary loops of the faces ``faces[region]``, in the faces' own winding.

    Parameters
    ----------
    faces : (m, 3) int
        The working faces (vertex indices).
    region : (k,) int
        The region's face indices.

    Returns
    -------
    list of (n,) int64
        Vertex indices of each loop, the first not repeated; an edge used by one face as
        ``a -> b`` runs ``a -> b`` in its loop.
    """
    f = np.asarray(faces, np.int64)[np.asarray(region, np.int64)]
    if not len(f):
        return []
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = int(e.max()) + 1
    key = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])  # one number per edge: a 1-D sort
    _, inv, count = np.unique(key, return_inverse=True, return_counts=True)
    b = e[count[inv.reshape(-1)] == 1]
    if not len(b):
        return []
    order = np.lexsort((b[:, 1], b[:, 0]))
    b = b[order]
    starts: dict[int, list[int]] = {}
    for i, a in enumerate(b[:, 0].tolist()):
        starts.setdefault(a, []).append(i)
    used = np.zeros(len(b), bool)
    loops = []
    for first in range(len(b)):
        if used[first]:
            continue
        loop, i = [], first
        while not used[i]:
            used[i] = True
            loop.append(int(b[i, 0]))
            nxt = [j for j in starts.get(int(b[i, 1]), ()) if not used[j]]
            if not nxt:
                break
            i = nxt[0]
        if len(loop) >= 3:
            loops.append(np.array(loop, np.int64))
    return loops


def outward(prim, points) -> Float:
    """The primitive's geometric outside normal direction at ``points`` (not normalised): its
    kind's (:meth:`houghcore.kinds._base.Kind.outward`)."""
    return kind_of(prim).outward(prim, points)


def primitive_loops(prim, vertices, faces) -> list:
    """The boundary loops of ``prim.faces`` oriented with the region on their left seen from
    the primitive's outside (reversed when its faces mostly face the other way)."""
    loops = boundary_loops(faces, prim.faces)
    if not loops:
        return loops
    v = np.asarray(vertices, np.float64)
    tri = v[np.asarray(faces, np.int64)[np.asarray(prim.faces, np.int64)]]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    if float(np.einsum("ij,ij->", n, outward(prim, tri.mean(axis=1)))) < 0:
        loops = [lp[::-1].copy() for lp in loops]
    return loops


def primitive_line(prim, number_format: str) -> str:
    """The primitive's line in the simplified OBJ: its ``obj_line``; a plane without the
    convex-hull outline (its loops bound it)."""
    return kind_of(prim).line(prim, number_format)


def loop_records(loops, written) -> str:
    """The ``#loop`` records of ``loops`` (working vertex indices).

    Parameters
    ----------
    loops : list of (n,) int
    written : (n',) int
        The working vertices the file's ``v`` lines hold, ascending (``v`` line ``i + 1``);
        every loop vertex is one of them.
    """
    written = np.asarray(written, np.int64)
    out = []
    for lp in loops:
        pos = np.searchsorted(written, lp) + 1
        out.append(f"#loop {len(lp)} " + " ".join(map(str, pos.tolist())) + "\n")
    return "".join(out)


def loop_frame_bytes(loops) -> int:
    """Bytes of the ``#loop`` records of ``loops`` other than their tokens."""
    return sum(7 + len(str(len(lp))) + len(lp) for lp in loops)  # "#loop", " n", " " per token, "\n"


#: The record that ends a simplified OBJ holding primitives (a file cut short has none).
END_RECORD = "#end\n"

__all__ = [
    "END_RECORD",
    "boundary_loops",
    "loop_frame_bytes",
    "loop_records",
    "outward",
    "primitive_line",
    "primitive_loops",
]
