"""Rows of the candidate list, candidate surfaces, and the heat map of the distance to the
simplified model.

The candidates of every kind are the engine's (:mod:`houghcore.detectors.engine`, see
:mod:`app.controllers.controller`); the selected kind ``state.kind`` picks the engine run whose
ranking is listed. After every edit the job "error" measures the current result as a
reader of the written file gets it (the simplified OBJ decoded): the distance of the
ORIGINAL vertices to it (the "error" layer) and ``houghcore.assess.error.compare_meshes`` (the
Table I panel's Hausdorff and RMS), the figures ``table --error`` prints.

The job function has no Qt; :class:`KindCommands` is mixed into
:class:`app.controllers.controller.Controller`.
"""
from __future__ import annotations

import numpy as np

from app.model.state import PeakRow


# -- jobs (worker thread, no Qt) -----------------------------------------------------------
def error_map(mesh, primitives):
    """``(distances (n_vertices,), ErrorReport)`` of the mesh with ``primitives`` substituted,
    measured on what a reader of the written file gets, as ``table --error`` measures it:
    the simplified OBJ rebuilt from its lines and loops (``houghcore.model.decode.decoded_model``)."""
    from houghcore.assess.error import compare_meshes
    from houghcore.closest import point_to_mesh_distance
    from houghcore.model.decode import decoded_model
    from houghcore.pipeline import simplify

    dv, df = decoded_model(mesh, simplify(mesh, list(primitives)))
    return point_to_mesh_distance(mesh.vertices, dv, df), compare_meshes(mesh, dv, df)


# -- display helpers --------------------------------------------------------------------------
def surface(prim):
    """``(vertices, faces)`` to draw a primitive other than a sphere (a cylinder open and
    tessellated, a plane patch, a cone's frustum, a torus)."""
    if prim.kind == "cylinder":
        return prim.tessellate(48)
    return prim.tessellate()


def summary(prim) -> str:
    """A primitive's parameters in one short line."""
    if prim.kind == "sphere":
        return f"r={prim.radius:.4g}"
    if prim.kind == "cylinder":
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"r={prim.radius:.4g} h={prim.height:.4g} axis ({a})"
    if prim.kind == "plane":
        n = ", ".join(f"{v:.2f}" for v in prim.normal)
        return f"n=({n}) d={prim.offset:.4g}"
    if prim.kind == "cone":
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"half-angle {np.degrees(prim.half_angle):.3g}° axis ({a})"
    if prim.kind == "torus":
        return f"R={prim.major_radius:.4g} r={prim.minor_radius:.4g}"
    return prim.obj_line("%.4g")


def center_of(prim) -> tuple:
    if prim.kind == "sphere":
        c = prim.center
    elif prim.kind == "cylinder":
        c = prim.axis_point + 0.5 * (prim.h0 + prim.h1) * prim.axis
    elif prim.kind == "plane":
        c = prim.outline.mean(axis=0) if prim.bounded else prim.offset * prim.normal
    elif prim.kind == "cone":
        c = prim.apex + 0.5 * (prim.t0 + prim.t1) * prim.axis
    elif prim.kind == "torus":
        c = prim.center
    else:
        c = np.asarray(prim.tessellate()[0]).mean(axis=0)
    return tuple(float(v) for v in np.asarray(c))


def row_of(rank: int, cand) -> PeakRow:
    """The list row of an engine ``Candidate``: kind, faces, error, bytes saved; a sphere's
    votes and cube size too."""
    prim, prov = cand.primitive, cand.provenance
    sphere = prim.kind == "sphere"
    return PeakRow(rank, tuple(int(v) for v in prov.get("cell", (0, 0, 0))) if sphere else (0, 0, 0),
                   float(prov.get("votes", 0.0)) if sphere else float(len(prim.faces)), center_of(prim),
                   float(prim.radius) if prim.kind in ("sphere", "cylinder") else None, len(prim.faces),
                   status=prim.kind, kind=prim.kind, summary=summary(prim), error=float(cand.error),
                   bytes_saved=int(cand.bytes_saved),
                   cell_size=float(prov["cell_size"]) if sphere and "cell_size" in prov else None)


# -- the controller's part --------------------------------------------------------------------
class KindCommands:
    """The kind selector and the error map; mixed into the controller."""

    def _init_kinds(self) -> None:
        self.error_distances = None          # (n_vertices,) distances of the last error job
        self.state.events.kind.connect(self._on_kind, priority=-100)

    def _clear_kinds(self) -> None:
        self.error_distances = None

    def _on_kind(self, value, old=None) -> None:
        """Another kind's engine run: listed at once when cached, else computed in the worker."""
        if self._quiet or self.loaded is None:
            return
        self._timer.stop()
        self._quiet += 1
        try:
            self.state.peaks, self.state.peak_index, self.state.candidate = (), 0, None
        finally:
            self._quiet -= 1
        self.view = None
        if self.engine_key() not in self._states:
            self.scene.set_peaks(None, None)
            self._draw_current_peak()
            self.scene.render()
        self._request_analysis()

    # -- accepted primitives and the error map ----------------------------------------------
    def _draw_accepted(self) -> None:
        acc = self.state.accepted
        self.scene.set_accepted_spheres([(np.asarray(s.center), s.radius) for s in acc if s.kind == "sphere"],
                                        surfaces=[surface(s.primitive()) for s in acc if s.kind != "sphere"],
                                        surface_kinds=[s.kind for s in acc if s.kind != "sphere"])

    def _request_error(self) -> None:
        prims = [s.primitive() for s in self.state.accepted]
        self.runner.submit("error", error_map, self.loaded.mesh, prims, label="Measuring the error",
                           on_done=self._on_error_map, on_error=self._fail)

    def _on_error_map(self, result) -> None:
        d, report = result
        self.error_distances = d
        self.state.error_report = report
        m = self.loaded.mesh
        self.scene.set_error_map(m.vertices, m.faces, d)
        self.scene.render()
