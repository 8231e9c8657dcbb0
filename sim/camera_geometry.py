"""Pinhole camera geometry in the OpenCV optical frame, and SAPIEN's camera frame.

Conventions (docs/conventions.md): poses are 4x4 matrices ``T_parent_child``; the optical frame
has +x right, +y down, +z forward; intrinsics ``K`` are in pixels with the centre of the
top-left pixel at (0, 0). SAPIEN's camera entity frame has +x forward, +y left, +z up, and its
own intrinsic matrix puts the image edge at 0 (pixel centres at 0.5), so its principal point is
half a pixel larger than ours. Everything here is pure numpy.
"""

from __future__ import annotations

import math

import numpy as np

# Columns: the optical frame's axes written in SAPIEN's camera frame
# (x_cv = -y_sapien, y_cv = -z_sapien, z_cv = +x_sapien).
OPTICAL_IN_SAPIEN = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def intrinsics(width: int, height: int, fovy: float) -> np.ndarray:
    """K (3x3, pixels, pixel centres at integers) of a camera with vertical field of view `fovy`
    (radians) and square pixels, principal point at the image centre."""
    focal = (height / 2.0) / math.tan(fovy / 2.0)
    return np.array(
        [[focal, 0.0, (width - 1) / 2.0], [0.0, focal, (height - 1) / 2.0], [0.0, 0.0, 1.0]]
    )


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = (0.0, 0.0, 1.0)) -> np.ndarray:
    """T_world_camera (optical frame) of a camera at `eye` looking at `target`, image up ≈ `up`."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = np.asarray(target, dtype=np.float64) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("look_at: the view direction is parallel to `up`; pick another up")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = right, down, forward, eye
    return pose


def top_down(centre: np.ndarray, height: float, yaw: float) -> np.ndarray:
    """T_world_camera looking straight down (−z world) from `height` above `centre` (x, y).

    `yaw` (radians) turns the image: at yaw 0 image right is world −y and image down is
    world −x, so image up is world +x (as a camera mounted on a gripper pointing along +x).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    right = np.array([s, -c, 0.0])
    down = np.array([-c, -s, 0.0])
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = right, down, np.array([0.0, 0.0, -1.0])
    pose[:3, 3] = [centre[0], centre[1], height]
    return pose


def optical_to_sapien(pose: np.ndarray) -> np.ndarray:
    """T_world_sapiencamera (the pose to give a SAPIEN camera entity) from T_world_optical."""
    result = np.array(pose, dtype=np.float64, copy=True)
    result[:3, :3] = pose[:3, :3] @ OPTICAL_IN_SAPIEN.T
    return result


def project(
    points_world: np.ndarray, K: np.ndarray, pose: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (N, 2) and depths (N,) in metres of world points (N, 3) seen by a camera."""
    points = np.atleast_2d(np.asarray(points_world, dtype=np.float64))
    camera = (points - pose[:3, 3]) @ pose[:3, :3]  # R^T (p - t), row-wise
    depth = camera[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        pixels = (camera[:, :2] / depth[:, None]) * np.diag(K)[:2] + K[:2, 2]
    return pixels, depth


def back_project(
    pixels: np.ndarray, depth: np.ndarray, K: np.ndarray, pose: np.ndarray
) -> np.ndarray:
    """World points (N, 3) of pixels (N, 2) at depths (N,) in metres along the optical axis."""
    pixels = np.atleast_2d(np.asarray(pixels, dtype=np.float64))
    depth = np.asarray(depth, dtype=np.float64).reshape(-1)
    xy = (pixels - K[:2, 2]) / np.diag(K)[:2] * depth[:, None]
    camera = np.column_stack([xy, depth])
    return camera @ pose[:3, :3].T + pose[:3, 3]
