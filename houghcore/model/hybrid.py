"""The hybrid model (``rest="decimate"``): the primitives with compact loops, and the faces no
primitive takes decimated by quadric edge collapse to the same error budget, their border
following the loops and locked.

Notes
-----
*Compact loops* (:mod:`houghcore.model.compact`): each run of a loop between two anchors keeps
only the vertices its chords need within :data:`LOOP_SHARE` of the budget, the same on both
sides of every boundary, so a bore exported with 64 facets is written with as few vertices as
a decimation would keep. The rest's border vertices the loops drop are collapsed onto the
vertices kept (:func:`houghcore.model.compact.follow`).

*Locked loops.* The rest (the kept faces, on the working vertices: a soup welded) is one open
mesh whose border is the primitives' compact loops and the input's own open edges.
``pyfqmr`` with ``preserve_border`` collapses no edge that touches a border vertex
(:func:`decimate_locked`), so every loop vertex stays where it was, bit for bit: the written
loops name the decimated rest's own ``v`` lines and ``decode`` welds the primitives' patches
to it edge to edge, watertight where the input was.

*The budget.* The decimation target is the fewest faces whose two-sided deviation from the
rest's original faces stays within the budget (:func:`decimate_to_tolerance`): bisection on
the face count, each step measured exactly at the vertices, face centroids and edge midpoints
of both sides (:func:`houghcore.closest.point_to_mesh_distance`), the result then measured to
convergence (:func:`houghcore.assess.converged.converged_compare`) and given more faces while
that exceeds the budget. A primitive's own error is within the budget too, so the whole
model is.

*Against decimation.* The engine prices each primitive against an estimate of its region's
decimated cost; the file is then measured against plain quadric decimation of the whole mesh
as a reader would measure it (:func:`houghcore.assess.against.against_decimation`: geometry bytes, the converged
Hausdorff distance of what the file decodes to). Where the decimation within the budget is no
larger, or the peer's decimation at the same bytes no less accurate, or the hybrid decodes past
the budget, the file is that decimation and holds no primitive (:class:`Choice` says so, the
command line prints it and the
sidecar records it): on the cow and spot at 0.2 and 0.5 % of the diagonal the primitives the
engine takes save less than their loops cost, and a quadric decimation's largest error is
erratic in its face count, so at the hybrid's bytes one is often more accurate.
"""

from __future__ import annotations

import math
import threading
from concurrent.futures import Future
from dataclasses import dataclass, replace

import numpy as np

from houghcore.typed import Faces, Points

#: The quadric decimation's aggressiveness values the rest is decimated with (the fewest faces
#: within the budget wins): its largest errors are erratic in the target and in this setting
#: (on spot at 1,650 faces 0.53 % of the diagonal at 7, 0.26 % at 4; on the cow at 3,000 faces
#: 0.28 % at 7, 0.61 % at 4).
AGGRESSIVENESS = (7.0, 4.0)

#: Bisection on the face count stops when the bracket is this narrow (relative).
COUNT_RTOL = 0.03

#: Most rounds of "more faces" when the converged error exceeds the budget.
MORE_ROUNDS = 8

#: The bisection aims the probes' deviation (:func:`deviation`, a lower bound) at this
#: fraction of the budget: on the cow at 0.2 % they miss up to 9 % of the converged distance.
PROBE_MARGIN = 0.9

#: The share of the budget a compact loop's chords may stray from the loop they replace
#: (:func:`hybrid_block`): the rest of the budget is the primitives' own and the tessellation's.
LOOP_SHARE = 0.9

#: Rounds of "keep the vertices whose collapse would flip a face of the rest" before the
#: loops are written whole (:func:`decimate_rest`).
FOLLOW_ROUNDS = 4

#: Distance evaluations of the converged check of the result (per source surface): a tenth
#: of :data:`houghcore.assess.converged.CONVERGED_MAX_SAMPLES` (5 s on a CAD part's slivers).
CHECK_SAMPLES = 100_000


def decimate_locked(
    vertices, faces, count: int, *, aggressiveness: float = 7.0, max_iterations: int = 200
) -> tuple[Points, Faces]:
    """Quadric decimation of an open mesh to about ``count`` faces with its border vertices
    kept in place (``pyfqmr``, ``preserve_border=True``): the boundary a primitive region
    leaves stays exactly where the primitive's patch meets it.

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
        Unused vertices dropped.
    """
    import pyfqmr

    s = pyfqmr.Simplify()
    s.setMesh(np.array(vertices, np.float64, order="C"), np.array(faces, np.int32, order="C"))  # copies: pyfqmr writes
    s.simplify_mesh(
        target_count=int(count),
        aggressiveness=aggressiveness,
        max_iterations=max_iterations,
        preserve_border=True,
        verbose=False,
    )
    v, f, _ = s.getMesh()
    f = np.asarray(f, np.int64).reshape(-1, 3)
    used, f = np.unique(f, return_inverse=True)
    return np.asarray(v, np.float64)[used], f.reshape(-1, 3)


def _probes(v, f) -> Points:
    """Vertices, face centroids and edge midpoints of a mesh: where a deviation peaks. Each
    edge's midpoint once (its two faces share it: a third fewer probes, and the same points to
    the bit, ``a + b`` being ``b + a``)."""
    tri = v[f]
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1).astype(np.int64)
    n = np.int64(max(len(v), 1))
    keys = np.unique(e[:, 0] * n + e[:, 1])
    return np.concatenate([v, tri.mean(axis=1), 0.5 * (v[keys // n] + v[keys % n])])


def deviation(v0, f0, v1, f1) -> float:
    """Two-sided deviation of two meshes in their units, measured exactly at each side's
    :func:`_probes` (a lower bound of the Hausdorff distance, close to it for a decimation)."""
    return _Deviation(v0, f0)(v1, f1)


#: How many of the source's probes farthest past the bound a failed answer remembers
#: (:meth:`_Deviation.within`): the next decimation of a bisection usually fails at the same spots.
FAR_PROBES = 256


class _Deviation:
    """:func:`deviation` from one source mesh, its probes and its triangle tree built once
    (a bisection measures many decimations of it)."""

    def __init__(self, v0, f0) -> None:
        from houghcore.closest import build_triangles

        v0, f0 = np.asarray(v0, np.float64), np.asarray(f0, np.int64)
        self.probes = _probes(v0, f0)
        self.tree = build_triangles(v0, f0)
        self.far = np.zeros(0, np.int64)  # the source's probes the last failed answer found past its bound

    def __call__(self, v1, f1, within: float = math.inf) -> float:
        """The deviation of ``v1, f1``; once its own probes are past ``within`` that far
        (the cheaper side: a decimation has few), the source's are not looked at: past
        ``within``, the distance returned is only a lower bound past it."""
        from houghcore.closest import build_triangles, nearest_faces

        if not len(f1):
            return math.inf
        v1, f1 = np.asarray(v1, np.float64), np.asarray(f1, np.int64)
        b = float(nearest_faces(self.tree, _probes(v1, f1))[0].max(initial=0.0))
        if b > within:
            return b
        a = float(nearest_faces(build_triangles(v1, f1), self.probes)[0].max(initial=0.0))
        return max(a, b)

    def within(self, v1, f1, bound: float) -> bool:
        """Whether the deviation of ``v1, f1`` is at most ``bound`` (all a bisection asks),
        told at less cost than measuring it: its own probes first; then the source's probes
        a failed answer before found farthest past its bound (:data:`FAR_PROBES`); then every
        source probe, each searched only until a triangle within ``bound`` is found
        (:func:`houghcore.closest.beyond`: those past it, searched to the end, are the
        next answer's :data:`FAR_PROBES`)."""
        from houghcore.closest import beyond, build_triangles, nearest_faces

        if not len(f1):
            return False
        v1, f1 = np.asarray(v1, np.float64), np.asarray(f1, np.int64)
        if float(nearest_faces(self.tree, _probes(v1, f1))[0].max(initial=0.0)) > bound:
            return False
        tree = build_triangles(v1, f1)
        if len(self.far) and float(nearest_faces(tree, self.probes[self.far])[0].max()) > bound:
            return False
        past, d = beyond(tree, self.probes, bound)
        if not len(past):
            return True
        self.far = past[np.argsort(-d, kind="stable")[:FAR_PROBES]]
        return False


def decimate_to_tolerance(
    vertices, faces, tolerance: float, *, converged: bool = True, aggressiveness=AGGRESSIVENESS, source=None
):
    """The locked decimation (:func:`decimate_locked`) with the fewest faces whose deviation
    from ``vertices, faces`` (or from ``source``, a ``(vertices, faces)`` pair: the rest before
    its border followed the compact loops) is within ``tolerance`` (mesh units).

    Bisection on the target face count at each ``aggressiveness``, each step measured by
    :func:`deviation`, the fewest faces kept; with
    ``converged`` it aims at :data:`PROBE_MARGIN` of the tolerance, then the result is measured
    to convergence (at most :data:`CHECK_SAMPLES` evaluations) and given more faces (a quarter
    more each round, at most :data:`MORE_ROUNDS`, then none collapsed) while that exceeds the
    tolerance.

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int64
    error : float
        Its deviation (converged with ``converged``), mesh units; 0 when nothing collapsed.
    """
    v0 = np.asarray(vertices, np.float64)
    f0 = np.asarray(faces, np.int64).reshape(-1, 3)
    n = len(f0)
    if n < 8:
        return v0, f0, 0.0
    vs, fs = (v0, f0) if source is None else (np.asarray(source[0], np.float64), np.asarray(source[1], np.int64))
    key = (_digest(v0, f0, vs, fs), float(tolerance), bool(converged), tuple(aggressiveness))
    made = _made_once(key, lambda: _to_tolerance(v0, f0, vs, fs, tolerance, converged, aggressiveness))
    dv, df, err = made
    return dv.copy(), df.copy(), err


#: :func:`decimate_to_tolerance`'s last two results: the engine's pricing and the file's check
#: against plain decimation ask for the same one (of the whole mesh), the rest's in between.
_MADE: dict = {}
#: Those being made, by key: a second caller waits for the first (the pricing runs on a thread
#: of its own, :meth:`houghcore.detectors.engine.Context.rest_price`).
_MAKING: dict = {}
_LOCK = threading.Lock()


def _made_once(key, make):
    """``make()``, or what it made for ``key`` last (:data:`_MADE`); made by one thread at a
    time: a caller asking while another thread makes it waits for that one's result."""
    with _LOCK:
        made = _MADE.pop(key, None)
        making, mine = None, False
        if made is None:
            making = _MAKING.get(key)
            if making is None:
                making = _MAKING[key] = Future()
                mine = True
    if making is not None and mine:
        try:
            made = make()
            making.set_result(made)
        except BaseException as exc:
            making.set_exception(exc)
            raise
        finally:
            with _LOCK:
                del _MAKING[key]
    elif making is not None:
        made = making.result()  # the engine's pricing is making it on its own thread
    with _LOCK:
        _MADE[key] = made  # the newest last
        while len(_MADE) > 2:
            del _MADE[next(iter(_MADE))]
    return made


def _digest(*arrays) -> bytes:
    import hashlib

    h = hashlib.blake2b(digest_size=16)
    for a in arrays:
        h.update(str(a.shape).encode())
        h.update(np.ascontiguousarray(a).data)
    return h.digest()


def _to_tolerance(v0, f0, vs, fs, tolerance: float, converged: bool, aggressiveness):
    n = len(f0)
    aim = PROBE_MARGIN * tolerance if converged else tolerance
    measure = _Deviation(vs, fs)
    found = [_bisect(v0, f0, aim, agg, measure) for agg in aggressiveness]
    count, agg, (dv, df, err) = min(found, key=lambda x: (len(x[2][1]), x[2][2]))
    if not converged or len(df) >= n:
        return dv, df, err
    for _ in range(MORE_ROUNDS):
        err = _converged(vs, fs, dv, df)
        if err <= tolerance:
            return dv, df, err
        count = int(np.ceil(1.25 * count))
        if count >= n:
            break
        dv, df = decimate_locked(v0, f0, count, aggressiveness=agg)
    return v0, f0, 0.0


def _bisect(v0, f0, aim: float, aggressiveness: float, measure: _Deviation) -> tuple:
    """``(count, aggressiveness, (vertices, faces, deviation))``: the smallest target count
    (within :data:`COUNT_RTOL`) whose locked decimation deviates (``measure``) at most ``aim``."""
    n = len(f0)
    cache: dict = {}
    floor: list = []  # the decimation that stopped short of its count (see at)

    def at(count: int):
        if floor and count < len(floor[0][1]):
            return floor[0]  # it ran to its last iteration above this count too: the same mesh
        if count not in cache:
            dv, df = decimate_locked(v0, f0, count, aggressiveness=aggressiveness)
            cache[count] = (dv, df, len(df) >= n or measure.within(dv, df, aim))
            if len(df) > count:
                floor[:] = [cache[count]]
        return cache[count]

    lo, hi = 4, n  # at(hi) is within (nothing collapsed), at(lo) is assumed not
    if at(lo)[2]:
        hi = lo
    while hi - lo > max(1, COUNT_RTOL * hi):
        mid = int(round(np.sqrt(lo * hi)))  # geometric: the count spans decades
        mid = min(max(mid, lo + 1), hi - 1)
        lo, hi = (lo, mid) if at(mid)[2] else (mid, hi)
    dv, df, _ = at(hi)  # the answer's deviation measured once, as each step's was before it was only told
    return hi, aggressiveness, (dv, df, 0.0 if len(df) >= n else measure(dv, df, within=aim))


def _converged(v0, f0, v1, f1) -> float:
    """The two-sided Hausdorff distance of ``v1, f1`` to ``v0, f0`` measured to convergence
    (:func:`houghcore.assess.converged.hausdorff_bounds`' lower bound, at most
    :data:`CHECK_SAMPLES` evaluations per side: the measure the file's check uses)."""
    from houghcore.assess.converged import hausdorff_bounds
    from houghcore.io.load import from_arrays

    return float(hausdorff_bounds(from_arrays(v0, f0), v1, f1, max_samples=CHECK_SAMPLES)[0])


@dataclass(frozen=True)
class RestParts:
    """The rest of a substitution on the working vertices: ``vertices`` (those some kept face
    uses, working order) and ``faces`` indexing them."""

    vertices: Points
    faces: Faces


def rest_parts(mesh, simplified) -> RestParts:
    """The kept faces of ``simplified`` on the working (welded) vertices, compacted."""
    from houghcore.io.objsize import working_parts

    wv, wf = working_parts(mesh)
    f = wf[np.asarray(simplified.kept_faces, np.int64)]
    used, inv = np.unique(f, return_inverse=True)
    return RestParts(wv[used], inv.reshape(-1, 3).astype(np.int64))


def decimate_rest(mesh, simplified, budget: float, *, care: int = 0):
    """The hybrid of ``simplified`` (a substitution of ``mesh``): its primitives with compact
    loops, and its kept faces decimated within ``budget`` (a fraction of the diagonal) with
    their border following those loops and locked.

    The loops are simplified within :data:`LOOP_SHARE` of the budget
    (:func:`houghcore.model.compact.compact_loops`, the faces no primitive takes one more
    neighbour); the rest's border vertices the loops drop are collapsed onto the nearer
    vertex they keep (:func:`houghcore.model.compact.follow`; a vertex whose collapse would
    flip a face stays, and the loops are simplified again); the rest is then decimated with
    its border locked, measured against the rest as it was. ``care``: 0, the whole share
    everywhere; 1, each vertex's share less its own distance from its primitives
    (:func:`loop_tolerances`), for a hybrid whose primitives only just fit; 2, the loops
    whole (the rest's border locked as the regions leave it), for one whose compact loops
    change what its patches cover (a sphere fitted to a cylinder's band, bounded by
    octagons, covers a quarter more than the band).

    Returns
    -------
    houghcore.model.substitute.Simplified
        ``rest="decimate"``: ``vertices, faces`` the decimated rest (working coordinates), no
        input face kept as it was (``kept_faces`` and ``kept_vertices`` empty), no texture
        coordinates or file normals; the primitives those of ``simplified`` and ``loops``
        their compact loops. With primitives, ``choice`` (a :class:`Choice`) is the hybrid
        measured against plain decimation, and where a decimation is no larger and no less
        accurate the model is that decimation, without primitives
        (:func:`houghcore.assess.against.against_decimation`, which
        :func:`houghcore.pipeline.simplify` calls).
    """
    from houghcore.io.objsize import working_parts
    from houghcore.model.compact import compact_loops, follow, open_border
    from houghcore.model.loops import primitive_loops

    if not 0 < float(budget) <= 1:
        raise ValueError(f"the budget must lie in (0, 1], got {budget!r}")
    tolerance = float(budget) * float(mesh.diagonal)
    wv, wf = working_parts(mesh)
    kept = wf[np.asarray(simplified.kept_faces, np.int64)]
    prims = tuple(simplified.primitives)
    loops = [primitive_loops(p, wv, wf) for p in prims]
    rest = np.zeros(len(wv), bool)
    rest[kept.reshape(-1)] = True
    locked = np.zeros(len(wv), bool)
    border = open_border(wf, len(wv))
    share: float | np.ndarray
    if care == 1:
        share = loop_tolerances(prims, loops, wv, tolerance)
    else:
        share = LOOP_SHARE * tolerance if care == 0 else 0.0  # care 2: the loops whole
    compact, faces = loops, kept
    for _ in range(FOLLOW_ROUNDS):
        trial = compact_loops(prims, loops, wv, locked, share, border=border, rest=rest)
        followed, flipped = follow(kept, loops, trial, wv)
        if not flipped.any():
            compact, faces = trial, followed
            break
        locked |= flipped
    used, inv = np.unique(faces, return_inverse=True)
    v, f = wv[used], inv.reshape(-1, 3).astype(np.int64)
    if len(f):
        before = rest_parts(mesh, simplified)  # the rest as it was: what the decimation answers to
        v, f, _ = decimate_to_tolerance(v, f, tolerance, source=(before.vertices, before.faces))
    out = as_rest(simplified, v, f)
    return replace(out, loops=tuple(tuple(np.asarray(lp, np.int64) for lp in pl) for pl in compact))


def loop_tolerances(primitives, loops, vertices, tolerance: float) -> np.ndarray:
    """How far a compact loop may stray at each working vertex (mesh units): what
    :data:`LOOP_SHARE` of the budget ``tolerance`` leaves after the vertex's own distance from
    the surfaces of the primitives whose ``loops`` pass through it. There the two add up: a
    chord between loop vertices 1 % off a sphere fitted to a cow's hoof lies that much farther
    from the input (the cow at 2 % decoded at 3.1 % with the whole share everywhere)."""
    v = np.asarray(vertices, np.float64)
    off = np.zeros(len(v))
    for p, pl in zip(primitives, loops):
        ids = np.unique(np.concatenate(pl)) if len(pl) else np.zeros(0, np.int64)
        if len(ids):
            with np.errstate(all="ignore"):
                d = np.nan_to_num(p.surface_distance(v[ids]), nan=np.inf)
            off[ids] = np.maximum(off[ids], d)
    return np.maximum(0.0, LOOP_SHARE * float(tolerance) - off)


def as_rest(simplified, v, f):
    """``simplified`` with the triangles ``v, f`` as its decimated rest."""
    empty = np.zeros(0, np.int64)
    return replace(
        simplified,
        vertices=v,
        faces=f,
        kept_faces=empty,
        kept_vertices=empty,
        texcoords=None,
        face_texcoords=None,
        file_normals=None,
        face_file_normals=None,
        rest="decimate",
    )


#: The models :func:`decimate_rest` measures, by what :attr:`Choice.written` calls them.
MODELS = ("hybrid", "decimation within the budget", "decimation at equal bytes")


@dataclass(frozen=True)
class Choice:
    """The hybrid measured against plain quadric decimation, and the model written.

    Parameters
    ----------
    written : str
        One of :data:`MODELS`.
    primitives : int
        Primitives the hybrid had (none are written unless ``written == "hybrid"``).
    bytes, errors : tuple
        Geometry bytes and two-sided Hausdorff distances (converged, fractions of the diagonal;
        the hybrid's of its decoded file) of each of :data:`MODELS`, in that order; the last is
        the decimation at the bytes of the better of the first two. A hybrid no smaller than the
        decimation is not measured: NaN (``None`` in :meth:`as_dict`).
    """

    written: str
    primitives: int
    bytes: tuple[int, ...]
    errors: tuple[float, ...]

    def as_dict(self) -> dict:
        """JSON-ready, as the sidecar's ``"hybrid"`` records it."""
        return {
            "written": self.written,
            "primitives": self.primitives,
            "models": [
                {"model": m, "bytes": int(b), "hausdorff": None if math.isnan(e) else float(e)}
                for m, b, e in zip(MODELS, self.bytes, self.errors)
            ],
        }

    def summary(self) -> str:
        """One line: what was measured and what the file holds."""
        figures = "; ".join(
            f"{m} {b:,} B, " + ("not measured" if math.isnan(e) else f"{100 * e:.3f} %")
            for m, b, e in zip(MODELS, self.bytes, self.errors)
        )
        if self.written == "hybrid":
            return f"hybrid kept: no decimation is as small and as accurate ({figures})"
        n = self.primitives
        return f"the {n} primitive{'s' if n != 1 else ''} do not pay: the file is the {self.written} ({figures})"


def hybrid_block(mesh, primitives, vertices, loops=None) -> tuple[Points, str]:
    """The ``v`` rows and the primitive block (each line and its ``#loop`` records) of the
    hybrid whose triangles use ``vertices``: each loop's vertices found among ``vertices`` by
    position (a locked border keeps them) or appended as ``v`` rows of their own (a loop
    between two primitives, touching no triangle). ``loops``: each primitive's loops on the
    working vertices (the compact ones of :func:`decimate_rest`); None: their regions'
    boundaries whole."""
    from scipy.spatial import cKDTree

    from houghcore.io.objsize import working_parts
    from houghcore.model.loops import loop_records, primitive_line, primitive_loops

    fmt = mesh.number_format or "%.6f"
    v = np.asarray(vertices, np.float64).reshape(-1, 3)
    if not primitives:
        return v, ""
    wv, wf = working_parts(mesh)
    if loops is None:
        loops = [primitive_loops(p, wv, wf) for p in primitives]
    ids = np.unique(np.concatenate([lp for pl in loops for lp in pl] or [np.zeros(0, np.int64)]))
    where = np.full(len(wv), -1, np.int64)
    if len(ids):
        if len(v):
            dist, near = cKDTree(v).query(wv[ids])
            found = dist <= 1e-12 * max(float(mesh.diagonal), 1.0)
            where[ids[found]] = near[found]
        lost = ids[where[ids] < 0]
        where[lost] = len(v) + np.arange(len(lost))
        v = np.concatenate([v, wv[lost]])
    block = "".join(
        primitive_line(p, fmt) + "\n" + loop_records([where[lp] for lp in pl], np.arange(len(v)))
        for p, pl in zip(primitives, loops)
    )
    return v, block


def hybrid_text(mesh, primitives, vertices, faces, loops=None) -> str:
    """The simplified OBJ of ``primitives`` beside the triangles ``vertices, faces`` (the rest
    of ``mesh`` decimated with its border locked, :func:`decimate_locked`), geometry only, as
    :func:`houghcore.io.export.simplified_obj_text` writes one (:func:`hybrid_block`, then
    ``#end``)."""
    from houghcore.io.objtext import obj_text
    from houghcore.model.loops import END_RECORD

    fmt = mesh.number_format or "%.6f"
    if not primitives:
        return obj_text(vertices, faces, number_format=fmt)
    v, block = hybrid_block(mesh, primitives, vertices, loops)
    return obj_text(v, faces, primitive_text=block, trailer=END_RECORD, number_format=fmt)


__all__ = [
    "MODELS",
    "as_rest",
    "Choice",
    "decimate_locked",
    "decimate_rest",
    "decimate_to_tolerance",
    "FOLLOW_ROUNDS",
    "deviation",
    "LOOP_SHARE",
    "loop_tolerances",
    "hybrid_block",
    "hybrid_text",
    "rest_parts",
]
