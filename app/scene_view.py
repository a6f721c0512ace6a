"""The 3-D view: owns the pyvista plotter (a pyvistaqt ``QtInteractor``) and one actor per layer.

The controller calls these methods; the view never calls the controller or other views and
computes nothing from ``houghcore``: it only turns arrays into display geometry.

Layers (:data:`LAYERS`): "mesh", "normals", "volume", "peak_cell", "peaks", "lines",
"candidate", "accepted", "error" (the original mesh coloured by its distance to the
simplified model). Each is at most ONE named actor (the renderer's actor name is the
layer name); new data replaces it or updates its dataset in place. The ``set_*`` methods never
render: call :meth:`SceneView.render` once per state change (``auto_update=False``).
Call it from the GUI thread only (VTK and Qt objects are not thread-safe).

Notes
-----
Camera presets name the side the camera looks FROM: ``"+z"`` puts the camera on the +z side of
the scene looking down the -z axis (direction of projection ``(0, 0, -1)``, view up +y);
``"-z"`` looks along +z. ``"+x"``/``"+y"`` (and the negatives) use +z as view up.
Accumulator cube ``(i, j, k)`` is drawn as the box ``origin + cell_size * [i, i+1] x ...``.
"""
from __future__ import annotations

import dataclasses
from typing import NamedTuple

import numpy as np
import pyvista as pv

from . import colors
from . import scene_geometry as geometry
from .screenshot import write_image

LAYERS = tuple(colors.DEFAULT_STYLES)
COLORMAPPED = ("volume", "peaks", "error")  # colour=None -> drawn through their colormap
BARS = {"volume": "votes", "error": "distance"}   # layer -> title of its colour bar
PRESETS = ("isometric", "+x", "-x", "+y", "-y", "+z", "-z")
MAX_CUBES = 200_000                         # default cap of displayed accumulator cubes
_VIEW = {"+x": ((1, 0, 0), (0, 0, 1)), "-x": ((-1, 0, 0), (0, 0, 1)),
         "+y": ((0, 1, 0), (0, 0, 1)), "-y": ((0, -1, 0), (0, 0, 1)),
         "+z": ((0, 0, 1), (0, 1, 0)), "-z": ((0, 0, -1), (0, 1, 0))}


class VolumeInfo(NamedTuple):
    """What :meth:`SceneView.set_volume` displays: the threshold used (raised above the one
    asked for when ``capped``) and the number of cubes drawn."""

    threshold: float
    n_cubes: int
    capped: bool


class SceneView:
    """The 3-D view of the mesh and the Hough transform's layers.

    Parameters
    ----------
    parent : QWidget, optional
        Qt parent of the ``QtInteractor``.
    off_screen : bool
        Use a plain ``pyvista.Plotter(off_screen=True)`` (no Qt, no window; for figure
        export) with the same layer code. ``widget`` is then ``None``.
    window_size : (2,) int, optional
        Render size in pixels (off-screen), or the initial widget size.
    """

    def __init__(self, parent=None, *, off_screen: bool = False, window_size=None) -> None:
        if off_screen:                       # figures: the theme's multisampling
            self._plotter = pv.Plotter(off_screen=True, window_size=window_size)
            self._widget = None
        else:                                # interactive on llvmpipe: MSAA costs ~3x, FXAA ~0.3x
            from pyvistaqt import QtInteractor

            self._plotter = QtInteractor(parent, auto_update=False, multi_samples=0)
            self._plotter.enable_anti_aliasing("fxaa")
            self._widget = self._plotter
            if window_size is not None:
                self._widget.resize(*window_size)
        self._plotter.set_background(colors.BACKGROUND)
        self._styles = dict(colors.DEFAULT_STYLES)
        self._show_bar = True
        self._mesh: pv.PolyData | None = None      # mapper input of the "mesh" actor
        self._faces = np.zeros((0, 3), np.int64)   # all faces of the current mesh
        self._shown_faces = np.zeros(0, np.int64)  # input index of each displayed cell
        self._closed = False

    @property
    def widget(self):
        """The Qt widget to put in a layout (the ``QtInteractor``; ``None`` off-screen)."""
        return self._widget

    @property
    def plotter(self):
        """The pyvista plotter, for inspection (tests, picking); add no actors through it."""
        return self._plotter

    def layer_dataset(self, layer: str):
        """The dataset drawn for ``layer`` (``None`` when the layer is empty)."""
        actor = self._actor(layer)
        return None if actor is None else actor.mapper.dataset

    def shown_faces(self) -> np.ndarray:
        """Input face index of each cell of the mesh layer (maps a picked cell to its face)."""
        return self._shown_faces

    # -- data --------------------------------------------------------------------------
    def set_mesh(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        """Show a new mesh (replaces the old, clears the face state, refits the camera)."""
        v = geometry.points(vertices, "vertices")
        f = np.asarray(faces)
        if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
            raise ValueError(f"faces must be an (m, 3) integer array, got {f.shape} {f.dtype}")
        if f.size and (f.min() < 0 or f.max() >= len(v)):
            raise ValueError(f"face indices must lie in [0, {len(v)})")
        self._mesh = geometry.shaded(v, f.astype(np.int64, copy=False))
        self._faces = np.array(self._mesh.regular_faces, dtype=np.int64)  # ``faces``' order
        lut = pv.LookupTable()
        lut.values = np.zeros((2, 4), np.uint8)
        lut.scalar_range = (0, 1)
        self._set_face_arrays(self._faces, np.zeros(len(f), np.uint8), np.arange(len(f)))
        actor = self._plotter.add_mesh(self._mesh, name="mesh", scalars="state", cmap=lut,
                                       show_scalar_bar=False, reset_camera=False, render=False)
        actor.mapper.SetColorModeToMapScalars()
        actor.prop.interpolation = "phong"
        actor.prop.specular = 0.2
        self._apply_style("mesh")
        self._plotter.renderer.reset_camera(render=False)

    def set_face_state(self, *, hidden: np.ndarray | None = None,
                       highlighted: np.ndarray | None = None) -> None:
        """Hide faces and highlight others (each a bool mask over faces, indices, or None).

        The mesh actor's dataset is updated in place: its triangles become the visible faces
        and its cell array "state" marks the highlighted ones (0 base, 1 highlight colour).
        """
        if self._mesh is None:
            return
        n = len(self._faces)
        hide, light = geometry.face_mask(hidden, n, "hidden"), geometry.face_mask(highlighted, n, "highlighted")
        keep = np.arange(n) if hide is None else np.flatnonzero(~hide)
        state = np.zeros(len(keep), np.uint8) if light is None else light[keep].astype(np.uint8)
        faces = self._faces if len(keep) == n else self._faces[keep]
        self._set_face_arrays(faces, state, keep)

    def _set_face_arrays(self, faces, state, keep) -> None:
        self._mesh.regular_faces = faces
        self._mesh.cell_data["state"] = state
        self._mesh.set_active_scalars("state", preference="cell")
        self._shown_faces = keep

    def set_normals(self, centroids: np.ndarray | None, normals: np.ndarray | None, *, length: float) -> None:
        """Face normals as ONE line set from each centroid to ``centroid + normal * length``."""
        if centroids is None or normals is None or len(centroids) == 0:
            return self._clear("normals")
        c, nrm = geometry.points(centroids, "centroids"), geometry.points(normals, "normals")
        self._draw("normals", geometry.segments(c, c + float(length) * nrm), line_width=1)

    def set_volume(self, votes: np.ndarray | None, grid, *, threshold: float,
                   max_cubes: int = MAX_CUBES) -> VolumeInfo | None:
        """Accumulator cubes with ``votes >= threshold`` as a translucent heat volume.

        At most ``max_cubes`` cubes are drawn: beyond that the threshold is raised to the
        smallest value that keeps the count within the cap. Returns what is drawn (``None``
        when cleared). The scalar bar is titled "votes".

        The layer's dataset is a PolyData of 6 quads per cube (corners not shared, so inner
        cubes show through the translucent outer ones) with cell data "votes": built with
        numpy from the selected cubes only, and cheaper to draw than an UnstructuredGrid of
        voxels, which VTK would first run through a geometry filter.
        """
        if votes is None or grid is None:
            self._clear("volume")
            return None
        votes = np.asarray(votes)
        if votes.shape != tuple(grid.shape):
            raise ValueError(f"votes must have the grid's shape {tuple(grid.shape)}, got {votes.shape}")
        if int(max_cubes) < 1:
            raise ValueError(f"max_cubes must be >= 1, got {max_cubes}")
        thr, mask, capped = geometry.cap_threshold(votes, float(threshold), int(max_cubes))
        n = int(np.count_nonzero(mask))
        if n == 0:
            self._clear("volume")
            return VolumeInfo(thr, 0, capped)
        poly = geometry.cubes(votes, mask, grid.origin, float(grid.cell_size))
        top = float(votes[mask].max())
        self._draw("volume", poly, scalars="votes", cmap=colors.VOLUME_CMAP,
                   clim=(thr, top if top > thr else thr + 1.0))
        self._sync_scalar_bar(rebuild=True)
        return VolumeInfo(thr, n, capped)

    def set_peak_cell(self, grid, cell) -> None:
        """Outline the cube ``cell`` = (i, j, k) of ``grid`` (None clears)."""
        if grid is None or cell is None:
            return self._clear("peak_cell")
        lo = np.asarray(grid.origin, dtype=np.float64) + grid.cell_size * np.asarray(cell, dtype=np.float64)
        hi = lo + grid.cell_size
        box = pv.Box(bounds=(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))
        self._draw("peak_cell", box, style="wireframe", line_width=3, lighting=False)

    def set_peaks(self, centers: np.ndarray | None, ranks: np.ndarray | None) -> None:
        """Peaks as ONE point set coloured by rank (0 = most salient; default 0..n-1)."""
        if centers is None or len(centers) == 0:
            return self._clear("peaks")
        pts = geometry.points(centers, "centers")
        rank = np.arange(len(pts)) if ranks is None else np.asarray(ranks, dtype=np.float64).ravel()
        if rank.shape != (len(pts),):
            raise ValueError(f"ranks must have shape ({len(pts)},), got {rank.shape}")
        cloud = pv.PolyData(pts)
        cloud.point_data["rank"] = rank
        self._draw("peaks", cloud, scalars="rank", cmap=colors.PEAKS_CMAP,
                   clim=(0.0, max(float(rank.max()), 1.0)), point_size=14,
                   render_points_as_spheres=True)

    def set_voting_lines(self, points: np.ndarray | None, directions: np.ndarray | None, *, length: float) -> None:
        """The voting lines of the current peak: segments ``point -/+ direction * length``."""
        if points is None or directions is None or len(points) == 0:
            return self._clear("lines")
        p, d = geometry.points(points, "points"), float(length) * geometry.points(directions, "directions")
        self._draw("lines", geometry.segments(p - d, p + d), line_width=1)

    def set_candidate_sphere(self, center, radius) -> None:
        """The translucent candidate sphere (``center=None`` or ``radius=None`` clears)."""
        if center is None or radius is None:
            return self._clear("candidate")
        center, radius = geometry.points([center], "center")[0], geometry.radii([radius])[0]
        sphere = pv.Sphere(radius=radius, center=center, theta_resolution=48, phi_resolution=24)
        actor = self._draw("candidate", sphere)
        actor.prop.culling = "back"          # clean single-layer translucency

    def set_candidate_surface(self, vertices, faces) -> None:
        """The translucent candidate cylinder or plane patch, as a triangulated surface
        (e.g. ``Cylinder.tessellate()``; ``vertices=None`` clears). Drawn from both sides."""
        if vertices is None or faces is None or len(faces) == 0:
            return self._clear("candidate")
        self._draw("candidate", geometry.surfaces([(vertices, faces)]))

    def set_accepted_spheres(self, spheres: list, *, surfaces=()) -> None:
        """Accepted primitives, opaque and merged into ONE actor.

        ``spheres`` holds ``(center, radius)`` pairs or objects with ``center``/``radius``;
        ``surfaces`` holds ``(vertices, faces)`` of the other accepted primitives (tessellated
        cylinders, triangulated plane patches).
        """
        if not spheres and not surfaces:
            return self._clear("accepted")
        balls = None
        if spheres:
            pairs = [(s.center, s.radius) if hasattr(s, "center") else s for s in spheres]
            centers = geometry.points([c for c, _ in pairs], "sphere centres")
            balls = geometry.spheres(centers, geometry.radii([r for _, r in pairs]))
        other = geometry.surfaces(list(surfaces)) if surfaces else None
        self._draw("accepted", geometry.merged(balls, other))

    def set_error_map(self, vertices, faces, distances, *, clim=None) -> None:
        """The mesh ``(vertices, faces)`` coloured by the per-vertex ``distances`` (point data
        "distance", colormap :data:`app.colors.ERROR_CMAP`, colour bar "distance").
        ``distances=None`` clears. ``clim`` defaults to ``(0, max)``. Drawn with a polygon
        offset towards the camera so it shows over the coincident mesh layer."""
        if vertices is None or faces is None or distances is None:
            self._clear("error")
            return
        poly = geometry.surfaces([(vertices, faces)])
        d = np.asarray(distances, dtype=np.float64).ravel()
        if d.shape != (poly.n_points,):
            raise ValueError(f"distances must have one value per vertex ({poly.n_points}), got {d.shape}")
        poly.point_data["distance"] = d
        top = float(d.max()) if d.size else 0.0
        lo, hi = clim if clim is not None else (0.0, top if top > 0 else 1.0)
        actor = self._draw("error", poly, scalars="distance", cmap=colors.ERROR_CMAP, clim=(lo, hi))
        actor.mapper.SetResolveCoincidentTopologyToPolygonOffset()
        actor.mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-2.0, -4.0)
        self._sync_scalar_bar(rebuild=True)

    # -- style -------------------------------------------------------------------------
    def set_layer_style(self, layer: str, *, visible: bool | None = None, color=None,
                        opacity: float | None = None) -> None:
        """Show/hide, colour or fade a layer; the style persists across data updates.

        ``color`` is anything ``pyvista.Color`` accepts; for "volume" and "peaks" the string
        ``"colormap"`` returns to colouring by votes/rank. ``None`` leaves a setting unchanged.
        """
        style = self._style(layer)
        if opacity is not None and not 0.0 <= float(opacity) <= 1.0:
            raise ValueError(f"opacity must lie in [0, 1], got {opacity}")
        if color is not None:
            if color == "colormap" and layer not in COLORMAPPED:
                raise ValueError(f"layer {layer!r} has no colormap")
            color = None if color == "colormap" else pv.Color(color).hex_rgb
            style = dataclasses.replace(style, color=color)
        if visible is not None:
            style = dataclasses.replace(style, visible=bool(visible))
        if opacity is not None:
            style = dataclasses.replace(style, opacity=float(opacity))
        self._styles[layer] = style
        self._apply_style(layer)
        if layer in BARS:
            self._sync_scalar_bar()

    def layer_style(self, layer: str) -> colors.LayerStyle:
        """The current style of ``layer``."""
        return self._style(layer)

    def set_show_scalar_bar(self, show: bool) -> None:
        """Show the "votes" ("distance") colour bar whenever the volume (error) layer is shown."""
        self._show_bar = bool(show)
        self._sync_scalar_bar()

    # -- camera & output ---------------------------------------------------------------
    def set_camera_preset(self, name: str) -> None:
        """View from ``name`` in :data:`PRESETS` (see the module Notes), fitted to the scene."""
        if name not in PRESETS:
            raise ValueError(f"camera preset must be one of {PRESETS}, got {name!r}")
        if name == "isometric":
            self._plotter.view_isometric(render=False)
            return
        axis, up = _VIEW[name]
        cam = self._plotter.renderer.camera
        focal = np.asarray(cam.focal_point)
        cam.position = tuple(focal + np.asarray(axis, dtype=np.float64))
        cam.up = up
        self._plotter.renderer.reset_camera(render=False)

    def camera_state(self) -> dict:
        """JSON-ready camera: position, focal_point, view_up, view_angle, parallel_*."""
        cam = self._plotter.renderer.camera
        return {"position": [float(x) for x in cam.position],
                "focal_point": [float(x) for x in cam.focal_point],
                "view_up": [float(x) for x in cam.up],
                "view_angle": float(cam.view_angle),
                "parallel_projection": bool(cam.parallel_projection),
                "parallel_scale": float(cam.parallel_scale)}

    def restore_camera(self, state: dict) -> None:
        """Apply a dict from :meth:`camera_state`."""
        cam = self._plotter.renderer.camera
        cam.position = tuple(state["position"])
        cam.focal_point = tuple(state["focal_point"])
        cam.up = tuple(state["view_up"])
        cam.view_angle = float(state.get("view_angle", 30.0))
        cam.parallel_projection = bool(state.get("parallel_projection", False))
        cam.parallel_scale = float(state.get("parallel_scale", 1.0))
        self._plotter.renderer.reset_camera_clipping_range()

    def render(self) -> None:
        """One explicit render (auto_update is off)."""
        if not self._closed:
            self._plotter.render()

    def screenshot(self, path, *, scale: int = 1, transparent: bool = False,
                   scalar_bar: bool = True, legend: bool = False, protect=()) -> np.ndarray:
        """Write the view to ``path`` and return the image, (h*scale, w*scale, 3 or 4) uint8.

        ``.png`` is the window at ``scale`` x (1..4), RGBA with a transparent background when
        ``transparent``. ``.svg``/``.pdf``/``.eps``/``.ps`` go through ``save_graphic`` at
        window size (``scale``/``transparent`` do not apply): text is vector, the 3-D scene
        is embedded as one raster image (GL2PS cannot write VTK's 3-D props as vectors).
        ``scalar_bar=False`` leaves the colour bar out; ``legend=True`` adds a legend of the
        visible layers. The file is written atomically and never over a ``protect`` path.
        ``path=None`` only returns the image.
        """
        if isinstance(scale, bool) or int(scale) != scale or not 1 <= scale <= 4:
            raise ValueError(f"scale must be an integer 1..4, got {scale!r}")
        bars = [b for b in self._plotter.scalar_bars.values() if b.GetVisibility()]
        for bar in bars if not scalar_bar else ():
            bar.SetVisibility(False)
        entries = self._legend_entries() if legend else []
        legend = bool(entries)
        if legend:
            self._plotter.renderer.add_actor(geometry.legend(entries), name="legend",
                                             reset_camera=False, pickable=False, render=False)
        changed = legend or (bars and not scalar_bar)
        sized = [a.prop for a in self._plotter.renderer.actors.values() if hasattr(a, "prop")]
        for prop in sized:                   # pixel sizes would shrink in a scaled image
            prop.point_size, prop.line_width = prop.point_size * scale, prop.line_width * scale
        try:
            self._plotter.render()
            img = self._plotter.screenshot(None, transparent_background=bool(transparent),
                                           scale=int(scale))
            if path is not None:
                write_image(self._plotter, img, path, protect=protect)
        finally:
            for prop in sized:
                prop.point_size, prop.line_width = prop.point_size / scale, prop.line_width / scale
            for bar in bars:
                bar.SetVisibility(True)
            if legend:
                self._plotter.remove_actor("legend", reset_camera=False, render=False)
            if changed:
                self._plotter.render()       # the window shows the scene again
        return np.asarray(img)

    def close(self) -> None:
        """Release the render window (``QtInteractor.close()``); safe to call twice."""
        if not self._closed:
            self._closed = True
            self._plotter.close()

    # -- internals ---------------------------------------------------------------------
    def _style(self, layer: str) -> colors.LayerStyle:
        if layer not in self._styles:
            raise ValueError(f"unknown layer {layer!r}; expected one of {LAYERS}")
        return self._styles[layer]

    def _actor(self, layer: str):
        self._style(layer)                    # validates the name
        return self._plotter.renderer.actors.get(layer)

    def _clear(self, layer: str) -> None:
        self._plotter.remove_actor(layer, reset_camera=False, render=False)
        if layer in BARS:
            self._sync_scalar_bar()

    def _draw(self, layer: str, data, **kwargs):
        """(Re)place the layer's one named actor and apply its style."""
        kwargs.setdefault("smooth_shading", False)
        actor = self._plotter.add_mesh(data, name=layer, show_scalar_bar=False,
                                       reset_camera=False, render=False, **kwargs)
        if data.point_data.active_normals is not None and layer not in ("normals", "lines"):
            actor.prop.interpolation = "phong"
        self._apply_style(layer)
        return actor

    def _apply_style(self, layer: str) -> None:
        actor, style = self._actor(layer), self._styles[layer]
        if actor is None:
            return
        actor.SetVisibility(style.visible)
        actor.prop.opacity = style.opacity
        if layer == "mesh":
            rgba = [list(pv.Color(c, opacity=1.0).int_rgba) for c in (style.color, colors.HIGHLIGHT)]
            actor.mapper.lookup_table.values = np.array(rgba, dtype=np.uint8)
        elif layer in COLORMAPPED:
            actor.mapper.scalar_visibility = style.color is None
            if style.color is not None:
                actor.prop.color = style.color
        else:
            actor.prop.color = style.color

    def _sync_scalar_bar(self, *, rebuild: bool = False) -> None:
        """The "votes" ("distance") bar exists iff the volume (error) layer is shown through
        its colormap and wanted; ``rebuild`` ties the bars to new actors."""
        for layer, title in BARS.items():
            actor, style = self._actor(layer), self._styles[layer]
            want = (self._show_bar and actor is not None and style.visible and style.color is None)
            have = title in self._plotter.scalar_bars
            if have and (rebuild or not want):
                self._plotter.remove_scalar_bar(title, render=False)
                have = False
            if want and not have:
                x = 0.86 if layer == "volume" else 0.02
                bar = self._plotter.add_scalar_bar(title, mapper=actor.mapper, color=colors.TEXT,
                                                   vertical=True, position_x=x, position_y=0.1,
                                                   width=0.08, height=0.7 if layer == "volume" else 0.5,
                                                   fmt="%.4g", render=False)
                bar.SetVerticalTitleSeparation(8)

    def _legend_entries(self) -> list:
        """[label, colour] of every visible, non-empty layer (colormapped: a mid colour)."""
        import matplotlib

        out = []
        for layer in LAYERS:
            actor, style = self._actor(layer), self._styles[layer]
            if actor is None or not style.visible:
                continue
            color = style.color
            if color is None:
                cmap = {"volume": colors.VOLUME_CMAP, "error": colors.ERROR_CMAP}.get(layer, colors.PEAKS_CMAP)
                color = matplotlib.colormaps[cmap](0.15 if layer == "peaks" else 0.75)[:3]
            out.append([colors.LABELS[layer], color])
            if layer == "mesh" and self._mesh is not None and self._mesh.cell_data["state"].any():
                out.append(["highlighted faces", colors.HIGHLIGHT])
        return out
