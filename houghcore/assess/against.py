"""The hybrid (``rest="decimate"``) against plain quadric decimation, measured as a reader
measures a file (:func:`against_decimation`): the file :func:`houghcore.pipeline.simplify` writes
is the hybrid only where no decimation is as small and as accurate."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houghcore.assess.assessment import geometry_bytes
from houghcore.assess.baseline import best_decimation
from houghcore.assess.converged import converged_compare
from houghcore.io.decoded import decoded_model
from houghcore.io.objsize import working_parts
from houghcore.model.hybrid import MODELS, Choice, as_rest, decimate_to_tolerance
from houghcore.model.soundness import AREA_TOLERANCE

#: How far past the budget the decoded hybrid may lie (the tessellation of its patches).
TESSELLATION_SLACK = 0.1


def _area(v, f) -> float:
    t = np.asarray(v, np.float64)[np.asarray(f, np.int64)]
    return float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


def against_decimation(mesh, hybrid, budget: float, *, rebuild=None):
    """``hybrid``, or plain quadric decimation of ``mesh`` where that is no larger (both are
    within the budget: the user asked for the smallest file within it), or no less accurate at
    the same bytes: first the fewest faces within ``budget``
    (:func:`houghcore.model.hybrid.decimate_to_tolerance`), then
    the peer at the bytes of the better so far (:func:`houghcore.assess.baseline.best_decimation`;
    its largest error is erratic in the face count). Each model is measured as ``table --error``
    and ``curve`` measure a file: geometry bytes, and the converged two-sided Hausdorff distance
    of what it decodes to. So at its own bytes no decimation is more accurate than the file.
    A hybrid that decodes farther from ``mesh`` than the budget and its tessellation's
    :data:`TESSELLATION_SLACK` (its compact loops' chords, :mod:`houghcore.model.compact`, on top
    of its primitives' errors), or whose area differs from the input's by more than
    :data:`houghcore.model.soundness.AREA_TOLERANCE`, is built again by ``rebuild(care)`` when
    given, with more care each time (``care`` 1, then 2:
    :func:`houghcore.model.hybrid.decimate_rest`), and is never written while it still is:
    the decimation within the budget is.
    """

    def plain(v, f):
        return replace(as_rest(hybrid, v, f), primitives=())

    def measured(model) -> tuple[float, float]:  # of the file as it decodes (coordinates rounded as written)
        try:
            v, f = decoded_model(mesh, model)
        except ValueError:  # the file does not decode: any decimation is better
            return float("inf"), float("inf")
        return float(converged_compare(mesh, v, f).relative["hausdorff"]), abs(_area(v, f) / area - 1)

    def error(model) -> float:
        return measured(model)[0]

    def sound(err: float, change: float) -> bool:
        return err <= budget * (1 + TESSELLATION_SLACK) and change <= AREA_TOLERANCE

    area = _area(mesh.vertices, mesh.faces)
    first, change = measured(hybrid)
    for care in (1, 2) if rebuild is not None else ():
        if sound(first, change):
            break
        hybrid = rebuild(care)
        first, change = measured(hybrid)
    models, sizes, errors = [hybrid], [geometry_bytes(mesh, hybrid)], [first]
    wv, wf = working_parts(mesh)
    dv, df, _ = decimate_to_tolerance(wv, wf, budget * float(mesh.diagonal))
    models.append(plain(dv, df))
    sizes.append(geometry_bytes(mesh, models[1]))
    errors.append(error(models[1]))
    over = not sound(first, change)  # the hybrid decodes past its budget or changes the area
    best = 1 if over or sizes[1] <= sizes[0] else 0  # both within the budget: the smaller
    peer, report = best_decimation(mesh, sizes[best], number_format=mesh.number_format)
    models.append(plain(peer.vertices, peer.faces))
    sizes.append(geometry_bytes(mesh, models[2]))
    errors.append(float(report.relative["hausdorff"]))
    if peer.fits and errors[2] <= errors[best]:
        best = 2
    return replace(models[best], choice=Choice(MODELS[best], len(hybrid.primitives), tuple(sizes), tuple(errors)))


__all__ = ["TESSELLATION_SLACK", "against_decimation"]
