"""What every primitive record shares (:class:`_Record`): its OBJ comment line, its size in the
output and its JSON. Each kind's module holds its own record (:class:`houghcore.kinds.sphere.Sphere`,
...) beside its :class:`houghcore.kinds._base.Kind`."""

from __future__ import annotations

from houghcore.typed import Int


def _vector(x) -> list[float]:
    return [float(v) for v in x]


class _Record:
    """What every primitive shares: its OBJ comment line (``#kind`` then :meth:`numbers`), its size
    in the output, and its JSON (``kind``, :meth:`fields`, the faces, the provenance).

    The JSON's own keys (:meth:`record_keys`: ``kind``, ``faces`` and :data:`FIELDS`, the keys of
    :meth:`fields`) are the record's alone: a primitive whose ``info`` holds one is refused on
    construction (:meth:`_own_info`), so the provenance merged into :meth:`as_dict` never
    shadows what the primitive is or which faces it replaces."""

    kind = ""
    #: The keys of :meth:`fields`, in order.
    FIELDS: tuple[str, ...] = ()
    faces: Int
    info: dict

    @classmethod
    def record_keys(cls) -> frozenset:
        """The keys :meth:`as_dict` writes of the record itself; ``info`` may use none."""
        return frozenset(("kind", "faces", *cls.FIELDS))

    def _own_info(self) -> None:
        """Keep a copy of ``info`` (the caller's dict may change later); refuse a record key in it."""
        info = dict(self.info)
        clash = sorted(set(info) & self.record_keys())
        if clash:
            raise ValueError(
                f"a {self.kind}'s info may not hold {', '.join(map(repr, clash))}: "
                "the record's own field (the provenance never replaces what the primitive is)"
            )
        object.__setattr__(self, "info", info)

    def numbers(self) -> tuple:
        raise NotImplementedError

    def fields(self) -> dict:
        raise NotImplementedError

    def obj_line(self, number_format: str = "%.6f") -> str:
        """The primitive as one OBJ comment line, e.g. ``#sphere 0.1 0.2 0.3 1.5``."""
        return f"#{self.kind} " + " ".join(number_format % v for v in self.numbers())

    @property
    def bytes(self) -> int:
        """Size of the primitive in the output: the length of its OBJ line (default format)."""
        return len(self.obj_line())

    def as_dict(self, *, with_faces: bool = True) -> dict:
        """``kind``, the parameters (:meth:`fields`), ``faces`` (the input faces replaced, a
        list of indices into the input's faces) unless ``with_faces`` is False, then the
        provenance ``info`` (whose keys are never the record's, :meth:`_own_info`)."""
        d = {"kind": self.kind, **self.fields()}
        if with_faces:
            d["faces"] = [int(v) for v in self.faces]
        for k, v in self.info.items():
            d.setdefault(k, v)  # a record key is refused in info; were one there, the record wins
        return d
