"""Read a simplified OBJ back and rebuild the whole triangle mesh from it alone.

The file (:func:`houghcore.io.export.simplified_obj_text`) holds the kept faces, each
primitive's line and its boundary loops (``#loop`` records, :mod:`houghcore.model.loops`), and
ends with ``#end``. :func:`read_simplified` reads it strictly (any damage is a
:class:`houghcore.io.errors.MeshError` naming the file, the line and the problem);
:func:`rebuild` tessellates each primitive inside its loops (:mod:`houghcore.model.trimmed`) and
welds everything by exact position, so the loops' vertices (written once, as ``v`` lines or
as the same coordinates in every loop that has them) join the pieces edge to edge: the
result is watertight wherever the input was.

A file made within a budget records it (``#budget``, :mod:`houghcore.model.budget`), and the
reader checks that every loop vertex lies on its primitive's surface within it: a primitive
whose parameters were damaged (its loops far off its surface) is refused, not rebuilt. A
file without the record (written before it existed) is not checked: it named no budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from houghcore.io.errors import MeshError
from houghcore.kinds import Plane, kind_of
from houghcore.model.budget import TAG as BUDGET_TAG
from houghcore.model.budget import TESSELLATION_SLACK, Budget, check_loops, parse_budget
from houghcore.model.text import parse_primitive_line, primitive_tags
from houghcore.typed import Faces, Int, Points

#: Segments per full turn of the smallest radius of curvature for a file that records no
#: budget (and the engine's check of a candidate's patch, at most).
DEFAULT_SEGMENTS = 48

#: Fewest and most segments per turn a file's budget gives (:func:`budget_segments`): never
#: finer than the default (past about 100 a sphere's band, its loops chords of the input's
#: rings, grows fins along them: 2 % more area at 124).
MIN_SEGMENTS, MAX_SEGMENTS = 12, DEFAULT_SEGMENTS
_IGNORED = {"vt", "vn", "vp", "o", "g", "s", "usemtl", "mtllib", "l"}


@dataclass(frozen=True)
class Encoded:
    """A simplified OBJ as read: the kept mesh and each primitive with its loops.

    Parameters
    ----------
    vertices : (n, 3) float64
        Every ``v`` record: the kept faces' vertices and those the loops use.
    faces : (m, 3) int64
        The kept faces (polygons fanned), 0-based.
    primitives : tuple
        The primitives, in file order (a plane's ``outline`` is its first loop).
    loops : tuple of tuple of (k, 3) float64
        Each primitive's loops, as coordinates.
    budget : houghcore.model.budget.Budget or None
        The file's ``#budget`` record (None: it has none, and was not checked).
    """

    vertices: Points
    faces: Faces
    primitives: tuple
    loops: tuple
    budget: Budget | None = None


def _float(tok: str) -> float:
    x = float(tok)
    if not math.isfinite(x):
        raise ValueError(f"non-finite number {tok}")
    return x


def read_simplified(path) -> Encoded:
    """Read a simplified OBJ strictly.

    Raises
    ------
    houghcore.io.errors.MeshError
        Binary data, a bad or unknown record, a primitive with invalid parameters, a loop
        before any primitive or pointing past the vertices, a file cut short (primitives and
        no ``#end``), data after ``#end``, nothing to decode, a bad ``#budget`` record (or two,
        or one after a primitive), or a loop vertex off its primitive's surface by more than
        the recorded budget (:func:`houghcore.model.budget.check_loops`).
    OSError
        The file cannot be read.
    """
    return parse_simplified(Path(path).read_bytes(), path)


def parse_simplified(data: bytes, path="<simplified OBJ>") -> Encoded:
    """:func:`read_simplified` of the bytes ``data`` (``path`` names them in errors)."""
    if b"\0" in data:
        raise MeshError(path, "binary data, not a simplified OBJ")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MeshError(path, f"not UTF-8 text at byte {exc.start}: binary data, not a simplified OBJ") from None
    verts: list[list[float]] = []
    faces: list[list[int]] = []
    prims = []
    loops: list[list[list[list[float] | int]]] = []  # per primitive, per loop: xyz or a vertex index
    refs: list[int] = []
    prim_lines: list[int] = []
    budget: Budget | None = None
    budget_line = 0
    ended = False
    tags = primitive_tags()
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line:
            continue
        if ended:
            raise MeshError(path, f"line {no}: data after #end")
        parts = line.split()
        tag = parts[0]
        try:
            if tag == "v":
                if len(parts) < 4:
                    raise ValueError("a vertex needs 3 coordinates")
                verts.append([_float(t) for t in parts[1:4]])
            elif tag == "f":
                idx = [int(t.split("/")[0]) for t in parts[1:]]
                if len(idx) < 3:
                    raise ValueError("a face needs 3 vertices")
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                if min(idx) < 0 or max(idx) >= len(verts):
                    raise ValueError(f"a face refers to a vertex past the {len(verts)} before it")
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
            elif tag in _IGNORED:
                continue
            elif tag in tags:
                p = parse_primitive_line(line)
                if p is None:
                    raise ValueError(f"invalid {tag} record (wrong count, or non-finite or out-of-range parameters)")
                prims.append(p)
                prim_lines.append(no)
                loops.append([])
            elif tag == "#loop":
                if not prims:
                    raise ValueError("a #loop before any primitive")
                n = int(parts[1]) if len(parts) > 1 else -1
                if n < 3 or len(parts) != n + 2:
                    raise ValueError(
                        f"a #loop record needs a count of at least 3 and that many vertices, "
                        f"got {len(parts) - 2} for {parts[1] if len(parts) > 1 else 'none'}"
                    )
                pts: list[list[float] | int] = []
                for t in parts[2:]:
                    if "," in t:
                        xyz = [_float(c) for c in t.split(",")]
                        if len(xyz) != 3:
                            raise ValueError(f"a loop vertex {t} needs 3 coordinates")
                        pts.append(xyz)
                    else:
                        i = int(t)
                        if not 1 <= i <= len(verts):
                            raise ValueError(f"a #loop refers to vertex {i}, the file has {len(verts)} before it")
                        pts.append(i - 1)
                loops[-1].append(pts)
                refs.append(no)
            elif tag == "#end":
                ended = True
            elif tag == BUDGET_TAG:
                if budget is not None:
                    raise ValueError(f"a second {BUDGET_TAG} record (the first on line {budget_line})")
                if prims:
                    raise ValueError(f"a {BUDGET_TAG} record after the primitives")
                budget, budget_line = parse_budget(line), no
            elif tag.startswith("#") and tag != "#" and verts or not tag.startswith("#"):
                raise ValueError(f"unknown record {tag[:40]}")
        except ValueError as exc:
            raise MeshError(path, f"line {no}: {exc}") from None
    if prims and not ended:
        raise MeshError(path, "cut short: the primitives' file has no #end record")
    if not faces and not prims:
        raise MeshError(path, "nothing to decode: no faces and no primitives")
    v = np.array(verts, np.float64).reshape(-1, 3)
    coords = tuple(
        tuple(np.array([v[t] if isinstance(t, int) else t for t in lp], np.float64) for lp in pl) for pl in loops
    )
    kept = tuple(replace(p, outline=c[0]) if isinstance(p, Plane) and c else p for p, c in zip(prims, coords))
    if budget is not None and kept:
        bad = check_loops(kept, coords, budget, _number_format(text))
        if bad is not None:
            i, d, allowed = bad
            raise MeshError(
                path,
                f"line {prim_lines[i]}: the {kept[i].kind}'s loops lie up to {d:.6g} from its surface, past the "
                f"file's budget of {budget.tolerance:.6g} ({BUDGET_TAG} on line {budget_line}; allowed {allowed:.6g} "
                "with the printing's rounding)",
            )
    return Encoded(v, np.array(faces, np.int64).reshape(-1, 3), kept, coords, budget)


def _number_format(text: str) -> str:
    """The printf format of the file's ``v`` records (the writer prints the primitives' numbers
    in it too): :func:`houghcore.io._parse.detect_number_format` of the first few."""
    from houghcore.io._parse import FORMAT_SAMPLE, detect_number_format

    tokens: list[str] = []
    for line in text.splitlines():
        if line.startswith("v "):
            tokens += line.split()[1:4]
            if len(tokens) >= FORMAT_SAMPLE:
                break
    return detect_number_format(tokens)


def budget_segments(p, loops, tolerance: float) -> int:
    """Segments per turn of ``p``'s smallest radius of curvature ``r`` (over its loops) whose
    triangles lie within ``tolerance`` of it: an edge subtending ``theta`` has a sagitta of
    ``r (1 - cos(theta / 2))``, a triangle of such edges stands a third more off a sphere at
    its centre, and the patch's longest edges are twice its spacing ``2 pi r / segments``
    (:func:`houghcore.model.trimmed.patch` splits longer ones), so ``cos(2 pi / segments)`` is
    held to ``1 - 3/4 tolerance / r``; between :data:`MIN_SEGMENTS` and :data:`MAX_SEGMENTS`
    (:data:`DEFAULT_SEGMENTS` for a plane, which has no chords, or without a tolerance): a
    loose budget tessellates a small radius coarser than the default, never a large one finer."""
    from houghcore.model.charts import curvature_radius

    r = curvature_radius(p, loops)
    if not (math.isfinite(r) and r > 0 and tolerance > 0):
        return DEFAULT_SEGMENTS
    sag = 0.75 * tolerance / r
    if sag >= 1:
        return MIN_SEGMENTS
    return int(min(MAX_SEGMENTS, max(MIN_SEGMENTS, math.ceil(2 * math.pi / math.acos(1 - sag)))))


#: Most triangles the engine's measure of a decoded patch tessellates (:func:`check_segments`).
CHECK_TRIANGLES = 20_000


def check_segments(prim, loops: list, area: float) -> int:
    """The segments per turn the engine measures a decoded patch at: ``decode``'s default, or
    fewer where that would tessellate more than :data:`CHECK_TRIANGLES` (a long fillet of a
    small radius: its chords then lie a few hundredths of that radius off it, which the measure
    counts against the budget, never for it)."""
    import math

    from houghcore.kinds import kind_of
    from houghcore.model.charts import curvature_radius

    r = curvature_radius(prim, loops)
    if not (math.isfinite(r) and r > 0 and area > 0):
        return DEFAULT_SEGMENTS
    stretch = kind_of(prim).stretch(prim, loops, r)  # a long cylinder's chart is stretched along it
    # triangles of edge 2 pi r / s cover the area in about area / (0.43 (2 pi r / s) ** 2)
    fit = 2 * math.pi * r * math.sqrt(0.43 * CHECK_TRIANGLES / area) / stretch
    return int(max(8, min(DEFAULT_SEGMENTS, fit)))


def _default_patch(p, loops: list, tolerance: float) -> tuple[Points, Faces]:
    """``p``'s patch at the default density: :func:`budget_segments` of ``tolerance`` (the
    file's share of its budget; :data:`DEFAULT_SEGMENTS` without one), and no finer than the
    engine checked it at (:func:`check_segments`: at most about
    :data:`CHECK_TRIANGLES` triangles, measured on a first patch at
    :data:`MIN_SEGMENTS`). An edge round along a plate's side, a long cylinder of a small
    radius, would otherwise be hundreds of thousands of triangles."""
    from houghcore.model.charts import curvature_radius
    from houghcore.model.trimmed import patch

    seg = budget_segments(p, loops, tolerance)
    if not math.isfinite(curvature_radius(p, loops)) or seg <= MIN_SEGMENTS:
        return patch(p, loops, seg)  # a plane: no chords to tessellate finer
    pv, pf = patch(p, loops, MIN_SEGMENTS)
    t = pv[pf]
    area = float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())
    seg = max(MIN_SEGMENTS, min(seg, check_segments(p, loops, area)))
    return (pv, pf) if seg == MIN_SEGMENTS else patch(p, loops, seg)


def rebuild(encoded: Encoded, *, segments: int | None = None) -> tuple[Points, Faces]:
    """The whole triangle mesh: the kept faces and every primitive tessellated inside its
    loops at ``segments`` per turn (default: within :data:`houghcore.model.budget.TESSELLATION_SLACK`
    of the file's budget, :func:`budget_segments`, :data:`DEFAULT_SEGMENTS` when it records
    none, and no finer than the engine checked it: :func:`_default_patch`), welded by exact
    position, faces oriented with their neighbours (:func:`_orient`).

    Raises
    ------
    ValueError
        A primitive's loops cannot be triangulated (they cross, or a torus's wrap round both its circles).
    """
    from houghcore.model.trimmed import patch

    slack = 0.0 if encoded.budget is None else TESSELLATION_SLACK * encoded.budget.tolerance
    vs, fs, owners = [encoded.vertices], [encoded.faces], [np.full(len(encoded.faces), -1)]
    n = len(encoded.vertices)
    for i, (p, lps) in enumerate(zip(encoded.primitives, encoded.loops)):
        if segments is None:
            pv, pf = _default_patch(p, list(lps), slack)
        else:
            pv, pf = patch(p, list(lps), segments)
        vs.append(pv)
        fs.append(pf + n)
        owners.append(np.full(len(pf), i))
        n += len(pv)
    v = np.concatenate(vs)
    if not np.isfinite(v).all():
        raise ValueError(
            "a primitive's tessellation left its chart (loops too far from it, or a part too long for its radius)"
        )
    f = np.concatenate(fs).astype(np.int64)
    owner = np.concatenate(owners)
    v, inv = np.unique(v, axis=0, return_inverse=True)
    f = inv.reshape(-1)[f]
    good = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
    f, owner = f[good], owner[good]
    piece, of = _pieces(f, owner)
    anchored = [kind_of(p).anchored for p in encoded.primitives]
    f = _orient(f, piece, [anchored[i] for i in of], v)
    used = np.unique(f)
    remap = np.full(len(v), -1, np.int64)
    remap[used] = np.arange(len(used))
    return v[used], remap[f]


def _edges(f) -> tuple[Int, Int, Int]:
    """Each face's directed edges 01, 12, 20 (all first edges, then the second, the third) as
    ``(x, y, key)``: from, to, and the undirected edge as the one integer ``min n + max``
    (``n`` past the largest vertex index: it sorts as the pair)."""
    x, y = np.concatenate([f[:, 0], f[:, 1], f[:, 2]]), np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    n = np.int64(f.max(initial=0) + 1)
    return x, y, np.minimum(x, y) * n + np.maximum(x, y)


def _pieces(f, owner) -> tuple[np.ndarray, list]:
    """Each face's piece (-1: a kept face) and each piece's primitive: a primitive's patch
    split where its faces share no edge. One primitive may take disconnected faces of its
    surface that face opposite ways (a cylinder through a tray's bore and its boss, at a loose
    budget), and its patch is one orientation: each piece is oriented on its own."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    on = np.flatnonzero(owner >= 0)
    piece = np.full(len(f), -1, np.int64)
    if not len(on):
        return piece, []
    _, _, edge = _edges(f[on])
    own, rows = np.tile(owner[on], 3), np.tile(np.arange(len(on)), 3)
    order = np.lexsort((own, edge))
    key = edge[order]
    join = (key[1:] == key[:-1]) & (own[order][1:] == own[order][:-1])  # an edge of two faces of one patch
    a, b = rows[order][:-1][join], rows[order][1:][join]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(on), len(on)))
    _, label = connected_components(graph, directed=False)
    # number the pieces in the order of their primitives (and, within one, of their first face)
    first = np.full(label.max() + 1, len(on))
    np.minimum.at(first, label, np.arange(len(on)))
    rank = np.lexsort((first, owner[on][first]))
    renum = np.empty_like(rank)
    renum[rank] = np.arange(len(rank))
    piece[on] = renum[label]
    return piece, owner[on][first][rank].tolist()


#: :func:`_seams`: how far apart, over the span of their vertices, two open edges may lie and
#: still be one seam (patches meeting at loop vertices the file wrote twice, a rounding apart).
SEAM_GAP = 1e-6


def _seams(v, open_edges) -> bool:
    """Is every open edge (rows of vertex pairs) one side of a seam: another open edge with
    its ends within :data:`SEAM_GAP` of the span? A group of patches so open is a solid
    (an unwelded tube's caps meet its walls so: 32 of its 1,456 edges, each beside its
    twin), where a sheet's open edges are its border, each alone."""
    if len(open_edges) < 2:
        return not len(open_edges)
    from scipy.spatial import cKDTree

    ends = v[open_edges]  # (k, 2, 3)
    gap = SEAM_GAP * float(np.ptp(ends.reshape(-1, 3), axis=0).max())
    mid, half = ends.mean(axis=1), 0.5 * (ends[:, 1] - ends[:, 0])
    size = np.linalg.norm(half, axis=1)[:, None, None]
    # an edge whichever way round: its midpoint and h h^T / |h| of its half h (twins differ by a gap)
    turn = np.divide(half[:, :, None] * half[:, None, :], size, out=np.zeros((len(half), 3, 3)), where=size > 0)
    key = np.concatenate([mid, turn[:, [0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]]], axis=1)
    d = cKDTree(key).query(key, k=2)[0][:, 1]
    return bool((d <= 4 * gap).all())


def _orient(f, owner, anchored, v) -> Faces:
    """Flip whole patches (``owner``: each face's, -1 a kept face; the pieces of
    :func:`_pieces`) so that each agrees with its neighbours across shared edges (opposite
    directed edges, by the most of those it shares with each), starting from the kept faces and
    the planes (whose normal is the side their faces faced). Patches joined to neither agree
    with the first of them, which keeps its outward side; when they close a solid on their own
    (:func:`_seams`) and enclose a negative volume, all of them turn (a tube all primitives: its
    inner wall faces the axis, not its outward side, and its caps' sphere and outer wall say so)."""
    x, y, key = _edges(f)
    own = np.tile(owner, 3)
    forward = x < y
    order = np.argsort(key, kind="stable")  # ties in input order, as a lexsort of the pair
    k, o, d = key[order], own[order], forward[order]
    same = (k[1:] == k[:-1]) & (o[1:] != o[:-1])
    votes: dict = {}  # (a, b) -> [edges run opposite ways, the same way]: which says b turns
    for a, b, par in zip(o[:-1][same].tolist(), o[1:][same].tolist(), (d[:-1][same] == d[1:][same]).tolist()):
        votes.setdefault((min(a, b), max(a, b)), [0, 0])[par] += 1
    links: dict = {}
    for (a, b), (agree, turn) in votes.items():  # by the most edges: a seam's stray triangle is outvoted
        links.setdefault(a, []).append((b, turn > agree))
        links.setdefault(b, []).append((a, turn > agree))
    flip = {-1: False}
    flip.update({i: False for i, anchor in enumerate(anchored) if anchor})
    todo = list(flip)

    def spread(todo: list) -> list:
        reached = list(todo)
        while todo:
            a = todo.pop()
            for b, par in links.get(a, ()):
                if b not in flip:
                    flip[b] = flip[a] ^ par
                    todo.append(b)
                    reached.append(b)
        return reached

    spread(todo)
    for seed in range(len(anchored)):  # the patches no kept face or plane reaches
        if seed in flip:
            continue
        flip[seed] = False
        group = spread([seed])
        turned = np.zeros(len(anchored), bool)
        turned[group] = [flip[i] for i in group]
        rows = np.isin(owner, group)
        g = f[rows]
        g = np.where(turned[owner[rows]][:, None], g[:, ::-1], g)
        edges = np.sort(np.concatenate([g[:, [0, 1]], g[:, [1, 2]], g[:, [2, 0]]]), axis=1)
        uniq, uses = np.unique(edges, axis=0, return_counts=True)
        closed = len(g) > 0 and bool((uses <= 2).all()) and _seams(np.asarray(v, np.float64), uniq[uses == 1])
        t = np.asarray(v, np.float64)[g]
        t = t - t.reshape(-1, 3).mean(axis=0)  # about its middle: a seam's gap weighs little
        if closed and float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum()) < 0:
            for i in group:
                flip[i] = not flip[i]
    flips = np.array([flip.get(i, False) for i in range(len(anchored))], bool)
    rows = (owner >= 0) & flips[np.maximum(owner, 0)] if len(anchored) else np.zeros(len(f), bool)
    f = f.copy()
    f[rows] = f[rows][:, ::-1]
    return f


__all__ = [
    "CHECK_TRIANGLES",
    "DEFAULT_SEGMENTS",
    "MAX_SEGMENTS",
    "MIN_SEGMENTS",
    "budget_segments",
    "check_segments",
    "Encoded",
    "parse_simplified",
    "read_simplified",
    "rebuild",
]
