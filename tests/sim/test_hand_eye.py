"""Hand-eye calibration (AX = XB) from simulated board views (numpy + OpenCV, no SAPIEN)."""

import math

import numpy as np
import pytest

from semgrasp.sim.camera_geometry import intrinsics
from semgrasp.sim.hand_eye import (
    METHODS,
    BoardSpec,
    board_detections,
    calibrate,
    pose_error,
    solve_hand_eye,
)
from semgrasp.sim.robot import DEFAULT_MOUNT, camera_mount, tool_pose

SIZE = (320, 240)
K = intrinsics(*SIZE, math.radians(50.0))


@pytest.mark.parametrize("method", METHODS)
def test_noise_free_views_recover_the_mount(method):
    result = calibrate(DEFAULT_MOUNT, K, SIZE, views=12, noise_px=0.0, seed=1, methods=(method,))
    one = result[method]
    assert one.views == 12
    assert one.rotation_error_deg < 0.5 and one.translation_error_mm < 1.0


def test_another_mount_is_recovered_too():
    mount = camera_mount(offset=(0.03, -0.05, -0.12), tilt_deg=(-4.0, 3.0, 95.0))
    result = calibrate(mount, K, SIZE, views=10, noise_px=0.0, seed=2, methods=("tsai",))
    assert result["tsai"].translation_error_mm < 1.0
    assert result["tsai"].rotation_error_deg < 0.5


def test_pixel_noise_gives_small_but_nonzero_error():
    result = calibrate(DEFAULT_MOUNT, K, SIZE, views=15, noise_px=0.3, seed=0, methods=("tsai",))
    tsai = result["tsai"]
    assert 0.0 < tsai.rotation_error_deg < 1.0 and 0.0 < tsai.translation_error_mm < 10.0


def test_calibration_is_deterministic_for_a_seed():
    first = calibrate(DEFAULT_MOUNT, K, SIZE, noise_px=0.2, seed=4, methods=("park",))
    second = calibrate(DEFAULT_MOUNT, K, SIZE, noise_px=0.2, seed=4, methods=("park",))
    assert np.array_equal(first["park"].estimate, second["park"].estimate)


def test_yaw_only_poses_cannot_see_the_offset_along_the_approach():
    # Why calibration poses tilt: rotating about world z only leaves the mount's z offset
    # (along the approach) unobservable in AX = XB.
    rng = np.random.default_rng(0)
    board = BoardSpec()
    poses = [
        tool_pose([*rng.uniform(-0.03, 0.03, 2), rng.uniform(0.25, 0.4)], rng.uniform(-3, 3))
        for _ in range(12)
    ]
    detections = board_detections(poses, DEFAULT_MOUNT, K, SIZE, board, 0.0, rng)
    assert sum(d is not None for d in detections) >= 6
    estimate = solve_hand_eye(poses, detections, K, board, "andreff")
    rotation, _ = pose_error(estimate, DEFAULT_MOUNT)
    assert rotation < 0.01  # the rotation is found ...
    assert abs(estimate[2, 3] - DEFAULT_MOUNT[2, 3]) > 0.05  # ... the z offset is not


def test_unknown_method_and_too_few_views_are_errors():
    with pytest.raises(ValueError, match="unknown hand-eye method"):
        solve_hand_eye([], [], K, BoardSpec(), "magic")
    with pytest.raises(ValueError, match="at least 3"):
        solve_hand_eye([np.eye(4)], [None], K, BoardSpec(), "tsai")
