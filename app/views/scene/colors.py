"""The look of the 3-D view: kind colours, colormaps, text and background (the layers' default
styles are :data:`app.model.styles.DEFAULT_STYLES`, re-exported here).

One place to change the palette. Colours are hex strings (anything pyvista's ``Color`` takes
is accepted by :meth:`app.views.scene.view.SceneView.set_layer_style`). A layer whose default
``color`` is ``None`` is coloured through its colormap (``volume`` by votes, ``peaks`` by rank,
``error`` by the distance to the simplified model, ``accepted`` by primitive kind).
"""

from __future__ import annotations

# the layers' default look lives with the state; re-exported for the views
from app.model.styles import DEFAULT_STYLES as DEFAULT_STYLES
from app.model.styles import LayerStyle as LayerStyle

#: Window background (white, like the paper's figures) and 2-D text (scalar bar, legend).
BACKGROUND = "#ffffff"
TEXT = "#000000"

#: Colour of the candidate sphere's faces in the mesh layer.
HIGHLIGHT = "#d81b60"

#: ONE colour per primitive kind: accepted primitives in the 3-D view, their legend entries,
#: the lists' swatches. ``KIND_RGB`` is the same palette as 0..255 integers, for reuse by
#: non-Qt code (e.g. ``houghcore.assess.report``) without importing pyvista.
KINDS = ("sphere", "cylinder", "plane", "cone", "torus")
KIND_COLORS: dict[str, str] = {
    "sphere": "#2ca02c",  # green, as in the paper's Fig. 4
    "cylinder": "#1f5fbf",  # strong blue (darker than the mesh)
    "plane": "#c08a00",  # ochre
    "cone": "#8e3fbf",  # purple
    "torus": "#138f8f",
}  # teal
KIND_RGB: dict[str, tuple[int, int, int]] = {
    k: (int(h[1:3], 16), int(h[3:5], 16), int(h[5:7], 16)) for k, h in KIND_COLORS.items()
}

_PLURAL = {"sphere": "spheres", "cylinder": "cylinders", "plane": "planes", "cone": "cones", "torus": "tori"}


def kind_name(kind: str, n: int = 1) -> str:
    """``"sphere"`` / ``"spheres"`` (any other ``n`` than 1 is plural)."""
    return kind if n == 1 else _PLURAL.get(kind, kind + "s")


def count_kinds(kinds) -> str:
    """``"2 spheres, 1 cylinder"`` (in :data:`KINDS` order; ``"no primitives"`` when empty)."""
    kinds = list(kinds)
    parts = [f"{kinds.count(k)} {kind_name(k, kinds.count(k))}" for k in KINDS if k in kinds]
    return ", ".join(parts) or "no primitives"


def shade(rgb, j: int) -> tuple:
    """The ``j``-th shade of ``rgb`` (0: ``rgb`` itself): darker or lighter by a factor in
    [0.62, 1.12) from the golden-ratio sequence, so no two primitives of a kind share one."""
    if j <= 0:
        return tuple(int(c) for c in rgb)
    f = 0.62 + 0.5 * ((j * 0.6180339887) % 1.0)
    if f <= 1.0:
        return tuple(int(round(c * f)) for c in rgb)
    return tuple(int(round(c + (255 - c) * (f - 1.0))) for c in rgb)


#: Colormaps: votes of the accumulator cubes; peak rank (rank 0, the most salient, is red).
VOLUME_CMAP = "YlOrRd"
#: The part of :data:`VOLUME_CMAP` the votes span: its first 40 % runs from cream to pale
#: yellow, which cannot be told from the white background (the fewest votes must show).
VOLUME_CMAP_SPAN = (0.4, 1.0)
PEAKS_CMAP = "coolwarm_r"
#: Colormap of the distance from the original mesh to the simplified model: 0 is near white
#: (shaded like the mesh, never a black silhouette), the largest distance dark red.
ERROR_CMAP = "Reds"

#: Display name of each layer (legend entries; the candidate's is :func:`layer_label`).
LABELS: dict[str, str] = {
    "mesh": "mesh",
    "normals": "normals",
    "volume": "votes",
    "peak_cell": "peak cube",
    "peaks": "peaks",
    "lines": "voting lines",
    "candidate": "candidate",
    "accepted": "accepted primitives",
    "error": "distance to model",
}


def volume_colors(n: int) -> list:
    """``n`` RGB colours (0..1) of the votes, fewest to most (the colour bar's, opaque)."""
    import matplotlib
    import numpy as np

    cmap = matplotlib.colormaps[VOLUME_CMAP]
    return [tuple(cmap(t)[:3]) for t in np.linspace(*VOLUME_CMAP_SPAN, n)]


def over_background(rgba, background=BACKGROUND) -> tuple:
    """``rgba`` (0..255) as it shows over ``background``: the opaque RGB (0..255) of one
    translucent layer of it (what a lone voted cube looks like in the view)."""
    bg = [int(background[i : i + 2], 16) for i in (1, 3, 5)]
    a = rgba[3] / 255.0 if len(rgba) > 3 else 1.0
    return tuple(int(round(a * c + (1.0 - a) * b)) for c, b in zip(rgba[:3], bg))


def layer_label(layer: str, kind: str = "sphere") -> str:
    """Display name of ``layer`` when the candidates are of ``kind`` ("candidate cylinder")."""
    if layer == "candidate":
        return "candidate" if kind == "all" else f"candidate {kind}"
    return LABELS.get(layer, layer)
