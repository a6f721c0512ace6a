"""Table I with error columns: the simplified model's geometric error and the decimation
baseline's at the same bytes, both in % of the bounding-box diagonal.

Notes
-----
*Equal bytes* means equal geometry bytes: decimation keeps no texture coordinates or file
normals, so the baseline is given the size of the simplified model's ``v``, ``f`` and
primitive lines alone (:func:`geometry_bytes`). On a mesh with ``vt``/``vn`` records (spot)
the full after-size would hand decimation the texture's bytes for free: it would keep
every face and show no error.
"""

from __future__ import annotations

import math
from dataclasses import replace


def geometry_bytes(mesh, simplified) -> int:
    """Bytes of the simplified OBJ without texture coordinates, file normals and header
    comments: its ``v`` and ``f`` lines (a soup's welded, as written) and primitive lines
    with their loops, in the input's number format."""
    from houghcore.io.export import simplified_obj_text

    return len(simplified_obj_text(mesh, simplified, geometry_only=True).encode("utf-8"))


def with_error(mesh, simplified, row, *, samples: int | None = None, rng=0):
    """``row`` (a :class:`houghcore.assess.metrics.TableRow`) with its error fields filled in.

    The model's error is that of what a reader of the written file gets: the simplified
    OBJ rebuilt from its primitive lines and loops (:func:`houghcore.io.decoded.decoded_model`)
    against ``mesh`` (:func:`houghcore.assess.error.compare_meshes`); the baseline's is
    :func:`houghcore.assess.baseline.baseline_error` at :func:`geometry_bytes` of ``simplified``
    (``row.after.bytes`` when the mesh has no texture coordinates or file normals). Without
    ``samples`` both Hausdorff distances are measured to convergence
    (:func:`houghcore.assess.converged.converged_compare`).
    """
    from houghcore.assess.baseline import baseline_error
    from houghcore.assess.converged import converged_compare
    from houghcore.assess.error import compare_meshes
    from houghcore.io.decoded import decoded_model

    dv, df = decoded_model(mesh, simplified)
    rel = (
        converged_compare(mesh, dv, df, rng=rng)
        if samples is None
        else compare_meshes(mesh, dv, df, samples=samples, rng=rng)
    ).relative
    base = baseline_error(mesh, geometry_bytes(mesh, simplified), samples=samples, rng=rng)["error"]["relative"]

    def pct(v):
        return math.nan if v is None else 100.0 * float(v)

    return replace(
        row,
        hausdorff_pct=pct(rel["hausdorff"]),
        rms_pct=pct(rel["rms"]),
        baseline_hausdorff_pct=pct(base["hausdorff"]),
        baseline_rms_pct=pct(base["rms"]),
    )


__all__ = ["geometry_bytes", "with_error"]
