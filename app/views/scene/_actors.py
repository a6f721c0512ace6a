"""The named actors of one plotter: one per layer, the dataset each draws kept alive, and the
in-place update of a layer drawn again with the same keywords."""

from __future__ import annotations

import pyvista as pv


class Actors:
    """Layer name -> its one actor (the renderer's actor name is the layer name)."""

    def __init__(self, plotter, styles: dict) -> None:
        self.plotter = plotter
        self.styles = styles  # layer -> LayerStyle (the view's, shared)
        self.inputs: dict = {}  # layer -> the dataset its actor draws (see keep)
        self.drawn: dict = {}  # layer -> (actor, keywords it was drawn with)
        self.in_place = False  # the last update copied into a dataset in place

    def style(self, layer: str):
        if layer not in self.styles:
            raise ValueError(f"unknown layer {layer!r}; expected one of {tuple(self.styles)}")
        return self.styles[layer]

    def actor(self, layer: str):
        self.style(layer)  # validates the name
        return self.plotter.renderer.actors.get(layer)

    def keep(self, layer: str, data) -> None:
        """Hold the layer's dataset for as long as its actor is shown.

        A pyvista mapper refers to its dataset by a WEAK reference (``mapper.dataset``); with
        scalars (e.g. the accepted layer's "rgb") an ``ActiveScalarsAlgorithm`` sits between
        them and only its input keeps the C++ data alive. Once the last Python reference to the
        dataset goes (the plotter's ``mesh`` moves on at the next ``add_mesh``),
        ``mapper.dataset`` falls back to the algorithm's not yet executed, empty output.
        """
        self.inputs[layer] = data

    def remove(self, layer: str) -> None:
        self.plotter.remove_actor(layer, reset_camera=False, render=False)
        self.inputs.pop(layer, None)
        self.drawn.pop(layer, None)

    def add(self, layer: str, data, **kwargs):
        """(Re)place the layer's one named actor (unstyled)."""
        kwargs.setdefault("smooth_shading", False)
        actor = self.plotter.add_mesh(
            data, name=layer, show_scalar_bar=False, reset_camera=False, render=False, **kwargs
        )
        self.keep(layer, actor.mapper.dataset)  # add_mesh may have wrapped or converted ``data``
        if data.point_data.active_normals is not None and layer not in ("normals", "lines"):
            actor.prop.interpolation = "phong"
        return actor

    @staticmethod
    def signature(kwargs: dict, culling) -> list:
        sig = sorted(
            (k, v) for k, v in kwargs.items() if k != "clim" and not (k == "cmap" and isinstance(v, pv.LookupTable))
        )
        return sig + [("culling", culling)]

    def update(self, layer: str, data, kwargs: dict, culling):
        """``data`` copied into the layer's dataset when its actor was drawn with the same
        keywords (a new ``clim`` and lookup-table ``cmap`` aside): the actor, else None
        (:attr:`in_place` says which)."""
        actor, kept, prev = self.actor(layer), self.inputs.get(layer), self.drawn.get(layer)
        self.in_place = (
            actor is not None
            and kept is not None
            and prev is not None
            and prev[0] is actor
            and prev[1] == self.signature(kwargs, culling)
            and type(kept) is type(data)
        )
        if not self.in_place:
            return None
        assert kept is not None  # in_place says so
        kept.copy_from(data, deep=False)
        cmap = kwargs.get("cmap")
        if isinstance(cmap, pv.LookupTable):
            actor.mapper.lookup_table = cmap
        if "clim" in kwargs:
            actor.mapper.scalar_range = kwargs["clim"]
        return actor

    def placed(self, layer: str, actor, kwargs: dict, culling) -> None:
        """``actor`` was drawn anew for ``layer`` with ``kwargs``: later updates may go in place."""
        if culling is not None:
            actor.prop.culling = culling
        self.drawn[layer] = (actor, self.signature(kwargs, culling))


def paint(actor, layer: str, style, *, lod_on: bool, mesh_opacity: float, cutaway: bool = False) -> None:
    """Give a layer's actor its style: visibility, opacity, colour (the mesh: its two-entry
    lookup table, plain and highlighted, and its near side left out when ``cutaway``; a
    colormapped layer: its colormap unless a colour is set; the "mip" volume: nothing more,
    its lookup table holds colours and opacity)."""
    import numpy as np
    import pyvista as pv

    from app.model.styles import COLORMAPPED
    from app.views.scene import colors

    if actor is None:
        return
    actor.SetVisibility(style.visible)
    if isinstance(actor, pv.Volume):
        return
    actor.prop.opacity = style.opacity
    if layer == "mesh":
        actor.SetVisibility(style.visible and not lod_on)
        actor.prop.opacity = mesh_opacity
        # see-through over the heat volume: its near side is left out (a cutaway; the far side
        # frames the cubes), so a cube inside shows the colour its bar gives its votes
        actor.prop.culling = "front" if cutaway else "none"
        rgba = [list(pv.Color(c, opacity=1.0).int_rgba) for c in (style.color, colors.HIGHLIGHT)]
        actor.mapper.lookup_table.values = np.array(rgba, dtype=np.uint8)
    elif layer in COLORMAPPED:
        actor.mapper.scalar_visibility = style.color is None
        if style.color is not None:
            actor.prop.color = style.color
    else:
        actor.prop.color = style.color


def in_front(actor) -> None:
    """Resolve coincident topology: draw the actor slightly towards the camera."""
    actor.mapper.SetResolveCoincidentTopologyToPolygonOffset()
    actor.mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-1.0, -2.0)
