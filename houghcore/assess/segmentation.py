"""Primitives against the true surfaces of a part, scored as the ABC benchmarks score them.

SPFN, ParSeNet and HPNet score a segmentation of a CAD part's points against the B-rep
faces they were sampled from: the predicted segments are matched one to one to the true
ones by the Hungarian algorithm on their IoU, and the matched IoU is averaged over the true
segments. Here the segments are sets of triangles, every set measured by its area (the
triangles' areas play the part of uniformly sampled points); a primitive's segment is the
input faces it replaced (``.faces``), its type its ``.kind``.

Two labellings of the truth are scored:

- **surface mIoU**: a true surface is every triangle of one geometric surface, the B-rep
  faces lying on it merged (a bore cut in two by a groove is one cylinder): what "one
  primitive for each true surface" asks;
- **ABC mIoU**: each B-rep face a segment of its own, as the ABC labels are.

and beside them, on the surfaces:

- **type accuracy**: the share of the area of the analytic true surfaces (plane, cylinder,
  cone, sphere, torus) lying under a primitive of the surface's kind. Area left uncovered
  counts as wrong; the ``other`` surfaces (B-splines...), which no primitive kind is, are
  left out;
- **primitives per surface**: each primitive assigned to the true surface it overlaps most,
  the mean count over the surfaces that got at least one (1.0 when none is split);
- **radius error**: over the Hungarian pairs of one kind, the median relative error of the
  radius (cylinder, sphere), of the half angle (cone), of the worse of the two radii (torus).

Nothing is tuned: an unmatched surface scores an IoU of 0, a primitive on no surface is
simply unmatched.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houghcore.kinds import KINDS

__all__ = ["Segmentation", "score", "score_labelled", "relative_radius_error"]

#: The kinds a primitive can be; a true surface of any other kind (``other``) has no right type.
ANALYTIC = ("plane", "cylinder", "cone", "sphere", "torus")


@dataclass(frozen=True)
class Segmentation:
    """The scores of one set of primitives on one labelled part.

    Parameters
    ----------
    surfaces : int
        True surfaces (B-rep faces on one geometric surface merged).
    patches : int
        B-rep faces.
    primitives : int
    surface_miou : float
        Hungarian-matched IoU averaged over the true surfaces.
    abc_miou : float
        The same over the B-rep faces.
    type_accuracy : float
        The share of the analytic surfaces' area under a primitive of their kind.
    primitives_per_surface : float
        Over the surfaces that are some primitive's main surface, the mean number of such
        primitives; NaN when there are no primitives.
    radius_error : float
        The median relative radius error of the matched pairs of one curved kind; NaN when
        there is none.
    radius_pairs : int
        The pairs it is the median of.
    """

    surfaces: int
    patches: int
    primitives: int
    surface_miou: float
    abc_miou: float
    type_accuracy: float
    primitives_per_surface: float
    radius_error: float
    radius_pairs: int


def _overlap(labels: np.ndarray, n: int, members: list, areas: np.ndarray) -> np.ndarray:
    """``(len(members), n)``: the area each primitive's faces share with each label."""
    out = np.zeros((len(members), n))
    for i, faces in enumerate(members):
        np.add.at(out[i], labels[faces], areas[faces])
    return out


def _iou(inter: np.ndarray, prim_area: np.ndarray, true_area: np.ndarray) -> np.ndarray:
    union = prim_area[:, None] + true_area[None, :] - inter
    return np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)


def _matched_miou(labels, members, areas) -> tuple:
    """The mean Hungarian-matched IoU over the labels, and the pairs ``(primitive, label)``."""
    from scipy.optimize import linear_sum_assignment

    n = int(labels.max()) + 1
    true_area = np.bincount(labels, areas, minlength=n)
    if not members:
        return 0.0, []
    inter = _overlap(labels, n, members, areas)
    iou = _iou(inter, np.array([areas[f].sum() for f in members]), true_area)
    rows, cols = linear_sum_assignment(iou, maximize=True)
    keep = iou[rows, cols] > 0
    return float(iou[rows, cols].sum() / n), list(zip(rows[keep].tolist(), cols[keep].tolist()))


def relative_radius_error(kind: str, primitive, truth: dict) -> float | None:
    """The relative error of a primitive's size against its true surface's parameters (the
    :class:`houghcore.synthetic.brep.Surface` names): cylinder and sphere ``radius``, cone
    ``half_angle``, torus the worse of ``major_radius`` and ``minor_radius``; None for a
    plane or another kind (its kind's :attr:`houghcore.kinds.Kind.size_fields`)."""
    known = KINDS.get(kind)
    keys = known.size_fields if known is not None else ()
    if not keys:
        return None
    try:
        return max(abs(float(getattr(primitive, k)) - truth[k]) / truth[k] for k in keys)
    except (AttributeError, KeyError, TypeError):
        return None


def score(labels, kinds, areas, primitives, *, patches=None, parameters=None) -> Segmentation:
    """Score ``primitives`` against the true surfaces of a mesh's triangles.

    Parameters
    ----------
    labels : array of int, shape (m,)
        Each triangle's true surface, from 0.
    kinds : sequence of str
        Each true surface's kind (``plane``... ``torus``, or anything else for no primitive
        kind).
    areas : array of float, shape (m,)
        The triangles' areas.
    primitives : sequence
        Each with ``.kind`` and ``.faces`` (the triangles it replaced). They should not
        share triangles; a shared triangle counts in each.
    patches : array of int, shape (m,), optional
        Each triangle's B-rep face, for the ABC mIoU (default: ``labels``).
    parameters : sequence of dict, optional
        Each true surface's parameters, for the radius error (default: not measured).

    Returns
    -------
    Segmentation
    """
    labels = np.asarray(labels, np.int64)
    areas = np.asarray(areas, np.float64)
    patches = labels if patches is None else np.asarray(patches, np.int64)
    kinds = list(kinds)
    members = [np.asarray(p.faces, np.int64) for p in primitives]
    surface_miou, pairs = _matched_miou(labels, members, areas)
    abc_miou, _ = _matched_miou(patches, members, areas)

    right = np.zeros(len(labels), bool)
    true_kind = np.array(kinds, dtype=object)[labels]
    for p, faces in zip(primitives, members):
        right[faces] |= true_kind[faces] == p.kind
    analytic = np.isin(true_kind.astype(str), ANALYTIC)
    type_accuracy = float(areas[right & analytic].sum() / areas[analytic].sum()) if analytic.any() else float("nan")

    if members:
        inter = _overlap(labels, len(kinds), members, areas)
        main = np.bincount(inter.argmax(axis=1), minlength=len(kinds))
        per_surface = float(main[main > 0].mean())
    else:
        per_surface = float("nan")

    errors = []
    if parameters is not None:
        for i, j in pairs:
            p = primitives[i]
            if p.kind == kinds[j]:
                e = relative_radius_error(p.kind, p, parameters[j])
                if e is not None:
                    errors.append(e)
    return Segmentation(
        surfaces=len(kinds),
        patches=int(patches.max()) + 1,
        primitives=len(members),
        surface_miou=surface_miou,
        abc_miou=abc_miou,
        type_accuracy=type_accuracy,
        primitives_per_surface=per_surface,
        radius_error=float(np.median(errors)) if errors else float("nan"),
        radius_pairs=len(errors),
    )


def score_labelled(part, primitives) -> Segmentation:
    """:func:`score` on a :class:`houghcore.synthetic.brep.Labelled` part: its surfaces,
    its B-rep faces and its triangles' areas."""
    tri = part.vertices[part.faces]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return score(
        part.face_surface,
        [s.kind for s in part.surfaces],
        areas,
        primitives,
        patches=part.face_id,
        parameters=[s.parameters for s in part.surfaces],
    )
