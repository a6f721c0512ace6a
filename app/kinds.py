"""Cylinder and plane candidates, and the heat map of the distance to the simplified model.

With ``state.kind`` "cylinder" or "plane" the candidate list comes from
``houghcore.cylinder.find_cylinders`` / ``houghcore.plane.find_planes`` on the faces still
active (not replaced by an accepted primitive), run off the GUI thread by the controller's
job runner under the job name "analysis" (so a new request supersedes a sphere analysis and
Cancel stops it). The rows are listed in the same peak table and accepted, rejected and
undone as spheres are; a rejected cylinder or plane (same kind, same faces) is left out of
later lists. After every edit the job "error" measures the current result:
``houghcore.error.model_distance`` of the ORIGINAL vertices to the simplified model (the
"error" layer) and ``houghcore.error.hausdorff`` (the Table I panel's Hausdorff and RMS).

The two job functions have no Qt; :class:`KindCommands` is mixed into
:class:`app.controller.Controller`.
"""
from __future__ import annotations

import numpy as np

from .state import PeakRow

#: Candidates listed per cylinder/plane analysis.
MAX_CANDIDATES = 20


# -- jobs (worker thread, no Qt) -----------------------------------------------------------
def find_primitives(mesh, frames, active, kind: str, *, max_count: int = MAX_CANDIDATES) -> list:
    """``CylinderFit`` or ``PlaneFit`` list of the active faces; planes are searched after the
    cylinders, with the cylinders' faces inactive (as the pipeline runs them)."""
    from houghcore.cylinder import find_cylinders

    if kind == "cylinder":
        return find_cylinders(mesh.vertices, mesh.faces, frames, active=active, max_count=max_count)
    if kind != "plane":
        raise ValueError(f"kind must be 'cylinder' or 'plane', got {kind!r}")
    from houghcore.plane import find_planes

    free = np.asarray(active, bool).copy()
    for fit in find_cylinders(mesh.vertices, mesh.faces, frames, active=free):
        free[fit.faces] = False
    return find_planes(mesh.vertices, mesh.faces, frames, active=free, max_count=max_count)


def error_map(mesh, primitives):
    """``(distances (n_vertices,), ErrorReport)`` of the mesh with ``primitives`` substituted."""
    from houghcore.error import hausdorff, model_distance
    from houghcore.pipeline import simplify

    simplified = simplify(mesh, list(primitives))
    return model_distance(mesh.vertices, simplified), hausdorff(mesh, simplified)


# -- display helpers --------------------------------------------------------------------------
def primitive_of(fit):
    """The houghcore primitive of a ``CylinderFit`` / ``PlaneFit``."""
    return fit.cylinder if hasattr(fit, "cylinder") else fit.plane


def surface(prim):
    """``(vertices, faces)`` to draw a cylinder (open, tessellated) or a plane patch."""
    if prim.kind == "cylinder":
        return prim.tessellate(48)
    return prim.tessellate()


def summary(prim) -> str:
    """A cylinder's or plane's parameters in one short line."""
    if prim.kind == "cylinder":
        a = ", ".join(f"{v:.2f}" for v in prim.axis)
        return f"r={prim.radius:.4g} h={prim.height:.4g} axis ({a})"
    n = ", ".join(f"{v:.2f}" for v in prim.normal)
    return f"n=({n}) d={prim.offset:.4g}"


def row_of(rank: int, fit) -> PeakRow:
    prim = primitive_of(fit)
    center = (prim.axis_point + 0.5 * (prim.h0 + prim.h1) * prim.axis if prim.kind == "cylinder"
              else (prim.outline.mean(axis=0) if prim.bounded else prim.offset * prim.normal))
    return PeakRow(rank, (0, 0, 0), float(len(prim.faces)), tuple(float(v) for v in center),
                   float(prim.radius) if prim.kind == "cylinder" else None, len(prim.faces),
                   status=prim.kind, kind=prim.kind, summary=summary(prim))


# -- the controller's part --------------------------------------------------------------------
class KindCommands:
    """Candidates of the other kinds and the error map; mixed into the controller."""

    def _init_kinds(self) -> None:
        self.prim_analysis = None            # (key, fits) of the list shown for a non-sphere kind
        self._prim_cache: dict = {}          # key -> fits
        self.error_distances = None          # (n_vertices,) distances of the last error job
        self.state.events.kind.connect(self._on_kind, priority=-100)

    def _clear_kinds(self) -> None:
        self.prim_analysis, self.error_distances = None, None
        self._prim_cache.clear()

    def primitive_key(self):
        st = self.state
        rejected = tuple(sorted(s.faces for s in st.rejected if s.kind == st.kind))
        return st.kind, st.removed_faces().tobytes(), rejected

    def primitives_are_current(self) -> bool:
        return self.prim_analysis is not None and self.prim_analysis[0] == self.primitive_key()

    def current_primitive_fit(self):
        a, i = self.prim_analysis, self.state.peak_index
        if a is None or a[0][0] != self.state.kind or not 0 <= i < len(a[1]):
            return None
        return a[1][i]

    def _on_kind(self, value, old=None) -> None:
        if self._quiet or self.loaded is None:
            return
        self._timer.stop()
        self._quiet += 1
        try:
            self.state.peaks, self.state.peak_index, self.state.candidate = (), 0, None
        finally:
            self._quiet -= 1
        self.scene.set_volume(None, None, threshold=0.0)
        self.scene.set_peaks(None, None)
        self._draw_current_peak()
        self.scene.render()
        self._request_analysis()

    def _request_primitives(self) -> None:
        key = self.primitive_key()
        if key in self._prim_cache:
            return self._show_primitives(key, self._prim_cache[key])
        kind = key[0]
        self.runner.submit("analysis", find_primitives, self.loaded.mesh, self.loaded.frames,
                           self.active_mask(), kind, label=f"Finding {kind}s",
                           on_done=lambda fits: self._show_primitives(key, fits),
                           on_error=self._on_analysis_error)

    def _show_primitives(self, key, fits) -> None:
        st = self.state
        rejected = set(key[2])
        fits = [f for f in fits if tuple(int(v) for v in f.faces) not in rejected]
        self._prim_cache[key] = fits
        if key[0] != st.kind:
            return                           # the kind changed meanwhile; its own job follows
        self.prim_analysis = (key, fits)
        self._quiet += 1
        try:
            st.peaks = tuple(row_of(i + 1, f) for i, f in enumerate(fits))
            st.peak_index = min(st.peak_index, max(len(fits) - 1, 0))
            st.candidate = None
        finally:
            self._quiet -= 1
        st.status = f"{len(fits)} {key[0]} candidate(s) on the active faces"
        if st.error.startswith("analysis failed"):
            st.error = ""
        self.scene.set_volume(None, None, threshold=0.0)
        self.scene.set_peaks(None, None)
        self._draw_current_peak()
        self.scene.render()

    def _draw_current_primitive(self) -> None:
        st = self.state
        fit = self.current_primitive_fit()
        st.candidate = fit
        self.scene.set_peak_cell(None, None)
        self.scene.set_voting_lines(None, None, length=0.0)
        self.scene.set_candidate_sphere(None, None)
        if fit is not None:
            self.scene.set_candidate_surface(*surface(primitive_of(fit)))
        self.scene.set_face_state(hidden=st.removed_faces(), highlighted=fit.faces if fit is not None else None)

    # -- accepted primitives and the error map ----------------------------------------------
    def _draw_accepted(self) -> None:
        acc = self.state.accepted
        self.scene.set_accepted_spheres([(np.asarray(s.center), s.radius) for s in acc if s.kind == "sphere"],
                                        surfaces=[surface(s.primitive()) for s in acc if s.kind != "sphere"])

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
