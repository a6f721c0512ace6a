"""The tuning every detector shares, checked on construction: the assignment of faces to a fitted
primitive (:class:`Options`) and, for the kinds that vote on the direction sphere, its grid
(:class:`DirectionOptions`). Each kind's options add their own fields and defaults."""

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
