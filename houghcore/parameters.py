"""What decides a detection, at the bottom of the core: :class:`Parameters` (checked on
construction), the error budget (:func:`budget_of`), the objectives, the kinds of surface a run
may ask for and the accumulator grid the parameters ask for (:func:`make_grid`). Everything
above reads them; this module imports nothing of the engine, and nothing but the standard
library when it is imported: the command line reads its defaults before it parses (numpy and
the grid are loaded by :func:`make_grid`)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from functools import partial
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from houghcore.detectors.cone.detector import ConeOptions
    from houghcore.detectors.cylinder.detector import CylinderOptions
    from houghcore.detectors.plane import PlaneOptions
    from houghcore.detectors.sphere import SphereOptions
    from houghcore.detectors.torus.detector import TorusOptions
    from houghcore.vote.grid import VoxelGrid

#: Default error budget: a fraction of the bounding-box diagonal (see :func:`budget_of`).
DEFAULT_MAX_ERROR = 0.005


#: ``rest`` values: keep the faces no primitive takes (the paper's), or decimate them.
RESTS = ("keep", "decimate")


def check_rest(rest) -> str:
    """``rest`` validated: one of :data:`RESTS`."""
    if rest not in RESTS:
        raise ValueError(f"rest must be one of {', '.join(RESTS)}, got {rest!r}")
    return str(rest)


def all_kinds() -> tuple:
    """Every kind of surface the engine has (:data:`houghcore.kinds.KINDS`), in its ranking order."""
    from houghcore.kinds import KINDS

    return tuple(KINDS)


def check_kinds(kinds, known: tuple | None = None) -> tuple:
    """``kinds`` as a tuple of ``known`` kinds (default :func:`all_kinds`); ``"all"`` means
    every one of them."""
    known = all_kinds() if known is None else tuple(known)
    if isinstance(kinds, str):
        kinds = known if kinds == "all" else tuple(k.strip() for k in kinds.split(",") if k.strip())
    kinds = tuple(dict.fromkeys(kinds))
    bad = [k for k in kinds if k not in known]
    if bad or not kinds:
        raise ValueError(
            f"kinds must be some of {', '.join(known)} (or all), got {', '.join(map(str, kinds)) or 'none'}"
        )
    return kinds


#: What the run maximises. ``bytes`` (the paper's simplification): a candidate must make the
#: written file smaller, best saving first. ``coverage`` (shape detection, as a RANSAC
#: detector): every candidate within the budget is taken, the most faces first, even one that
#: costs a few bytes more than its triangles (a small fillet whose every vertex a neighbour's
#: loop keeps); the bytes are still counted and reported.
OBJECTIVES = ("bytes", "coverage")


def objective_of(params) -> str:
    """The objective of ``params`` (``bytes`` when it has none), checked."""
    obj = getattr(params, "objective", "bytes")
    if obj not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}, got {obj!r}")
    return obj


def rule_of(params) -> str:
    """What fits within the budget means for ``params``' objective (the rule a written file
    records, :data:`houghcore.model.budget.RULES`): under ``bytes`` (simplification of the mesh
    as given) ``hausdorff``, the two-sided Hausdorff of a primitive's faces; under ``coverage``
    (shape detection) ``vertices``, its faces' vertices within the budget of its surface and
    their normals agreeing with it (CGAL's epsilon and normal threshold), so a coarse
    export's facets, chords of the true surface, still give it."""
    return "vertices" if objective_of(params) == "coverage" else "hausdorff"


def budget_of(params) -> float:
    """The error budget of ``params`` as a fraction of the diagonal (the default when unset)."""
    e = DEFAULT_MAX_ERROR if params.max_error is None else float(params.max_error)
    if not (e > 0 and math.isfinite(e)):
        raise ValueError(f"max_error must be a positive fraction of the diagonal, got {params.max_error}")
    return e


#: Each kind's options record, ``Parameters`` field -> (module, class); imported when asked:
#: ``houghcore --help`` reads this module and must not compile the detectors' kernels.
_OPTION_CLASSES = {
    "sphere": ("houghcore.detectors.sphere", "SphereOptions"),
    "cylinder": ("houghcore.detectors.cylinder.detector", "CylinderOptions"),
    "plane": ("houghcore.detectors.plane", "PlaneOptions"),
    "cone": ("houghcore.detectors.cone.detector", "ConeOptions"),
    "torus": ("houghcore.detectors.torus.detector", "TorusOptions"),
}


def _default_options(name: str):
    from importlib import import_module

    module, cls = _OPTION_CLASSES[name]
    return getattr(import_module(module), cls)()


#: The :class:`Parameters` field of each kind's options -> its default (a new record each call).
OPTIONS = {name: partial(_default_options, name) for name in _OPTION_CLASSES}


def options_record(name: str, value: dict):
    """The options of the :data:`OPTIONS` field ``name`` from their JSON form (a saved
    workspace's or sidecar's): keys the record does not have are dropped, lists become tuples."""
    from dataclasses import fields

    default = OPTIONS[name]()
    known = {f.name for f in fields(default)}
    return type(default)(**{k: tuple(v) if isinstance(v, list) else v for k, v in value.items() if k in known})


#: Cubes along the longest bounding-box edge when neither cell size nor resolution is given.
DEFAULT_RESOLUTION = 48


@dataclass(frozen=True)
class Parameters:
    """Everything that decides a detection; recorded in the provenance sidecar.

    Parameters
    ----------
    cell_size : float, optional
        Cube edge ``s`` in mesh units. Takes precedence over ``resolution``.
    resolution : int, optional
        Cubes along the longest bounding-box edge; default :data:`DEFAULT_RESOLUTION`.
    origin, shape : optional
        Explicit grid origin (3,) and shape (3,); default the bounding-box minimum and
        ``ceil(extent / s)``.
    spheres, cylinders, planes, cones, tori : int
        The most primitives of each kind to take; 0 (the default for every kind): as many as
        pay within the budget. The paper's Table I is ``spheres=1``.
    sphere, cylinder, plane, cone, torus : options
        Each kind's detector tuning (:class:`houghcore.detectors.sphere.SphereOptions`,
        :class:`houghcore.detectors.cylinder.detector.CylinderOptions`,
        :class:`houghcore.detectors.plane.PlaneOptions`,
        :class:`houghcore.detectors.cone.detector.ConeOptions`,
        :class:`houghcore.detectors.torus.detector.TorusOptions`); default their defaults.
    peaks_per_sphere : int
        Peaks fitted per scale each time the spheres are voted.
    min_distance : int
        Non-maximum suppression radius in cubes.
    area_weighted : bool
        Votes weighted by face area instead of 1 per face.
    kinds : tuple of str
        Primitive kinds (:func:`all_kinds`); default the paper's spheres.
    max_error : float, optional
        The error budget, a fraction of the bounding-box diagonal: no primitive is taken
        whose own Hausdorff error exceeds it, and a primitive takes every connected face
        within it (:mod:`houghcore.detectors.regions`). None: :data:`DEFAULT_MAX_ERROR`.
    objective : str
        ``"bytes"`` (default, the paper's): a primitive must make the file smaller, the
        largest saving first; ``"coverage"``: every primitive within the budget, the most
        faces first (:data:`OBJECTIVES`).
    rest : {"keep", "decimate"}
        The faces no primitive takes: ``"keep"`` (default, the paper's) writes them as they
        are; ``"decimate"`` (the hybrid) decimates them within the budget, the loops locked
        (:func:`houghcore.model.hybrid.decimate_rest`), and the engine then takes a primitive
        only where it saves bytes against the decimated cost of its region
        (:mod:`houghcore.detectors.pricing`).
    """

    cell_size: float | None = None
    resolution: int | None = None
    origin: tuple | None = None
    shape: tuple | None = None
    spheres: int = 0
    peaks_per_sphere: int = 6
    min_distance: int = 2
    area_weighted: bool = False
    sphere: SphereOptions = field(default_factory=OPTIONS["sphere"])
    kinds: tuple = ("sphere",)
    cylinders: int = 0
    planes: int = 0
    max_error: float | None = None
    objective: str = "bytes"
    rest: str = "keep"
    cones: int = 0
    tori: int = 0
    cylinder: CylinderOptions = field(default_factory=OPTIONS["cylinder"])
    plane: PlaneOptions = field(default_factory=OPTIONS["plane"])
    cone: ConeOptions = field(default_factory=OPTIONS["cone"])
    torus: TorusOptions = field(default_factory=OPTIONS["torus"])

    def __post_init__(self) -> None:
        check_rest(self.rest)
        objective_of(self)
        budget_of(self)

    def as_dict(self) -> dict:
        """JSON-ready, with the budget in force as ``budget`` (a fraction of the diagonal) and
        what was held within it as ``rule`` (:func:`rule_of`)."""
        d = asdict(self)
        d["sphere"] = asdict(self.sphere)
        d["budget"] = budget_of(self)
        d["rule"] = rule_of(self)  # what fits within it means (the written file's #budget rule)
        return d


def make_grid(bounds, params: Parameters) -> VoxelGrid:
    """The accumulator grid the parameters ask for, over the mesh bounding box ``(2, 3)``."""
    from houghcore.vote.grid import VoxelGrid

    if params.cell_size is not None:
        return VoxelGrid.from_cell_size(bounds, params.cell_size, origin=params.origin, shape=params.shape)
    grid = VoxelGrid.from_resolution(bounds, params.resolution or DEFAULT_RESOLUTION, origin=params.origin)
    if params.shape is not None:
        grid = replace(grid, shape=tuple(params.shape))
    return grid


__all__ = [
    "DEFAULT_MAX_ERROR",
    "DEFAULT_RESOLUTION",
    "OBJECTIVES",
    "RESTS",
    "Parameters",
    "all_kinds",
    "budget_of",
    "check_kinds",
    "check_rest",
    "make_grid",
    "objective_of",
    "rule_of",
    "options_record",
    "OPTIONS",
]
