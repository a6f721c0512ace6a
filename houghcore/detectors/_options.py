"""What the detectors share: their tuning, checked on construction (the assignment of faces to a
fitted primitive, :class:`Options`; for the kinds that vote on the direction sphere, its grid,
:class:`DirectionOptions`; for the round surfaces, their gates, :class:`SurfaceOptions`), and the
shape of what a step finds (:class:`Fit`). Each kind adds its own fields and defaults."""

from __future__ import annotations

from dataclasses import dataclass

from houghcore.detectors._inputs import check_options


@dataclass(frozen=True)
class Options:
    """What every kind's assignment of faces shares.

    Parameters
    ----------
    min_faces : int
        A primitive must replace at least this many faces.
    tolerance_sigmas, min_tolerance : float
        Distance tolerance: this many robust standard deviations of the residuals, at least
        ``min_tolerance`` (of the diagonal, or of the primitive's own size: see each kind).
    min_angle, max_angle : float
        Degrees: the bounds the kind puts on the angle between a face normal and the
        primitive's (see each kind).
    """

    min_faces: int = 8
    tolerance_sigmas: float = 3.0
    min_tolerance: float = 2e-3
    min_angle: float = 0.0
    max_angle: float = 45.0

    def __post_init__(self) -> None:
        check_options(self)


@dataclass(frozen=True)
class DirectionOptions(Options):
    """:class:`Options` and the direction sphere the kind's first Hough votes on.

    Parameters
    ----------
    directions, smoothing, peak_separation : int, float, float
        Direction grid size, Gaussian width of its votes (grid spacings), degrees between peaks.
    """

    directions: int = 4096
    smoothing: float = 1.0
    peak_separation: float = 6.0


@dataclass(frozen=True)
class SurfaceOptions(DirectionOptions):
    """:class:`DirectionOptions` and the gates of the round surfaces (cylinders, cones, tori).

    Parameters
    ----------
    max_tolerance : float
        The distance tolerance is at most this times the primitive's radius (its mean radius,
        its tube radius).
    min_patch : float
        Connected patches smaller than this fraction of the largest are dropped.
    min_arc, min_coverage : float
        Gates: degrees of turn about the axis; the assigned area over the area of the surface
        the primitive claims.
    max_rounds : int
        Voting rounds (the faces taken leave between rounds).
    resolution : int
        Cells of the 2-D Hough across the axis, along its longer side.
    """

    resolution: int = 96
    max_tolerance: float = 0.05
    min_patch: float = 0.05
    min_arc: float = 60.0
    min_coverage: float = 0.5
    max_rounds: int = 3


@dataclass(frozen=True)
class AxialOptions(SurfaceOptions):
    """:class:`SurfaceOptions` of the surfaces whose normals are checked against their own at each
    face (cones and tori; a cylinder bounds the angle to its radial direction instead).

    Parameters
    ----------
    max_normal : float
        Degrees between a face normal and the surface's.
    """

    max_normal: float = 25.0


class Fit:
    """What a detector's step found for one primitive: the primitive (the field named by the
    class's ``PRIMITIVE``) and its evidence; :attr:`faces` are the primitive's."""

    PRIMITIVE = ""

    @property
    def primitive(self):
        return getattr(self, self.PRIMITIVE)

    @property
    def faces(self):
        return self.primitive.faces
