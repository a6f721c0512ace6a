"""What a detector is to the engine (:class:`Detector`), what it reads of a run
(:class:`Inputs`) and what the engine reads of a primitive (:class:`Shape`). The built-in
detectors are :data:`houghcore.detectors.registry.BUILTIN`; the parameters, the budget and the
objectives are :mod:`houghcore.parameters`."""

from __future__ import annotations

from typing import Any, Protocol

from houghcore.typed import Bool, Faces, Int, Points


class Inputs(Protocol):
    """What a detector reads of a run (:class:`houghcore.detectors.engine.Context` is one): the
    mesh and its working parts, its face frames, the parameters, the budget (a fraction of the
    diagonal, and in mesh units ``tolerance``) and the detector's own memory (its kind's key)."""

    mesh: Any
    params: Any
    frames: Any
    vertices: Points
    faces: Faces
    budget: float
    tolerance: float
    diagonal: float
    memory: dict


class Detector:
    """A primitive kind's detector: subclass it, name its ``kind`` and give it to the engine
    (:func:`houghcore.detectors.engine.start`'s ``detectors``; the built-in ones are
    :data:`houghcore.detectors.registry.BUILTIN`). It proposes primitives; it knows nothing of
    bytes or budgets, which the engine decides.

    Attributes
    ----------
    kind : str
        The kind of surface it proposes (a key of :data:`houghcore.kinds.KINDS`).
    refresh_on_accept : bool
        Propose again after each of its candidates is accepted, not only when they run out.
    """

    kind: str = ""
    refresh_on_accept: bool = False

    def propose(self, context: Inputs, active: Bool) -> list:
        """Primitives (with ``faces`` and a JSON-ready ``info`` holding the provenance) on the
        ``active`` faces."""
        raise NotImplementedError

    def rest(self, context: Inputs, active: Bool) -> list | None:
        """What is left to propose (with the objective ``coverage``, or what pays under
        ``bytes``) when no kind's :meth:`propose` finds anything more; None (the default):
        this kind has no such step."""
        return None


class Shape(Protocol):
    """What the engine reads of a primitive: its kind, the input faces it replaces and its line."""

    @property
    def kind(self) -> str: ...

    @property
    def faces(self) -> Int: ...

    def obj_line(self, number_format: str) -> str: ...
