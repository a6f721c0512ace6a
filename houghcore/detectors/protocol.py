"""What a detector is to the engine (:class:`Detector`), the registry of kinds, the objectives and
the error budget a run is asked for."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from houghcore.typed import Bool, Int

if TYPE_CHECKING:
    from houghcore.detectors.engine import Context

#: Default error budget: a fraction of the bounding-box diagonal (see :func:`budget_of`).
DEFAULT_MAX_ERROR = 0.005


class Detector(Protocol):
    """A primitive kind's detector.

    ``kind`` names it; ``refresh_on_accept`` (default False) asks for a new proposal after
    each of its candidates is accepted, not only when they run out. ``propose(context, active)``
    returns primitives (with ``faces`` and a JSON-ready ``info`` holding the provenance) on
    the ``active`` faces. An optional ``rest(context, active)`` proposes, with the objective
    ``coverage``, what is left when no kind's ``propose`` finds anything more.
    """

    kind: str

    def propose(self, context: Context, active: Bool) -> list: ...


_REGISTRY: dict = {}


def register(detector):
    """Register a detector for its kind (once; the last registration of a kind wins)."""
    _REGISTRY[detector.kind] = detector
    return detector


def registered() -> dict:
    """Kind -> detector, in registration order (the tie-break order of the ranking)."""
    from houghcore.detectors import registry as detectors  # noqa: F401  (registers the built-in kinds)

    return dict(_REGISTRY)


def all_kinds() -> tuple:
    return tuple(registered())


def check_kinds(kinds) -> tuple:
    """``kinds`` as a tuple of registered kinds; ``"all"`` means every kind the engine has."""
    known = all_kinds()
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


def budget_of(params) -> float:
    """The error budget of ``params`` as a fraction of the diagonal (the default when unset)."""
    e = DEFAULT_MAX_ERROR if params.max_error is None else float(params.max_error)
    if not (e > 0 and np.isfinite(e)):
        raise ValueError(f"max_error must be a positive fraction of the diagonal, got {params.max_error}")
    return e


class Shape(Protocol):
    """What the engine reads of a primitive: its kind, the input faces it replaces and its line."""

    @property
    def kind(self) -> str: ...

    @property
    def faces(self) -> Int: ...

    def obj_line(self, number_format: str) -> str: ...
