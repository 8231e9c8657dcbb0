"""Grasp maps: centre-third drawing, one width normalisation, decode round trip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semgrasp.grasps.geometry import angle_diff, grasp_iou
from semgrasp.grasps.grasp_maps import decode_grasps, grasp_maps


def test_axis_aligned_rectangle_draws_its_centre_third():
    # opening 30 along x, jaw 10: the centre third is 10 x 10, pixel centres -5..5 inclusive
    maps = grasp_maps(np.array([[40.0, 30.0, 0.0, 30.0, 10.0]]), (64, 80), width_scale=100.0)
    rows, cols = np.nonzero(maps["quality"])
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (25, 35, 35, 45)
    assert maps["quality"].sum() == 11 * 11
    inside = maps["quality"] > 0
    assert np.allclose(maps["cos"][inside], 1.0) and np.allclose(maps["sin"][inside], 0.0)
    assert np.allclose(maps["width"][inside], 0.3)
    assert all(m.dtype == np.float32 and m.shape == (64, 80) for m in maps.values())
    assert not maps["width"][~inside].any()


def test_vertical_grasp_draws_along_y():
    maps = grasp_maps(np.array([[40.0, 30.0, math.pi / 2, 30.0, 10.0]]), (64, 80))
    rows, cols = np.nonzero(maps["quality"])
    assert rows.max() - rows.min() == 10 and cols.max() - cols.min() == 10
    assert np.allclose(maps["cos"][rows, cols], -1.0)


def test_later_grasps_overwrite_earlier_ones_and_clipping():
    grasps = np.array([[20.0, 20.0, 0.0, 30.0, 10.0], [22.0, 20.0, 0.7, 60.0, 10.0]])
    maps = grasp_maps(grasps, (40, 40), width_scale=50.0)
    assert maps["width"][20, 22] == pytest.approx(1.0)  # 60 / 50 clipped to 1
    assert maps["sin"][20, 22] == pytest.approx(math.sin(1.4), abs=1e-6)
    edge = grasp_maps(np.array([[0.0, 0.0, 0.3, 60.0, 20.0]]), (30, 30))
    assert edge["quality"][0, 0] == 1.0  # a rectangle over the border is drawn where it is inside
    assert grasp_maps(np.zeros((0, 5)), (5, 6))["quality"].sum() == 0


@pytest.mark.parametrize("theta", [0.0, 0.5, -1.2, math.pi / 2 - 0.01, -math.pi / 2])
def test_round_trip_recovers_the_rectangle(theta):
    grasp = np.array([[70.3, 55.0, theta, 54.0, 27.0]])
    maps = grasp_maps(grasp, (120, 140), width_scale=120.0)
    decoded, scores = decode_grasps(**maps, width_scale=120.0)
    assert decoded.shape == (1, 5) and scores.shape == (1,)
    assert np.hypot(*(decoded[0, :2] - grasp[0, :2])) < 1.0
    assert float(angle_diff(decoded[0, 2], theta)) < math.radians(1)
    assert decoded[0, 3] == pytest.approx(54.0, rel=0.01)
    assert decoded[0, 4] == pytest.approx(27.0, rel=0.01)  # jaw = opening / 2
    assert grasp_iou(decoded, grasp)[0, 0] > 0.95


def test_several_peaks_top_k_and_min_distance():
    grasps = np.array(
        [[30.0, 30.0, 0.2, 45.0, 20.0], [100.0, 80.0, -0.9, 45.0, 20.0], [36.0, 30.0, 0.2, 45, 8]]
    )
    maps = grasp_maps(grasps[:2], (128, 128))
    maps["quality"][80, 100] = 0.9  # the second grasp's peak becomes weaker
    decoded, scores = decode_grasps(**maps, top_k=5, min_distance=10)
    assert len(decoded) == 2
    assert scores[0] >= scores[1]
    assert np.hypot(*(decoded[0, :2] - [30, 30])) < 1.5
    one, _ = decode_grasps(**maps, top_k=1)
    assert len(one) == 1
    far, _ = decode_grasps(**maps, top_k=5, min_distance=200)
    assert len(far) == 1


def test_the_same_width_scale_both_ways():
    grasp = np.array([[50.0, 50.0, 0.0, 75.0, 20.0]])
    maps = grasp_maps(grasp, (100, 100), width_scale=150.0)
    assert maps["width"].max() == pytest.approx(0.5)
    decoded, _ = decode_grasps(**maps, width_scale=150.0)
    assert decoded[0, 3] == pytest.approx(75.0, rel=1e-3)


def test_nothing_above_threshold_gives_no_grasps():
    zeros = np.zeros((20, 20), np.float32)
    grasps, scores = decode_grasps(zeros, zeros, zeros, zeros)
    assert grasps.shape == (0, 5) and scores.shape == (0,)
