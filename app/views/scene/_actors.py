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
        # layer -> [(keywords, actor, dataset)]: actors taken out of the renderer (a layer
        # cleared, or drawn otherwise: the candidate's sphere and surface), put back and filled
        # in place when the layer is drawn alike again (a kind switch and back re-added four)
        self.parked: dict = {}
        self.in_place = False  # the last update copied into the shown actor's dataset in place
        self.unparked = False  # the last update put a parked actor back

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

    def forget(self) -> None:
        """Let go of every dataset and parked actor (the view is closed)."""
        self.inputs.clear()
        self.drawn.clear()
        self.parked.clear()

    def remove(self, layer: str) -> None:
        """Take the layer's actor out of the renderer; one drawn by :meth:`placed` is parked
        (kept, with its dataset, for :meth:`update` to put back)."""
        actor, kept, prev = self.actor(layer), self.inputs.pop(layer, None), self.drawn.pop(layer, None)
        if actor is not None and kept is not None and prev is not None and prev[0] is actor:
            shelf = [p for p in self.parked.get(layer, []) if p[0] != prev[1]]
            self.parked[layer] = shelf + [(prev[1], actor, kept)]
        self.plotter.remove_actor(layer, reset_camera=False, render=False)

    def _unpark(self, layer: str, data, sig: list):
        """The parked actor of ``layer`` drawn with ``sig`` back in the renderer (the layer's
        current actor parked in its place), or None."""
        shelf = self.parked.get(layer, [])
        hit = next((p for p in shelf if p[0] == sig and type(p[2]) is type(data)), None)
        if hit is None:
            return None
        if self.actor(layer) is not None:
            self.remove(layer)
            shelf = self.parked.get(layer, [])
        self.parked[layer] = [p for p in shelf if p is not hit]
        _, actor, kept = hit
        self.plotter.renderer.add_actor(actor, name=layer, reset_camera=False, render=False)
        self.inputs[layer], self.drawn[layer] = kept, (actor, sig)
        return actor

    def add(self, layer: str, data, **kwargs):
        """(Re)place the layer's one named actor (unstyled); the one it replaces is parked when
        it was placed (:meth:`remove`), for when the layer is drawn so again."""
        self.remove(layer)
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
        """``data`` copied into the layer's dataset when its actor (or a parked one, put back)
        was drawn with the same keywords (a new ``clim`` and lookup-table ``cmap`` aside): the
        actor, else None (:attr:`in_place` says whether the actor shown was kept; ``unparked``,
        whether a parked one was put back)."""
        actor, kept, prev = self.actor(layer), self.inputs.get(layer), self.drawn.get(layer)
        sig = self.signature(kwargs, culling)
        self.in_place = (
            actor is not None
            and kept is not None
            and prev is not None
            and prev[0] is actor
            and prev[1] == sig
            and type(kept) is type(data)
        )
        self.unparked = False
        if not self.in_place:
            actor = self._unpark(layer, data, sig)
            if actor is None:
                return None
            self.unparked = True  # back in the renderer, with the layer's style now (a placed layer is never the mesh)
            paint(actor, layer, self.styles[layer], lod_on=False, mesh_opacity=1.0)
            kept = self.inputs[layer]
        assert kept is not None  # in place, or put back with its dataset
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
