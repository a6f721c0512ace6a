"""Write results: the simplified OBJ with one comment line per primitive, the JSON provenance
sidecar, a tessellated preview. Every write is atomic (temporary file, fsync, rename), so a
crash or an error never leaves a half-written or clobbered output.

Notes
-----
The OBJ layout is ``# header`` lines (the input OBJ's own leading comments), ``v x y z``
lines in the given printf number format, ``vt`` and ``vn`` lines when the mesh has them, one
``#sphere cx cy cz r`` line per primitive, then ``f a b c`` lines (``f a/b/c ...`` with texture
coordinates or normals) with
1-based indices. The primitive lines are comments, so any OBJ reader loads the remaining
mesh unchanged.

The simplified OBJ (:func:`simplified_obj_text`) is self-contained: after each primitive's
line come its boundary loops as ``#loop n t1 ... tn`` records (:mod:`houghcore.model.loops`; a
plane's line then carries no outline), and a file with primitives ends with ``#end``, so
``houghcore decode`` rebuilds the whole model from it alone (:mod:`houghcore.model.decode`). A
file with primitives taken within a budget records it after the header lines
(``#budget rule=hausdorff fraction=... tolerance=...``, :mod:`houghcore.model.budget`), and
``decode`` checks every loop against it.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from houghcore.io.atomic import atomic_write_bytes
from houghcore.io.objtext import obj_text
from houghcore.io.sidecar import sidecar_path, write_sidecar
from houghcore.kinds import KINDS
from houghcore.model.text import parse_primitive_line, primitive_tags

#: Preview formats :func:`write_preview` writes (trimesh picks the writer by extension).
PREVIEW_FORMATS = (".glb", ".ply", ".obj", ".stl")


#: Preview colours, RGBA: the kept mesh and the tessellated primitives.
MESH_COLOR = (190, 190, 190, 255)


PRIMITIVE_COLOR = (230, 120, 40, 255)


def write_obj(path, vertices, faces, *, primitives=(), number_format: str = "%.6f", header_lines=(), **corners) -> int:
    """Write :func:`obj_text` to ``path`` atomically; return the file size in bytes.

    ``corners`` are :func:`obj_text`'s texture-coordinate and normal keywords.
    """
    text = obj_text(
        vertices, faces, primitives=primitives, number_format=number_format, header_lines=header_lines, **corners
    )
    return atomic_write_bytes(path, text.encode("utf-8"))


def simplified_obj_text(mesh, simplified, *, geometry_only: bool = False) -> str:
    """The exact text :func:`write_simplified` writes: the input's header comment lines, the
    kept mesh (:func:`output_parts`: a triangle soup welded), its texture coordinates and file
    normals, and the primitives, in the source mesh's number formats.

    Parameters
    ----------
    mesh : houghcore.io.load.Mesh
        The input mesh (its header lines and number formats are used).
    simplified : houghcore.model.substitute.Simplified
        Of ``mesh`` (``houghcore.pipeline.simplify(mesh, ...)``).
    geometry_only : bool
        Without the texture coordinates, file normals, header lines and budget record (the
        geometry the decimation baseline is measured at,
        :func:`houghcore.assess.assessment.geometry_bytes`).

    Notes
    -----
    With primitives and ``simplified.budget``, the ``#budget`` record
    (:meth:`houghcore.model.budget.Budget.record`) follows the header lines; a header line that
    is a ``#budget`` record (an older simplification's, read back as a header) is not written.
    A primitive whose loops lie farther from it than that budget (taken within a larger one, or
    made by hand) is refused with ``ValueError``: ``decode`` would refuse the file
    (:func:`houghcore.model.budget.check_loops`).
    """
    from houghcore.io.objsize import working_parts
    from houghcore.model.budget import TAG
    from houghcore.model.loops import END_RECORD, loop_records, primitive_line, primitive_loops

    part = output_parts(mesh, simplified)
    style = _obj_style(mesh, part)
    style["header_lines"] = [h for h in style["header_lines"] if h.split()[:1] != [TAG]]
    if geometry_only:
        style = {"number_format": style["number_format"]}
    if part.primitives and simplified.budget is not None and not geometry_only:
        style["header_lines"] = [*style["header_lines"], simplified.budget.record()]
    if simplified.rest == "decimate":  # the hybrid: its loops name the decimated rest's vertices
        from houghcore.model.hybrid import hybrid_block

        v, block = hybrid_block(mesh, part.primitives, part.vertices, simplified.loops)
        trailer = END_RECORD if part.primitives else ""
        return obj_text(v, part.faces, primitive_text=block, trailer=trailer, **style)
    if not part.primitives:
        return obj_text(part.vertices, part.faces, **style)
    wv, wf = working_parts(mesh)
    kept = np.asarray(part.kept_vertices if len(part.faces) else np.zeros(0), np.int64)
    loops = [primitive_loops(p, wv, wf) for p in part.primitives]
    ids = np.concatenate([kept] + [lp for pl in loops for lp in pl])
    written = np.unique(ids)  # a loop's vertices stay v lines
    faces = np.searchsorted(written, kept)[np.asarray(part.faces, np.int64)] if len(part.faces) else part.faces
    fmt = style["number_format"]
    if simplified.budget is not None and not geometry_only:
        from houghcore.model.budget import check_loops

        bad = check_loops(part.primitives, [[wv[lp] for lp in pl] for pl in loops], simplified.budget, fmt)
        if bad is not None:
            i, d, _ = bad
            raise ValueError(
                f"primitive {i + 1} (a {part.primitives[i].kind}) lies up to {d:.6g} from its loops, past the budget "
                f"of {simplified.budget.tolerance:.6g} the file would record: decode would refuse it"
            )
    block = "".join(primitive_line(p, fmt) + "\n" + loop_records(pl, written) for p, pl in zip(part.primitives, loops))
    return obj_text(wv[written], faces, primitive_text=block, trailer=END_RECORD, **style)


def output_parts(mesh, simplified):
    """The vertices and faces the simplified OBJ holds: ``simplified`` itself, or when ``mesh``
    is a triangle soup (:attr:`houghcore.io.load.Mesh.is_soup`, every STL) the kept faces on the
    mesh welded by position (:attr:`houghcore.io.load.Mesh.soup_weld`).

    Welding changes only vertex indices: the faces, their order (``kept_faces``), their corner
    attributes and the primitives (which name input faces) are those of ``simplified``. The
    welded vertices keep the order of the welded input, so the parts of ``simplify(mesh, [])``
    are the whole welded mesh and those of any substitution a sub-sequence of it;
    ``kept_vertices`` then indexes the welded vertices.

    Returns
    -------
    houghcore.model.substitute.Simplified
    """
    weld = getattr(mesh, "soup_weld", None)
    if weld is None or not len(simplified.faces) or simplified.rest == "decimate":  # a hybrid's are welded
        return simplified
    index, welded = weld
    kept = np.asarray(simplified.kept_vertices, np.int64)
    if len(kept) and kept.max() >= len(index):
        raise ValueError(f"the simplified model refers to vertex {int(kept.max())}, the mesh has {len(index)}")
    ids = index[kept][np.asarray(simplified.faces, np.int64)]
    used = np.unique(ids)
    remap = np.full(len(welded), -1, np.int64)
    remap[used] = np.arange(len(used))
    return replace(simplified, vertices=welded[used], faces=remap[ids], kept_vertices=used)


def mesh_obj_text(mesh) -> str:
    """``mesh`` itself, every vertex as read (a soup not welded), in its number formats and
    after its header lines, without primitives."""
    return obj_text(mesh.vertices, mesh.faces, **_obj_style(mesh, mesh))


def _obj_style(mesh, part) -> dict:
    return {
        "number_format": mesh.number_format or "%.6f",
        "texcoord_format": mesh.texcoord_format,
        "normal_format": mesh.normal_format,
        "texcoords": part.texcoords,
        "face_texcoords": part.face_texcoords,
        "file_normals": part.file_normals,
        "face_file_normals": part.face_file_normals,
        "header_lines": getattr(mesh, "header_lines", ()),
    }


def read_obj_primitives(path) -> list:
    """The primitives stored as ``#sphere``, ``#cylinder``, ``#plane``, ``#cone`` and ``#torus``
    comment lines in an OBJ (:func:`houghcore.model.text.parse_primitive_line`), in file order.

    Raises
    ------
    OSError
        The file cannot be read.
    """
    text = Path(path).read_bytes().decode("utf-8", errors="replace")
    found = (parse_primitive_line(line) for line in text.splitlines() if line.lstrip().startswith(primitive_tags()))
    return [p for p in found if p is not None]


def write_preview(path, vertices, faces, primitives, *, subdivisions: int = 3) -> int:
    """Write the kept mesh plus every primitive tessellated, as one coloured mesh.

    The format follows the extension (one of :data:`PREVIEW_FORMATS`); vertices are grey,
    primitives orange (colours are dropped by STL). The faces are the kept faces followed
    by each primitive's icosphere, in order. Returns the number of bytes written.
    """
    import trimesh

    ext = Path(path).suffix.lower()
    if ext not in PREVIEW_FORMATS:
        raise ValueError(f"preview format must be one of {', '.join(PREVIEW_FORMATS)}, got {ext or 'no extension'!r}")
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    vs, fs, cs, n = [v], [f], [np.tile(MESH_COLOR, (len(v), 1))], len(v)
    for p in primitives:
        pv, pf = KINDS[p.kind].preview(p, subdivisions)
        vs.append(pv)
        fs.append(pf + n)
        cs.append(np.tile(PRIMITIVE_COLOR, (len(pv), 1)))
        n += len(pv)
    if not sum(len(x) for x in fs):
        raise ValueError("nothing to preview: no faces and no primitives")
    mesh = trimesh.Trimesh(
        np.concatenate(vs), np.concatenate(fs), vertex_colors=np.concatenate(cs).astype(np.uint8), process=False
    )
    data = mesh.export(file_type=ext[1:])
    assert not isinstance(data, dict)  # one file, not a multi-file export (.obj with a material)
    return atomic_write_bytes(path, data.encode("utf-8") if isinstance(data, str) else data)


def ensure_not_input(out_path, input_path) -> None:
    """Raise ``ValueError`` if writing ``out_path`` would overwrite the input mesh.

    Both existing: ``os.path.samefile`` (catches symlinks and hard links); otherwise the
    resolved paths are compared.
    """
    try:
        same = os.path.samefile(out_path, input_path)
    except OSError:
        same = Path(out_path).resolve() == Path(input_path).resolve()
    if same:
        raise ValueError(f"refusing to overwrite the input mesh {input_path}")


def write_simplified(out_obj, mesh, simplified, *, parameters: dict, preview=None) -> dict:
    """Write the simplified model: the OBJ, its provenance sidecar and optionally a preview.

    The one export of the simplified model; ``houghcore simplify`` and the viewer both call it.

    Parameters
    ----------
    out_obj : str or os.PathLike
        The OBJ to write (:func:`simplified_obj_text`); the sidecar goes to
        :func:`sidecar_path` of it.
    mesh : houghcore.io.load.Mesh
        The input mesh: its path is never overwritten, its number formats are used.
    simplified : houghcore.model.substitute.Simplified
    parameters : dict
        The detection parameters, recorded in the sidecar.
    preview : str or os.PathLike, optional
        Also write the kept mesh with each primitive tessellated (:func:`write_preview`).

    Returns
    -------
    dict
        ``{"obj": path, "sidecar": path, "preview": path or None, "bytes": size of the OBJ}``.

    Raises
    ------
    ValueError
        A target is the input mesh, two targets are the same file, or the preview format is
        not one of :data:`PREVIEW_FORMATS`. Nothing is written then.
    FileNotFoundError
        A target's directory does not exist (checked before anything is written).
    """
    side = sidecar_path(out_obj)
    targets = [Path(out_obj), side] + ([Path(preview)] if preview else [])
    for t in targets:
        if mesh.path:
            ensure_not_input(t, mesh.path)
        if not t.parent.is_dir():
            raise FileNotFoundError(f"cannot write {t}: the directory {t.parent} does not exist")
    if len({t.resolve() for t in targets}) < len(targets):
        raise ValueError(f"the outputs {', '.join(map(str, targets))} must be different files")
    if preview and Path(preview).suffix.lower() not in PREVIEW_FORMATS:
        raise ValueError(f"preview format must be one of {', '.join(PREVIEW_FORMATS)}, got {Path(preview).name!r}")
    n = atomic_write_bytes(out_obj, simplified_obj_text(mesh, simplified).encode("utf-8"))
    write_sidecar(
        side,
        source=os.path.abspath(mesh.path) if mesh.path else None,
        parameters=parameters,
        primitives=simplified.primitives,
        hybrid=simplified.choice.as_dict() if getattr(simplified, "choice", None) else None,
    )
    if preview:
        write_preview(preview, simplified.vertices, simplified.faces, simplified.primitives)
    return {"obj": str(out_obj), "sidecar": str(side), "preview": str(preview) if preview else None, "bytes": n}


__all__ = [
    "PREVIEW_FORMATS",
    "ensure_not_input",
    "mesh_obj_text",
    "obj_text",
    "output_parts",
    "read_obj_primitives",
    "simplified_obj_text",
    "write_obj",
    "write_preview",
    "write_simplified",
]
