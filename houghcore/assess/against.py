"""The hybrid (``rest="decimate"``) against plain quadric decimation, measured as a reader
measures a file (:func:`against_decimation`): the file :func:`houghcore.pipeline.simplify` writes
is the hybrid only where no decimation is as small and as accurate."""

from __future__ import annotations

from dataclasses import replace

from houghcore.assess.assessment import geometry_bytes
from houghcore.assess.baseline import best_decimation
from houghcore.assess.converged import converged_compare
from houghcore.io.decoded import decoded_model
from houghcore.io.objsize import working_parts
from houghcore.model.hybrid import MODELS, Choice, as_rest, decimate_to_tolerance

#: How far past the budget the decoded hybrid may lie (the tessellation of its patches).
TESSELLATION_SLACK = 0.1


def against_decimation(mesh, hybrid, budget: float, *, careful=None):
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
    of its primitives' errors) is built again by ``careful()`` when given (the loops' share less
    what their primitives use up, :func:`houghcore.model.hybrid.loop_tolerances`) and is never
    written while it still does: the decimation within the budget is.
    """

    def plain(v, f):
        return replace(as_rest(hybrid, v, f), primitives=())

    def error(model) -> float:  # of the file as it decodes (coordinates rounded as written)
        try:
            return float(converged_compare(mesh, *decoded_model(mesh, model)).relative["hausdorff"])
        except ValueError:  # the file does not decode: any decimation is better
            return float("inf")

    first = error(hybrid)
    if first > budget * (1 + TESSELLATION_SLACK) and careful is not None:
        hybrid = careful()
        first = error(hybrid)
    models, sizes, errors = [hybrid], [geometry_bytes(mesh, hybrid)], [first]
    wv, wf = working_parts(mesh)
    dv, df, _ = decimate_to_tolerance(wv, wf, budget * float(mesh.diagonal))
    models.append(plain(dv, df))
    sizes.append(geometry_bytes(mesh, models[1]))
    errors.append(error(models[1]))
    over = errors[0] > budget * (1 + TESSELLATION_SLACK)  # the hybrid decodes past its budget
    best = 1 if over or sizes[1] <= sizes[0] else 0  # both within the budget: the smaller
    peer, report = best_decimation(mesh, sizes[best], number_format=mesh.number_format)
    models.append(plain(peer.vertices, peer.faces))
    sizes.append(geometry_bytes(mesh, models[2]))
    errors.append(float(report.relative["hausdorff"]))
    if peer.fits and errors[2] <= errors[best]:
        best = 2
    return replace(models[best], choice=Choice(MODELS[best], len(hybrid.primitives), tuple(sizes), tuple(errors)))


__all__ = ["TESSELLATION_SLACK", "against_decimation"]
