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


def against_decimation(mesh, hybrid, budget: float):
    """``hybrid``, or plain quadric decimation of ``mesh`` where that is no larger and no less
    accurate: first the fewest faces within ``budget`` (:func:`houghcore.model.hybrid.decimate_to_tolerance`), then
    the peer at the bytes of the better so far (:func:`houghcore.assess.baseline.best_decimation`;
    its largest error is erratic in the face count). Each model is measured as ``table --error``
    and ``curve`` measure a file: geometry bytes, and the converged two-sided Hausdorff distance
    of what it decodes to. So at its own bytes no decimation is more accurate than the file.
    """

    def plain(v, f):
        return replace(as_rest(hybrid, v, f), primitives=())

    def error(model) -> float:  # of the file as it decodes (coordinates rounded as written)
        try:
            return float(converged_compare(mesh, *decoded_model(mesh, model)).relative["hausdorff"])
        except ValueError:  # the file does not decode: any decimation is better
            return float("inf")

    models, sizes, errors = [hybrid], [geometry_bytes(mesh, hybrid)], [error(hybrid)]
    wv, wf = working_parts(mesh)
    dv, df, _ = decimate_to_tolerance(wv, wf, budget * float(mesh.diagonal))
    models.append(plain(dv, df))
    sizes.append(geometry_bytes(mesh, models[1]))
    errors.append(error(models[1]))
    best = 1 if sizes[1] <= sizes[0] and errors[1] <= errors[0] else 0
    peer, report = best_decimation(mesh, sizes[best], number_format=mesh.number_format)
    models.append(plain(peer.vertices, peer.faces))
    sizes.append(geometry_bytes(mesh, models[2]))
    errors.append(float(report.relative["hausdorff"]))
    if peer.fits and errors[2] <= errors[best]:
        best = 2
    return replace(models[best], choice=Choice(MODELS[best], len(hybrid.primitives), tuple(sizes), tuple(errors)))


__all__ = ["against_decimation"]
