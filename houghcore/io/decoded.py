"""The simplified OBJ as a reader gets it: :func:`decoded_model` (the exact text the writer
writes, parsed and rebuilt by :mod:`houghcore.model.decode`) and ``houghcore decode``'s file
to file (:func:`decode`), written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from houghcore.io.errors import MeshError
from houghcore.model.decode import parse_simplified, read_simplified, rebuild
from houghcore.typed import Faces, Points

#: Formats :func:`write_decoded` writes (trimesh picks the writer by extension).
DECODE_FORMATS = (".ply", ".obj", ".stl", ".glb")


def write_decoded(path, vertices, faces) -> int:
    """Write the rebuilt mesh atomically in the format of ``path``'s extension; return its bytes."""
    import trimesh

    from houghcore.io.atomic import atomic_write_bytes

    ext = Path(path).suffix.lower()
    if ext not in DECODE_FORMATS:
        raise ValueError(
            f"the rebuilt mesh's format must be one of {', '.join(DECODE_FORMATS)}, got {ext or 'no extension'!r}"
        )
    data = trimesh.Trimesh(vertices, faces, process=False).export(file_type=ext[1:])
    assert not isinstance(data, dict)  # only file_type="dict" exports a dict
    return atomic_write_bytes(path, data.encode("utf-8") if isinstance(data, str) else data)


def decoded_model(mesh, simplified, *, segments: int | None = None) -> tuple[Points, Faces]:
    """What a reader of the simplified OBJ gets: the exact text :func:`houghcore.io.export.write_simplified`
    writes for ``simplified`` (of ``mesh``), parsed and rebuilt (:func:`rebuild`)."""
    from houghcore.io.export import simplified_obj_text

    return rebuild(parse_simplified(simplified_obj_text(mesh, simplified).encode("utf-8")), segments=segments)


def decode(path, out, *, segments: int | None = None) -> dict:
    """Read ``path``, rebuild it and write ``out``; nothing is written on any error.

    Returns
    -------
    dict
        ``{"output", "vertices", "faces", "primitives", "watertight", "winding_consistent",
        "volume", "bytes", "budget", "rule"}``; ``watertight``: every edge shared by two faces;
        ``winding_consistent``: each shared edge run opposite ways by its two faces; ``volume``
        the enclosed one when both hold (negative: the solid faces in), else None;
        ``budget`` is the fraction of the diagonal the loops were checked within (None: the
        file records none, and was not checked), ``rule`` what the file says was held within
        it (:mod:`houghcore.model.budget`; None without a record).
    """
    import trimesh

    from houghcore.io.export import ensure_not_input

    ensure_not_input(out, path)
    if Path(out).suffix.lower() not in DECODE_FORMATS:
        raise ValueError(
            f"the rebuilt mesh's format must be one of {', '.join(DECODE_FORMATS)}, got {Path(out).name!r}"
        )
    import shapely.errors

    enc = read_simplified(path)
    try:
        with np.errstate(all="ignore"):  # a damaged loop's overflow is the error below
            v, f = rebuild(enc, segments=segments)
    except (ValueError, ArithmeticError, RuntimeError, shapely.errors.ShapelyError) as exc:  # RuntimeError: Qhull
        raise MeshError(path, f"cannot rebuild the primitives: {exc}") from None
    n = write_decoded(out, v, f)
    tm = trimesh.Trimesh(v, f, process=False)
    tight, wound = bool(tm.is_watertight), bool(tm.is_winding_consistent)
    return {
        "output": str(out),
        "vertices": len(v),
        "faces": len(f),
        "primitives": len(enc.primitives),
        "watertight": tight,
        "winding_consistent": wound,
        "volume": float(tm.volume) if tight and wound else None,
        "bytes": n,
        "budget": None if enc.budget is None else enc.budget.fraction,
        "rule": None if enc.budget is None else enc.budget.rule,
    }


__all__ = ["DECODE_FORMATS", "decode", "decoded_model", "write_decoded"]
