"""Principal curvatures and directions of a mesh's faces from their centroids and normals:
the shape operator ``dn = S dp`` fitted over each face's nearest faces.
"""

from __future__ import annotations

import numpy as np

from houghcore.typed import Float, Points

__all__ = ["principal_curvatures"]


def principal_curvatures(
    centroids: Points, normals: Points, *, neighbours: int = 8, max_angle: float = 40.0
) -> tuple[Float, Points]:
    """Principal curvatures ``(m, 2)`` and directions ``(m, 2, 3)`` of each face.

    The shape operator ``dn = S dp`` (``S`` symmetric on the tangent plane) is fitted by least
    squares over the face's ``neighbours`` nearest centroids whose normals turn less than
    ``max_angle`` degrees; with the outward normals of a sphere of radius ``R`` both
    curvatures are ``1 / R`` (the focal point ``p - n / kappa`` is its centre). Faces with
    too few neighbours get curvatures 0.
    """
    from scipy.spatial import cKDTree

    m = len(centroids)
    kap = np.zeros((m, 2))
    dirs = np.zeros((m, 2, 3))
    if m < 4:
        return kap, dirs
    k = min(neighbours + 1, m)
    _, j = cKDTree(centroids).query(centroids, k=k)
    j = j[:, 1:]
    e = np.where(np.abs(normals[:, :1]) < 0.6, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    u = e - np.einsum("ij,ij->i", e, normals)[:, None] * normals
    u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-300)
    w = np.cross(normals, u)
    dp = centroids[j] - centroids[:, None]
    dn = normals[j] - normals[:, None]
    ok = (np.einsum("ikx,ix->ik", normals[j], normals) >= np.cos(np.radians(max_angle))).astype(np.float64)
    pu, pw = np.einsum("ikx,ix->ik", dp, u) * ok, np.einsum("ikx,ix->ik", dp, w) * ok
    nu, nw = np.einsum("ikx,ix->ik", dn, u) * ok, np.einsum("ikx,ix->ik", dn, w) * ok
    suu, sww, suw = (pu * pu).sum(1), (pw * pw).sum(1), (pu * pw).sum(1)
    A = np.zeros((m, 3, 3))
    A[:, 0, 0], A[:, 0, 1], A[:, 1, 0] = suu, suw, suw
    A[:, 1, 1], A[:, 1, 2], A[:, 2, 1], A[:, 2, 2] = suu + sww, suw, suw, sww
    b = np.stack([(pu * nu).sum(1), (pw * nu).sum(1) + (pu * nw).sum(1), (pw * nw).sum(1)], 1)
    good = (ok.sum(1) >= 3) & (np.linalg.det(A) > 1e-30 * np.maximum(suu + sww, 1e-300) ** 3)
    if not good.any():
        return kap, dirs
    s = np.linalg.solve(A[good], b[good][..., None])[..., 0]
    S = np.stack([np.stack([s[:, 0], s[:, 1]], 1), np.stack([s[:, 1], s[:, 2]], 1)], 1)
    vals, vecs = np.linalg.eigh(S)  # (g, 2), (g, 2, 2) columns
    kap[good] = vals
    dirs[good] = np.einsum("gab,gx->gbx", vecs[:, :1, :], u[good]) + np.einsum("gab,gx->gbx", vecs[:, 1:, :], w[good])
    return kap, dirs
