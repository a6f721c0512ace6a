"""The kind selector and the rows of the candidate list.

The candidates of every kind are the engine's (:mod:`houghcore.detectors.engine`, see
:mod:`app.controllers.controller`); the selected kind ``state.kind`` picks the engine run whose
ranking is listed (:class:`KindSelector`, a collaborator of
:class:`app.controllers.controller.Controller`), each candidate a row (:func:`row_of`). The
accepted surfaces are drawn by :mod:`app.controllers.surfaces`, the error map measured by
:mod:`app.controllers.error_map`.
"""

from __future__ import annotations

from app.model.primitives import center_of, summary
from app.model.state import PeakRow, as_cell
from houghcore.kinds import kind_of


def row_of(rank: int, cand) -> PeakRow:
    """The list row of an engine ``Candidate``: kind, faces, error, bytes saved; a peak's
    votes and cube size too (:attr:`houghcore.kinds.Kind.from_peaks`), the radius of a kind
    with one."""
    prim, prov = cand.primitive, cand.provenance
    kind = kind_of(prim)
    peak = kind.from_peaks
    return PeakRow(
        rank,
        as_cell(prov.get("cell", (0, 0, 0))) if peak else (0, 0, 0),
        float(prov.get("votes", 0.0)) if peak else float(len(prim.faces)),
        center_of(prim),
        kind.radius(prim),
        len(prim.faces),
        status=prim.kind,
        kind=prim.kind,
        summary=summary(prim),
        error=float(cand.error),
        bytes_saved=int(cand.bytes_saved),
        cell_size=float(prov["cell_size"]) if peak and "cell_size" in prov else None,
    )


class KindSelector:
    """``state.kind``: the candidate list of another kind (a collaborator of the controller)."""

    def __init__(self, ctx, analysis) -> None:
        self.ctx, self.analysis = ctx, analysis

    def on_kind(self, value, old=None) -> None:
        """Another kind's engine run: listed at once when cached, else computed in the worker."""
        ctx, an = self.ctx, self.analysis
        if ctx.quiet or ctx.loaded is None:
            return
        ctx.clear_error()
        an.timer.stop()
        with ctx.quietly():
            ctx.state.peaks, ctx.state.peak_index, ctx.state.candidate = (), 0, None
        an.view = None
        if an.engine_key() not in an.states:
            ctx.scene.set_peaks(None, None)
            an.draw_current_peak()
            ctx.scene.render()
        an.request_analysis()
