"""Hand-eye calibration of the eye-in-hand camera: AX = XB from views of a chessboard.

The main paper's equations 11–14: with the board fixed in the robot's base frame,

    T_base^cal = T_base^tool(k) · T_tool^cam · T_cam(k)^cal           (11), for every view k,

so two views k = 1, 2 give A X = X B with A = T_base^tool(2)⁻¹ T_base^tool(1),
B = T_cam(2)^cal T_cam(1)^cal⁻¹ and X = T_tool^cam (12–14), solved here with OpenCV's
`cv2.calibrateHandEye` (every method it has: Tsai, Park, Horaud, Andreff, Daniilidis).

How the views are simulated (the board method): a chessboard of `BoardSpec` lies on the
table; for each of N gripper poses the board's inner corners are projected into the camera
through the *true* mount and intrinsics, with Gaussian pixel noise of `noise_px` standing for
corner detection error (projected board points with noise, not a rendered board: the
detector's error is what matters for AX = XB, and this keeps the calibration seconds-free
and exactly repeatable). Each view's board pose in the camera, T_cam^cal, is then recovered
from those 2-D points alone with `cv2.solvePnP`, as after a real corner detection; the
gripper poses T_base^tool are what the robot reads from its joints.

The gripper poses tilt the hand by up to `max_tilt_deg` about its x and y axes: with rotations
about one axis only (an x, y, z + yaw arm), the mount's offset along that axis is
unobservable in AX = XB, so a calibration needs at least two non-parallel rotation axes.
Lengths in metres, angles in degrees where the name says so, else radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semgrasp.sim.camera_geometry import look_at, project

METHODS = ("tsai", "park", "horaud", "andreff", "daniilidis")


@dataclass(frozen=True)
class BoardSpec:
    """A chessboard: `corners` inner corners (columns, rows), `square` metres each, lying on
    the table with its centre at `centre` (x, y) and turned by `yaw` radians."""

    corners: tuple[int, int] = (8, 6)
    square: float = 0.025
    centre: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.3

    def object_points(self) -> np.ndarray:
        """The inner corners (N, 3) in the board frame (z = 0), centred on the board."""
        cols, rows = self.corners
        xs = (np.arange(cols) - (cols - 1) / 2) * self.square
        ys = (np.arange(rows) - (rows - 1) / 2) * self.square
        grid = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)
        return np.column_stack([grid, np.zeros(len(grid))])

    def pose(self) -> np.ndarray:
        """T_world_board: on the table top (1 mm up), board z up."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        pose = np.eye(4)
        pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        pose[:3, 3] = [*self.centre, 0.001]
        return pose


@dataclass(frozen=True)
class HandEyeResult:
    """One method's estimate: `estimate` T_tool_camera (4×4), its errors against the true
    mount (`rotation_error_deg`: the angle of R_est⁻¹ R_true; `translation_error_mm`:
    ‖t_est − t_true‖), the number of `views` used and the pixel `noise_px`."""

    method: str
    estimate: np.ndarray
    rotation_error_deg: float
    translation_error_mm: float
    views: int
    noise_px: float

    def to_json(self) -> dict:
        return {
            "method": self.method,
            "estimate": self.estimate.tolist(),
            "rotation_error_deg": self.rotation_error_deg,
            "translation_error_mm": self.translation_error_mm,
            "views": self.views,
            "noise_px": self.noise_px,
        }


def pose_error(estimate: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    """(rotation error in degrees, translation error in millimetres) between two poses."""
    relative = estimate[:3, :3].T @ truth[:3, :3]
    cosine = float(np.clip((np.trace(relative) - 1) / 2, -1.0, 1.0))
    return math.degrees(math.acos(cosine)), 1000.0 * float(
        np.linalg.norm(estimate[:3, 3] - truth[:3, 3])
    )


def calibration_poses(
    mount: np.ndarray,
    board: BoardSpec,
    count: int,
    rng: np.random.Generator,
    *,
    heights: tuple[float, float] = (0.3, 0.45),
    spread: float = 0.08,
    max_tilt_deg: float = 25.0,
) -> list[np.ndarray]:
    """`count` gripper poses T_world_tool whose camera looks at the board from `heights`
    metres, displaced up to `spread` metres sideways, tilted up to `max_tilt_deg` and turned
    about the view axis at random (the operator aims the camera; the mount is used only to
    aim, as jogging a real robot until the board is in view would)."""
    centre = np.array([*board.centre, 0.0])
    poses = []
    tilt = math.radians(max_tilt_deg)
    for _ in range(count):
        height = rng.uniform(*heights)
        angle = rng.uniform(0, tilt)
        azimuth = rng.uniform(-math.pi, math.pi)
        eye = centre + np.array(
            [
                height * math.tan(angle) * math.cos(azimuth),
                height * math.tan(angle) * math.sin(azimuth),
                height,
            ]
        )
        target = centre + np.array([*rng.uniform(-spread, spread, 2), 0.0]) * 0.3
        spin = rng.uniform(-math.pi, math.pi)
        up = np.array([math.cos(spin), math.sin(spin), 0.0])
        camera = look_at(eye, target, up)
        poses.append(camera @ np.linalg.inv(mount))
    return poses


def board_detections(
    tool_poses: list[np.ndarray],
    mount: np.ndarray,
    K: np.ndarray,
    size: tuple[int, int],
    board: BoardSpec,
    noise_px: float,
    rng: np.random.Generator,
) -> list[np.ndarray | None]:
    """Per gripper pose, the board's inner corners (N, 2) in pixels as a detector would find
    them (true projection + Gaussian noise of `noise_px`), or None when a corner falls
    outside the `size` (width, height) image or behind the camera."""
    points = board.object_points()
    world = points @ board.pose()[:3, :3].T + board.pose()[:3, 3]
    width, height = size
    detections: list[np.ndarray | None] = []
    for tool in tool_poses:
        pixels, depth = project(world, K, tool @ mount)
        inside = (
            (depth > 0)
            & (pixels[:, 0] >= 0)
            & (pixels[:, 0] <= width - 1)
            & (pixels[:, 1] >= 0)
            & (pixels[:, 1] <= height - 1)
        )
        if not inside.all():
            detections.append(None)
            continue
        detections.append(pixels + rng.normal(0.0, noise_px, pixels.shape) if noise_px else pixels)
    return detections


def solve_hand_eye(
    tool_poses: list[np.ndarray],
    detections: list[np.ndarray | None],
    K: np.ndarray,
    board: BoardSpec,
    method: str,
) -> np.ndarray:
    """T_tool_camera from gripper poses and board detections (views with None are skipped):
    T_cam^cal per view by `cv2.solvePnP`, then `cv2.calibrateHandEye` with `method`."""
    import cv2

    flags = {
        "tsai": cv2.CALIB_HAND_EYE_TSAI,
        "park": cv2.CALIB_HAND_EYE_PARK,
        "horaud": cv2.CALIB_HAND_EYE_HORAUD,
        "andreff": cv2.CALIB_HAND_EYE_ANDREFF,
        "daniilidis": cv2.CALIB_HAND_EYE_DANIILIDIS,
    }
    if method not in flags:
        raise ValueError(f"unknown hand-eye method {method!r} (one of {', '.join(METHODS)})")
    object_points = board.object_points()
    r_tool, t_tool, r_board, t_board = [], [], [], []
    for tool, pixels in zip(tool_poses, detections, strict=True):
        if pixels is None:
            continue
        ok, rvec, tvec = cv2.solvePnP(
            object_points, pixels.astype(np.float64), K, None, flags=cv2.SOLVEPNP_ITERATIVE
        )
        if not ok:
            continue
        r_tool.append(tool[:3, :3])
        t_tool.append(tool[:3, 3].reshape(3, 1))
        r_board.append(cv2.Rodrigues(rvec)[0])
        t_board.append(tvec.reshape(3, 1))
    if len(r_tool) < 3:
        raise ValueError(f"hand-eye calibration needs at least 3 usable views, got {len(r_tool)}")
    rotation, translation = cv2.calibrateHandEye(
        r_tool, t_tool, r_board, t_board, method=flags[method]
    )
    estimate = np.eye(4)
    estimate[:3, :3], estimate[:3, 3] = rotation, np.ravel(translation)
    return estimate


def calibrate(
    mount: np.ndarray,
    K: np.ndarray,
    size: tuple[int, int],
    *,
    views: int = 15,
    noise_px: float = 0.2,
    seed: int = 0,
    methods: tuple[str, ...] = METHODS,
    board: BoardSpec = BoardSpec(),
) -> dict[str, HandEyeResult]:
    """Simulate `views` board views of the camera mounted at `mount` (true T_tool_camera)
    with intrinsics `K` and image `size` (width, height), and solve AX = XB with each of
    `methods`. Deterministic for a `seed`."""
    rng = np.random.default_rng(seed)
    poses: list[np.ndarray] = []
    detections: list[np.ndarray | None] = []
    for _ in range(20):  # draw poses until `views` of them see the whole board
        batch = calibration_poses(mount, board, views, rng)
        for tool, found in zip(
            batch, board_detections(batch, mount, K, size, board, noise_px, rng), strict=True
        ):
            if found is not None and len(poses) < views:
                poses.append(tool)
                detections.append(found)
        if len(poses) == views:
            break
    results = {}
    for method in methods:
        estimate = solve_hand_eye(poses, detections, K, board, method)
        rotation, translation = pose_error(estimate, mount)
        results[method] = HandEyeResult(
            method, estimate, rotation, translation, len(poses), noise_px
        )
    return results
