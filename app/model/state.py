"""The viewer's single source of truth: one psygnal-evented dataclass and its small records.

Every field emits ``state.events.<field>(new, old)`` when assigned a different value.
Two kinds of fields live here:

* **inputs** the user changes through a view (cell size, current peak, layer styles,
  normals length, volume threshold) or through the controller's edit commands (accepted
  and rejected substitutions, so every edit goes through the undo history);
* **results** only the controller writes (grid shape, peak rows, candidate fit, Table I
  row, busy/status/error text). Views read them and redraw; they never write them.

Records are frozen and hold plain Python values (tuples, floats), so equality is cheap and
exact and no event fires for an unchanged value. The candidate ``SphereFit`` is compared by
identity (it holds numpy arrays).
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, ClassVar

from psygnal import evented

from app.model.styles import DEFAULT_STYLES, LayerStyle
from houghcore.parameters import all_kinds

if TYPE_CHECKING:
    from psygnal import SignalGroup

#: The 3-D view's layers, in drawing order (the same names as ``app.views.scene.view.LAYERS``).
LAYERS = ("mesh", "normals", "volume", "peak_cell", "peaks", "lines", "candidate", "accepted", "error")

#: Primitive kinds the candidate list can come from (the peaks panel's kind selector): the
#: core's kinds, in its order.
KINDS = all_kinds()
#: The kind selector's "every kind": one ranking of all the core's kinds, as ``--kinds all``.
ALL = "all"
KIND_CHOICES = (*KINDS, ALL)


def kinds_of(kind: str) -> tuple:
    """The engine's kinds behind a choice of the selector ("all": every kind)."""
    return tuple(KINDS) if kind == ALL else (kind,)


def kind_words(kind: str, n: int = 1) -> str:
    """How texts name the candidates of ``kind``: "sphere", "cylinders", "primitive" (all); a
    kind's plural is its own (:attr:`houghcore.kinds.Kind.plural_name`: "tori")."""
    from houghcore.kinds import KINDS as TABLE

    if kind == ALL:
        return "primitive" if n == 1 else "primitives"
    known = TABLE.get(kind)
    return kind if n == 1 else known.plural_name if known is not None else kind + "s"


#: How the heat volume can be drawn (the layers panel's selector; app.views.scene.view.VOLUME_MODES).
VOLUME_MODES = ("cubes", "glyphs", "mip", "slices")

#: The mesh axis the camera keeps upwards (the View menu's "Up axis", figure mode's --up).
UP_AXES = ("z", "y")

#: Rows listed at most (the engine's ranking, best first, is cut here for display only).
TOP_PEAKS = 200


#: Layers hidden until asked for: the normals, the voting lines of the current peak and the
#: heat map of the distance to the simplified model.
HIDDEN_BY_DEFAULT = ("normals", "lines", "error")


def default_layers() -> dict[str, LayerStyle]:
    """The default styles (:mod:`app.model.styles`), with the on-request layers hidden."""
    return {name: replace(style, visible=name not in HIDDEN_BY_DEFAULT) for name, style in DEFAULT_STYLES.items()}


def as_cell(value) -> tuple[int, int, int]:
    """An accumulator cell ``(i, j, k)`` (numpy ints, a list, ...) as three Python ints."""
    i, j, k = value
    return int(i), int(j), int(k)


@dataclass(frozen=True)
class Substitution:
    """One primitive accepted (or rejected) for the faces it replaces, and its provenance.

    ``primitive`` is the houghcore primitive of any of the engine's kinds (:data:`KINDS`), with
    its faces and the fit's provenance in its ``info`` (as in the CLI's sidecar). A sphere's
    ``cell`` and ``cell_size`` name the accumulator peak it came from (a rejected peak is
    excluded from the peak search again only on a grid of the same cube size); another kind's
    are ``(0, 0, 0)`` and 0, and its ``votes`` its face count.

    Equality and hashing go by the primitive's exact OBJ record (``record``, its kind's line
    at full precision), its faces and the peak provenance, never by ``info``. A record is
    written and parsed by its kind module (:data:`houghcore.kinds.KINDS`).
    """

    primitive: Any = field(compare=False, repr=False)
    cell: tuple[int, int, int] = (0, 0, 0)
    cell_size: float = 0.0
    votes: float = 0.0
    kind: str = field(init=False)
    record: str = field(init=False)
    faces: tuple[int, ...] = field(init=False)

    def __post_init__(self) -> None:
        prim = self.primitive
        if prim.kind not in KINDS:
            raise ValueError(f"unknown primitive kind {prim.kind!r}; expected one of {KINDS}")
        object.__setattr__(self, "kind", str(prim.kind))
        object.__setattr__(self, "record", prim.obj_line(RECORD_FORMAT))
        object.__setattr__(self, "faces", tuple(int(v) for v in prim.faces))
        object.__setattr__(self, "cell", tuple(int(v) for v in self.cell))
        object.__setattr__(self, "cell_size", float(self.cell_size))
        object.__setattr__(self, "votes", float(self.votes))

    @classmethod
    def from_candidate(cls, cand) -> Substitution:
        """From a :class:`houghcore.detectors.engine.Candidate` (its primitive and provenance:
        a peak's cell, cube size and votes when its kind's candidates are the accumulator's
        peaks, :attr:`houghcore.kinds.Kind.from_peaks`)."""
        from app.model.primitives import from_peaks

        prim = cand.primitive
        if not from_peaks(prim.kind):
            return cls.from_primitive(prim)
        prov = cand.provenance
        cell = as_cell(prov.get("cell", (0, 0, 0)))
        return cls(prim, cell, float(prov.get("cell_size", 0.0)), float(prov.get("votes", 0.0)))

    @classmethod
    def from_primitive(cls, prim) -> Substitution:
        """From a primitive found without a peak (a cylinder, plane, cone, torus): votes are
        its face count."""
        return cls(prim, (0, 0, 0), 0.0, float(len(prim.faces)))

    def as_dict(self) -> dict:
        """The workspace record: the kind, its exact OBJ record, faces, peak provenance, info."""
        return {
            "kind": self.kind,
            "record": self.record,
            "faces": list(self.faces),
            "cell": list(self.cell),
            "cell_size": self.cell_size,
            "votes": self.votes,
            "info": dict(self.primitive.info),
        }

    @classmethod
    def from_dict(cls, d: dict) -> Substitution:
        """Inverse of :meth:`as_dict`; also reads the records of workspaces written before
        (:func:`_old_primitive`).

        Raises
        ------
        ValueError
            An unknown kind, or a record that makes no valid primitive of it.
        """
        import numpy as np

        kind = str(d.get("kind", "sphere"))  # a record without "kind" (the oldest) is a sphere
        if kind not in KINDS:
            raise ValueError(f"unknown primitive kind {kind!r}; expected one of {KINDS}")
        cell = tuple(int(v) for v in d.get("cell", (0, 0, 0)))
        if len(cell) != 3:
            raise ValueError("a substitution needs a 3-integer cell")
        faces = np.asarray([int(v) for v in d["faces"]], np.int64)
        prim = _record_primitive(kind, str(d["record"])) if "record" in d else _old_primitive(kind, d)
        prim = replace(prim, faces=faces, info=_provenance(kind, d.get("info", {})))
        return cls(prim, cell, float(d.get("cell_size", 0.0)), float(d.get("votes", 0.0)))


#: How a substitution's record writes its numbers: exactly (a float's shortest round trip).
RECORD_FORMAT = "%.17g"


def _record_primitive(kind: str, line: str):
    """The primitive of ``kind`` whose OBJ record is ``line``, parsed by its kind module."""
    from houghcore.kinds import KINDS as TABLE

    known = TABLE[kind]
    parts = line.split()
    if not parts or parts[0] != known.tag:
        raise ValueError(f"not a {kind} record: {line[:60]!r}")
    nums = [float(v) for v in parts[1:]]
    prim = known.parse(nums)
    if prim is None:
        raise ValueError(known.count_error(len(nums)))
    return prim


def _old_primitive(kind: str, d: dict):
    """The primitive of a record written before substitutions kept their OBJ record
    (workspace version 1): a sphere as ``center``/``radius``, a cylinder or plane as
    ``params`` (its ``as_dict`` fields), any other kind as ``params = {"line": ...}``
    (:data:`_OLD_TOP`, :data:`_OLD_PARAMS`)."""
    if kind in _OLD_TOP:
        return _OLD_TOP[kind](d)
    p = dict(d["params"])
    need, build = _OLD_PARAMS.get(kind, (("line",), None))
    missing = set(need) - set(p) - {"outline"}
    if missing:
        raise ValueError(f"a {kind} substitution needs {', '.join(sorted(missing))}")
    if build is None:
        return _record_primitive(kind, str(p["line"]))
    return build(p)


def _old_sphere(d: dict):
    """A sphere of workspace version 1: its ``center`` and ``radius`` beside the record's keys."""
    import numpy as np

    from houghcore.kinds import Sphere

    center = [float(v) for v in d["center"]]
    if len(center) != 3:
        raise ValueError("a substitution needs a 3-number centre")
    return Sphere(np.asarray(center), float(d["radius"]))


def _old_cylinder(p: dict):
    """A cylinder of workspace version 1 from its ``params``."""
    import numpy as np

    from houghcore.kinds import Cylinder

    return Cylinder(
        np.asarray(p["axis_point"], float),
        np.asarray(p["axis"], float),
        float(p["radius"]),
        float(p["h0"]),
        float(p["h1"]),
    )


def _old_plane(p: dict):
    """A plane of workspace version 1 from its ``params`` (its outline may be missing)."""
    import numpy as np

    from houghcore.kinds import Plane

    return Plane(
        np.asarray(p["normal"], float), float(p["offset"]), np.asarray(p.get("outline", []), float).reshape(-1, 3)
    )


def _provenance(kind: str, info) -> dict:
    """A saved substitution's ``info`` without the primitive record's own keys
    (:meth:`houghcore.kinds.sphere.Sphere.record_keys`), which a primitive refuses in its
    provenance: workspaces saved before a flat patch's face count became ``seed_faces``
    hold ``"faces"`` there."""
    from houghcore.kinds import Cone, Cylinder, Plane, Sphere, Torus

    cls = {c.kind: c for c in (Sphere, Cylinder, Plane, Cone, Torus)}.get(kind, Sphere)
    return {k: v for k, v in dict(info).items() if k not in cls.record_keys()}


#: How workspace version 1 kept a substitution's primitive, by kind (a frozen format: the kinds
#: it names are the kinds it had). A sphere's parameters among the record's own keys:
_OLD_TOP = {"sphere": _old_sphere}
#: The parameters a cylinder or plane substitution of workspace version 1 kept in ``params``,
#: and what builds it from them; any other kind kept its exact OBJ line as ``{"line": ...}``.
_OLD_PARAMS = {
    "cylinder": (("axis_point", "axis", "radius", "h0", "h1"), _old_cylinder),
    "plane": (("normal", "offset", "outline"), _old_plane),
}


@dataclass(frozen=True)
class PeakRow:
    """One line of the peak list. ``status``: "pending" (not fitted yet), "sphere", "none",
    "failed" (the analysis stopped on an error before fitting it); a cylinder or plane row has
    status and ``kind`` "cylinder" or "plane" and its parameters in ``summary``."""

    rank: int  # 1-based
    cell: tuple[int, int, int]
    votes: float
    center: tuple[float, float, float]
    radius: float | None = None
    faces: int | None = None
    status: str = "pending"
    kind: str = "sphere"  # a cylinder or plane row is always fitted
    summary: str = ""  # a cylinder's or plane's parameters, for the list
    error: float | None = None  # the candidate's own error / diagonal (engine)
    bytes_saved: int | None = None  # exact bytes it saves on the written OBJ (engine)
    cell_size: float | None = None  # a sphere's cube size (its scale)


@dataclass(frozen=True)
class MeshInfo:
    name: str
    n_vertices: int
    n_faces: int
    diagonal: float
    sha256: str = ""


@evented(equality_operators={"candidate": operator.is_, "curve": operator.is_, "error_report": operator.is_})
@dataclass
class AppState:
    if TYPE_CHECKING:  # added by @evented: one signal per field (``events.<field>``)
        events: ClassVar[SignalGroup]

    # -- inputs --------------------------------------------------------------------------
    mesh_path: str = ""
    cell_size: float = 0.0  # cube edge s, mesh units
    peak_index: int = 0  # 0-based index into ``peaks``
    accepted: tuple = ()  # Substitution, in acceptance order
    rejected: tuple = ()
    layers: dict = field(default_factory=default_layers)
    normals_length: float = 0.03  # fraction of the bounding-box diagonal
    volume_threshold: float = 0.25  # fraction of the largest vote
    kind: str = "sphere"  # primitive kind of the candidate list (KIND_CHOICES: a kind, or "all")
    show_scalar_bar: bool = True
    volume_mode: str = "cubes"  # how the votes are drawn (VOLUME_MODES)
    up_axis: str = "z"  # the mesh axis shown upwards: "z" or "y" (UP_AXES)
    dragging: bool = False  # the cube-size slider is held down (a drag)
    # -- results (written by the controller only) ----------------------------------------
    mesh: MeshInfo | None = None
    cell_size_range: tuple = (0.001, 1.0)  # slider bounds for this mesh
    cell_size_floor: float = 0.0  # the smallest cube size whose grid fits in memory (0: any)
    grid_shape: tuple = ()
    peaks: tuple = ()  # PeakRow
    max_votes: float = 0.0  # largest vote of the accumulator shown
    candidate: object = None  # houghcore.detectors.engine.Candidate of the current row
    curve: object = None  # its RadiusCurve (a sphere's, from the detector's fit)
    table: object = None  # houghcore.assess.metrics.TableRow (live Table I)
    error_report: object = None  # houghcore.assess.error.ErrorReport of the current result
    budget: float = 0.0  # the engine's error budget E, fraction of the diagonal (0: unknown)
    own_errors: tuple = ()  # each primitive taken: its own error over its faces / diagonal
    busy: str = ""  # what is computing ("" when idle), with the step it reported
    busy_counts: tuple = ()  # (done, total) of that step when it has counts, else ()
    status: str = ""
    error: str = ""
    can_undo: bool = False
    can_redo: bool = False

    # -- small helpers views use to assign ------------------------------------------------
    def set_layer(self, name: str, **changes) -> None:
        """Replace one layer's style (``visible=``, ``color=``, ``opacity=``)."""
        if name not in self.layers:
            raise KeyError(f"unknown layer {name!r}; layers are {', '.join(LAYERS)}")
        self.layers = {**self.layers, name: replace(self.layers[name], **changes)}

    @property
    def current_peak(self) -> PeakRow | None:
        return self.peaks[self.peak_index] if 0 <= self.peak_index < len(self.peaks) else None

    def removed_faces(self):
        """Sorted face indices the accepted spheres replace."""
        import numpy as np

        if not self.accepted:
            return np.zeros(0, np.int64)
        return np.unique(np.concatenate([np.asarray(s.faces, np.int64) for s in self.accepted]))
