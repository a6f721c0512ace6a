"""The one detection engine: every primitive kind behind one protocol, one loop over their
candidates, driven by the user's error budget.

Design
------
- **Detectors** (:class:`houghcore.detectors.protocol.Detector`), one per kind, are given to
  :func:`start` (default the built-in ones, :data:`houghcore.detectors.registry.BUILTIN`, whose
  order is the ranking's tie-break). A detector proposes primitives on the faces still in the
  mesh; it knows nothing of bytes or budgets.
- **Candidates** (:class:`Candidate`): each proposal's region is decided by the budget
  (:func:`houghcore.detectors.regions.region`: trim, grow across edges, rebuild), then it carries its
  own error by the run's rule (:func:`houghcore.parameters.rule_of`: under ``bytes`` the
  Hausdorff of its faces against its surface over the diagonal, as ``table --error``
  measures it; under ``coverage`` the largest distance of its faces' vertices, the faces'
  Hausdorff reported beside it: a coarse export's facets are chords of the true surface,
  deeper than the budget, their corners on it), the exact bytes it saves on the written OBJ net of its own
  line (:class:`houghcore.io.objsize.ObjSizer`) and its provenance (votes, cube, scale). Only
  candidates within the budget exist, and (objective ``bytes``, the default) only those
  that save bytes; the objective ``coverage`` keeps every one and ranks the most faces
  first (:data:`houghcore.parameters.OBJECTIVES`).
- **State** (:class:`EngineState`, immutable): the faces still in the mesh, the primitives
  taken, the pool of candidates. :meth:`EngineState.ranking` is the candidates best first
  (bytes saved, or faces and then own error, then kind order, then first face);
  :meth:`EngineState.accept` takes one
  and returns the next state: the taken faces stop voting, candidates that shared faces
  with it are re-decided on the faces left to them, and the accepted kind proposes again on
  what is left: after each of its primitives when its detector says ``refresh_on_accept``
  (spheres: the paper's K spheres, each voted without the faces taken before), else when
  its candidates ran out (cylinders and planes, whose detectors already take each find out
  of the voting before the next). When no kind has a candidate left, every kind whose last
  proposal saw a quarter more faces than are left (:data:`LOOK_AGAIN`) proposes again: on a
  machined part the chamfers' votes are lost among the planes' until the planes are taken.
  When that finds nothing either, a detector's optional ``rest(context, active)`` proposes
  what no Hough transform found (the plane detector: every flat patch), decided as every
  candidate is (under ``bytes`` only the patches that pay survive: a pocket's floors).
- **The loop** (:func:`run`) accepts the first candidate of the ranking until none is left
  or the caps are reached. The viewer steps the same states, so accepting its first
  candidate again and again gives exactly the CLI's result; undo is the previous state.

The paper's path is this loop with ``kinds=("sphere",)`` at one cube size.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from houghcore._blas import with_one_blas_thread
from houghcore.detectors.protocol import Shape
from houghcore.detectors.registry import BUILTIN
from houghcore.kinds import KINDS
from houghcore.model.soundness import AREA_TOLERANCE, forgiven
from houghcore.parameters import Parameters, budget_of, check_kinds, objective_of, rule_of
from houghcore.typed import Bool

if TYPE_CHECKING:
    from houghcore.detectors.pricing import RestPrice

#: Most primitives one run takes.
MAX_STEPS = 512


#: Samples of a candidate's own Hausdorff error.
ERROR_SAMPLES = 2000


#: A candidate needs at least this many faces.
MIN_FACES = 3


#: A kind with no candidate left looks again once this fraction of the faces it last looked
#: at has been taken by the others (see :meth:`EngineState.accept`).
LOOK_AGAIN = 0.25


#: The smallest region of the objective ``coverage``: a wall of two triangles is a plane too.
MIN_FACES_COVERAGE = 2


#: Tolerances (times the budget) the region is decided with until the error is within it.
SHRINK = (1.0, 0.95, 0.8)


#: Two candidates sharing more than this fraction of the smaller one's faces are one.
OVERLAP = 0.5


#: The kinds whose regions, checks and merges read a mesh cut finer as its uncut triangles
#: (:meth:`Context.coarse`, issue 18), as the sphere's fit does: an organic mesh's spheres. The
#: CAD kinds read the faces: a machined part cut finer gives its primitives already
#: (tests/detectors/test_invariance.py), and a part's own flat faces with vertices on their
#: straight edges would be cut facets too (octagonal_pocket: 30 faces fewer replaced).
UNCUT_KINDS = ("sphere",)

#: The kinds whose proposed faces keep no flat facet of several triangles that their surface
#: crosses at an angle (:func:`houghcore.detectors.regions.planar_seed`): a sphere through a
#: tube's two rims holds its flat annuli within the budget, and would be taken for both caps'
#: planes (the grow step already refuses such faces).
PLANAR_GATED_KINDS = ("sphere",)


@dataclass(frozen=True)
class Candidate:
    """A primitive the engine may take: its region decided by the budget, its own error,
    the exact bytes it saves (net of its own line) and how it was found."""

    primitive: Shape
    error: float  # own error / diagonal, by the run's rule (Hausdorff of its faces, or of its vertices: coverage)
    bytes_saved: int  # exact, on the written OBJ, net of its own line
    own_bytes: int
    provenance: dict = field(default_factory=dict)
    loop_vertices: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # its loop tokens
    area_change: float = 0.0  # its decoded patch's area less its faces', less what is forgiven (mesh units^2)
    roughness: float = 0.0  # its faces' noise (+) or chords (-) against its surface (soundness.Verdict, forgiven)
    hausdorff: float | None = None  # own Hausdorff error of its faces / diagonal (None: it is ``error``)
    seed: bytes = field(default=b"", compare=False, repr=False)  # the proposal it was decided from (seed_of)

    @property
    def kind(self) -> str:
        return self.primitive.kind

    @property
    def faces(self):
        return self.primitive.faces

    def as_dict(self) -> dict:
        d = {
            "kind": self.kind,
            "bytes_saved": self.bytes_saved,
            "own_bytes": self.own_bytes,
            "relative_error": self.error,
            "faces": len(self.faces),
        }
        if self.hausdorff is not None:  # the vertices' rule (coverage): both errors
            d["hausdorff_error"] = self.hausdorff
        return {**d, **{k: v for k, v in self.provenance.items() if k not in d}}  # never over the record


def seed_of(prim) -> bytes:
    """A proposal's identity: its kind, numbers, faces and provenance, exactly (a detector
    asked again proposes many of the same primitives: :meth:`EngineState.accept`)."""
    import hashlib
    import sys

    h = hashlib.blake2b(digest_size=16)
    h.update(prim.kind.encode())
    h.update(np.asarray(prim.numbers(), np.float64).tobytes())
    h.update(np.asarray(prim.faces, np.int64).tobytes())
    with np.printoptions(threshold=sys.maxsize, floatmode="unique"):  # arrays whole, to the last digit
        h.update(repr(sorted(prim.info.items())).encode())
    return h.digest()


#: The last meshes' working vertices, faces and face adjacency (:func:`_mesh_parts`).
_PARTS: list = []


def _mesh_parts(mesh):
    """The vertices and faces the engine works on (:func:`houghcore.io.objsize.working_parts`)
    and their face adjacency, computed once per mesh: the viewer starts a run at every cube
    size of one mesh, and the adjacency of a million faces takes seconds. The last two meshes
    are kept, by weak reference (a mesh's arrays are read-only, so the parts stay its own)."""
    import weakref

    from houghcore.detectors.regions import face_adjacency
    from houghcore.io.objsize import working_parts

    for ref, parts in _PARTS:
        if ref() is mesh:
            return parts
    vertices, faces = working_parts(mesh)
    adjacency = face_adjacency(vertices, faces)
    for array in (vertices, faces, adjacency.indptr, adjacency.indices):
        if array.flags.writeable:
            array.setflags(write=False)  # shared by every run on the mesh
    parts = (vertices, faces, adjacency)
    _PARTS[:] = [(weakref.ref(mesh), parts), *[(r, p) for r, p in _PARTS if r() is not None][:1]]
    return parts


def sphere_lines(mesh, frames):
    """The facets of ``mesh`` and their normal lines (``frames`` its faces'), which the sphere's
    votes are cast from (:func:`houghcore.detectors.facets.facet_lines`): the viewer shows the
    votes the engine's first round casts."""
    from houghcore.detectors.facets import facet_lines

    vertices, faces, adjacency = _mesh_parts(mesh)
    return facet_lines(frames, adjacency, vertices, faces)


def branch(memory):
    """A copy of a detectors' memory a new state may change without touching its parent's:
    every dict and list copied, down to their leaves (arrays, tuples, grids, fits), which are
    shared (a detector replaces them; it never changes one in place)."""
    if isinstance(memory, dict):
        return {k: branch(v) for k, v in memory.items()}
    if isinstance(memory, list):
        return [branch(v) for v in memory]
    return memory


class Context:
    """What every step of one run shares: the mesh, its frames, the parameters, the budget in
    mesh units, the exact sizer, the face adjacency, and the detectors' memory of the state
    that is proposing (:attr:`memory`: each :class:`EngineState` holds its own, and points
    this at it before its detectors are asked, so an undo and a different accept never see
    what a later state remembered: failed peaks, cast votes, fits)."""

    def __init__(self, mesh, params, frames=None, detectors=None) -> None:
        from houghcore.io.objsize import ObjSizer
        from houghcore.vote.normals import face_frames

        self.mesh = mesh
        self.params = params
        #: Kind -> detector, in the ranking's tie-break order.
        self.available = dict(BUILTIN if detectors is None else {d.kind: d for d in detectors})
        self.kinds = check_kinds(params.kinds, tuple(self.available))
        self.budget = budget_of(params)
        self.diagonal = float(mesh.diagonal)
        self.tolerance = self.budget * self.diagonal
        self.frames = frames if frames is not None else face_frames(mesh.vertices, mesh.faces)
        #: What within the budget means for a face and a candidate (:func:`houghcore.parameters.rule_of`):
        #: the two-sided Hausdorff of its faces under ``bytes``, its vertices and normals under ``coverage``.
        self.rule = rule_of(params)
        self.sizer = ObjSizer(mesh, budget=self.budget, rule=self.rule)  # the file records the budget and rule
        self.vertices, self.faces, self.adjacency = _mesh_parts(mesh)
        self.detectors = {k: self.available[k] for k in self.kinds}
        self.memory: dict = {k: {} for k in self.kinds}
        self.objective = objective_of(params)
        self._same: dict = {}  # (id, id) -> (a, b, similar): see _similar
        self._decoded: dict = {}  # a region's primitive and faces -> its decoded patch's error and area change
        self._sound: dict = {}  # a region's primitive and faces -> what regions.sound made of it: see settled
        self._price: RestPrice | None = None  # the hybrid's pricing (rest="decimate"): see saving
        self._pricing = None  # its making, started here on the idle core: see rest_price
        self._facets = None  # the facets' lines: see facets
        self._chords = None  # the faces' chord depths (coverage): see chords
        self._flats: np.ndarray | None = None  # the flat facets of several triangles: see flats
        self.min_faces = MIN_FACES if self.objective == "bytes" else MIN_FACES_COVERAGE
        # the area budget: the decoded model keeps the input's area within AREA_TOLERANCE
        self.area_allowance = AREA_TOLERANCE * float(self.frames.areas.sum())
        self.caps = {k: int(getattr(params, KINDS[k].cap or "_", 0) or 0) or MAX_STEPS for k in self.kinds}
        if params.rest == "decimate":
            self._pricing = self._start_pricing()

    def round_frames(self, active: Bool):
        """The face frames the cylinder, cone and torus detectors read: under ``coverage`` each
        face has its facet's centroid and normal (:func:`houghcore.detectors.facets.facet_frames`,
        the facets of the ``active`` faces: a coarse export's strip of a bore, or its
        trapezoid between two parallels of a groove, is one exact sample of its normals,
        whatever its triangles), under ``bytes`` the mesh's own."""
        if self.objective != "coverage":
            return self.frames
        from houghcore.detectors.facets import facet_frames

        return facet_frames(self.frames, self.facets().labels, active)

    def facets(self):
        """The mesh's facets and their normal lines
        (:class:`houghcore.detectors.facets.FacetLines`, made once): what the sphere's votes read."""
        if self._facets is None:
            self._facets = sphere_lines(self.mesh, self.frames)
        return self._facets

    def coarse(self, kind: str):
        """The mesh's triangles cut finer made whole again
        (:class:`houghcore.detectors.facets.Coarse`, of :meth:`facets`) for a region of ``kind``
        (:data:`UNCUT_KINDS`), or None: the pieces its region takes whole, the triangles its
        check and a merge's refit read."""
        return self.facets().coarse if kind in UNCUT_KINDS else None

    def flats(self, kind: str):
        """The mesh's flat facets of as many (uncut) triangles as a primitive needs (its
        ``min_faces``), a label per face (:func:`houghcore.detectors.regions.flat_facets`, made
        once) for a region of ``kind`` (:data:`PLANAR_GATED_KINDS`), or None."""
        if kind not in PLANAR_GATED_KINDS:
            return None
        if self._flats is None:
            from houghcore.detectors.regions import flat_facets

            facets = self.facets()
            units = facets.coarse.owner if facets.coarse is not None else np.arange(len(facets.labels))
            self._flats = flat_facets(facets.labels, units, self.min_faces)
        return self._flats

    def chords(self):
        """How far each face may leave a surface between its corners under the rule ``vertices``
        and how far it may turn from it at a corner (:func:`houghcore.detectors.regions.chord_bounds`,
        made once), None under ``hausdorff``."""
        if self.rule == "hausdorff":
            return None
        if self._chords is None:
            from houghcore.detectors.regions import chord_bounds

            self._chords = chord_bounds(self.vertices, self.faces, self.frames, self.adjacency, self.facets().labels)
        return self._chords

    def not_curved(self, patches: list, taken: tuple) -> list:
        """The flat patches (the plane detector's ``rest``) of which no curved primitive taken
        fits every face (under ``coverage``, :func:`houghcore.detectors.regions.fits`): a strip
        of two coplanar triangles left beside a cylinder, a cone or a sphere that its vertices
        and normals lie on is a chord of that surface, no plane of its own (issue 18). Under
        ``bytes`` all of them."""
        if self.rule == "hausdorff":
            return list(patches)
        from houghcore.detectors.regions import fits

        curved = [c.primitive for c in taken if not KINDS[c.kind].flat]
        chords = self.chords()
        return [
            p
            for p in patches
            if not any(
                fits(q, self.vertices, self.faces, self.frames, self.tolerance, np.asarray(p.faces), chords)
                for q in curved
            )
        ]

    # ------------------------------------------------------------------ candidates
    def saving(self, prim, gone: Bool, lines, own: int, ids, size: int) -> int:
        """Bytes taking ``prim`` (``own`` bytes of line and frames, loop tokens ``ids``) saves
        when the faces ``gone`` are taken, its own included: on the written OBJ, exactly
        (``rest="keep"``), or against the decimated cost of its region in the hybrid
        (``rest="decimate"``, :class:`houghcore.detectors.pricing.RestPrice`, made once per run;
        at most the exact saving: decimating a region never costs more than keeping it)."""
        exact = size - self.sizer.size(gone, written=lines.plus(own, ids))
        if self.params.rest == "keep":
            return exact
        price = self.rest_price()
        compact = price.compact(self.sizer.loops(prim))
        return min(exact, price.saving(prim.faces, gone, lines, own, compact, ids))  # decimating never costs more

    def rest_price(self):
        """The hybrid's pricing (:class:`houghcore.detectors.pricing.RestPrice`), made once per
        run: on a thread of its own from the context's making
        (:func:`houghcore._threads.in_background`), while the detectors propose on this one
        (it is the decimation, nearest-face search and k-d tree of the whole mesh, which
        release the GIL), and waited for at the first candidate it prices."""
        if self._price is None:
            self._price = (self._pricing or self._start_pricing()).result()
            self._pricing = None
        return self._price

    def _start_pricing(self):
        """The making of :meth:`rest_price`'s pricing, started on a thread of its own."""
        from houghcore._threads import in_background
        from houghcore.detectors.pricing import RestPrice

        v, f, sizer = self.vertices, self.faces, self.sizer
        return in_background(RestPrice, v, f, self.tolerance, sizer.vbytes, sizer.number_format)

    def cannot_pay(self, got) -> bool:
        """Is the region ``got`` (before :func:`houghcore.detectors.regions.sound`) sure to save
        no byte in the hybrid (objective ``bytes``, ``rest="decimate"``), whatever its repair?
        :meth:`saving` is at most the pricing's, which is at most
        :meth:`houghcore.detectors.pricing.RestPrice.most` of any of its faces (``sound`` only
        drops faces: :meth:`houghcore.kinds._base.Kind.rebuild` on a part of them) and of the
        line and newline its rebuild writes at least (:meth:`houghcore.kinds._base.Kind.line_floor`;
        its loop frames and tokens cost more still). Under one byte, its ``net`` is at most 0:
        :meth:`decide` refuses it as it would after the repair and the pricing, at less cost
        (the tray: 60 of its 116 regions that pay nothing, before their repair)."""
        if self.objective != "bytes" or self.params.rest != "decimate":
            return False
        own = KINDS[got.kind].line_floor(got, self.sizer.number_format) + 1
        return self.rest_price().most(got.faces, own) < 1

    def decide(self, prim, active: Bool, removed: Bool, lines, size: int, provenance=None):
        """The :class:`Candidate` of a proposed primitive on the ``active`` faces, or None when
        its region is empty, its error exceeds the budget or (objective ``bytes``) it saves no
        bytes.

        ``lines`` is the :class:`houghcore.io.objsize.Written` of the primitives taken (their
        lines and ``#loop`` records)."""
        from houghcore.detectors.regions import region

        m = self.mesh
        for shrink in SHRINK:  # a sample between the test points may
            got = region(
                prim,
                self.vertices,
                self.faces,
                self.frames,
                self.adjacency,
                active,
                shrink * self.tolerance,
                rule=self.rule,
                chords=self.chords(),
                coarse=self.coarse(prim.kind),
                flats=self.flats(prim.kind),
            )  # still exceed: test a little tighter
            if got is None or len(got.faces) < self.min_faces or self.cannot_pay(got):
                return None
            settled = self.settled(got)
            if settled is None or len(settled[0].faces) < self.min_faces:  # no repair of it decodes
                return None
            got, verdict = settled
            change = verdict.area_change + forgiven(verdict.roughness, self.objective)
            if abs(change) > self.area_allowance:
                return None
            gone = removed.copy()
            gone[got.faces] = True
            own = self.sizer.primitive_bytes(got)
            ids = self.sizer.loop_vertices(got)
            net = self.saving(got, gone, lines, own, ids, size)
            if net <= 0 and self.objective == "bytes":
                return None
            err = primitive_error(m, got, rule=self.rule)
            if err <= self.budget:
                break
        else:
            return None
        seed = seed_of(prim) if provenance is None else b""  # a proposal as the detector made it
        prim = got
        prov = dict(provenance if provenance is not None else prim.info)
        both = primitive_error(m, got) if self.rule != "hausdorff" else None
        return Candidate(prim, err, int(net), int(own), prov, ids, change, verdict.roughness, both, seed)

    def settled(self, got):
        """``(primitive, verdict)``: the region of ``got`` repaired until it decodes
        (:func:`houghcore.detectors.regions.sound`), or None. Made once per region: the check
        reads only the region and the mesh, and a candidate untouched by an acceptance is
        decided again with the same region (on the cow, half of the checks). Only the faces
        the repair kept and the verdict are kept: the primitive is ``got`` rebuilt on them, so
        its record (``info``: another peak may propose the same region) and its arrays are
        its own (a rebuild reads only the surface and the faces: one on the last faces is the
        repair's chain of them)."""
        from houghcore.detectors.regions import sound

        key = (got.kind, got.obj_line("%.17g"), np.asarray(got.faces, np.int64).tobytes())
        hit = self._sound.get(key, False)
        if hit is False:
            made = sound(
                got,
                self.vertices,
                self.faces,
                self.frames,
                self.adjacency,
                self.tolerance,
                self.sizer.loops,
                self.coarse(got.kind),
            )
            hit = self._sound[key] = None if made is None else (np.array(made[0].faces, np.int64), made[1])
            return made
        if hit is None:
            return None
        kept, verdict = hit
        if np.array_equal(kept, got.faces):
            return got, verdict
        return KINDS[got.kind].rebuild(got, kept.copy(), self.vertices, self.faces), verdict  # the repair's faces

    def rebyte(self, cand: Candidate, removed: Bool, lines, size: int):
        """``cand`` with its bytes counted against a new state (None when it no longer pays,
        objective ``bytes``)."""
        gone = removed.copy()
        gone[cand.faces] = True
        ids = self.sizer.loop_vertices(cand.primitive)  # also for a candidate made outside (the viewer's)
        net = self.saving(cand.primitive, gone, lines, cand.own_bytes, ids, size)
        if net <= 0 and self.objective == "bytes":
            return None
        return replace(cand, bytes_saved=int(net), loop_vertices=ids)

    def decoded(self, cand: Candidate) -> Candidate | None:
        """``cand`` with the area change of the patch ``decode`` builds for it (from its loops
        alone, at the default segments), or None when that patch leaves the budget of its
        faces either way (:func:`houghcore.model.soundness.patch_error`). Measured once per
        region, and only when its loops lie off its surface: loops on it (an exact part) are
        decoded on the surface itself, which the region's check already measured."""
        from houghcore.model.decode import check_segments
        from houghcore.model.skirt import ROUNDING
        from houghcore.model.soundness import patch_error

        prim = cand.primitive
        loops = self.sizer.loops(prim)
        rim = self.vertices[np.concatenate(loops)] if loops else np.zeros((0, 3))
        span = float(np.ptp(rim, axis=0).max()) if len(rim) else 0.0
        if not len(rim) or KINDS[prim.kind].distance(prim, rim).max() <= ROUNDING * span:
            return cand  # loops on the surface: decoded as checked (a graph over it, its faces within the budget)
        key = (prim.kind, prim.obj_line("%.17g"), np.asarray(prim.faces, np.int64).tobytes())
        hit = self._decoded.get(key)
        if hit is None:
            segments = check_segments(prim, [self.vertices[lp] for lp in loops], self.frames.areas[prim.faces].sum())
            hit = self._decoded[key] = patch_error(
                prim, loops, self.vertices, self.faces, segments=segments, rule=self.rule
            )
        err, area = hit  # the patch's area less the faces'
        if err > self.tolerance:
            return None
        return replace(cand, area_change=area + forgiven(cand.roughness, self.objective))

    def propose(self, kind: str, active: Bool, removed: Bool, lines, size: int, known=None) -> list:
        """The candidates of one kind on the active faces: proposed, decided, the same surface
        seen twice merged, overlapping ones reduced to the best. ``known``: as in
        :meth:`candidates`."""
        raw = self.detectors[kind].propose(self, active)
        return self.candidates(kind, raw, active, removed, lines, size, known)

    def candidates(self, kind: str, raw, active: Bool, removed: Bool, lines, size: int, known=None) -> list:
        """``raw`` primitives of ``kind`` decided (:meth:`decide`), the same surface seen twice
        merged, overlapping ones reduced to the best.

        ``known``: seed (:func:`seed_of`) -> a candidate decided from that very proposal whose
        faces are all still in the mesh (the accept's own bookkeeping); such a proposal is not
        decided again, only its bytes counted again (:meth:`rebyte`): its region grows over
        the same faces, so its decision is the one it had."""
        known = known or {}
        out = []
        for p in raw:
            hit = known.get(seed_of(p)) if known else None
            c = (
                self.rebyte(hit, removed, lines, size)
                if hit is not None
                else self.decide(p, active, removed, lines, size)
            )
            if c is not None:
                out.append(c)
        return self._dedupe(out, active, removed, lines, size)

    def _dedupe(self, cands: list, active, removed, lines, size) -> list:
        """Best first, each candidate kept unless it is the same surface as a kept one of its
        kind and the two merged (refitted on the union) pay more, or it shares more than
        :data:`OVERLAP` of its faces with a kept one."""
        from houghcore.detectors.regions import merged

        kept: list = []
        owner = np.full(len(self.faces), -1, np.int64)  # face -> kept candidate
        for c in sorted(cands, key=self.order_key):
            mine = owner[c.faces]
            shared = np.bincount(mine[mine >= 0], minlength=len(kept)) if (mine >= 0).any() else None
            drop = False
            for i, k in enumerate(kept):
                if k.kind == c.kind and self._similar(k.primitive, c.primitive):
                    u = merged(k.primitive, c.primitive, self.vertices, self.faces, self.coarse(c.kind))
                    u = self.decide(u, active, removed, lines, size, k.provenance) if u is not None else None
                    if u is not None and self.order_key(u)[:1] <= self.order_key(k)[:1]:
                        owner[k.faces[owner[k.faces] == i]] = -1
                        kept[i] = u
                        owner[u.faces[owner[u.faces] < 0]] = i
                        drop = True
                        break
                if shared is not None and shared[i] > OVERLAP * min(len(k.faces), len(c.faces)):
                    drop = True
                    break
            if not drop:
                free = c.faces[owner[c.faces] < 0]
                owner[free] = len(kept)
                kept.append(c)
        return sorted(kept, key=self.order_key)

    def _similar(self, a, b) -> bool:
        """:func:`houghcore.detectors.regions.similar` within the budget, remembered per pair of
        primitives (the same candidates meet again in every step's de-duplication)."""
        from houghcore.detectors.regions import similar

        key = (id(a), id(b))
        hit = self._same.get(key)
        if hit is None or hit[0] is not a or hit[1] is not b:
            hit = self._same[key] = (a, b, similar(a, b, self.tolerance))
        return hit[2]

    def order_key(self, c: Candidate) -> tuple:
        """The ranking: the largest saving first (objective ``bytes``) or the most faces
        first (``coverage``), then (``coverage``) the smaller own Hausdorff error of the faces:
        of two kinds on the same faces, both within the budget (a short chamfer is a cone and,
        within 0.02 % of the diagonal, a sphere too; a coarse boss's facets are chords of its
        cylinder and of the sphere through its two rims), the one the faces lie on. Then the kinds' registration
        order, the first face, the count."""
        order = list(self.available)
        coverage = self.objective == "coverage"
        return (
            -len(c.faces) if coverage else -c.bytes_saved,
            (c.error if c.hausdorff is None else c.hausdorff) if coverage else 0.0,
            order.index(c.kind) if c.kind in order else len(order),
            -c.bytes_saved,
            int(c.faces[0]),
            len(c.faces),
        )


@dataclass(frozen=True)
class EngineState:
    """One step of a run: immutable, so the viewer's undo is the previous state."""

    context: Context
    active: np.ndarray
    taken: tuple = ()
    pool: dict = field(default_factory=dict)
    size: int = 0
    seen: dict = field(default_factory=dict)  # kind -> faces in the mesh when it last proposed
    memory: dict = field(default_factory=dict)  # the detectors' memory as of this state (see Context)

    @property
    def primitives(self) -> tuple:
        return tuple(c.primitive for c in self.taken)

    def count(self, kind: str) -> int:
        return sum(c.kind == kind for c in self.taken)

    def ranking(self) -> tuple:
        """Every candidate the caps still allow, best first."""
        ctx = self.context
        if len(self.taken) >= MAX_STEPS:
            return ()
        room = ctx.area_allowance - self.area_drift
        out = [
            c
            for k in ctx.kinds
            if self.count(k) < ctx.caps[k]
            for c in self.pool.get(k, ())
            if abs(c.area_change) <= room
        ]
        return tuple(sorted(out, key=ctx.order_key))

    @property
    def area_drift(self) -> float:
        """The taken primitives' area changes, as absolute values (the area budget spent)."""
        return float(sum(abs(c.area_change) for c in self.taken))

    @property
    def line_bytes(self) -> int:
        """Bytes of the taken primitives' lines (and loop frames)."""
        return sum(c.own_bytes for c in self.taken)

    @property
    def written(self):
        """The :class:`houghcore.io.objsize.Written` of the taken primitives."""
        from houghcore.io.objsize import Written

        w = Written()
        for c in self.taken:
            w = w.plus(c.own_bytes, c.loop_vertices)
        return w

    @with_one_blas_thread
    def accept(self, cand: Candidate) -> EngineState:
        """Take ``cand``: its faces leave the mesh (and stop voting), candidates that shared
        faces or vertices with it are decided again on what is left, and its kind proposes
        again on the faces still in the mesh (see the module notes for when).

        Its exact saving is counted first, then its patch as ``decode`` builds it is measured
        against its faces (:meth:`Context.decoded`); a candidate that no longer pays (the
        numbering of the vertices moved since it was ranked), whose decoded patch leaves the
        budget or whose decoded area change exceeds the area budget left leaves the pool, and
        nothing is taken.
        """
        ctx = self.context
        exact = ctx.rebyte(cand, ~self.active, self.written, self.size)
        if exact is not None:
            exact = ctx.decoded(exact)
        if exact is not None and abs(exact.area_change) > ctx.area_allowance - self.area_drift:
            exact = None  # its patch as decoded would spend more than the area budget left
        if exact is None:
            pool = {k: tuple(c for c in v if c is not cand) for k, v in self.pool.items()}
            kind, left = cand.kind, int(self.active.sum())
            if pool.get(kind) == () and self.count(kind) < ctx.caps[kind] and self.seen.get(kind, 0) > left:
                # its kind has nothing left, and faces were taken since it last looked: it looks
                # again, as after an accept (a pipe's inner wall, concentric with the outer one
                # taken, is proposed only now); once per set of faces, so refusals end
                memory = ctx.memory = branch(self.memory)
                removed = ~self.active
                pool[kind] = tuple(ctx.propose(kind, self.active, removed, self.written, self.size))
                return EngineState(ctx, self.active, self.taken, pool, self.size, {**self.seen, kind: left}, memory)
            return EngineState(ctx, self.active, self.taken, pool, self.size, self.seen, self.memory)
        cand = exact
        memory = ctx.memory = branch(self.memory)  # this state's detectors remember in their own copy
        active = self.active.copy()
        active[cand.faces] = False
        active.setflags(write=False)
        removed = ~active
        taken = self.taken + (cand,)
        lines = self.written.plus(cand.own_bytes, cand.loop_vertices)
        size = ctx.sizer.size(removed, written=lines)
        faces = ctx.faces
        touched = np.zeros(len(ctx.vertices), bool)
        touched[faces[cand.faces].reshape(-1)] = True
        pool = {}
        known: dict = {}  # kind -> seed -> a candidate as decided from it, its faces all left
        for kind in ctx.kinds:
            redecided = []
            known[kind] = {}
            for c in self.pool.get(kind, ()):
                if c.primitive is cand.primitive:
                    continue
                if not active[c.faces].all():  # it lost faces: decide its region again
                    d = ctx.decide(c.primitive, active, removed, lines, size, c.provenance)
                elif touched[faces[c.faces].reshape(-1)].any():  # shares vertices: count again
                    d = ctx.rebyte(c, removed, lines, size)
                    d = replace(d, seed=b"") if d is not None else None  # decided beside faces now gone
                else:
                    d = c  # ranked on its bytes so far
                    if c.seed:  # decided on this very neighbourhood: a proposal of it again is this
                        known[kind][c.seed] = c
                if d is not None:
                    redecided.append(d)
            pool[kind] = tuple(ctx._dedupe(redecided, active, removed, lines, size))
        left = int(active.sum())
        seen = dict(self.seen)

        def open_(k) -> bool:
            return sum(c.kind == k for c in taken) < ctx.caps.get(k, MAX_STEPS)

        def again(k) -> None:
            pool[k] = tuple(ctx.propose(k, active, removed, lines, size, known.get(k)))  # the faces taken stop voting
            seen[k] = left

        kind = cand.kind
        if kind in pool and open_(kind) and (ctx.detectors[kind].refresh_on_accept or not pool[kind]):
            again(kind)
        if not any(pool.get(k) for k in ctx.kinds if open_(k)):
            # nothing left to take: every kind that last looked at more faces looks again (a
            # part's chamfers are lost among its planes' votes until the planes are taken)
            for k in ctx.kinds:
                if open_(k) and left <= (1 - LOOK_AGAIN) * seen.get(k, 0):
                    again(k)
        if not any(pool.get(k) for k in ctx.kinds if open_(k)):
            for k in ctx.kinds:  # then what no Hough found (a detector's ``rest``; under bytes what pays)
                found = ctx.detectors[k].rest(ctx, active) if open_(k) else None
                if found is not None:
                    found = ctx.not_curved(found, taken)
                    pool[k] = tuple(ctx.candidates(k, found, active, removed, lines, size))
        return EngineState(ctx, active, taken, pool, size, seen, memory)


@with_one_blas_thread
def start(mesh, params=None, *, frames=None, detectors=None) -> EngineState:
    """The first state of a run: nothing taken, every kind's candidates on the whole mesh.

    ``detectors``: the detectors the run may ask (one per kind, in the ranking's tie-break
    order); default the built-in ones (:data:`houghcore.detectors.registry.BUILTIN`).
    ``params.kinds`` picks among them."""
    from houghcore.io.objsize import Written

    ctx = Context(mesh, params or Parameters(), frames, detectors)
    active = np.ones(mesh.n_faces, bool)
    active.setflags(write=False)
    removed = ~active
    size = ctx.sizer.size(removed)
    # every kind proposes before any is decided: the hybrid's pricing, which the first decision
    # waits for, is being made on the other core meanwhile (Context.rest_price)
    raw = {k: ctx.detectors[k].propose(ctx, active) for k in ctx.kinds}
    pool = {k: tuple(ctx.candidates(k, raw[k], active, removed, Written(), size)) for k in ctx.kinds}
    return EngineState(ctx, active, (), pool, size, {k: mesh.n_faces for k in ctx.kinds}, ctx.memory)


@dataclass(frozen=True)
class EngineResult:
    """What a run found: the primitives in the order taken, one :class:`Candidate` each,
    the final state and the budget (fraction of the diagonal)."""

    primitives: tuple
    steps: tuple
    state: EngineState
    budget: float

    @property
    def rule(self) -> str:
        """What the run held within the budget (:func:`houghcore.parameters.rule_of`), as the
        written file records it."""
        return self.state.context.rule

    @property
    def grid(self):
        """The sphere detector's finest grid (None without spheres)."""
        ev = self.state.memory.get("sphere", {}).get("grids")
        return ev[-1] if ev else None


def run(mesh, params=None, *, frames=None, progress=None, detectors=None) -> EngineResult:
    """The one loop: accept the best candidate until none is left (see the module notes);
    ``detectors`` as in :func:`start`."""
    state = start(mesh, params, frames=frames, detectors=detectors)
    while True:
        if progress:
            progress(len(state.taken), MAX_STEPS)
        ranking = state.ranking()
        if not ranking:
            break
        state = state.accept(ranking[0])
    return EngineResult(state.primitives, state.taken, state, state.context.budget)


def primitive_error(mesh, prim, *, rule: str = "hausdorff") -> float:
    """The primitive's own two-sided Hausdorff error (its faces against the patch of its
    surface they stand for) over the diagonal; with ``rule="vertices"`` (the objective
    ``coverage``) the largest distance of its faces' vertices to the surface instead: a
    coarse export's facets are chords of the true surface, their corners on it.

    The patch is the projection of the faces onto the surface (radial for spheres and
    cylinders, orthogonal for planes, :mod:`houghcore.model.patches`), so every patch point lies
    within the surface distance of the face point it comes from: the patch-to-faces side is
    at most the faces-to-surface side, and the error is the largest surface distance over the
    faces. That is sampled at the vertices, centroids, edge midpoints, each kind's feature
    points and :data:`ERROR_SAMPLES` area-uniform points (fixed seed), as in
    :func:`houghcore.assess.error.hausdorff`.
    """
    from houghcore.model.patches import draw_samples, face_areas, surface_kind

    v = np.asarray(mesh.vertices, np.float64)
    f = np.asarray(mesh.faces, np.int64)[np.asarray(prim.faces, np.int64)]
    tri = v[f]
    if rule == "vertices":
        d = KINDS[prim.kind].distance(prim, tri.reshape(-1, 3))
        return float(d.max() / mesh.diagonal) if len(d) else 0.0
    pts = [
        tri.reshape(-1, 3),
        tri.mean(axis=1),
        0.5 * (tri + np.roll(tri, -1, axis=1)).reshape(-1, 3),
        surface_kind(prim).features(prim, tri),
    ]
    areas = face_areas(v, f)
    if areas.sum() > 0:
        pts.append(draw_samples(v, f, areas, ERROR_SAMPLES, np.random.default_rng(0))[0])
    d = KINDS[prim.kind].distance(prim, np.concatenate(pts))  # to the surface: the patch is
    return float(d.max() / mesh.diagonal) if len(d) else 0.0  # the faces' projection on it


__all__ = ["Candidate", "Context", "EngineResult", "EngineState", "primitive_error", "run", "sphere_lines", "start"]
