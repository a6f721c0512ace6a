"""The text form of the primitives read back: one OBJ comment line each (``#sphere``, ``#cylinder``,
``#plane``, ``#cone``, ``#torus``; each kind's record writes its own (``obj_line``, its module in
:mod:`houghcore.kinds`), each kind's :meth:`houghcore.kinds._base.Kind.parse` reads its own)."""

from __future__ import annotations

from houghcore.kinds import KINDS, Primitive


def primitive_tags() -> tuple[str, ...]:
    """The comment tags of every primitive line :func:`parse_primitive_line` reads: those of
    the kinds registered now (:data:`houghcore.kinds.KINDS`; a kind registered later is read
    too)."""
    return tuple(kind.tag for kind in KINDS.values())


def _by_tag(tag: str):
    return next((kind for kind in KINDS.values() if kind.tag == tag), None)


#: The comment tags of the built-in kinds' lines (:func:`primitive_tags` for the kinds
#: registered at any time).
PRIMITIVE_TAGS = primitive_tags()


def parse_primitive_line(line: str) -> Primitive | None:
    """Read a primitive back from its OBJ comment line; ``None`` when the line is not one (or
    its numbers make no valid primitive)."""
    parts = line.strip().split()
    kind = _by_tag(parts[0]) if parts else None
    if kind is None:
        return None
    try:
        return kind.parse([float(v) for v in parts[1:]])
    except ValueError:
        return None


def primitive_of(kind: str, numbers) -> Primitive:
    """The primitive of ``kind`` whose line holds ``numbers`` (its ``numbers()``).

    Raises
    ------
    ValueError
        An unknown kind, the wrong count, or numbers that make no valid primitive.
    """
    nums = [float(v) for v in numbers]
    known = KINDS.get(kind)
    prim = known.parse(nums) if known is not None else None
    if prim is None:
        raise ValueError(known.count_error(len(nums)) if known is not None else f"no {kind} of {len(nums)} numbers")
    return prim
