"""``houghcore report``: Table I with error columns and the paper's figures per mesh, as a
Markdown file with off-screen PNGs beside it.

Figures (as in the paper): 2, the mesh with some face normals; 3, the mesh with the
accumulator cubes above half the largest vote; 4, the detected sphere(s) on the model; 5, the
model's cylinders. Drawn with matplotlib's Agg canvas (imported here only, lazily, never
pyplot), faces subsampled to :data:`MAX_FACES` for speed.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

#: Faces drawn per figure (a random, seeded subset beyond that).
MAX_FACES = 12_000
#: Normals drawn in Fig. 2, accumulator cubes drawn at most in Fig. 3.
MAX_NORMALS, MAX_CUBES = 300, 400
FIGURES = ("normals", "accumulator", "spheres", "cylinders")
MESH_RGBA, PRIM_RGBA = (0.72, 0.72, 0.75, 1.0), (0.9, 0.47, 0.16, 0.9)


def _canvas(size):
    from houghcore.assess._figures import agg_figure

    dpi = 100
    fig = agg_figure(size[0] / dpi, size[1] / dpi, dpi)
    ax = fig.add_axes([0, 0, 1, 1], projection="3d")
    ax.set_axis_off()
    return fig, ax


def _shade(tris, rgba):
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    light = np.array([0.4, -0.5, 0.77])
    k = 0.35 + 0.65 * np.abs(n @ (light / np.linalg.norm(light)))
    c = np.tile(np.asarray(rgba, float), (len(tris), 1))
    c[:, :3] *= k[:, None]
    return c


def _add_triangles(ax, vertices, faces, rgba, *, max_faces=MAX_FACES, rng=0):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    f = np.asarray(faces, np.int64)
    if len(f) > max_faces:
        f = f[np.sort(np.random.default_rng(rng).choice(len(f), max_faces, replace=False))]
    if not len(f):
        return
    tris = np.asarray(vertices, float)[f]
    ax.add_collection3d(Poly3DCollection(tris, facecolors=_shade(tris, rgba), edgecolors="none"))


def _frame(ax, bounds):
    lo, hi = np.asarray(bounds, float)
    c, r = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-12)
    ax.set_xlim(c[0] - r, c[0] + r)
    ax.set_ylim(c[1] - r, c[1] + r)
    ax.set_zlim(c[2] - r, c[2] + r)
    ax.set_box_aspect((1, 1, 1), zoom=1.45)  # the model fills the picture
    ax.view_init(elev=20, azim=-60)


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", facecolor="white")
    return buf.getvalue()


def figures(mesh, *, primitives=(), params=None, size=(640, 480)) -> dict:
    """The four figures of ``mesh`` as PNG bytes, keyed by :data:`FIGURES`.

    Parameters
    ----------
    mesh : houghcore.io.load.Mesh
    primitives : sequence
        Detected primitives; Fig. 4 draws the spheres, Fig. 5 the cylinders among them, or
        when there are none, those :func:`houghcore.detectors.cylinder.detector.find_cylinders` finds.
    params : houghcore.parameters.Parameters, optional
        The grid of Fig. 3 (and the spheres of Fig. 4 when ``primitives`` has none).
    size : (width, height) pixels
    """
    from houghcore.kinds.cylinder import CYLINDER
    from houghcore.kinds.sphere import SPHERE
    from houghcore.parameters import Parameters, make_grid
    from houghcore.pipeline import accumulate
    from houghcore.vote.normals import face_frames

    params = params or Parameters()
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
    frames = face_frames(v, f)
    out = {}
    fig, ax = _canvas(size)  # Fig. 2: normals
    _add_triangles(ax, v, f, MESH_RGBA)
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    pick = np.flatnonzero(frames.valid)
    pick = pick[np.random.default_rng(0).choice(len(pick), min(MAX_NORMALS, len(pick)), replace=False)]
    length = 0.05 * mesh.diagonal
    segs = np.stack([frames.centroids[pick], frames.centroids[pick] + length * frames.normals[pick]], axis=1)
    ax.add_collection3d(Line3DCollection(segs, colors="tab:blue", linewidths=0.8))
    _frame(ax, mesh.bounds)
    out["normals"] = _png(fig)
    fig, ax = _canvas(size)  # Fig. 3: accumulator cubes
    grid = make_grid(mesh.bounds, params)
    votes = accumulate(frames, grid, area_weighted=params.area_weighted)
    _add_triangles(ax, v, f, (0.72, 0.72, 0.75, 0.35))
    top = np.argwhere(votes >= 0.5 * votes.max()) if votes.max() > 0 else np.zeros((0, 3), int)
    if len(top) > MAX_CUBES:
        top = top[np.argsort(-votes[tuple(top.T)])[:MAX_CUBES]]
    if len(top):
        centres = np.asarray(grid.origin) + (top + 0.5) * grid.cell_size
        w = votes[tuple(top.T)] / votes.max()
        ax.scatter(*centres.T, marker="s", s=30, c=w, cmap="inferno", vmin=0, vmax=1, depthshade=False)
    _frame(ax, mesh.bounds)
    out["accumulator"] = _png(fig)
    spheres = _of(SPHERE, primitives) or _spheres(mesh, params, frames)
    cylinders = _of(CYLINDER, primitives)
    if not cylinders:
        from houghcore.detectors.cylinder.detector import find_cylinders

        cylinders = [c.cylinder for c in find_cylinders(v, f, frames, max_count=8)]
    for key, prims in (("spheres", spheres), ("cylinders", cylinders)):  # Figs. 4 and 5
        fig, ax = _canvas(size)
        replaced = np.zeros(len(f), bool)
        for p in prims:
            replaced[p.faces] = True
        _add_triangles(ax, v, f[~replaced], MESH_RGBA)
        for p in prims:
            pv, pf = p.tessellate()
            _add_triangles(ax, pv, pf, PRIM_RGBA)
        _frame(ax, mesh.bounds)
        out[key] = _png(fig)
    return out


def _of(kind, primitives) -> list:
    """The primitives of ``kind`` (a :class:`houghcore.kinds.Kind`): Fig. 4 draws the
    spheres, Fig. 5 the cylinders."""
    return [p for p in primitives if p.kind == kind.name]


def _spheres(mesh, params, frames) -> list:
    """The spheres the engine takes on ``mesh`` (Fig. 4 when the primitives hold none)."""
    from dataclasses import replace

    from houghcore.detectors.engine import run

    return list(run(mesh, replace(params, kinds=("sphere",)), frames=frames).primitives)


CAPTIONS = {
    "normals": "Fig. 2: the mesh and some face normals",
    "accumulator": "Fig. 3: accumulator cubes above half the largest vote",
    "spheres": "Fig. 4: the sphere(s) on the model",
    "cylinders": "Fig. 5: the model as cylinders",
}


def report_mesh(path, out_dir, params=None, *, size=(640, 480), stem: str | None = None):
    """One mesh of the report: its Table I row with the error columns, and its four figures
    written (atomically) as ``out_dir/<stem>.<figure>.png``.

    Returns
    -------
    (houghcore.assess.metrics.TableRow, str)
        The row and the mesh's Markdown section (figures and captions).
    """
    from houghcore.assess.assessment import with_error
    from houghcore.detectors.engine import run
    from houghcore.io.atomic import atomic_write_bytes
    from houghcore.io.load import load_mesh
    from houghcore.parameters import Parameters
    from houghcore.pipeline import simplify, table_row

    params = params or Parameters()
    mesh = load_mesh(path)
    result = run(mesh, params)
    prims = result.primitives
    simp = simplify(mesh, prims, rest=params.rest, budget=result.budget, rule=result.rule)
    row = with_error(mesh, simp, table_row(mesh, simp))
    stem = stem or Path(path).stem
    lines = [f"## {row.model}", ""]
    for key, data in figures(mesh, primitives=prims, params=params, size=size).items():
        name = f"{stem}.{key}.png"
        atomic_write_bytes(Path(out_dir) / name, data)
        lines += [f"![{CAPTIONS[key]}]({name})", "", f"*{CAPTIONS[key]}*", ""]
    return row, "\n".join(lines)


def report_text(rows, sections, params) -> str:
    """report.md: the parameters, Table I over ``rows`` and the mesh sections."""
    from houghcore.assess.metrics import format_table
    from houghcore.parameters import budget_of

    kinds = ", ".join(params.kinds)
    bound = f"{100 * budget_of(params):g} % of the diagonal per primitive"
    hybrid = "; the rest decimated within the budget (the hybrid)" if params.rest == "decimate" else ""
    return (
        f"# Hough simplification report\n\nKinds: {kinds}; error budget: {bound}; "
        f"objective: {getattr(params, 'objective', 'bytes')}{hybrid}. "
        "Orig. and New sizes are both the OBJ this tool writes (same writer, number formats and "
        "header; a triangle soup counted and written welded by position); File #V and File size are "
        "the input file as read. "
        "Error columns are in % of the bounding-box diagonal; decimation is quadric edge collapse "
        "to the same OBJ bytes.\n\n" + format_table(list(rows), "md") + "\n" + "\n".join(sections)
    )


def write_report(paths, out_dir, params=None, *, size=(640, 480)) -> Path:
    """Write ``out_dir/report.md``: Table I of ``paths`` with error and decimation columns,
    and per mesh the four figures as ``out_dir/<stem>.<figure>.png`` (written atomically),
    in this process (``houghcore report`` runs :func:`report_mesh` per file in a pool).

    Returns
    -------
    Path
        The report.
    """
    from houghcore.io.atomic import atomic_write_text
    from houghcore.parameters import Parameters

    params = params or Parameters()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    done = [report_mesh(path, out, params, size=size) for path in paths]
    target = out / "report.md"
    atomic_write_text(target, report_text([r for r, _ in done], [s for _, s in done], params))
    return target


__all__ = ["CAPTIONS", "FIGURES", "figures", "report_mesh", "report_text", "write_report"]
