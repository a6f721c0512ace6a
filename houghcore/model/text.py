"""The text form of the primitives read back: one OBJ comment line each (``#sphere``, ``#cylinder``,
``#plane``, ``#cone``, ``#torus``; :mod:`houghcore.model.primitives` writes them)."""

from __future__ import annotations

import numpy as np

from houghcore.model.primitives import Cone, Cylinder, Plane, Sphere, Torus


def parse_primitive_line(line: str) -> Sphere | Cylinder | Plane | Cone | Torus | None:
    """Read a primitive back from its OBJ comment line; ``None`` when the line is not one."""
    parts = line.strip().split()
    if parts and parts[0] in _PARSERS:
        return _parse_other(parts)
    if not parts or parts[0] != "#sphere" or len(parts) != 5:
        return None
    try:
        cx, cy, cz, r = (float(v) for v in parts[1:])
        return Sphere(np.array([cx, cy, cz]), r)
    except ValueError:
        return None


def _parse_cylinder(nums: list[float]) -> Cylinder | None:
    if len(nums) != 9:
        return None
    return Cylinder(np.array(nums[0:3]), np.array(nums[3:6]), nums[6], nums[7], nums[8])


def _parse_plane(nums: list[float]) -> Plane | None:
    if len(nums) == 4:
        return Plane(np.array(nums[:3]), nums[3])
    if len(nums) < 5 or nums[4] != int(nums[4]) or len(nums) != 5 + 3 * int(nums[4]):
        return None
    return Plane(np.array(nums[:3]), nums[3], np.array(nums[5:]).reshape(-1, 3))


def _parse_cone(nums: list[float]) -> Cone | None:
    if len(nums) != 9:
        return None
    return Cone(np.array(nums[0:3]), np.array(nums[3:6]), nums[6], nums[7], nums[8])


def _parse_torus(nums: list[float]) -> Torus | None:
    if len(nums) != 8:
        return None
    return Torus(np.array(nums[0:3]), np.array(nums[3:6]), nums[6], nums[7])


_PARSERS = {"#cylinder": _parse_cylinder, "#plane": _parse_plane, "#cone": _parse_cone, "#torus": _parse_torus}


def primitive_of(kind: str, numbers) -> Sphere | Cylinder | Plane | Cone | Torus:
    """The primitive of ``kind`` whose line holds ``numbers`` (its ``numbers()``).

    Raises
    ------
    ValueError
        An unknown kind, the wrong count, or numbers that make no valid primitive.
    """
    nums = [float(v) for v in numbers]
    if kind == "sphere":
        if len(nums) != 4:
            raise ValueError(f"a sphere has 4 numbers, got {len(nums)}")
        return Sphere(np.array(nums[:3]), nums[3])
    parse = _PARSERS.get("#" + kind)
    prim = parse(nums) if parse is not None else None
    if prim is None:
        raise ValueError(f"no {kind} of {len(nums)} numbers")
    return prim


#: The comment tags of every primitive line :func:`parse_primitive_line` reads.
PRIMITIVE_TAGS = ("#sphere", *_PARSERS)


def _parse_other(parts: list[str]):
    """``#cylinder``, ``#plane``, ``#cone`` and ``#torus`` lines (``#sphere`` is read by
    parse_primitive_line itself); a line whose numbers make no valid primitive is None."""
    try:
        return _PARSERS[parts[0]]([float(v) for v in parts[1:]])
    except ValueError:
        return None
