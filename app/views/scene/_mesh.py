"""The mesh layer's data: the shown mesh (its visible faces and highlight), and its
level-of-detail copy drawn instead while the user interacts.

:class:`MeshLayer` holds the datasets; :class:`~app.views.scene.view.SceneView` owns the
"mesh" actor and styles it. The LOD actor ("mesh_lod") is this object's.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv

from app.views.scene import geometry


class MeshLayer:
    """The mesh shown by one plotter and its level-of-detail copy."""

    def __init__(self, plotter) -> None:
        self.plotter = plotter
        self.mesh: pv.PolyData | None = None  # mapper input of the "mesh" actor
        self.faces = np.zeros((0, 3), np.int64)  # all faces of the current mesh
        self.shown_faces = np.zeros(0, np.int64)  # input index of each displayed cell
        self.lod: pv.PolyData | None = None  # level-of-detail copy of the mesh (interaction)
        self.lod_on = False  # the LOD copy is drawn instead of the mesh

    def load(self, vertices: np.ndarray, faces: np.ndarray) -> pv.PolyData:
        """A new mesh's dataset (all faces shown, none highlighted); the LOD copy is dropped."""
        v = geometry.points(vertices, "vertices")
        f = np.asarray(faces)
        if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
            raise ValueError(f"faces must be an (m, 3) integer array, got {f.shape} {f.dtype}")
        if f.size and (f.min() < 0 or f.max() >= len(v)):
            raise ValueError(f"face indices must lie in [0, {len(v)})")
        self.set_lod(None, None)
        self.mesh = geometry.shaded(v, f.astype(np.int64, copy=False))
        self.faces = np.array(self.mesh.regular_faces, dtype=np.int64)  # ``faces``' order
        self._set_face_arrays(self.faces, np.zeros(len(f), np.uint8), np.arange(len(f)))
        return self.mesh

    def set_lod(self, vertices, faces) -> None:
        """A reduced copy of the mesh (``None`` drops it), hidden until :meth:`show_lod`."""
        self.plotter.remove_actor("mesh_lod", reset_camera=False, render=False)
        self.lod, self.lod_on = None, False
        if vertices is None or faces is None or len(faces) == 0:
            return
        self.lod = geometry.shaded(geometry.points(vertices, "vertices"), np.asarray(faces, np.int64))
        actor = self.plotter.add_mesh(
            self.lod, name="mesh_lod", show_scalar_bar=False, reset_camera=False, render=False, smooth_shading=False
        )
        actor.prop.interpolation = "phong"
        actor.prop.specular = 0.2
        actor.SetVisibility(False)

    def show_lod(self, on: bool) -> bool:
        """Draw the LOD copy instead of the mesh (True) or not; True when that changed."""
        on = bool(on) and self.lod is not None
        if on == self.lod_on:
            return False
        self.lod_on = on
        return True

    def style_lod(self, style, opacity: float, cutaway: bool = False) -> None:
        """The LOD actor in the mesh's style (shown only while :attr:`lod_on`), its near side
        left out when ``cutaway``."""
        lod = self.plotter.renderer.actors.get("mesh_lod") if self.lod is not None else None
        if lod is not None:
            lod.SetVisibility(style.visible and self.lod_on)
            lod.prop.opacity = opacity
            lod.prop.color = style.color
            lod.prop.culling = "front" if cutaway else "none"  # as the mesh (paint)

    def highlighted(self) -> bool:
        """Whether some shown face is highlighted."""
        return self.mesh is not None and bool(self.mesh.cell_data["state"].any())

    def set_face_state(self, hidden, highlighted) -> None:
        """Hide faces and highlight others (bool masks over faces, indices, or None): the
        dataset is updated in place (triangles: the visible faces; cell array "state": 1 where
        highlighted)."""
        if self.mesh is None:
            return
        n = len(self.faces)
        hide, light = geometry.face_mask(hidden, n, "hidden"), geometry.face_mask(highlighted, n, "highlighted")
        keep = np.arange(n) if hide is None else np.flatnonzero(~hide)
        state = np.zeros(len(keep), np.uint8) if light is None else light[keep].astype(np.uint8)
        if np.array_equal(keep, self.shown_faces):  # same faces: only the highlight changes
            old = self.mesh.cell_data["state"]
            if not np.array_equal(old, state):
                # pyvista_ndarray.__setitem__ is typed for ints and int arrays only, not slices
                old[:] = state  # type: ignore[index]
                vtk_array = self.mesh.cell_data["state"].VTKObject
                assert vtk_array is not None  # a dataset's array wraps its VTK array
                vtk_array.Modified()
                self.mesh.Modified()
            return
        faces = self.faces if len(keep) == n else self.faces[keep]
        self._set_face_arrays(faces, state, keep)

    def _set_face_arrays(self, faces, state, keep) -> None:
        mesh = self.mesh
        assert mesh is not None  # made by load
        mesh.regular_faces = faces
        mesh.cell_data["state"] = state
        mesh.set_active_scalars("state", preference="cell")
        self.shown_faces = keep
