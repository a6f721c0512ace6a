"""The budget a simplified OBJ was made within, recorded in the file, and the check its reader makes.

A file with primitives (:func:`houghcore.io.export.simplified_obj_text`) carries one record
after the input's header lines, before the first ``v`` record::

    #budget rule=hausdorff fraction=0.005 tolerance=0.0123

``fraction`` is the budget as a fraction of the input's bounding-box diagonal (what
``--max-error`` asked), ``tolerance`` the same in mesh units (the reader does not know the
input's diagonal), ``rule`` what was held within it (:func:`houghcore.parameters.rule_of`):
``hausdorff`` (objective ``bytes``), every primitive's own two-sided Hausdorff error (the
engine's, :func:`houghcore.detectors.engine.primitive_error`); ``vertices`` (``coverage``),
the replaced faces' vertices within the budget of the primitive's surface and their normals
agreeing with it: the decoded model is within the budget of the input's vertices, and its
distance to a coarse export's facets may exceed the budget by their chord error. Under either
rule every loop vertex (a vertex of the replaced faces) lies within ``tolerance`` of its
primitive's surface, and that is what a reader checks (:func:`check_loops`).

A file without the record (written before it existed) names no budget, and any positive
budget was allowed, so no default is sound: the check is skipped for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from houghcore.typed import Float

#: The record's tag.
TAG = "#budget"

#: The rules a budget may name (see the module notes).
RULES = ("hausdorff", "vertices")

#: Relative slack on the recorded tolerance (its own printing, a welded soup's vertex moves).
RELATIVE_SLACK = 1e-6

#: How far past its budget a file's decoded model may lie: the tessellation of its patches
#: (``decode`` tessellates each primitive within this share of the budget,
#: :func:`houghcore.model.decode.budget_segments`).
TESSELLATION_SLACK = 0.1


@dataclass(frozen=True)
class Budget:
    """The budget of a simplified OBJ: ``fraction`` of the diagonal, ``tolerance`` in mesh units."""

    fraction: float
    tolerance: float
    rule: str = "hausdorff"

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"unknown {TAG} rule {self.rule!r}; expected one of {', '.join(RULES)}")
        for name in ("fraction", "tolerance"):  # a mesh of no extent has a tolerance of 0
            x = float(getattr(self, name))
            if not (math.isfinite(x) and (x > 0 or (x == 0 and name == "tolerance"))):
                raise ValueError(f"a {TAG}'s {name} must be a positive number, got {getattr(self, name)!r}")
            object.__setattr__(self, name, x)

    @classmethod
    def of(cls, fraction: float, diagonal: float, rule: str = "hausdorff") -> Budget:
        """The budget ``fraction`` of a mesh whose bounding-box diagonal is ``diagonal``."""
        return cls(float(fraction), float(fraction) * float(diagonal), rule)

    def record(self) -> str:
        """The record's line, without its newline: the fraction as given (its shortest exact
        form), the tolerance to 9 digits (within :data:`RELATIVE_SLACK` of the engine's)."""
        return f"{TAG} rule={self.rule} fraction={self.fraction!r} tolerance={self.tolerance:.9g}"


def parse_budget(line: str) -> Budget:
    """The :class:`Budget` of a ``#budget`` record.

    Raises
    ------
    ValueError
        Not ``rule=``, ``fraction=`` and ``tolerance=`` once each (and nothing else), an
        unknown rule, or a number that is not positive and finite.
    """
    parts = line.split()
    if not parts or parts[0] != TAG:
        raise ValueError(f"not a {TAG} record")
    fields: dict[str, str] = {}
    for tok in parts[1:]:
        key, eq, value = tok.partition("=")
        if not eq or key not in ("rule", "fraction", "tolerance") or key in fields:
            raise ValueError(f"a {TAG} record holds rule=, fraction= and tolerance= once each, got {tok[:40]!r}")
        fields[key] = value
    if len(fields) != 3:
        missing = sorted({"rule", "fraction", "tolerance"} - set(fields))
        raise ValueError(f"a {TAG} record needs {', '.join(k + '=' for k in missing)}")
    try:
        fraction, tolerance = float(fields["fraction"]), float(fields["tolerance"])
    except ValueError:
        raise ValueError(f"a {TAG} record's fraction and tolerance must be numbers") from None
    return Budget(fraction, tolerance, fields["rule"])


def quantum(number_format: str) -> tuple[float, float]:
    """``(absolute, relative)`` rounding of a number printed with ``number_format``: half a unit
    of its last digit (``%.6f``: ``(5e-7, 0)``; ``%.9g``: ``(0, 5e-9)``)."""
    fmt = number_format.strip()
    digits = int(fmt[2:-1]) if fmt[:2] == "%." and fmt[2:-1].isdigit() else 17
    if fmt.endswith("f"):
        return 0.5 * 10.0**-digits, 0.0
    return 0.0, 0.5 * 10.0 ** (1 - max(digits, 1))


def rounding_slack(prim, points, number_format: str) -> Float:
    """How far printing may have moved each of ``points`` off ``prim``'s surface: the first-order
    change of :meth:`surface_distance` under each number of the primitive's line moved by its
    rounding, summed, plus a point's own rounding, doubled (for the second order).

    Parameters
    ----------
    prim : a primitive record of :mod:`houghcore.kinds`
        As read back (its numbers already rounded).
    points : (n, 3) float64
    number_format : str
        The format the file's numbers were printed in (:func:`houghcore.io._parse.detect_number_format`
        of its ``v`` records).
    """
    from houghcore.model.text import primitive_of

    absolute, relative = quantum(number_format)
    p = np.asarray(points, np.float64).reshape(-1, 3)
    base = prim.surface_distance(p)
    nums = [float(x) for x in prim.numbers()]
    total = np.sqrt(3.0) * (absolute + relative * np.abs(p).max(axis=1))
    for j, x in enumerate(nums):
        step = absolute + relative * abs(x)
        if step == 0:
            continue
        moved = list(nums)
        moved[j] = x + step
        try:
            other = primitive_of(prim.kind, moved)
        except ValueError:  # at the edge of its range (a half-angle near 90 degrees): the other side
            moved[j] = x - step
            try:
                other = primitive_of(prim.kind, moved)
            except ValueError:
                continue
        total = total + np.abs(other.surface_distance(p) - base)
    return 2.0 * total


def check_loops(primitives, loops, budget: Budget, number_format: str) -> tuple[int, float, float] | None:
    """The first primitive with a loop vertex off its surface by more than the budget allows,
    as ``(index, distance, allowed)``; None when every loop vertex lies within it.

    A vertex is allowed :attr:`Budget.tolerance` times ``1 +`` :data:`RELATIVE_SLACK`, plus
    what printing its coordinates and the primitive's numbers may have moved it
    (:func:`rounding_slack`). The surface is the primitive's unbounded one
    (:meth:`surface_distance`): its extent in the file is its loops'.
    """
    for i, (prim, lps) in enumerate(zip(primitives, loops)):
        if not len(lps):
            continue
        pts = np.concatenate([np.asarray(lp, np.float64).reshape(-1, 3) for lp in lps])
        with np.errstate(all="ignore"):
            d = prim.surface_distance(pts)
            allowed = budget.tolerance * (1 + RELATIVE_SLACK) + rounding_slack(prim, pts, number_format)
        bad = ~(d <= allowed)  # NaN is bad
        if bad.any():
            k = int(np.argmax(np.where(bad, np.nan_to_num(d - allowed, nan=np.inf), -np.inf)))
            return i, float(d[k]), float(allowed[k])
    return None


__all__ = [
    "RELATIVE_SLACK",
    "RULES",
    "TAG",
    "TESSELLATION_SLACK",
    "Budget",
    "check_loops",
    "parse_budget",
    "quantum",
    "rounding_slack",
]
