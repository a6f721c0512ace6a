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

from app.views.scene import colors, geometry
from app.views.scene.screenshot import write_image

LAYERS = tuple(colors.DEFAULT_STYLES)
COLORMAPPED = ("volume", "peaks", "error", "accepted")  # colour=None -> colormap (accepted: by kind)
BARS = {"volume": "votes", "error": "distance"}   # layer -> title of its colour bar
PRESETS = ("isometric", "+x", "-x", "+y", "-y", "+z", "-z")
MAX_CUBES = 200_000                         # default cap of displayed accumulator cubes
VOLUME_MODES = ("cubes", "glyphs", "mip", "slices")   # how the heat volume is drawn (set_volume)
MARGIN = 0.2                                # window fraction kept on the right for bars + legend
SEE_THROUGH = 0.3                           # mesh opacity while an inner volume mode is shown
ALPHA_RANGE = (0.06, 0.9)                   # "cubes": opacity of the fewest .. most votes
UP_AXES = ("z", "y")
_ISO = {"z": ((1, 1, 1), (0, 0, 1)), "y": ((1, 1, 1), (0, 1, 0))}
_VIEW_Y = {"+x": ((1, 0, 0), (0, 1, 0)), "-x": ((-1, 0, 0), (0, 1, 0)),
           "+z": ((0, 0, 1), (0, 1, 0)), "-z": ((0, 0, -1), (0, 1, 0)),
           "+y": ((0, 1, 0), (0, 0, -1)), "-y": ((0, -1, 0), (0, 0, 1))}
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
        from vtkmodules.vtkRenderingCore import vtkRenderer

        self._margin = vtkRenderer()             # colour bars and legend: never over the model
        self._margin.SetViewport(1.0 - MARGIN, 0.0, 1.0, 1.0)
        self._margin.SetBackground(pv.Color(colors.BACKGROUND).float_rgb)
        self._margin.InteractiveOff()
        self._margin.DrawOff()
        self._plotter.render_window.AddRenderer(self._margin)
        self._legend = None                      # the legend actor while shown
        self._styles = dict(colors.DEFAULT_STYLES)
        self._show_bar = True
        self._volume_mode = "cubes"
        self._candidate_kind = "sphere"
        self._accepted_kinds: tuple = ()         # kinds present in the accepted layer
        self._mesh: pv.PolyData | None = None      # mapper input of the "mesh" actor
        self._inputs: dict = {}                    # layer -> the dataset its actor draws (see _keep)
        self._faces = np.zeros((0, 3), np.int64)   # all faces of the current mesh
        self._shown_faces = np.zeros(0, np.int64)  # input index of each displayed cell
        self._drawn: dict = {}                     # layer -> keywords its actor was drawn with
        self._lod: pv.PolyData | None = None       # level-of-detail copy of the mesh (interaction)
        self._lod_on = False                       # the LOD copy is drawn instead of the mesh
        self._closed = False
        self._in_place = False                     # the last _place updated a dataset in place
        self._up = "z"                           # the mesh axis shown upwards (UP_AXES)
        self._volume_ticks: list = []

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
        self.set_lod_mesh(None, None)
        self._mesh = geometry.shaded(v, f.astype(np.int64, copy=False))
        self._faces = np.array(self._mesh.regular_faces, dtype=np.int64)  # ``faces``' order
        lut = pv.LookupTable()
        lut.values = np.zeros((2, 4), np.uint8)
        lut.scalar_range = (0, 1)
        self._set_face_arrays(self._faces, np.zeros(len(f), np.uint8), np.arange(len(f)))
        actor = self._plotter.add_mesh(self._mesh, name="mesh", scalars="state", cmap=lut,
                                       show_scalar_bar=False, reset_camera=False, render=False)
        self._keep("mesh", self._mesh)
        actor.mapper.SetColorModeToMapScalars()
        actor.prop.interpolation = "phong"
        actor.prop.specular = 0.2
        self._apply_style("mesh")
        self.fit_camera()

    def set_up_axis(self, axis: str) -> None:
        """Which mesh axis points up on screen: "z" (default) or "y" (Y-up meshes); used by
        :meth:`fit_camera` and the camera presets from now on (the camera is not moved)."""
        if axis not in UP_AXES:
            raise ValueError(f"up axis must be one of {UP_AXES}, got {axis!r}")
        self._up = axis

    def up_axis(self) -> str:
        return self._up

    def fit_camera(self) -> None:
        """The isometric view of the up axis, fitted to the mesh alone (never to the layers of
        a previous mesh, nor keeping its zoom)."""
        if self._mesh is None:
            return self.set_camera_preset("isometric")
        bounds = self._mesh.bounds
        center = np.array([(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2])
        cam = self._plotter.renderer.camera
        direction, up = _ISO[self._up]
        cam.focal_point = tuple(center)
        cam.position = tuple(center + np.asarray(direction, float))
        cam.up = up
        self._plotter.renderer.ResetCamera(*bounds)

    # -- level of detail ---------------------------------------------------------------
    def set_lod_mesh(self, vertices, faces) -> None:
        """A reduced copy of the mesh (e.g. decimated; ``None`` drops it), drawn in the mesh's
        colour instead of the mesh while :meth:`show_lod` is on. The votes never use it."""
        self._plotter.remove_actor("mesh_lod", reset_camera=False, render=False)
        self._lod, self._lod_on = None, False
        if vertices is None or faces is None or len(faces) == 0:
            if self._actor("mesh") is not None:
                self._apply_style("mesh")
            return
        self._lod = geometry.shaded(geometry.points(vertices, "vertices"), np.asarray(faces, np.int64))
        actor = self._plotter.add_mesh(self._lod, name="mesh_lod", show_scalar_bar=False, reset_camera=False,
                                       render=False, smooth_shading=False)
        actor.prop.interpolation = "phong"
        actor.prop.specular = 0.2
        actor.SetVisibility(False)

    def show_lod(self, on: bool) -> bool:
        """Draw the level-of-detail copy (True) or the full mesh (False); True when that
        changed what is drawn (then render). Without a LOD copy the full mesh is always drawn."""
        on = bool(on) and self._lod is not None
        if on == self._lod_on:
            return False
        self._lod_on = on
        self._apply_style("mesh")
        return True

    def lod_shown(self) -> bool:
        """Whether the level-of-detail copy is drawn instead of the mesh."""
        return self._lod_on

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
        if np.array_equal(keep, self._shown_faces):   # same faces: only the highlight changes
            old = self._mesh.cell_data["state"]
            if not np.array_equal(old, state):
                old[:] = state
                self._mesh.cell_data["state"].VTKObject.Modified()
                self._mesh.Modified()
            return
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
        self._place("normals", geometry.segments(c, c + float(length) * nrm), line_width=1)

    def set_volume(self, votes: np.ndarray | None, grid, *, threshold: float,
                   max_cubes: int = MAX_CUBES, mode: str | None = None, cell=None) -> VolumeInfo | None:
        """The accumulator's votes, drawn as ``mode`` (:data:`VOLUME_MODES`, default the last one):

        * "cubes": cubes with ``votes >= threshold`` as a translucent heat volume whose
          opacity rises with the votes;
        * "glyphs": the same cubes as small opaque boxes with dark edges (the paper's Fig. 3);
        * "mip": a maximum-intensity projection of the whole grid (volume rendering);
        * "slices": the three axis slices through ``cell`` (the current peak; default the
          largest vote).

        Empty cubes (0 votes) are never drawn. At most ``max_cubes`` cubes are drawn: beyond
        that the threshold is raised to the smallest value that keeps the count within the
        cap. Colours are looked up, unlit, in ONE lookup table that the "votes" colour bar
        shares, with integer ticks. Returns what is drawn (``None`` when cleared).
        """
        if mode is not None:
            if mode not in VOLUME_MODES:
                raise ValueError(f"volume mode must be one of {VOLUME_MODES}, got {mode!r}")
            self._volume_mode = mode
        mode = self._volume_mode
        if votes is None or grid is None:
            self._clear("volume")
            return None
        votes = np.asarray(votes)
        if votes.shape != tuple(grid.shape):
            raise ValueError(f"votes must have the grid's shape {tuple(grid.shape)}, got {votes.shape}")
        if int(max_cubes) < 1:
            raise ValueError(f"max_cubes must be >= 1, got {max_cubes}")
        positive = votes[votes > 0]
        if positive.size == 0:
            self._clear("volume")
            return VolumeInfo(float(threshold), 0, False)
        floor = float(positive.min())
        thr, mask, capped = geometry.cap_threshold(votes, max(float(threshold), floor), int(max_cubes))
        mask &= votes > 0
        if mode == "slices":
            peak = np.unravel_index(int(np.argmax(votes)), votes.shape) if cell is None else tuple(cell)
            mask = geometry.slice_mask(votes, peak)
            thr, capped = floor, False
        elif mode == "mip":
            thr, capped, mask = floor, False, votes > 0
        n = int(np.count_nonzero(mask))
        if n == 0:
            self._clear("volume")
            return VolumeInfo(thr, 0, capped)
        top = float(votes[mask].max())
        lo, hi = geometry.integer_range(thr, top)
        lut = geometry.vote_lut(colors.VOLUME_CMAP, (lo, hi), alpha=ALPHA_RANGE if mode == "cubes" else None)
        origin, size = grid.origin, float(grid.cell_size)
        if mode == "mip":
            image = pv.ImageData(dimensions=np.array(votes.shape) + 1, origin=origin, spacing=(size,) * 3)
            image.cell_data["votes"] = np.where(votes > 0, votes, 0).astype(np.float32).ravel(order="F")
            image = image.cell_data_to_point_data()
            self._plotter.remove_actor("volume", reset_camera=False, render=False)
            actor = self._plotter.add_volume(image, scalars="votes", name="volume", cmap=colors.VOLUME_CMAP,
                                             clim=(lo, hi), blending="maximum", show_scalar_bar=False,
                                             opacity=[0.0] + [1.0] * 9, reset_camera=False, render=False)
            self._keep("volume", image)
            actor.mapper.lookup_table = lut
            actor.SetVisibility(self._styles["volume"].visible)
        else:
            shrink = 0.6 if mode == "glyphs" else 1.0
            poly = geometry.cubes(votes, mask, origin, size, shrink=shrink)
            actor = self._place("volume", poly, scalars="votes", cmap=lut, clim=(lo, hi), lighting=False,
                                show_edges=mode == "glyphs", edge_color="#303030", line_width=1)
        self._volume_ticks = geometry.integer_ticks(lo, hi)
        bars = self._plotter.scalar_bars
        bar = bars[BARS["volume"]] if BARS["volume"] in bars else None
        if mode != "mip" and self._in_place and bar is not None:   # same actor: retie the bar
            bar.SetLookupTable(actor.mapper.lookup_table)
            geometry.set_bar_ticks(bar, self._volume_ticks)
        else:
            self._sync_scalar_bar(rebuild=True)
        self._apply_style("mesh")
        return VolumeInfo(thr, n, capped)

    def volume_mode(self) -> str:
        """The mode the heat volume is drawn in (:data:`VOLUME_MODES`)."""
        return self._volume_mode

    def set_peak_cell(self, grid, cell) -> None:
        """Outline the cube ``cell`` = (i, j, k) of ``grid`` (None clears)."""
        if grid is None or cell is None:
            return self._clear("peak_cell")
        lo = np.asarray(grid.origin, dtype=np.float64) + grid.cell_size * np.asarray(cell, dtype=np.float64)
        hi = lo + grid.cell_size
        box = pv.Box(bounds=(lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]))
        self._place("peak_cell", box, style="wireframe", line_width=3, lighting=False)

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
        self._place("peaks", cloud, scalars="rank", cmap=colors.PEAKS_CMAP,
                    clim=(0.0, max(float(rank.max()), 1.0)), point_size=14,
                    render_points_as_spheres=True)

    def set_voting_lines(self, points: np.ndarray | None, directions: np.ndarray | None, *, length: float) -> None:
        """The voting lines of the current peak: segments ``point -/+ direction * length``."""
        if points is None or directions is None or len(points) == 0:
            return self._clear("lines")
        p, d = geometry.points(points, "points"), float(length) * geometry.points(directions, "directions")
        self._place("lines", geometry.segments(p - d, p + d), line_width=1)

    def set_candidate_sphere(self, center, radius) -> None:
        """The translucent candidate sphere (``center=None`` or ``radius=None`` clears)."""
        if center is None or radius is None:
            return self._clear("candidate")
        center, radius = geometry.points([center], "center")[0], geometry.radii([radius])[0]
        sphere = pv.Sphere(radius=radius, center=center, theta_resolution=48, phi_resolution=24)
        self._candidate_kind = "sphere"
        actor = self._place("candidate", sphere, culling="back")   # clean single-layer translucency
        _in_front(actor)                     # no z-fighting with the faces it replaces

    def set_candidate_surface(self, vertices, faces, *, kind: str = "cylinder") -> None:
        """The translucent candidate cylinder or plane patch, as a triangulated surface
        (e.g. ``Cylinder.tessellate()``; ``vertices=None`` clears). Drawn from both sides,
        with a polygon offset towards the camera (no z-fighting with the replaced faces)."""
        if vertices is None or faces is None or len(faces) == 0:
            return self._clear("candidate")
        self._candidate_kind = str(kind)
        _in_front(self._place("candidate", geometry.surfaces([(vertices, faces)]), culling=None))

    def set_accepted_spheres(self, spheres: list, *, surfaces=(), surface_kinds=None) -> None:
        """Accepted primitives, opaque and merged into ONE actor, each in its kind's colour
        (:data:`app.views.scene.colors.KIND_COLORS`, cell data "rgb") unless the layer has a colour.

        ``spheres`` holds ``(center, radius)`` pairs or objects with ``center``/``radius``;
        ``surfaces`` holds ``(vertices, faces)`` of the other accepted primitives (tessellated
        cylinders, triangulated plane patches) and ``surface_kinds`` their kinds ("cylinder"
        or "plane"; default all "cylinder").
        """
        if not spheres and not surfaces:
            self._accepted_kinds = ()
            return self._clear("accepted")
        kinds = list(surface_kinds) if surface_kinds is not None else ["cylinder"] * len(surfaces)
        if len(kinds) != len(surfaces):
            raise ValueError(f"surface_kinds must name the kind of each of the {len(surfaces)} surfaces")
        balls = None
        if spheres:
            pairs = [(s.center, s.radius) if hasattr(s, "center") else s for s in spheres]
            centers = geometry.points([c for c, _ in pairs], "sphere centres")
            balls = geometry.spheres(centers, geometry.radii([r for _, r in pairs]))
        other = geometry.surfaces(list(surfaces)) if surfaces else None
        poly = geometry.merged(balls, other)
        per_cell = (["sphere"] * (balls.n_cells if balls is not None else 0)
                    + [k for (_, f), k in zip(surfaces, kinds) for _ in range(len(np.asarray(f).reshape(-1, 3)))])
        rgb = np.array([colors.KIND_RGB.get(k, colors.KIND_RGB["cylinder"]) for k in per_cell], np.uint8)
        poly.cell_data["rgb"] = rgb.reshape(-1, 3)
        self._accepted_kinds = tuple(k for k in colors.KINDS if k in per_cell)
        self._draw("accepted", poly, scalars="rgb", rgb=True)

    def set_error_map(self, vertices, faces, distances, *, clim=None) -> None:
        """The mesh ``(vertices, faces)`` coloured by the per-vertex ``distances`` (point data
        "distance", colormap :data:`app.views.scene.colors.ERROR_CMAP`, colour bar "distance").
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
        if layer == "volume":
            self._apply_style("mesh")        # see-through while the volume is shown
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
        if name == "isometric" and self._up == "z":
            self._plotter.view_isometric(render=False)
            return
        axis, up = _ISO[self._up] if name == "isometric" else (_VIEW if self._up == "z" else _VIEW_Y)[name]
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
        """Write the view to ``path`` and return the 3-D image, (h*scale, w*scale, 3 or 4) uint8.

        ``.png`` is the window at ``scale`` x (1..4), RGBA with a transparent background when
        ``transparent``. ``.svg``/``.pdf``/``.eps``/``.ps`` hold the 3-D scene as ONE image at
        ``scale`` x the window (72 ppi per window pixel: ``scale=2`` is 144 ppi) under vector
        overlays drawn by matplotlib (:mod:`app.views.scene.vector_export`: colour bars, ticks, legend,
        text in embedded TrueType fonts). ``scalar_bar=False`` leaves the colour bars out;
        ``legend=True`` adds a legend of the visible layers. Bars and legend sit in the right
        margin, never over the model. The file is written atomically and never over a
        ``protect`` path. ``path=None`` only returns the image.
        """
        from pathlib import Path

        from app.views.scene.screenshot import VECTOR_SUFFIXES, atomic_path

        if isinstance(scale, bool) or int(scale) != scale or not 1 <= scale <= 4:
            raise ValueError(f"scale must be an integer 1..4, got {scale!r}")
        vector = path is not None and Path(path).suffix.lower() in VECTOR_SUFFIXES
        bars = [b for b in self._plotter.scalar_bars.values() if b.GetVisibility()]
        bar_info = self.bars() if scalar_bar else []
        for bar in bars if not scalar_bar else ():
            bar.SetVisibility(False)
        entries = self._legend_entries() if legend else []
        if entries:
            self._legend = geometry.legend(entries)
            self._margin.AddViewProp(self._legend)
            self._legend.GetPositionCoordinate().SetViewport(self._margin)
        self._layout_overlays()
        if vector:                               # overlays as vectors: the margin stays blank
            for a in bars + [self._legend] if self._legend is not None else bars:
                a.SetVisibility(False)
        sized = [a.prop for a in self._plotter.renderer.actors.values() if hasattr(a, "prop")
                 and hasattr(a.prop, "point_size")]
        for prop in sized:                   # pixel sizes would shrink in a scaled image
            prop.point_size, prop.line_width = prop.point_size * scale, prop.line_width * scale
        viewport = self.model_viewport()
        try:
            self._plotter.render()
            img = self._plotter.screenshot(None, transparent_background=bool(transparent),
                                           scale=int(scale))
            if vector:
                from app.views.scene import vector_export
                with atomic_path(path, protect) as tmp:
                    vector_export.compose(tmp, img, scale=int(scale), viewport=viewport, bars=bar_info, legend=entries)
            elif path is not None:
                write_image(self._plotter, img, path, protect=protect)
        finally:
            for prop in sized:
                prop.point_size, prop.line_width = prop.point_size / scale, prop.line_width / scale
            for bar in bars:
                bar.SetVisibility(True)
            if self._legend is not None:
                self._margin.RemoveViewProp(self._legend)
                self._legend = None
            self._layout_overlays()
            self._plotter.render()           # the window shows the scene again
        return np.asarray(img)

    def close(self) -> None:
        """Release the render window (``QtInteractor.close()``); safe to call twice."""
        if not self._closed:
            self._closed = True
            self._plotter.close()
            self._inputs.clear()

    # -- internals ---------------------------------------------------------------------
    def _style(self, layer: str) -> colors.LayerStyle:
        if layer not in self._styles:
            raise ValueError(f"unknown layer {layer!r}; expected one of {LAYERS}")
        return self._styles[layer]

    def _actor(self, layer: str):
        self._style(layer)                    # validates the name
        return self._plotter.renderer.actors.get(layer)

    def _keep(self, layer: str, data) -> None:
        """Hold the layer's dataset for as long as its actor is shown.

        A pyvista mapper refers to its dataset by a WEAK reference (``mapper.dataset``); with
        scalars (e.g. the accepted layer's "rgb") an ``ActiveScalarsAlgorithm`` sits between
        them and only its input keeps the C++ data alive. Once the last Python reference to the
        dataset goes (the plotter's ``mesh`` moves on at the next ``add_mesh``),
        ``mapper.dataset`` falls back to the algorithm's not yet executed, empty output.
        """
        self._inputs[layer] = data

    def _clear(self, layer: str) -> None:
        self._plotter.remove_actor(layer, reset_camera=False, render=False)
        self._inputs.pop(layer, None)
        self._drawn.pop(layer, None)
        if layer == "volume":
            self._apply_style("mesh")
        if layer in BARS:
            self._sync_scalar_bar()

    def _draw(self, layer: str, data, **kwargs):
        """(Re)place the layer's one named actor and apply its style."""
        kwargs.setdefault("smooth_shading", False)
        actor = self._plotter.add_mesh(data, name=layer, show_scalar_bar=False,
                                       reset_camera=False, render=False, **kwargs)
        self._keep(layer, actor.mapper.dataset)   # add_mesh may have wrapped or converted ``data``
        if data.point_data.active_normals is not None and layer not in ("normals", "lines"):
            actor.prop.interpolation = "phong"
        self._apply_style(layer)
        return actor

    def _place(self, layer: str, data, **kwargs):
        """:meth:`_draw`, or, when the layer's actor was drawn with the same keywords (a new
        ``clim`` and lookup-table ``cmap`` aside), ``data`` copied into its dataset in place:
        no actor re-added (``self._in_place`` says which). ``culling`` is the actor's face culling."""
        culling = kwargs.pop("culling", None)
        sig = sorted((k, v) for k, v in kwargs.items()
                     if k != "clim" and not (k == "cmap" and isinstance(v, pv.LookupTable)))
        sig.append(("culling", culling))
        actor, kept, prev = self._actor(layer), self._inputs.get(layer), self._drawn.get(layer)
        self._in_place = (actor is not None and kept is not None and prev is not None and prev[0] is actor
                          and prev[1] == sig and type(kept) is type(data))
        if self._in_place:
            kept.copy_from(data, deep=False)
            cmap = kwargs.get("cmap")
            if isinstance(cmap, pv.LookupTable):
                actor.mapper.lookup_table = cmap
            if "clim" in kwargs:
                actor.mapper.scalar_range = kwargs["clim"]
            return actor
        actor = self._draw(layer, data, **kwargs)
        if culling is not None:
            actor.prop.culling = culling
        self._drawn[layer] = (actor, sig)
        return actor

    def _apply_style(self, layer: str) -> None:
        if layer == "mesh" and self._lod is not None:
            lod = self._plotter.renderer.actors.get("mesh_lod")
            style = self._styles["mesh"]
            if lod is not None:
                lod.SetVisibility(style.visible and self._lod_on)
                lod.prop.opacity = self.mesh_opacity()
                lod.prop.color = style.color
        actor, style = self._actor(layer), self._styles[layer]
        if actor is None:
            return
        actor.SetVisibility(style.visible)
        if isinstance(actor, pv.Volume):     # "mip": colours and opacity come from the LUT
            return
        actor.prop.opacity = style.opacity
        if layer == "mesh":
            actor.SetVisibility(style.visible and not self._lod_on)
            actor.prop.opacity = self.mesh_opacity()
            rgba = [list(pv.Color(c, opacity=1.0).int_rgba) for c in (style.color, colors.HIGHLIGHT)]
            actor.mapper.lookup_table.values = np.array(rgba, dtype=np.uint8)
        elif layer in COLORMAPPED:
            actor.mapper.scalar_visibility = style.color is None
            if style.color is not None:
                actor.prop.color = style.color
        else:
            actor.prop.color = style.color

    def volume_shown(self) -> bool:
        """Whether the heat volume is drawn and visible (it lies inside the mesh)."""
        return self._actor("volume") is not None and self._styles["volume"].visible

    def mesh_opacity(self) -> float:
        """The mesh's drawn opacity: its style's, lowered to :data:`SEE_THROUGH` while the
        heat volume (inside the mesh) is shown, so the volume is never hidden."""
        op = self._styles["mesh"].opacity
        return min(op, SEE_THROUGH) if self.volume_shown() else op

    def overlay_boxes(self) -> list:
        """``(name, (x0, y0, x1, y1))`` in window pixels (origin bottom left) of every shown
        overlay: colour bars and legend. They all lie in the right margin."""
        w, h = self._plotter.render_window.GetSize()
        out = []
        for name, bar in self._plotter.scalar_bars.items():
            if bar.GetVisibility():
                out.append((name, _box(bar, self._margin, w, h)))
        if self._legend is not None:
            out.append(("legend", _box(self._legend, self._margin, w, h)))
        return out

    def model_viewport(self) -> tuple:
        """The (x0, y0, x1, y1) viewport fractions the 3-D scene is drawn in."""
        return tuple(self._plotter.renderer.GetViewport())

    def _layout_overlays(self) -> None:
        """Stack the legend and the bars in the right margin; the scene gets the rest."""
        items = ([("legend", self._legend)] if self._legend is not None else []) + [
            (n, b) for n, b in self._plotter.scalar_bars.items() if b.GetVisibility()]
        on = bool(items)
        self._margin.SetDraw(on)
        self._plotter.renderer.SetViewport(0.0, 0.0, 1.0 - MARGIN if on else 1.0, 1.0)
        if not on:
            return
        top = 0.97
        if self._legend is not None:
            n = self._legend.GetNumberOfEntries()
            height = min(0.055 * n + 0.02, 0.5)
            self._legend.SetPosition(0.04, top - height)
            self._legend.SetPosition2(0.94, height)
            top -= height + 0.04
        bars = [b for n, b in items if n != "legend"]
        if not bars:
            return
        share = (top - 0.03) / len(bars)
        for k, bar in enumerate(bars):
            y1 = top - k * share
            bar.SetPosition(0.08, y1 - share + 0.03)
            bar.SetPosition2(0.5, share - 0.12)  # the title sits above the bar, clear of the top tick

    def _sync_scalar_bar(self, *, rebuild: bool = False) -> None:
        """The "votes" ("distance") bar exists iff the volume (error) layer is shown through
        its colormap and wanted; ``rebuild`` ties the bars to new actors. Bars live in the
        right margin (a renderer of their own), the model is fitted into the rest."""
        live = [b for b in self._plotter.scalar_bars.values()]
        props = self._margin.GetViewProps()
        for stale in [props.GetItemAsObject(i) for i in range(props.GetNumberOfItems())]:
            if stale is not self._legend and not any(stale is b for b in live):
                self._margin.RemoveViewProp(stale)   # pyvista dropped it with its old actor
        for layer, title in BARS.items():
            actor, style = self._actor(layer), self._styles[layer]
            want = (self._show_bar and actor is not None and style.visible and style.color is None)
            have = title in self._plotter.scalar_bars
            if have and (rebuild or not want):
                self._margin.RemoveViewProp(self._plotter.scalar_bars[title])
                self._plotter.remove_scalar_bar(title, render=False)
                have = False
            if want and not have:
                bar = self._plotter.add_scalar_bar(title, mapper=actor.mapper, color=colors.TEXT,
                                                   vertical=True, fmt="%.0f" if layer == "volume" else "%.3g",
                                                   render=False)
                self._plotter.renderer.remove_actor(bar, reset_camera=False, render=False)
                self._margin.AddViewProp(bar)
                bar.GetPositionCoordinate().SetViewport(self._margin)
                bar.SetVerticalTitleSeparation(6)
                bar.SetTextPad(3)
                bar.UnconstrainedFontSizeOn()
                bar.GetTitleTextProperty().SetFontSize(14)
                bar.GetLabelTextProperty().SetFontSize(12)
                bar.SetTitleRatio(0.5)
                ticks = self._volume_ticks if layer == "volume" else geometry.nice_ticks(*actor.mapper.scalar_range)
                geometry.set_bar_ticks(bar, ticks)
        self._layout_overlays()

    def bar_ticks(self, title: str) -> list:
        """Tick values of the colour bar ``title`` ("votes": integers)."""
        bar = self._plotter.scalar_bars[title]
        arr = bar.GetCustomLabels()
        return [arr.GetValue(i) for i in range(arr.GetNumberOfTuples())] if arr is not None else []

    def _legend_entries(self) -> list:
        """[label, colour or list of colours] of every visible, non-empty layer: colormapped
        layers show the colours drawn (peaks: rank 0..n; accepted: one entry per kind)."""
        import matplotlib

        out = []
        for layer in LAYERS:
            actor, style = self._actor(layer), self._styles[layer]
            if actor is None or not style.visible:
                continue
            color = style.color
            label = colors.layer_label(layer, self._candidate_kind)
            if layer == "accepted" and color is None:
                out += [[f"accepted {colors.kind_name(k, 2)}", colors.KIND_COLORS[k]] for k in self._accepted_kinds]
                continue
            if color is None:
                if layer == "peaks":
                    lut, rng = actor.mapper.lookup_table, actor.mapper.scalar_range
                    color = [lut.map_value(v)[:3] for v in np.linspace(rng[0], rng[1], 5)]
                    color = [tuple(c / 255.0 for c in rgb) if max(rgb) > 1 else rgb for rgb in color]
                    label = "peaks (rank 1 → n)"
                else:
                    cmap = {"volume": colors.VOLUME_CMAP, "error": colors.ERROR_CMAP}[layer]
                    color = [matplotlib.colormaps[cmap](t)[:3] for t in np.linspace(0, 1, 5)]
            out.append([label, color])
            if layer == "mesh" and self._mesh is not None and self._mesh.cell_data["state"].any():
                out.append(["highlighted faces", colors.HIGHLIGHT])
        return out

    def legend_entries(self) -> list:
        """The legend's entries (see :meth:`_legend_entries`), for vector exports."""
        return self._legend_entries()

    def bars(self) -> list:
        """``[(title, lookup table, (lo, hi), ticks)]`` of the shown colour bars."""
        out = []
        for title, bar in self._plotter.scalar_bars.items():
            if bar.GetVisibility():
                lut = bar.GetLookupTable()
                out.append((title, pv.LookupTable(lut) if not isinstance(lut, pv.LookupTable) else lut,
                            tuple(lut.GetRange()), self.bar_ticks(title)))
        return out


def _in_front(actor) -> None:
    """Resolve coincident topology: draw the actor slightly towards the camera."""
    actor.mapper.SetResolveCoincidentTopologyToPolygonOffset()
    actor.mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-1.0, -2.0)


def _box(actor2d, renderer, w: int, h: int) -> tuple:
    """Window-pixel box of a 2-D actor placed in ``renderer``'s normalized viewport."""
    vx0, vy0, vx1, vy1 = renderer.GetViewport()
    (px, py), (sx, sy) = actor2d.GetPosition(), actor2d.GetPosition2()
    x0, y0 = (vx0 + px * (vx1 - vx0)) * w, (vy0 + py * (vy1 - vy0)) * h
    return (x0, y0, x0 + sx * (vx1 - vx0) * w, y0 + sy * (vy1 - vy0) * h)
