"""The hybrid (``rest="decimate"``) against plain quadric decimation, measured as a reader
measures a file (:func:`against_decimation`): the file :func:`houghcore.pipeline.simplify` writes
is the hybrid only where no decimation is as small and as accurate."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houghcore._threads import in_background
from houghcore.assess.assessment import geometry_bytes
from houghcore.assess.converged import hausdorff_bounds
from houghcore.io.decoded import decoded_model
from houghcore.io.objsize import working_parts
from houghcore.model.budget import TESSELLATION_SLACK
from houghcore.model.hybrid import CHECK_SAMPLES, MODELS, Choice, as_rest, decimate_to_tolerance
from houghcore.model.soundness import AREA_TOLERANCE


def _area(v, f) -> float:
    t = np.asarray(v, np.float64)[np.asarray(f, np.int64)]
    return float(0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())


def against_decimation(mesh, hybrid, budget: float, *, rebuild=None):
    """``hybrid``, or plain quadric decimation of ``mesh`` where that is no larger (both are
    within the budget: the user asked for the smallest file within it), or no less accurate at
    the same bytes.

    First the decimation with the fewest faces within ``budget``
    (:func:`houghcore.model.hybrid.decimate_to_tolerance`). A hybrid no smaller than it loses
    unmeasured (its error is NaN in the :class:`houghcore.model.hybrid.Choice`). A smaller
    one is measured; if it decodes farther from ``mesh`` than the budget and its
    tessellation's :data:`TESSELLATION_SLACK` (its compact loops' chords,
    :mod:`houghcore.model.compact`, on top of its primitives' errors), or its area differs from
    the input's by more than :data:`houghcore.model.soundness.AREA_TOLERANCE`, it is built
    again by ``rebuild(care)`` when given, with more care each time (``care`` 1, then 2:
    :func:`houghcore.model.hybrid.decimate_rest`), while it stays smaller, and is never
    written while it still is: the decimation within the budget is. Last, the peer at the
    bytes of the better so far (:func:`houghcore.assess.baseline.best_decimation`; its largest
    error is erratic in the face count) is written when it is no less accurate, so at its own
    bytes no decimation is more accurate than the file.

    Each model is measured as a reader measures a file: geometry bytes, and the two-sided
    Hausdorff distance of what it decodes to, the largest exact distance the branch and bound
    of :func:`houghcore.assess.converged.hausdorff_bounds` finds in
    :data:`houghcore.model.hybrid.CHECK_SAMPLES` evaluations per side (a CAD part's long
    facets need more to certify the bound than to find the peak, which comes first).
    """

    def plain(v, f):
        return replace(as_rest(hybrid, v, f), primitives=())

    def measured(model) -> tuple[float, float]:  # of the file as it decodes (coordinates rounded as written)
        try:
            v, f = decoded_model(mesh, model)
        except ValueError:  # the file does not decode: any decimation is better
            return float("inf"), float("inf")
        lower = hausdorff_bounds(mesh, v, f, max_samples=CHECK_SAMPLES)[0]
        return lower / diagonal, abs(_area(v, f) / area - 1)

    def sound(err: float, change: float) -> bool:
        return err <= budget * (1 + TESSELLATION_SLACK) and change <= AREA_TOLERANCE

    diagonal = float(mesh.diagonal)
    area = _area(mesh.vertices, mesh.faces)
    wv, wf = working_parts(mesh)
    dv, df, derr = decimate_to_tolerance(wv, wf, budget * diagonal)  # measured as below, unrounded
    decimation = plain(dv, df)
    size = geometry_bytes(mesh, decimation)
    made = {}  # bytes -> the peer's tries at them, made while a hybrid is measured
    for care in (0, 1, 2) if rebuild is not None else (0,):
        if care:
            hybrid = rebuild(care)
        hybrid_size = geometry_bytes(mesh, hybrid)
        first, over = float("nan"), True  # unmeasured, it loses
        if hybrid_size >= size:
            break  # no smaller than the decimation within the budget (more care is no smaller)
        job = in_background(measured, hybrid)  # on the other core: the decimations below release the GIL
        made[hybrid_size] = _tries(mesh, hybrid_size)  # the peer it meets if it is sound
        first, change = job.result()
        over = not sound(first, change)
        if not over:
            break
    models = [hybrid, decimation]
    sizes, errors = [hybrid_size, size], [first, derr / diagonal + _rounding(mesh, dv)]
    best = 1 if over else 0  # the hybrid past its budget, or no smaller: the decimation
    peer, err = _peer(mesh, sizes[best], errors[best], made.get(sizes[best]))
    models.append(plain(peer.vertices, peer.faces))
    sizes.append(geometry_bytes(mesh, models[2]))
    errors.append(err)
    if peer.fits and errors[2] <= errors[best]:
        best = 2
    return replace(models[best], choice=Choice(MODELS[best], len(hybrid.primitives), tuple(sizes), tuple(errors)))


def _rounding(mesh, vertices) -> float:
    """How far, over the diagonal, writing ``vertices`` in the file's digits moves the
    farthest (the decimation is measured before it is written; a surface moved by at most
    ``r`` is within ``r`` more of any other)."""
    from houghcore.io.objtext import number_records

    v = np.asarray(vertices, np.float64).reshape(-1, 3)
    text = number_records("", v, mesh.number_format or "%.6f")
    written = np.array(text.split(), np.float64).reshape(-1, 3)
    return float(np.linalg.norm(written - v, axis=1).max(initial=0.0)) / float(mesh.diagonal)


def _tries(mesh, target: int) -> list:
    """:func:`houghcore.assess.baseline.peer_decimations` at ``target`` bytes, all made."""
    from houghcore.assess.baseline import peer_decimations

    return list(peer_decimations(mesh, target, number_format=mesh.number_format))


def _peer(mesh, target: int, within: float, tries=None):
    """``(decimation, error)``: :func:`houghcore.assess.baseline.best_decimation`'s peer at
    ``target`` bytes (``tries``: its :func:`_tries`, when made already), each try measured as
    the file is, but only as far as telling whether its error is ``within`` (a fraction of the
    diagonal): one past it loses to the file, and its error is the first distance found past it."""
    diagonal = float(mesh.diagonal)

    def error(d) -> float:
        return (
            hausdorff_bounds(mesh, d.vertices, d.faces, above=within * diagonal, max_samples=CHECK_SAMPLES)[0]
            / diagonal
        )

    tried = [(d, error(d)) for d in (_tries(mesh, target) if tries is None else tries)]
    return min(tried, key=lambda t: (not t[0].fits, t[1]))  # one that fits the bytes first


__all__ = ["against_decimation"]
