"""Display geometry for the 3-D view: numpy arrays in, pyvista datasets out (no actors, no Qt).

Accumulator cube ``(i, j, k)`` is drawn as the box ``origin + cell_size * [i, i+1] x ...``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pyvista as pv

if TYPE_CHECKING:
    from vtkmodules.vtkRenderingAnnotation import vtkLegendBoxActor

from app.views.scene import colors

FEATURE_ANGLE = 40.0  # degrees: sharper mesh edges are not smoothed
_VOXEL = np.array(
    [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]], dtype=np.float64
)
_VOXEL_QUADS = np.array(
    [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]], dtype=np.int64
)


def points(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or not np.isfinite(a).all():
        raise ValueError(f"{name} must be a finite (n, 3) array, got shape {a.shape}")
    return a


def radii(r) -> np.ndarray:
    r = np.asarray(r, dtype=np.float64)
    if not (np.isfinite(r).all() and (r > 0).all()):
        raise ValueError(f"sphere radii must be positive and finite, got {r}")
    return r


_UNIT_SPHERES: dict = {}  # (theta, phi) -> the unit sphere at the origin (see sphere)


def sphere(center, radius: float, *, theta: int = 48, phi: int = 24) -> pv.PolyData:
    """``pyvista.Sphere(radius, center, theta, phi)`` (the same triangles and normals, points to
    float32 rounding): a unit sphere made once per resolution, scaled and moved. pyvista builds
    and transforms a new source each time, 35 ms of every candidate sphere drawn."""
    unit = _UNIT_SPHERES.get((theta, phi))
    if unit is None:
        unit = pv.Sphere(radius=1.0, center=(0.0, 0.0, 0.0), theta_resolution=theta, phi_resolution=phi)
        _UNIT_SPHERES[(theta, phi)] = unit
    pts = np.asarray(unit.points, np.float64) * float(radius) + np.asarray(center, np.float64)
    out = pv.PolyData()  # no vertex cells (PolyData(points) makes one a point)
    out.points = pts.astype(np.float32)  # points of its own (a shallow copy's are the unit's)
    out.SetPolys(unit.GetPolys())  # the triangles shared: never written
    for name in unit.point_data:  # the normals (a sphere's are the unit's)
        out.point_data[name] = np.asarray(unit.point_data[name])
    out.point_data.active_normals_name = unit.point_data.active_normals_name
    return out


def segments(start: np.ndarray, end: np.ndarray) -> pv.PolyData:
    """One line set: segment ``i`` joins ``start[i]`` and ``end[i]``."""
    if start.shape != end.shape:
        raise ValueError(f"points and directions must match, got {start.shape} and {end.shape}")
    n = len(start)
    pts = np.empty((2 * n, 3))
    pts[0::2], pts[1::2] = start, end
    cells = np.column_stack([np.full(n, 2), np.arange(0, 2 * n, 2), np.arange(1, 2 * n, 2)])
    return pv.PolyData(pts, lines=cells.ravel())


def shaded(v: np.ndarray, f: np.ndarray, *, feature_angle: float = FEATURE_ANGLE) -> pv.PolyData:
    """The mesh with point normals for smooth shading, split along edges sharper than
    ``feature_angle`` degrees (box edges stay crisp). Faces keep their order."""
    poly = pv.PolyData.from_regular_faces(v, f)
    if len(f) == 0:
        return poly
    out = poly.compute_normals(
        cell_normals=False,
        point_normals=True,
        split_vertices=True,
        feature_angle=feature_angle,
        consistent_normals=False,
        auto_orient_normals=False,
        non_manifold_traversal=False,
    )
    if out.n_cells != len(f):  # never seen; fall back to flat shading
        return poly
    shaded = pv.PolyData.from_regular_faces(out.points, out.regular_faces)
    shaded.point_data.active_normals = out.point_data["Normals"]
    return shaded


def face_mask(sel, n: int, name: str) -> np.ndarray | None:
    """A bool mask over ``n`` faces from ``None``, a bool mask or an index array."""
    if sel is None:
        return None
    sel = np.asarray(sel)
    if sel.dtype == bool:
        if sel.shape != (n,):
            raise ValueError(f"{name} mask must have shape ({n},), got {sel.shape}")
        return sel
    if sel.size and (not np.issubdtype(sel.dtype, np.integer) or sel.min() < 0 or sel.max() >= n):
        raise ValueError(f"{name} must be a bool mask or face indices in [0, {n})")
    mask = np.zeros(n, dtype=bool)
    mask[sel.ravel()] = True
    return mask


def cap_threshold(votes: np.ndarray, threshold: float, cap: int) -> tuple[float, np.ndarray, bool]:
    """The lowest threshold >= ``threshold`` that selects at most ``cap`` cubes, its mask,
    and whether it had to be raised (ties at the cut are all dropped, never half-kept)."""
    mask = votes >= threshold
    n = int(np.count_nonzero(mask))
    if n <= cap:
        return float(threshold), mask, False
    sel = votes[mask]
    kth = np.partition(sel, n - cap)[n - cap]  # the cap-th largest value
    if np.count_nonzero(sel >= kth) <= cap:
        thr = float(kth)
    else:  # ties at kth: the next value up
        above = sel[sel > kth]
        thr = float(above.min()) if above.size else float(np.nextafter(kth, np.inf))
    return thr, votes >= thr, True


def cubes(votes: np.ndarray, mask: np.ndarray, origin, size: float, *, shrink: float = 1.0) -> pv.PolyData:
    """The selected cubes as quads (6 per cube, corners not shared), cell data "votes";
    ``shrink`` < 1 draws each as a smaller box about its centre (glyphs)."""
    ijk = np.argwhere(mask)
    unit = 0.5 + float(shrink) * (_VOXEL - 0.5)
    pts = np.asarray(origin) + size * (ijk[:, None, :] + unit[None])
    quads = np.arange(len(ijk))[:, None, None] * 8 + _VOXEL_QUADS[None]
    # pyvista's stubs want ``dtype[float]`` points and ``dtype[int]`` faces: float32 points and
    # numpy integer faces (int64 here and below) fail them, though VTK takes both
    pts32 = pts.reshape(-1, 3).astype(np.float32)
    poly = pv.PolyData.from_regular_faces(pts32, quads.reshape(-1, 4))  # type: ignore[arg-type]
    poly.cell_data["votes"] = np.repeat(votes[mask].astype(np.float32), 6)
    return poly


def slice_mask(votes: np.ndarray, cell) -> np.ndarray:
    """The non-empty cubes of the three axis slices through ``cell`` = (i, j, k)."""
    mask = np.zeros(votes.shape, bool)
    i, j, k = (int(np.clip(c, 0, n - 1)) for c, n in zip(cell, votes.shape))
    mask[i, :, :] = mask[:, j, :] = mask[:, :, k] = True
    return mask & (votes > 0)


def integer_range(lo: float, hi: float) -> tuple[float, float]:
    """The vote range widened to integers, never empty."""
    lo, hi = float(np.floor(lo)), float(np.ceil(hi))
    return lo, hi if hi > lo else lo + 1.0


def integer_ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    """At most ``n`` round, integer ticks within [lo, hi], both ends included."""
    from matplotlib.ticker import MaxNLocator

    inner = [float(t) for t in MaxNLocator(nbins=n - 1, integer=True).tick_values(lo, hi) if lo < t < hi]
    step = (hi - lo) / (n - 1)
    inner = [t for t in inner if t - lo >= 0.4 * step and hi - t >= 0.4 * step]  # labels never collide
    return [float(lo)] + inner + [float(hi)]


def nice_ticks(lo: float, hi: float, n: int = 6) -> list[float]:
    """Round ticks within [lo, hi] (both ends included)."""
    from matplotlib.ticker import MaxNLocator

    step = (hi - lo) / (n - 1) if hi > lo else 1.0
    inner = [float(t) for t in MaxNLocator(nbins=n - 1).tick_values(lo, hi) if lo + 0.4 * step <= t <= hi - 0.4 * step]
    return [float(lo)] + inner + [float(hi)]


def spaced_ticks(ticks, lo: float, hi: float, min_gap: float) -> list[float]:
    """``ticks`` with both ends kept and every inner tick at least ``min_gap`` (in value)
    from the last one kept and from ``hi``: labels a bar's height apart never collide."""
    inner, last = [], float(lo)
    for t in sorted(float(t) for t in ticks):
        if lo < t < hi and t - last >= min_gap and hi - t >= min_gap:
            inner.append(t)
            last = t
    return [float(lo)] + inner + [float(hi)]


def vote_lut(cmap: str, clim, *, alpha=None, span=(0.0, 1.0), n: int = 256) -> pv.LookupTable:
    """The ONE lookup table of the votes' 3-D layer: ``cmap`` from ``span[0]`` to ``span[1]``
    over ``clim``; ``alpha=(a0, a1)`` makes the opacity rise linearly with the votes (the
    colour bar shows it over the background: :func:`bar_lut`)."""
    import matplotlib

    lut = pv.LookupTable(cmap=cmap, n_values=n)
    lo, hi = clim
    lut.scalar_range = (float(lo), float(hi))
    vals = np.round(255 * matplotlib.colormaps[cmap](np.linspace(span[0], span[1], n))).astype(np.uint8)
    if alpha is not None:
        vals[:, 3] = np.round(255 * np.linspace(alpha[0], alpha[1], n)).astype(np.uint8)
    lut.values = vals
    return lut


def bar_lut(lut: pv.LookupTable, background: str) -> pv.LookupTable:
    """The colour bar of ``lut``: each colour opaque, as one layer of it shows over
    ``background`` (a translucent bar would be blended on screen and opaque in a PDF):
    :func:`app.views.scene.colors.over_background` of each entry."""
    vals = np.array(lut.values, np.float64)
    out = pv.LookupTable(n_values=len(vals))
    out.scalar_range = lut.scalar_range
    bg = np.array([int(background[i : i + 2], 16) for i in (1, 3, 5)], np.float64)
    a = vals[:, 3:4] / 255.0
    opaque = np.empty((len(vals), 4), np.uint8)  # over_background of each entry, at once
    opaque[:, :3] = np.round(a * vals[:, :3] + (1.0 - a) * bg)
    opaque[:, 3] = 255
    out.values = opaque
    return out


def set_bar_ticks(bar, ticks) -> None:
    """Custom tick labels of a ``vtkScalarBarActor``."""
    from vtkmodules.vtkCommonCore import vtkDoubleArray

    arr = vtkDoubleArray()
    for t in ticks:
        arr.InsertNextValue(float(t))
    bar.SetUseCustomLabels(True)
    bar.SetCustomLabels(arr)
    bar.SetNumberOfLabels(len(ticks))


def swatch(color, size: int = 16) -> pv.ImageData:
    """A legend icon: one colour, or a left-to-right gradient of a list of colours."""
    icon = pv.ImageData(dimensions=(size, size, 1))
    cols = color if isinstance(color, list) else [color]
    rgb = np.array([pv.Color(c).int_rgb for c in cols], np.uint8)
    idx = np.minimum((np.arange(size) * len(rgb)) // size, len(rgb) - 1)
    icon.point_data["rgb"] = np.tile(rgb[idx], (size, 1))
    return icon


def spheres(centers: np.ndarray, radii: np.ndarray, *, res: int = 32) -> pv.PolyData:
    """Many tessellated spheres merged into one PolyData with point normals."""
    unit = pv.Sphere(radius=1.0, theta_resolution=res, phi_resolution=res // 2)
    up, uf = np.asarray(unit.points, dtype=np.float64), np.asarray(unit.regular_faces, dtype=np.int64)
    pts = centers[:, None, :] + radii[:, None, None] * up[None]
    faces = uf[None] + (np.arange(len(centers)) * len(up))[:, None, None]
    # int64 faces: pyvista's ``dtype[int]`` (see cubes)
    poly = pv.PolyData.from_regular_faces(pts.reshape(-1, 3), faces.reshape(-1, 3))  # type: ignore[arg-type]
    poly.point_data.active_normals = np.tile(up, (len(centers), 1))
    return poly


def surfaces(parts) -> pv.PolyData:
    """Triangle meshes ``[(vertices (n, 3), faces (m, 3)), ...]`` merged into one flat-shaded PolyData."""
    parts = [(points(v, "surface vertices"), np.asarray(f, np.int64).reshape(-1, 3)) for v, f in parts]
    offsets = np.cumsum([0] + [len(v) for v, _ in parts])
    pts = np.concatenate([v for v, _ in parts]) if parts else np.zeros((0, 3))
    tris = np.concatenate([f + o for (_, f), o in zip(parts, offsets)]) if parts else np.zeros((0, 3), np.int64)
    if tris.size and (tris.min() < 0 or tris.max() >= len(pts)):
        raise ValueError("surface faces must index their own vertices")
    return pv.PolyData.from_regular_faces(pts, tris)  # type: ignore[arg-type]  # int64 faces (see cubes)


def merged(a: pv.PolyData | None, b: pv.PolyData | None) -> pv.PolyData | None:
    """Two triangle PolyData as one (point normals dropped when only one has them)."""
    if a is None or b is None:
        return a if b is None else b
    out = surfaces([(a.points, a.regular_faces), (b.points, b.regular_faces)])
    na, nb = a.point_data.active_normals, b.point_data.active_normals
    if na is not None and nb is not None:
        out.point_data.active_normals = np.concatenate([na, nb])
    return out


def legend(entries) -> vtkLegendBoxActor:
    """A legend (transparent, no box): a swatch and black text per ``[label, colour]``;
    a list of colours is drawn as a gradient (colormapped layers, peak ranks)."""
    from vtkmodules.vtkRenderingAnnotation import vtkLegendBoxActor

    box = vtkLegendBoxActor()
    box.SetNumberOfEntries(len(entries))
    for i, (text, color) in enumerate(entries):
        box.SetEntry(i, swatch(color), text, list(pv.Color(colors.TEXT).float_rgb))
    box.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
    box.SetUseBackground(False)
    box.SetBorder(False)
    return box


def accepted(sphere_list, surface_list, surface_kinds) -> tuple:
    """``(poly, kinds)``: the accepted primitives merged into ONE dataset, each cell's kind
    colour in cell data "rgb", and the kinds present (in :data:`colors.KINDS` order)."""
    kinds = list(surface_kinds) if surface_kinds is not None else ["cylinder"] * len(surface_list)
    if len(kinds) != len(surface_list):
        raise ValueError(f"surface_kinds must name the kind of each of the {len(surface_list)} surfaces")
    balls = None
    if sphere_list:
        pairs = [(s.center, s.radius) if hasattr(s, "center") else s for s in sphere_list]
        centers = points([c for c, _ in pairs], "sphere centres")
        balls = spheres(centers, radii([r for _, r in pairs]))
    other = surfaces(list(surface_list)) if surface_list else None
    poly = merged(balls, other)
    assert poly is not None  # the caller passes at least one primitive (view.set_accepted_spheres)
    per_cell = ["sphere"] * (balls.n_cells if balls is not None else 0) + [
        k for (_, f), k in zip(surface_list, kinds) for _ in range(len(np.asarray(f).reshape(-1, 3)))
    ]
    # each primitive its own shade of its kind's colour (the first of a kind exactly it): two
    # parallel planes lit alike, the top and bottom of a plate, were one colour and its holes
    # vanished
    parts = [("sphere", balls.n_cells // len(sphere_list))] * len(sphere_list) if balls is not None else []
    parts += [(k, len(np.asarray(f).reshape(-1, 3))) for (_, f), k in zip(surface_list, kinds)]
    seen: dict = {}
    shades = []
    for k, n in parts:
        j = seen[k] = seen.get(k, -1) + 1
        shades += [colors.shade(colors.KIND_RGB.get(k, colors.KIND_RGB["cylinder"]), j)] * n
    poly.cell_data["rgb"] = np.array(shades, np.uint8).reshape(-1, 3)
    return poly, tuple(k for k in colors.KINDS if k in per_cell)


def cell_box(grid, cell) -> pv.PolyData:
    """The box of accumulator cube ``cell`` = (i, j, k) of ``grid``."""
    lo = np.asarray(grid.origin, dtype=np.float64) + grid.cell_size * np.asarray(cell, dtype=np.float64)
    hi = lo + grid.cell_size
    return pv.Box(bounds=(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))


def distance_surface(vertices, faces, distances, clim=None) -> tuple:
    """``(poly, (lo, hi))``: the mesh with point data "distance" and its colour range
    (``clim``, default ``(0, max)``)."""
    poly = surfaces([(vertices, faces)])
    d = np.asarray(distances, dtype=np.float64).ravel()
    if d.shape != (poly.n_points,):
        raise ValueError(f"distances must have one value per vertex ({poly.n_points}), got {d.shape}")
    poly.point_data["distance"] = d
    top = float(d.max()) if d.size else 0.0
    return poly, (clim if clim is not None else (0.0, top if top > 0 else 1.0))
