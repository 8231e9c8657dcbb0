"""Grasp geometry: angle wrap, corners, exact IoU, affine transforms."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import shapely

from semgrasp.core.errors import DataError
from semgrasp.grasps.geometry import (
    angle_diff,
    flip_matrix,
    from_corners,
    grasp_iou,
    grasp_overlap_over_a,
    inside_image,
    paired_iou,
    polygons,
    rotation_matrix,
    scale_matrix,
    to_corners,
    transform_grasps,
    translation_matrix,
    wrap_angle,
)

rad = math.radians


def random_grasps(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            rng.uniform(0, 640, n),
            rng.uniform(0, 480, n),
            rng.uniform(-math.pi / 2, math.pi / 2, n),
            rng.uniform(5, 90, n),
            rng.uniform(5, 40, n),
        ]
    )


def test_angle_wrap_is_modulo_pi():
    assert math.degrees(float(angle_diff(rad(89), rad(-89)))) == pytest.approx(2.0)
    assert float(angle_diff(0.0, math.pi)) == pytest.approx(0.0, abs=1e-12)
    assert float(angle_diff(rad(10), rad(100))) == pytest.approx(rad(90))
    assert float(angle_diff(rad(-80), rad(80))) == pytest.approx(rad(20))
    # the reference code's abs(a - b) % pi gets the first case wrong: 178 degrees
    assert math.degrees(abs(rad(89) - rad(-89)) % math.pi) == pytest.approx(178.0)
    matrix = angle_diff(np.array([0.0, 1.0])[:, None], np.array([0.0, 1.0, math.pi])[None, :])
    assert matrix.shape == (2, 3)


def test_wrap_angle_range():
    angles = np.linspace(-10, 10, 1001)
    wrapped = wrap_angle(angles)
    assert wrapped.min() >= -math.pi / 2 and wrapped.max() < math.pi / 2
    assert np.allclose(np.cos(2 * wrapped), np.cos(2 * angles))
    assert float(wrap_angle(math.pi / 2)) == pytest.approx(-math.pi / 2)


def test_corner_order_matches_cornell():
    # theta = 0: closing direction +x; p0 -> p1 is the opening edge along +x
    corners = to_corners(np.array([[10.0, 20.0, 0.0, 40.0, 10.0]]))[0]
    assert np.allclose(corners, [[-10, 15], [30, 15], [30, 25], [-10, 25]])
    # theta = +90 degrees (counter-clockwise on screen): the closing direction points up (-y)
    corners = to_corners(np.array([[0.0, 0.0, rad(90), 40.0, 10.0]]))[0]
    assert np.allclose(corners[1] - corners[0], [0, -40], atol=1e-9)


def test_corners_round_trip():
    grasps = random_grasps(200)
    back = from_corners(to_corners(grasps))
    assert np.allclose(back[:, [0, 1, 3, 4]], grasps[:, [0, 1, 3, 4]], atol=1e-9)
    assert np.allclose(angle_diff(back[:, 2], grasps[:, 2]), 0, atol=1e-12)
    assert back[:, 2].min() >= -math.pi / 2 and back[:, 2].max() < math.pi / 2


def test_from_corners_accepts_either_winding_and_rejects_bad_shapes():
    corners = to_corners(random_grasps(3))
    mirrored = corners[:, [1, 0, 3, 2]]  # the other winding, p0 -> p1 still the opening
    back, expected = from_corners(mirrored), from_corners(corners)
    assert np.allclose(angle_diff(back[:, 2], expected[:, 2]), 0, atol=1e-12)
    assert np.allclose(back[:, [0, 1, 3, 4]], expected[:, [0, 1, 3, 4]])
    with pytest.raises(DataError, match="corners"):
        from_corners(np.zeros((2, 3, 2)))
    assert from_corners(np.zeros((0, 4, 2))).shape == (0, 5)


def test_iou_hand_computed_cases():
    s = math.sqrt(2)
    a = np.array(
        [
            [0, 0, 0, 2, 2],
            [5, 5, 0, 4, 4],
            [0, 0, 0, 60, 20],
            [0, 0, 0, 10, 10],
        ],
        dtype=float,
    )
    b = np.array(
        [
            [1, 0, 0, 2, 2],  # half-side shift: 1/3
            [5, 5, math.pi / 4, 4, 4],  # square vs itself at 45 degrees: 1/sqrt 2
            [0, 0, math.pi / 2, 60, 20],  # perpendicular cross: 20 / (120 - 20)
            [10, 0, 0, 10, 10],  # touching edges: 0
        ],
        dtype=float,
    )
    iou = grasp_iou(a, b)
    assert iou.shape == (4, 4)
    expected = [1 / 3, 1 / s, 20 / 100, 0.0]
    assert np.allclose(np.diag(iou), expected, atol=1e-12, rtol=0)
    assert np.allclose(grasp_iou(b, a), iou.T, atol=1e-12)


def test_iou_uses_full_polygons_outside_the_image():
    # both centred left of the image (x < 0); shifted 15 px along a 60 px opening
    a = np.array([[-5.0, 10.0, 0.0, 60.0, 20.0]])
    b = np.array([[10.0, 10.0, 0.0, 60.0, 20.0]])
    assert grasp_iou(a, b)[0, 0] == pytest.approx(45 / 75, abs=1e-12)


def test_iou_half_turn_and_empty_inputs():
    g = np.array([[50.0, 60.0, 0.4, 30.0, 10.0]])
    turned = g.copy()
    turned[0, 2] -= math.pi
    assert grasp_iou(g, turned)[0, 0] == pytest.approx(1.0, abs=1e-12)
    assert grasp_iou(np.zeros((0, 5)), g).shape == (0, 1)
    assert grasp_iou(g, np.zeros((0, 5))).shape == (1, 0)
    zero = np.array([[0.0, 0.0, 0.0, 0.0, 10.0]])
    assert grasp_iou(zero, zero)[0, 0] == 0.0


def test_iou_matches_shapely_pairwise_on_random_rectangles():
    a, b = random_grasps(15, 1), random_grasps(12, 2)
    b[:, :2] = a[:12, :2] + 10  # make many pairs overlap
    iou = grasp_iou(a, b)
    pa, pb = polygons(a), polygons(b)
    for i in range(len(a)):
        for j in range(len(b)):
            inter = pa[i].intersection(pb[j]).area
            union = pa[i].area + pb[j].area - inter
            assert iou[i, j] == pytest.approx(inter / union, abs=1e-12)


def test_overlap_over_predicted_area():
    small = np.array([[0.0, 0.0, 0.0, 4.0, 4.0]])
    large = np.array([[1.0, 0.0, 0.0, 20.0, 20.0]])
    assert grasp_overlap_over_a(small, large)[0, 0] == pytest.approx(1.0)
    assert grasp_overlap_over_a(large, small)[0, 0] == pytest.approx(16 / 400)


def test_rotation_matrix_equals_opencv():
    ours = rotation_matrix(0.4, (30.0, 40.0), 1.3)
    theirs = cv2.getRotationMatrix2D((30.0, 40.0), math.degrees(0.4), 1.3)
    assert np.allclose(ours[:2], theirs, atol=1e-12)


@pytest.mark.parametrize(
    "matrix",
    [
        rotation_matrix(0.7, (320, 240)),
        rotation_matrix(-2.0, (10, 5), 0.5),
        scale_matrix(1.7, centre=(100, 100)),
        translation_matrix(-40, 25),
        flip_matrix(width=640),
        flip_matrix(height=480),
        translation_matrix(-100, -50) @ rotation_matrix(0.3, (320, 240), 1.2),
    ],
)
def test_transform_moves_rectangles_like_their_corners(matrix):
    grasps = random_grasps(30, 3)
    moved = transform_grasps(grasps, matrix)
    corners = to_corners(grasps) @ matrix[:2, :2].T + matrix[:2, 2]
    difference = shapely.area(
        shapely.symmetric_difference(polygons(moved), shapely.polygons(corners))
    )
    assert np.all(difference < 1e-6)
    assert moved[:, 2].min() >= -math.pi / 2 and moved[:, 2].max() < math.pi / 2


def test_rotation_adds_to_theta_and_flip_negates_it():
    g = np.array([[100.0, 100.0, 0.2, 40.0, 10.0]])
    assert transform_grasps(g, rotation_matrix(0.5, (0, 0)))[0, 2] == pytest.approx(0.7)
    flipped = transform_grasps(g, flip_matrix(width=200))
    assert flipped[0, 2] == pytest.approx(-0.2)
    assert flipped[0, 0] == pytest.approx(99.0)  # x -> width - 1 - x (pixel centres at integers)


def test_non_uniform_scale_keeps_area_and_direction():
    g = np.array([[10.0, 10.0, rad(30), 40.0, 10.0]])
    m = scale_matrix(2.0, 0.5)
    moved = transform_grasps(g, m)
    assert moved[0, 3] * moved[0, 4] == pytest.approx(40 * 10 * 2.0 * 0.5)
    d = m[:2, :2] @ np.array([math.cos(rad(30)), -math.sin(rad(30))])
    assert moved[0, 2] == pytest.approx(math.atan2(-d[1], d[0]))
    assert np.allclose(moved[0, :2], [20.0, 5.0])


def test_transform_matches_warped_image():
    """The matrix that warps the image moves the grasp onto the warped rectangle."""
    image = np.zeros((120, 160), np.uint8)
    g = np.array([[60.0, 50.0, 0.3, 50.0, 16.0]])
    cv2.fillPoly(image, [np.rint(to_corners(g)[0]).astype(np.int32)], 255)
    matrix = rotation_matrix(0.6, (80, 60), 0.9) @ translation_matrix(5, -3)
    warped = cv2.warpAffine(image, matrix[:2], (160, 120), flags=cv2.INTER_NEAREST)
    moved = transform_grasps(g, matrix)
    expected = np.zeros_like(image)
    cv2.fillPoly(expected, [np.rint(to_corners(moved)[0]).astype(np.int32)], 255)
    mismatch = np.count_nonzero(warped != expected) / np.count_nonzero(expected)
    assert mismatch < 0.15  # rounding on the outline only


def test_inside_image():
    g = np.array([[5.0, 5.0, 0.0, 20.0, 4.0], [50.0, 50.0, 0.0, 4.0, 4.0], [-1.0, 5.0, 0, 2, 2]])
    assert inside_image(g, (100, 100)).tolist() == [True, True, False]
    assert inside_image(g, (100, 100), centre_only=False).tolist() == [False, True, False]


def test_bad_shapes_raise_data_errors():
    with pytest.raises(DataError, match=r"\(N, 5\)"):
        grasp_iou(np.zeros((3, 4)), np.zeros((1, 5)))
    with pytest.raises(DataError, match="3x3"):
        transform_grasps(np.zeros((1, 5)), np.eye(4))


def test_paired_iou_matches_shapely_overlay_in_every_regime():
    rng = np.random.default_rng(7)
    a = random_grasps(400, 8)
    b = a.copy()
    b[:, :2] += rng.normal(0, 30, (400, 2))  # overlapping, separated, partly
    b[:, 2] = rng.uniform(-2, 2, 400)
    b[:, 3:] *= rng.uniform(0.2, 3.0, (400, 2))  # one inside the other, often
    b[:5, :3] = a[:5, :3]
    b[:5, 3:] = a[:5, 3:] / 4  # contained
    iou = paired_iou(a, b)
    pa, pb = polygons(a), polygons(b)
    inter = shapely.area(shapely.intersection(pa, pb))
    expected = inter / (shapely.area(pa) + shapely.area(pb) - inter)
    assert np.allclose(iou, expected, atol=1e-12, rtol=0)
    assert np.allclose(iou[:5], 1 / 16)
    assert (iou == 0).any() and (iou > 0).any()
    assert np.allclose(np.diag(grasp_iou(a[:20], b[:20])), iou[:20], atol=1e-15)
    with pytest.raises(DataError, match="equal shapes"):
        paired_iou(a[:3], b[:2])


def test_negative_sizes_are_sizes():
    g = np.array([[0.0, 0.0, 0.2, 10.0, 4.0]])
    flipped = np.array([[0.0, 0.0, 0.2, -10.0, -4.0]])
    assert grasp_iou(g, flipped)[0, 0] == pytest.approx(1.0)


def test_non_finite_rows_score_zero():
    g = np.array([[0.0, 0.0, 0.2, 10.0, 4.0], [np.nan, 0.0, 0.2, 10.0, 4.0]])
    iou = grasp_iou(g, g[:1])
    assert iou[0, 0] == pytest.approx(1.0) and iou[1, 0] == 0.0
    assert np.isfinite(grasp_overlap_over_a(g, g)).all()
