"""The segmentation scores on hand-made labels, where the geometry says what each must be."""

import math
from types import SimpleNamespace as P

import numpy as np
import pytest

from houghcore.assess.segmentation import relative_radius_error, score

# six triangles: surface 0 (a plane, area 4 = 1 + 1 + 2) and surface 1 (a cylinder of radius
# 2, area 4 = 3 + 1), and surface 2 (a B-spline, area 2); the cylinder is two B-rep faces
AREAS = np.array([1.0, 1.0, 2.0, 3.0, 1.0, 2.0])
LABELS = np.array([0, 0, 0, 1, 1, 2])
PATCHES = np.array([0, 0, 0, 1, 2, 3])
KINDS = ["plane", "cylinder", "other"]
PARAMS = [{"normal": (0, 0, 1), "offset": 0.0}, {"radius": 2.0}, {"type": "BSpline"}]


def _score(prims, **kw):
    return score(LABELS, KINDS, AREAS, prims, patches=PATCHES, parameters=PARAMS, **kw)


def _perfect():
    return [
        P(kind="plane", faces=[0, 1, 2]),
        P(kind="cylinder", faces=[3, 4], radius=2.0),
        P(kind="sphere", faces=[5], radius=9.0),
    ]


def test_a_perfect_segmentation_scores_one():
    s = _score(_perfect())
    assert (s.surfaces, s.patches, s.primitives) == (3, 4, 3)
    assert s.surface_miou == 1.0 and s.type_accuracy == 1.0 and s.primitives_per_surface == 1.0
    assert s.radius_error == 0.0 and s.radius_pairs == 1  # the sphere on the B-spline is no pair of one kind


def test_the_abc_miou_counts_each_brep_face():
    # the cylinder's one primitive covers both its faces: matched to the face of area 3, IoU 3/4;
    # the face of area 1 is unmatched: IoU 0
    s = _score(_perfect())
    assert s.abc_miou == pytest.approx((1 + 0.75 + 0 + 1) / 4)


def test_a_surface_split_in_two_primitives_scores_its_larger_share():
    prims = _perfect()
    prims[0:1] = [P(kind="plane", faces=[0, 1]), P(kind="plane", faces=[2])]  # areas 2 and 2 of 4
    s = _score(prims)
    assert s.surface_miou == pytest.approx((0.5 + 1 + 1) / 3)
    assert s.primitives_per_surface == pytest.approx((2 + 1 + 1) / 3)
    assert s.type_accuracy == 1.0  # every triangle is still under a plane


def test_a_primitive_over_two_surfaces_scores_the_iou_of_its_union():
    prims = [P(kind="plane", faces=[0, 1, 2, 3, 4]), P(kind="sphere", faces=[5])]
    s = _score(prims)
    # the plane covers surface 0 (4) and 1 (4): IoU 4/8 with either; surface 1 is then unmatched
    assert s.surface_miou == pytest.approx((0.5 + 0 + 1) / 3)
    assert s.type_accuracy == pytest.approx(4 / 8)  # the cylinder's area is under a plane
    assert s.primitives_per_surface == 1.0


def test_the_wrong_kind_lowers_type_accuracy_by_that_surfaces_area_share():
    prims = _perfect()
    prims[1] = P(kind="cone", faces=[3, 4], half_angle=0.1)
    s = _score(prims)
    # the analytic area is 8 (the B-spline is left out), the cylinder's is 4
    assert s.type_accuracy == pytest.approx(1 - 4 / 8)
    assert s.surface_miou == 1.0  # the segments are still right
    assert s.radius_pairs == 0  # no matched pair of one curved kind


def test_uncovered_area_is_wrong_and_no_primitive_scores_zero():
    s = _score(_perfect()[:1])
    assert s.type_accuracy == pytest.approx(4 / 8) and s.surface_miou == pytest.approx(1 / 3)
    none = _score([])
    assert none.surface_miou == 0.0 and none.type_accuracy == 0.0 and math.isnan(none.primitives_per_surface)
    assert math.isnan(none.radius_error)


def test_the_radius_error_is_relative_and_the_median_of_the_pairs():
    prims = _perfect()
    prims[1] = P(kind="cylinder", faces=[3, 4], radius=2.2)
    assert _score(prims).radius_error == pytest.approx(0.1)
    assert relative_radius_error(
        "torus", P(major_radius=10.5, minor_radius=2.0), {"major_radius": 10, "minor_radius": 2}
    ) == pytest.approx(0.05)
    assert relative_radius_error("cone", P(half_angle=0.3), {"half_angle": 0.25}) == pytest.approx(0.2)
    assert relative_radius_error("plane", P(), {}) is None


def test_scores_are_area_weighted_not_counted():
    # the plane's triangles weigh 1, 1 and 6: its two primitives cover 1 and 7 of its 8, two
    # of its three triangles (a count would say IoU 2/3)
    areas = np.array([1.0, 1.0, 6.0, 3.0, 1.0, 2.0])
    prims = [P(kind="plane", faces=[0]), P(kind="plane", faces=[1, 2])]
    s = score(LABELS, KINDS, areas, prims)
    assert s.surface_miou == pytest.approx(7 / 8 / 3)
    assert s.type_accuracy == pytest.approx(8 / 12)
