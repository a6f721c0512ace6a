"""The heat volume of the accumulator's votes: what :meth:`SceneView.set_volume
<app.views.scene.view.SceneView.set_volume>` draws in each mode (no actor is made here)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pyvista as pv

from app.views.scene import colors, geometry

MAX_CUBES = 200_000  # default cap of displayed accumulator cubes
VOLUME_MODES = ("cubes", "glyphs", "mip", "slices")  # how the heat volume is drawn (set_volume)
ALPHA_RANGE = (0.45, 1.0)  # "cubes": opacity of the fewest .. most votes (the most: opaque)


class VolumeInfo(NamedTuple):
    """What :meth:`SceneView.set_volume` displays: the threshold used (raised above the one
    asked for when ``capped``) and the number of cubes drawn."""

    threshold: float
    n_cubes: int
    capped: bool


class Plan(NamedTuple):
    """The cubes to draw (``mask``), the colour range ``(lo, hi)`` and the lookup table."""

    info: VolumeInfo
    mask: np.ndarray
    clim: tuple
    lut: pv.LookupTable


def plan(votes: np.ndarray, grid, *, threshold: float, max_cubes: int, mode: str, cell=None):
    """What to draw of ``votes`` in ``mode``: a :class:`Plan`, or a :class:`VolumeInfo` when
    there is nothing to draw (no positive vote, no cube over the threshold)."""
    votes = np.asarray(votes)
    if votes.shape != tuple(grid.shape):
        raise ValueError(f"votes must have the grid's shape {tuple(grid.shape)}, got {votes.shape}")
    if int(max_cubes) < 1:
        raise ValueError(f"max_cubes must be >= 1, got {max_cubes}")
    positive = votes[votes > 0]
    if positive.size == 0:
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
        return VolumeInfo(thr, 0, capped)
    top = float(votes[mask].max())
    lo, hi = geometry.integer_range(thr, top)
    alpha = ALPHA_RANGE if mode == "cubes" else None
    lut = geometry.vote_lut(colors.VOLUME_CMAP, (lo, hi), alpha=alpha, span=colors.VOLUME_CMAP_SPAN)
    return Plan(VolumeInfo(thr, n, capped), mask, (lo, hi), lut)


def mip_image(votes: np.ndarray, grid) -> pv.ImageData:
    """The votes as point data of an image (maximum-intensity projection)."""
    image = pv.ImageData(dimensions=np.array(votes.shape) + 1, origin=grid.origin, spacing=(float(grid.cell_size),) * 3)
    image.cell_data["votes"] = np.where(votes > 0, votes, 0).astype(np.float32).ravel(order="F")
    return image.cell_data_to_point_data()


def draw(view, votes, grid, plan: Plan, mode: str) -> None:
    """Draw ``plan`` of ``votes`` in ``mode`` on ``view`` (a :class:`~app.views.scene.view.SceneView`):
    the volume actor (a volume for "mip", cubes or glyphs else) and its colour bar, tied to the
    plan's lookup table."""
    from app.views.scene._overlays import BARS

    votes, (lo, hi), lut = np.asarray(votes), plan.clim, plan.lut
    if mode == "mip":
        image = mip_image(votes, grid)
        view._plotter.remove_actor("volume", reset_camera=False, render=False)
        actor = view._plotter.add_volume(
            image,
            scalars="votes",
            name="volume",
            cmap=colors.VOLUME_CMAP,
            clim=(lo, hi),
            blending="maximum",
            show_scalar_bar=False,
            opacity=[0.0] + [1.0] * 9,
            reset_camera=False,
            render=False,
        )
        view._keep("volume", image)
        actor.mapper.lookup_table = lut
        actor.SetVisibility(view._styles["volume"].visible)
    else:
        shrink = 0.6 if mode == "glyphs" else 1.0
        poly = geometry.cubes(votes, plan.mask, grid.origin, float(grid.cell_size), shrink=shrink)
        actor = view._place(
            "volume",
            poly,
            scalars="votes",
            cmap=lut,
            clim=(lo, hi),
            lighting=False,
            show_edges=mode == "glyphs",
            edge_color="#303030",
            line_width=1,
            culling="back" if mode == "cubes" else None,  # one layer per cube: its bar's colour
        )
    view._overlays.volume_ticks = geometry.integer_ticks(lo, hi)
    view._overlays.bar_luts[BARS["volume"]] = geometry.bar_lut(lut, colors.BACKGROUND)
    bars = view._plotter.scalar_bars
    bar = bars[BARS["volume"]] if BARS["volume"] in bars else None  # noqa: SIM401 (ScalarBars has no .get)
    if mode != "mip" and view._actors.in_place and bar is not None:  # same actor: retie the bar
        bar.SetLookupTable(view._overlays.bar_luts[BARS["volume"]])
        view._overlays.set_ticks(BARS["volume"], view._overlays.volume_ticks)
    else:
        view._sync_scalar_bar(rebuild=True)
