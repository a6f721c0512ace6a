"""What an analysis is of (:class:`EngineKey`) and what the candidate list shows of it (:class:`Shown`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple


class EngineKey(NamedTuple):
    """What an engine state depends on: the kind of the list (a kind or "all"), the user's cube
    size (None: the engine's scales) and the accepted substitutions, in order."""

    kind: str
    cell_size: float | None
    accepted: tuple


@dataclass(frozen=True)
class Shown:
    """The candidate list on screen: the engine state of ``key`` (a
    ``houghcore.detectors.engine.EngineState``), its sphere ``evidence`` (grid index ->
    ``(grid, votes, ...)``) and the ``candidates`` listed (its ranking, rejected ones left out,
    cut at ``top``)."""

    key: EngineKey
    state: Any
    evidence: Any
    candidates: tuple


__all__ = ["EngineKey", "Shown"]
