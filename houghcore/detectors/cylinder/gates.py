"""The gates a fitted cylinder must pass: angular span about the axis, the curvature of its
normal field, tolerance, coverage of the surface it claims, and no sphere as good.

The faces turn about the axis (angular span >= ``min_arc``,
:func:`~houghcore.detectors._common.arc.angular_span`); their normals turn at the rate
``1 / r`` with position across the axis (:func:`cylinder_curvature`: planes fail); they cover
at least ``min_coverage`` of the surface ``arc * r * (h1 - h0)`` they claim (two rings far
apart are no cylinder between them); they are at least ``min_height * r`` long, or go
``band_arc`` round (a flange's raised face); their normals do not turn along the axis
(:func:`axial_bend`: a band of a sphere fails); the tolerance stays below
``max_tolerance * r``; and no sphere explains them as well (:func:`sphere_like`: spheres are
the sphere step's).
:func:`passes_gates` applies them all with a :class:`~houghcore.detectors.cylinder.detector.CylinderOptions`.

Notes
-----
Inputs are in the detector's local units (:mod:`houghcore.detectors._inputs`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.detectors._common.arc import angular_span
from houghcore.detectors._common.assign import used_vertices
from houghcore.detectors._common.sphere_fit import fit_sphere_points
from houghcore.detectors.cylinder.fit import cylinder_cosines, cylinder_residuals
from houghcore.typed import Float, Int
from houghcore.vote.normals import FaceFrames


def cylinder_curvature(
    frames: FaceFrames, faces: Int, axis_point: Float, axis: Float, radius: float, *, neighbours: int = 6
) -> float:
    """``r`` times the least-squares rate at which normals turn with position across the axis.

    Over each face and its nearest faces (by centroid), ``|r sum dn_perp . dc_perp| /
    sum |dc_perp|^2`` with ``perp`` the components across the axis. On a cylinder the
    normal field is ``+-(c - axis) / r``, so ``dn_perp = +-dc_perp / r`` and the ratio is 1
    (faceted or not); on a plane it is 0. Faces sharing one frame (a facet's, seen at its
    middle) count once. Normal noise, uncorrelated with the offsets, averages
    out instead of adding up.
    """
    from scipy.spatial import cKDTree

    idx = np.asarray(faces)[frames.valid[faces]]
    if len(idx) < 2:
        return 0.0
    c = frames.centroids[idx]
    n = frames.normals[idx]
    first = np.unique(c, axis=0, return_index=True)[1]
    if len(first) < len(idx):  # facets' frames (houghcore.detectors.facets): each facet once
        c, n = c[np.sort(first)], n[np.sort(first)]
        if len(c) < 2:
            return 0.0
    k = min(neighbours + 1, len(c))
    _, j = cKDTree(c).query(c, k=k)
    dc = c[j[:, 1:]] - c[:, None]
    dn = n[j[:, 1:]] - n[:, None]
    dc -= (dc @ axis)[..., None] * axis
    dn -= (dn @ axis)[..., None] * axis
    return float(abs(radius * np.einsum("ijk,ijk->", dn, dc)) / max(np.einsum("ijk,ijk->", dc, dc), 1e-300))


def axial_bend(frames: FaceFrames, faces: Int, axis_point: Float, axis: Float, radius: float) -> float:
    """``r`` times the area-weighted least-squares rate at which the normals' component along
    the axis changes with height: 0 on a cylinder (and a cone), about 1 on a band of a sphere
    of radius about ``r``. 0 when the centroids do not spread along the axis (beyond a
    millionth of ``r``: a coarse ring of one row of facets, each seen at its middle,
    :mod:`houghcore.detectors.facets`): no rate is measured there."""
    idx = np.asarray(faces)[frames.valid[faces]]
    if len(idx) < 3:
        return 0.0
    w = frames.areas[idx]
    h = (frames.centroids[idx] - axis_point) @ axis
    y = frames.normals[idx] @ axis
    hm, ym = np.average(h, weights=w), np.average(y, weights=w)
    var = float(np.sum(w * (h - hm) ** 2))
    if not var > (1e-6 * radius) ** 2 * float(w.sum()):
        return 0.0
    return float(abs(radius * np.sum(w * (h - hm) * (y - ym)) / var))


def sphere_like(points, loc, assigned, x0, a, r, faces: tuple | None = None) -> bool:
    """Does a sphere explain the faces as well: vertices and centroids about as close and
    normals about as radial (a quarter more misfit allowed: it has one parameter fewer)?

    Centroids join the vertices because the two rims of a one-ring cylinder lie on a sphere.
    With ``faces`` (the mesh's local vertices and faces: given when the frames are facets',
    :mod:`houghcore.detectors.facets`) the normals are compared at the faces'
    corners too: a coarse ring's facets are chords of both the cylinder and the sphere
    through its two rims, and seen at its middle each facet's normal is radial to both; at
    its corners it turns across the axis only on the cylinder, along it too on the sphere.
    """
    pts = np.concatenate([points, loc.centroids[assigned]])
    try:
        c, _, sphere_rms = fit_sphere_points(pts)
    except ValueError:
        return False
    cyl_rms = float(np.sqrt(np.mean(cylinder_residuals(pts, x0, a, r) ** 2)))
    if sphere_rms > 1.25 * cyl_rms:
        return False
    ok = assigned[loc.valid[assigned]]
    d = loc.centroids[ok] - c
    cos_sph = np.einsum("ij,ij->i", loc.normals[ok], d) / np.maximum(np.linalg.norm(d, axis=1), 1e-300)
    off_sph = np.mean(1 - np.abs(cos_sph))
    off_cyl = np.mean(1 - np.abs(cylinder_cosines(loc, x0, a, ok)))
    if faces is not None:
        corners = faces[0][faces[1][ok]]  # (k, 3, 3) local corners
        n = loc.normals[ok][:, None, :]
        d = corners - c
        cos_sph = np.einsum("kcx,kcx->kc", np.broadcast_to(n, d.shape), d) / np.maximum(
            np.linalg.norm(d, axis=2), 1e-300
        )
        p = corners - x0
        radial = p - (p @ a)[..., None] * a
        cos_cyl = np.einsum("kcx,kcx->kc", np.broadcast_to(n, d.shape), radial) / np.maximum(
            np.linalg.norm(radial, axis=2), 1e-300
        )
        off_sph += np.mean(1 - np.abs(cos_sph))
        off_cyl += np.mean(1 - np.abs(cos_cyl))
    # at the corners the normals tell a short band of a cylinder from the sphere through its
    # rims (a flange's raised face, 2 high on r 54: 1 degree): whichever fits them better
    return bool(off_sph <= (1.0 if faces is not None else 1.25) * off_cyl + 1e-12)


@dataclass(frozen=True)
class Measures:
    """What the gates measured of faces that pass them all (local units).

    Attributes
    ----------
    h0, h1 : float
        The lowest and highest height of their vertices along the axis, from the axis point.
    rms : float
        RMS distance of their vertices to the cylinder.
    arc : float
        Degrees of turn about the axis their centroids cover.
    curvature : float
        :func:`cylinder_curvature` of the faces (1 on a cylinder, 0 on a plane).
    """

    h0: float
    h1: float
    rms: float
    arc: float
    curvature: float


def passes_gates(v, ff, loc, assigned, x0, a, r, tol, opt, *, facets: bool = False) -> Measures | None:
    """The :class:`Measures` of the faces ``assigned`` when they pass every gate, else None
    (``facets``: the frames are facets', :func:`sphere_like` then compares the corners' normals)."""
    used = used_vertices(ff, assigned, len(v))
    h = (v[used] - x0) @ a
    h0, h1 = float(h.min()), float(h.max())
    if tol > opt.max_tolerance * r:
        return None
    arc = angular_span(loc, assigned, x0, a)
    if h1 - h0 < opt.min_height * r and arc < opt.band_arc:
        return None  # short and of a few degrees: no evidence of an axis (a flange's raised face goes round)
    if arc < opt.min_arc or loc.areas[assigned].sum() < opt.min_coverage * np.radians(arc) * r * (h1 - h0):
        return None
    if axial_bend(loc, assigned, x0, a, r) > opt.max_bend:
        return None  # straight along its axis (a sphere's band bends)
    kappa = cylinder_curvature(loc, assigned, x0, a, r)
    corners = (v, ff) if facets else None
    if kappa < opt.min_curvature or sphere_like(v[used], loc, assigned, x0, a, r, corners):
        return None
    rms = float(np.sqrt(np.mean(cylinder_residuals(v[used], x0, a, r) ** 2)))
    return Measures(h0, h1, rms, arc, kappa)
