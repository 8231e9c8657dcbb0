import math

import numpy as np
import pytest

from semgrasp.sim.camera_geometry import (
    back_project,
    intrinsics,
    look_at,
    optical_to_sapien,
    project,
    top_down,
)


def _is_rotation(matrix):
    return np.allclose(matrix @ matrix.T, np.eye(3)) and np.isclose(np.linalg.det(matrix), 1.0)


def test_intrinsics_centre_and_focal():
    K = intrinsics(320, 240, math.radians(60))
    assert K[0, 2] == 159.5 and K[1, 2] == 119.5
    assert K[1, 1] == pytest.approx(120 / math.tan(math.radians(30)))


def test_top_down_looks_down_with_image_up_along_x():
    pose = top_down((0.1, -0.2), 0.6, 0.0)
    assert _is_rotation(pose[:3, :3])
    np.testing.assert_allclose(pose[:3, 2], [0, 0, -1])  # optical axis
    np.testing.assert_allclose(-pose[:3, 1], [1, 0, 0])  # image up = world +x
    K = intrinsics(320, 240, math.radians(50))
    pixels, depth = project(np.array([[0.1, -0.2, 0.0], [0.2, -0.2, 0.0]]), K, pose)
    np.testing.assert_allclose(pixels[0], K[:2, 2])
    assert depth[0] == pytest.approx(0.6)
    assert pixels[1, 1] < pixels[0, 1] and pixels[1, 0] == pytest.approx(pixels[0, 0])


def test_look_at_and_round_trip():
    pose = look_at([0.4, 0.3, 0.5], [0.0, 0.0, 0.0])
    assert _is_rotation(pose[:3, :3])
    K = intrinsics(320, 240, math.radians(50))
    pixels, depth = project(np.zeros((1, 3)), K, pose)
    np.testing.assert_allclose(pixels[0], K[:2, 2], atol=1e-9)
    assert depth[0] == pytest.approx(np.linalg.norm([0.4, 0.3, 0.5]))
    points = np.random.default_rng(0).uniform(-0.1, 0.1, (20, 3))
    pixels, depth = project(points, K, pose)
    np.testing.assert_allclose(back_project(pixels, depth, K, pose), points, atol=1e-12)
    with pytest.raises(ValueError, match="parallel"):
        look_at([0, 0, 1], [0, 0, 0])


def test_optical_to_sapien_axes():
    pose = top_down((0, 0), 1.0, 0.3)
    sapien_pose = optical_to_sapien(pose)
    # SAPIEN's camera: +x forward (= optical +z), +y left (= optical -x), +z up (= optical -y).
    np.testing.assert_allclose(sapien_pose[:3, 0], pose[:3, 2])
    np.testing.assert_allclose(sapien_pose[:3, 1], -pose[:3, 0])
    np.testing.assert_allclose(sapien_pose[:3, 2], -pose[:3, 1])
