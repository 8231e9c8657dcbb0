"""Pixel grasp → 3-D tool motion through depth, intrinsics and the hand-eye estimate
(equation 15), pure numpy."""

import math

import numpy as np
import pytest

from semgrasp.grasps.geometry import wrap_angle
from semgrasp.sim.camera_geometry import intrinsics, project
from semgrasp.sim.grasp_trials import GraspSettings, plan_grasp
from semgrasp.sim.gripper import DEFAULT_GRIPPER
from semgrasp.sim.robot import DEFAULT_MOUNT, Observation, camera_mount, tool_pose

SIZE = (320, 240)
K = intrinsics(*SIZE, math.radians(50.0))


def _observation(tool, hand_eye, depth_value, true_mount=DEFAULT_MOUNT):
    depth = np.full((SIZE[1], SIZE[0]), depth_value, np.float32)
    blank = np.zeros((SIZE[1], SIZE[0]), np.int32)
    return Observation(
        rgb=np.zeros((SIZE[1], SIZE[0], 3), np.uint8),
        depth=depth,
        segmentation=blank,
        semantic=blank.astype(np.uint8),
        K=K,
        tool_pose=tool,
        hand_eye=hand_eye,
        camera_pose=tool @ hand_eye,
        true_camera_pose=tool @ true_mount,
    )


def _pixel_grasp(point, closing, half_width, camera):
    ends = np.stack([point - closing * half_width, point + closing * half_width, point])
    pixels, depths = project(ends, K, camera)
    delta = pixels[1] - pixels[0]
    theta = float(wrap_angle(math.atan2(-delta[1], delta[0])))
    grasp = np.array([*pixels[2], theta, float(np.hypot(*delta)), 10.0])
    return grasp, float(depths[2])


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.0])
def test_pixel_to_3d_to_pixel_round_trip(yaw):
    tool = tool_pose([0.05, -0.02, 0.35], yaw)
    camera = tool @ DEFAULT_MOUNT
    point = np.array([0.08, 0.01, 0.04])
    closing = np.array([math.cos(0.4), math.sin(0.4), 0.0])
    grasp, depth = _pixel_grasp(point, closing, 0.02, camera)
    observation = _observation(tool, DEFAULT_MOUNT, depth)
    plan = plan_grasp(grasp, observation, GraspSettings(opening="predicted"))
    assert plan.surface == pytest.approx(point, abs=1e-6)
    back, _ = project(plan.surface, K, camera)
    assert back[0] == pytest.approx(grasp[:2], abs=1e-6)
    # The closing direction comes back within a degree (mod π), the opening within 3 %.
    turn = (plan.yaw - 0.4 + math.pi / 2) % math.pi - math.pi / 2
    assert abs(turn) < math.radians(1.0)
    assert plan.opening == pytest.approx(0.04, rel=0.03)
    # The tool goes grasp_depth below the surface (at most half way to the table).
    assert plan.position[2] == pytest.approx(0.04 - min(GraspSettings().grasp_depth, 0.02))
    # The opening policies: + the margin (the default), the gripper's full stroke.
    wider = plan_grasp(grasp, observation, GraspSettings(opening_margin=0.015))
    assert wider.opening == pytest.approx(plan.opening + 0.015)
    full = plan_grasp(grasp, observation, GraspSettings(opening="full"))
    assert full.opening == DEFAULT_GRIPPER.max_opening


def test_the_robots_estimate_not_the_truth_places_the_grasp():
    tool = tool_pose([0.0, 0.0, 0.35], 0.3)
    point = np.array([0.02, 0.03, 0.03])
    grasp, depth = _pixel_grasp(point, np.array([1.0, 0.0, 0.0]), 0.02, tool @ DEFAULT_MOUNT)
    wrong = camera_mount(tilt_deg=(2.5, -2.0, 3.0))  # 1° off about x
    plan = plan_grasp(grasp, _observation(tool, wrong, depth))
    miss = np.linalg.norm(plan.surface - point)
    assert 0.003 < miss < 0.02  # about depth × tan(1°) ≈ 7 mm


def test_invalid_depth_or_a_point_off_the_table_is_unreachable():
    tool = tool_pose([0.0, 0.0, 0.35])
    grasp = np.array([160.0, 120.0, 0.0, 20.0, 10.0])
    assert plan_grasp(grasp, _observation(tool, DEFAULT_MOUNT, 0.0)) is None
    assert plan_grasp(grasp, _observation(tool, DEFAULT_MOUNT, np.nan)) is None
    far = tool_pose([0.6, 0.0, 0.35])
    assert plan_grasp(grasp, _observation(far, DEFAULT_MOUNT, 0.4)) is None
    outside = np.array([400.0, 120.0, 0.0, 20.0, 10.0])
    assert plan_grasp(outside, _observation(tool, DEFAULT_MOUNT, 0.4)) is None


def test_fingertips_stay_above_the_table():
    tool = tool_pose([0.0, 0.0, 0.35])
    grasp, depth = _pixel_grasp(
        np.array([0.0, 0.0, 0.004]), np.array([1.0, 0.0, 0.0]), 0.02, tool @ DEFAULT_MOUNT
    )
    plan = plan_grasp(grasp, _observation(tool, DEFAULT_MOUNT, depth))
    settings = GraspSettings()
    assert plan.position[2] == pytest.approx(0.01 + settings.table_margin)  # tip_depth + margin


def test_mask_box_is_the_box_of_the_largest_region():
    from semgrasp.pipelines.methods import mask_box

    mask = np.zeros((20, 30), bool)
    mask[2:4, 2:4] = True  # a small region
    mask[10:16, 12:22] = True  # the largest: columns 12..21, rows 10..15
    assert mask_box(mask) == pytest.approx((11.5, 9.5, 10.0, 6.0))
    assert mask_box(np.zeros((5, 5), bool)) is None
