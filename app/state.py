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

from psygnal import evented

from .colors import DEFAULT_STYLES, LayerStyle

#: The 3-D view's layers, in drawing order (the same names as ``app.scene_view.LAYERS``).
LAYERS = ("mesh", "normals", "volume", "peak_cell", "peaks", "lines", "candidate", "accepted")

#: Peaks listed, and fitted in the worker, per analysis.
TOP_PEAKS = 20


#: Layers hidden until asked for: the normals, and the voting lines of the current peak.
HIDDEN_BY_DEFAULT = ("normals", "lines")


def default_layers() -> dict[str, LayerStyle]:
    """The palette of :mod:`app.colors`, with the on-request layers hidden."""
    return {name: replace(style, visible=name not in HIDDEN_BY_DEFAULT)
            for name, style in DEFAULT_STYLES.items()}


@dataclass(frozen=True)
class Substitution:
    """One sphere accepted (or rejected) for the faces it replaces.

    ``cell`` and ``cell_size`` name the accumulator peak it came from; a rejected peak is
    excluded from the peak search again only on a grid of the same cube size.
    ``info`` is the fit's provenance (as in the CLI's sidecar) and takes no part in equality.
    """

    center: tuple[float, float, float]
    radius: float
    faces: tuple[int, ...]
    cell: tuple[int, int, int]
    cell_size: float
    votes: float = 0.0
    info: dict = field(default_factory=dict, compare=False, hash=False)

    @classmethod
    def from_fit(cls, fit, cell_size: float) -> "Substitution":
        s = fit.sphere
        return cls(tuple(float(v) for v in s.center), float(s.radius), tuple(int(v) for v in s.faces),
                   tuple(int(v) for v in fit.cell), float(cell_size), float(fit.votes), dict(s.info))

    def sphere(self):
        """The :class:`houghcore.primitives.Sphere` (with its provenance) for export."""
        import numpy as np

        from houghcore.primitives import Sphere

        return Sphere(np.asarray(self.center), self.radius, np.asarray(self.faces, np.int64), info=dict(self.info))

    def as_dict(self) -> dict:
        return {"center": list(self.center), "radius": self.radius, "faces": list(self.faces),
                "cell": list(self.cell), "cell_size": self.cell_size, "votes": self.votes, "info": self.info}

    @classmethod
    def from_dict(cls, d: dict) -> "Substitution":
        center = tuple(float(v) for v in d["center"])
        cell = tuple(int(v) for v in d["cell"])
        if len(center) != 3 or len(cell) != 3:
            raise ValueError("a substitution needs a 3-number centre and a 3-integer cell")
        return cls(center, float(d["radius"]), tuple(int(v) for v in d["faces"]), cell,
                   float(d["cell_size"]), float(d.get("votes", 0.0)), dict(d.get("info", {})))


@dataclass(frozen=True)
class PeakRow:
    """One line of the peak list. ``status``: "pending" (not fitted yet), "sphere", "none",
    "failed" (the analysis stopped on an error before fitting it)."""

    rank: int                               # 1-based
    cell: tuple[int, int, int]
    votes: float
    center: tuple[float, float, float]
    radius: float | None = None
    faces: int | None = None
    status: str = "pending"


@dataclass(frozen=True)
class MeshInfo:
    name: str
    n_vertices: int
    n_faces: int
    diagonal: float
    sha256: str = ""


@evented(equality_operators={"candidate": operator.is_})
@dataclass
class AppState:
    # -- inputs --------------------------------------------------------------------------
    mesh_path: str = ""
    cell_size: float = 0.0                  # cube edge s, mesh units
    peak_index: int = 0                     # 0-based index into ``peaks``
    accepted: tuple = ()                    # Substitution, in acceptance order
    rejected: tuple = ()
    layers: dict = field(default_factory=default_layers)
    normals_length: float = 0.03            # fraction of the bounding-box diagonal
    volume_threshold: float = 0.25          # fraction of the largest vote
    show_scalar_bar: bool = True
    # -- results (written by the controller only) ----------------------------------------
    mesh: MeshInfo | None = None
    cell_size_range: tuple = (0.001, 1.0)   # slider bounds for this mesh
    grid_shape: tuple = ()
    peaks: tuple = ()                       # PeakRow
    max_votes: float = 0.0                  # largest vote of the accumulator shown
    candidate: object = None                # houghcore.sphere.SphereFit of the current peak
    table: object = None                    # houghcore.metrics.TableRow (live Table I)
    busy: str = ""                          # what is computing ("" when idle)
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
