"""The 3-D view: owns the pyvista plotter (a pyvistaqt ``QtInteractor``) and one actor per layer.

The controller calls these methods; the view never calls the controller or other views and
computes nothing from ``houghcore``: it only turns arrays into display geometry.

Layers (:data:`LAYERS`): "mesh", "normals", "volume", "peak_cell", "peaks", "lines",
"candidate", "accepted", "error" (the original mesh coloured by its distance to the
simplified model). Each is at most ONE named actor (the renderer's actor name is the
layer name); new data replaces it or updates its dataset in place. The ``set_*`` methods never
render: call :meth:`SceneView.render` once per state change (``auto_update=False``), from the
GUI thread only (VTK and Qt objects are not thread-safe).
The view holds its parts as objects: the named actors (:mod:`._actors`), the mesh and its LOD copy
(:mod:`._mesh`), colour bars and legend (:mod:`._overlays`); camera, heat volume and image output are
functions of the plotter (:mod:`._camera`, :mod:`._volume`, :mod:`._export`).

Notes
-----
Camera presets name the side the camera looks FROM: ``"+z"`` puts the camera on the +z side of
the scene looking down the -z axis (direction of projection ``(0, 0, -1)``, view up +y);
``"-z"`` looks along +z. ``"+x"``/``"+y"`` (and the negatives) use +z as view up.
Accumulator cube ``(i, j, k)`` is drawn as the box ``origin + cell_size * [i, i+1] x ...``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pyvista as pv

from app.model.styles import COLORMAPPED
from app.views.scene import _camera, _export, colors, geometry
from app.views.scene import _volume as volume
from app.views.scene._actors import Actors, in_front, paint
from app.views.scene._camera import PRESETS, UP_AXES
from app.views.scene._mesh import MeshLayer
from app.views.scene._overlays import BARS, MARGIN, Overlays, legend_entries
from app.views.scene._volume import MAX_CUBES, VOLUME_MODES, VolumeInfo

__all__ = [
    "BARS",
    "COLORMAPPED",
    "LAYERS",
    "MARGIN",
    "MAX_CUBES",
    "PRESETS",
    "SEE_THROUGH",
    "UP_AXES",
    "VOLUME_MODES",
    "SceneView",
    "VolumeInfo",
]

LAYERS = tuple(colors.DEFAULT_STYLES)
SEE_THROUGH = 0.3  # mesh opacity while an inner volume mode is shown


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
        if off_screen:  # figures: the theme's multisampling (on screen: a QtInteractor)
            self._plotter: pv.BasePlotter = pv.Plotter(off_screen=True, window_size=window_size)
            self._widget = None
        else:  # interactive on llvmpipe: MSAA costs ~3x, FXAA ~0.3x
            from pyvistaqt import QtInteractor

            self._plotter = QtInteractor(parent, auto_update=False, multi_samples=0)
            self._plotter.enable_anti_aliasing("fxaa")
            self._widget = self._plotter
            if window_size is not None:
                self._widget.resize(*window_size)
        # functools.wraps makes set_background a _Wrapped, not a method: mypy binds no self
        self._plotter.set_background(colors.BACKGROUND)  # type: ignore[arg-type]
        self._overlays = Overlays(self._plotter)  # colour bars and legend, in the right margin
        self._meshes = MeshLayer(self._plotter)  # the mesh's dataset and its level-of-detail copy
        self._styles = dict(colors.DEFAULT_STYLES)
        self._volume_mode = "cubes"
        self._candidate_kind = "sphere"
        self._accepted_kinds: tuple = ()  # kinds present in the accepted layer
        self._actors = Actors(self._plotter, self._styles)  # one named actor per layer
        self._closed = False
        self._up = "z"  # the mesh axis shown upwards (UP_AXES)
        self._fit = _camera.AutoFit(self._plotter)  # refitted while nobody moved the camera
        if self._widget is not None:
            self._resize_watch = _camera.ResizeWatch(self._widget, self._refit_if_untouched)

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
        return self._meshes.shown_faces

    # -- data --------------------------------------------------------------------------
    def set_mesh(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        """Show a new mesh (replaces the old, clears the face state, refits the camera)."""
        mesh = self._meshes.load(vertices, faces)
        lut = pv.LookupTable()
        lut.values = np.zeros((2, 4), np.uint8)
        lut.scalar_range = (0, 1)
        actor = self._plotter.add_mesh(
            mesh, name="mesh", scalars="state", cmap=lut, show_scalar_bar=False, reset_camera=False, render=False
        )
        self._keep("mesh", mesh)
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
        if self._meshes.mesh is None:
            self._fit.forget()
            return self.set_camera_preset("isometric")
        self._fit.fit(self._meshes.mesh.bounds, self._up)

    def _refit_if_untouched(self) -> bool:
        """Refit when the viewport's shape changed (docks, resize, bars) and nobody moved the
        camera since :meth:`fit_camera` (:class:`._camera.AutoFit`); True when it did."""
        if self._closed or self._meshes.mesh is None:
            return False
        return self._fit.refit(self._meshes.mesh.bounds, self._up)

    # -- level of detail ---------------------------------------------------------------
    def set_lod_mesh(self, vertices, faces) -> None:
        """A reduced copy of the mesh (e.g. decimated; ``None`` drops it), drawn in the mesh's
        colour instead of the mesh while :meth:`show_lod` is on. The votes never use it."""
        self._meshes.set_lod(vertices, faces)
        if self._meshes.lod is None and self._actor("mesh") is not None:
            self._apply_style("mesh")

    def show_lod(self, on: bool) -> bool:
        """Draw the level-of-detail copy (True) or the full mesh (False); True when that
        changed what is drawn (then render). Without a LOD copy the full mesh is always drawn."""
        if not self._meshes.show_lod(on):
            return False
        self._apply_style("mesh")
        return True

    def lod_shown(self) -> bool:
        """Whether the level-of-detail copy is drawn instead of the mesh."""
        return self._meshes.lod_on

    def set_face_state(self, *, hidden: np.ndarray | None = None, highlighted: np.ndarray | None = None) -> None:
        """Hide faces and highlight others (each a bool mask over faces, indices, or None).

        The mesh actor's dataset is updated in place: its triangles become the visible faces
        and its cell array "state" marks the highlighted ones (0 base, 1 highlight colour).
        """
        self._meshes.set_face_state(hidden, highlighted)

    def set_normals(self, centroids: np.ndarray | None, normals: np.ndarray | None, *, length: float) -> None:
        """Face normals as ONE line set from each centroid to ``centroid + normal * length``."""
        if centroids is None or normals is None or len(centroids) == 0:
            return self._clear("normals")
        c, nrm = geometry.points(centroids, "centroids"), geometry.points(normals, "normals")
        self._place("normals", geometry.segments(c, c + float(length) * nrm), line_width=1)

    def set_volume(
        self,
        votes: np.ndarray | None,
        grid,
        *,
        threshold: float,
        max_cubes: int = MAX_CUBES,
        mode: str | None = None,
        cell=None,
    ) -> VolumeInfo | None:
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
        plan = volume.plan(votes, grid, threshold=threshold, max_cubes=max_cubes, mode=mode, cell=cell)
        if isinstance(plan, VolumeInfo):
            self._clear("volume")
            return plan
        volume.draw(self, votes, grid, plan, mode)
        self._apply_style("mesh")
        return plan.info

    def volume_mode(self) -> str:
        """The mode the heat volume is drawn in (:data:`VOLUME_MODES`)."""
        return self._volume_mode

    def set_peak_cell(self, grid, cell) -> None:
        """Outline the cube ``cell`` = (i, j, k) of ``grid`` (None clears)."""
        if grid is None or cell is None:
            return self._clear("peak_cell")
        self._place("peak_cell", geometry.cell_box(grid, cell), style="wireframe", line_width=3, lighting=False)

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
        self._place(
            "peaks",
            cloud,
            scalars="rank",
            cmap=colors.PEAKS_CMAP,
            clim=(0.0, max(float(rank.max()), 1.0)),
            point_size=14,
            render_points_as_spheres=True,
        )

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
        sphere = geometry.sphere(center, radius, theta=48, phi=24)
        self._candidate_kind = "sphere"
        actor = self._place("candidate", sphere, culling="back")  # clean single-layer translucency
        in_front(actor)  # no z-fighting with the faces it replaces

    def set_candidate_surface(self, vertices, faces, *, kind: str = "cylinder") -> None:
        """The translucent candidate cylinder or plane patch, as a triangulated surface
        (e.g. ``Cylinder.tessellate()``; ``vertices=None`` clears). Drawn from both sides,
        with a polygon offset towards the camera (no z-fighting with the replaced faces)."""
        if vertices is None or faces is None or len(faces) == 0:
            return self._clear("candidate")
        self._candidate_kind = str(kind)
        in_front(self._place("candidate", geometry.surfaces([(vertices, faces)]), culling=None))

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
        poly, self._accepted_kinds = geometry.accepted(spheres, surfaces, surface_kinds)
        self._draw("accepted", poly, scalars="rgb", rgb=True)

    def set_error_map(self, vertices, faces, distances, *, clim=None) -> None:
        """The mesh ``(vertices, faces)`` coloured by the per-vertex ``distances`` (point data
        "distance", colormap :data:`app.views.scene.colors.ERROR_CMAP`, colour bar "distance").
        ``distances=None`` clears. ``clim`` defaults to ``(0, max)``. Drawn with a polygon
        offset towards the camera so it shows over the coincident mesh layer."""
        if vertices is None or faces is None or distances is None:
            self._clear("error")
            return
        poly, (lo, hi) = geometry.distance_surface(vertices, faces, distances, clim)
        actor = self._draw("error", poly, scalars="distance", cmap=colors.ERROR_CMAP, clim=(lo, hi))
        actor.mapper.SetResolveCoincidentTopologyToPolygonOffset()
        actor.mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-2.0, -4.0)
        self._sync_scalar_bar(rebuild=True)

    # -- style -------------------------------------------------------------------------
    def set_layer_style(
        self, layer: str, *, visible: bool | None = None, color=None, opacity: float | None = None
    ) -> None:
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
            self._apply_style("mesh")  # see-through while the volume is shown
        if layer in BARS:
            self._sync_scalar_bar()

    def layer_style(self, layer: str) -> colors.LayerStyle:
        """The current style of ``layer``."""
        return self._style(layer)

    def set_show_scalar_bar(self, show: bool) -> None:
        """Show the "votes" ("distance") colour bar whenever the volume (error) layer is shown."""
        self._overlays.show_bar = bool(show)
        self._sync_scalar_bar()

    # -- camera & output ---------------------------------------------------------------
    def set_camera_preset(self, name: str) -> None:
        """View from ``name`` in :data:`PRESETS` (see the module Notes), fitted to the scene."""
        _camera.preset(self._plotter, name, self._up)

    def camera_state(self) -> dict:
        """JSON-ready camera: position, focal_point, view_up, view_angle, parallel_*."""
        return _camera.state(self._plotter)

    def restore_camera(self, state: dict) -> None:
        """Apply a dict from :meth:`camera_state` (a camera chosen: never refitted)."""
        self._fit.forget()
        _camera.restore(self._plotter, state)

    def render(self) -> None:
        """One explicit render (auto_update is off)."""
        if not self._closed:
            self._refit_if_untouched()
            self._plotter.render()

    def screenshot(
        self,
        path,
        *,
        scale: int = 1,
        transparent: bool = False,
        scalar_bar: bool = True,
        legend: bool = False,
        protect=(),
        width: float | None = None,
        dpi: int = 300,
    ) -> np.ndarray:
        """Write the view to ``path`` and return the 3-D image, (h*scale, w*scale, 3 or 4) uint8.

        ``.png`` is the window at ``scale`` x (1..4), RGBA if ``transparent``; ``.svg``/``.pdf``/
        ``.eps``/``.ps`` the 3-D scene as ONE image at 72 * ``scale`` ppi under vector overlays
        (:mod:`.vector_export`). ``width`` (inches) makes a figure of that physical size instead,
        text in points, its image at ``dpi`` (:mod:`.physical`). ``scalar_bar``, ``legend``: the bars
        and a legend (never over the model). Atomic, never over ``protect``; ``path=None``: no file."""
        return _export.screenshot(
            self._plotter,
            self._overlays,
            path,
            scale=scale,
            transparent=transparent,
            scalar_bar=scalar_bar,
            entries=self.legend_entries() if legend else [],
            protect=protect,
            width=width,
            dpi=dpi,
        )

    def close(self) -> None:
        """Release the render window (``QtInteractor.close()``); safe to call twice."""
        if not self._closed:
            self._closed = True
            self._plotter.close()
            self._actors.forget()

    # -- internals ---------------------------------------------------------------------
    def _style(self, layer: str) -> colors.LayerStyle:
        return self._actors.style(layer)

    def _actor(self, layer: str):
        return self._actors.actor(layer)

    def _keep(self, layer: str, data) -> None:
        self._actors.keep(layer, data)

    def _clear(self, layer: str) -> None:
        self._actors.remove(layer)
        if layer == "volume":
            self._apply_style("mesh")
        if layer in BARS:
            self._sync_scalar_bar()

    def _draw(self, layer: str, data, **kwargs):
        """(Re)place the layer's one named actor and apply its style."""
        actor = self._actors.add(layer, data, **kwargs)
        self._apply_style(layer)
        return actor

    def _place(self, layer: str, data, **kwargs):
        """:meth:`_draw`, or ``data`` copied in place into the layer's actor, or one it parked, drawn
        with the same keywords (:meth:`Actors.update <app.views.scene._actors.Actors.update>`).
        ``culling`` is the actor's face culling."""
        culling = kwargs.pop("culling", None)
        actor = self._actors.update(layer, data, kwargs, culling)
        if actor is None:
            actor = self._draw(layer, data, **kwargs)
            self._actors.placed(layer, actor, kwargs, culling)
        return actor

    def _apply_style(self, layer: str) -> None:
        op, cut = self.mesh_opacity(), self.mesh_cutaway()
        if layer == "mesh":
            self._meshes.style_lod(self._styles["mesh"], op, cut)
        paint(self._actor(layer), layer, self._styles[layer], lod_on=self._meshes.lod_on, mesh_opacity=op, cutaway=cut)

    def volume_shown(self) -> bool:
        """Whether the heat volume is drawn and visible (it lies inside the mesh)."""
        return self._actor("volume") is not None and self._styles["volume"].visible

    def mesh_opacity(self) -> float:
        """The mesh's drawn opacity: its style's, lowered to :data:`SEE_THROUGH` while the
        heat volume (inside the mesh) is shown, so the volume is never hidden."""
        op = self._styles["mesh"].opacity
        return min(op, SEE_THROUGH) if self.volume_shown() else op

    def mesh_cutaway(self) -> bool:
        """Whether the mesh's near side is left out: while the heat volume is shown inside a
        translucent mesh, at any opacity (one made fainter by hand, under :data:`SEE_THROUGH`,
        too), so a cube inside shows the colour its bar gives its votes."""
        return self.volume_shown() and self.mesh_opacity() < 1.0

    def overlay_boxes(self) -> list:
        """``(name, (x0, y0, x1, y1))`` in window pixels (origin bottom left) of every shown
        overlay: colour bars and legend. They all lie in the right margin."""
        return self._overlays.boxes()

    def model_viewport(self) -> tuple:
        """The (x0, y0, x1, y1) viewport fractions the 3-D scene is drawn in."""
        return tuple(self._plotter.renderer.GetViewport())

    def _sync_scalar_bar(self, *, rebuild: bool = False) -> None:
        self._overlays.sync({layer: (self._actor(layer), self._styles[layer]) for layer in BARS}, rebuild=rebuild)

    def bar_ticks(self, title: str) -> list:
        """Tick values of the colour bar ``title`` ("votes": integers)."""
        return self._overlays.bar_ticks(title)

    def legend_entries(self) -> list:
        """[label, colour or list of colours] of every visible, non-empty layer: colormapped
        layers show the colours drawn (peaks: rank 0..n; accepted: one entry per kind)."""
        return legend_entries(
            [(layer, self._actor(layer), self._styles[layer]) for layer in LAYERS],
            candidate_kind=self._candidate_kind,
            accepted_kinds=self._accepted_kinds,
            highlighted=self._meshes.highlighted(),
        )

    def bars(self) -> list:
        """``[(title, lookup table, (lo, hi), ticks)]`` of the shown colour bars."""
        return self._overlays.bars()
