"""Grasp labels for rendered clutter: object-frame antipodal candidates projected into a view.

Each candidate of `semgrasp.datasets.catalogue.grasp_candidates` is placed in the world by its
object's settled pose, given a closing direction perpendicular to the camera ray (so the grasp
is planar in the image), and projected to a rectangle ``(cx, cy, theta, opening, jaw)`` in
pixels (docs/conventions.md). Opening and jaw come from metric sizes through the depth of the
grasp point. A candidate is dropped when its closing direction is tilted more than
`max_tilt` (25°) out of the image plane, when the object is not what the camera sees at
the grasp (occluded), or when a jaw would hit something on its way down to the grasp point:
no rendered surface point may lie inside the volume a jaw sweeps along the optical axis from
the camera to the grasp point's depth. With ``with_trials=True`` each label also comes with
its 3-D `GraspTrial`, which `semgrasp.sim.grasp_validation` executes in physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from semgrasp.datasets.catalogue import SampledObject, grasp_candidates
from semgrasp.datasets.sample import empty_grasps
from semgrasp.grasps.geometry import wrap_angle
from semgrasp.sim.camera_geometry import project
from semgrasp.sim.clutter_scene import RenderedView
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripperSpec

CLEARANCE = 0.01  # metres of free space drawn each side of the object between the jaws
MAX_TILT = math.radians(25.0)  # how far a closing direction may leave the image plane


@dataclass(frozen=True)
class GraspTrial:
    """A label's grasp in the world (metres): the object it is on (index into the scene's
    objects), the grasp `centre`, the unit `closing` direction (between the jaws), the unit
    `approach` direction (the view's optical axis, pointing away from the camera) and the
    pad separation `opening` (the object's width plus clearance both sides)."""

    object_index: int
    centre: tuple[float, float, float]
    closing: tuple[float, float, float]
    approach: tuple[float, float, float]
    opening: float


def _perpendicular_basis(ray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.array([1.0, 0.0, 0.0]) if abs(ray[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = np.cross(ray, helper)
    first /= np.linalg.norm(first)
    return first, np.cross(ray, first)


def _closing_directions(
    kind: str, direction: np.ndarray, ray: np.ndarray, max_tilt: float, free_angles: int
) -> list[np.ndarray]:
    sin_tilt = math.sin(max_tilt)
    if kind == "axis":
        along_ray = float(direction @ ray)
        if abs(along_ray) > sin_tilt:
            return []
        closing = direction - along_ray * ray
        return [closing / np.linalg.norm(closing)]
    if kind == "radial":
        closing = np.cross(direction, ray)
        norm = np.linalg.norm(closing)
        if norm >= sin_tilt:
            return [closing / norm]
        # The axis points at the camera (a standing can seen from above): any direction works.
    first, second = _perpendicular_basis(ray)
    angles = np.arange(free_angles) * math.pi / free_angles
    return [math.cos(a) * first + math.sin(a) * second for a in angles]


def _pixels_inside(pixels: np.ndarray, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    cols = np.round(pixels[:, 0]).astype(int)
    rows = np.round(pixels[:, 1]).astype(int)
    inside = (cols >= 0) & (cols < shape[1]) & (rows >= 0) & (rows < shape[0])
    return inside, np.stack([rows, cols], axis=1)


def _camera_points(view: RenderedView) -> np.ndarray:
    """The rendered surface as (H, W, 3) points in the camera's optical frame (metres)."""
    height, width = view.depth.shape
    cols, rows = np.meshgrid(np.arange(width), np.arange(height))
    z = view.depth.astype(np.float64)
    x = (cols - view.K[0, 2]) / view.K[0, 0] * z
    y = (rows - view.K[1, 2]) / view.K[1, 1] * z
    return np.stack([x, y, z], axis=2)


def _jaws_collide(
    points: np.ndarray,
    centre: np.ndarray,
    closing: np.ndarray,
    opening: float,
    gripper: ParallelGripperSpec,
    focal: float,
    tolerance: float,
) -> bool:
    """Whether a jaw, moving along the optical axis down to the grasp point's depth, meets any
    rendered surface. `centre` and `closing` are in the optical frame."""
    closing = closing - closing[2] * np.array([0.0, 0.0, 1.0])
    closing /= np.linalg.norm(closing)
    across = np.cross(np.array([0.0, 0.0, 1.0]), closing)
    # Only pixels near the grasp can hold such points: a window of the jaws' reach at half depth.
    height, width = points.shape[:2]
    reach = (
        (opening / 2 + gripper.finger_thickness + gripper.finger_width) * focal / (0.5 * centre[2])
    )
    col = centre[0] / centre[2] * focal + (width - 1) / 2
    row = centre[1] / centre[2] * focal + (height - 1) / 2
    r0, r1 = max(int(row - reach), 0), min(int(row + reach) + 1, height)
    c0, c1 = max(int(col - reach), 0), min(int(col + reach) + 1, width)
    window = points[r0:r1, c0:c1].reshape(-1, 3)
    window = window[(window[:, 2] > 0) & (window[:, 2] < centre[2] - tolerance)]
    if window.size == 0:
        return False
    offset = window - centre
    along = offset @ closing
    side = np.abs(offset @ across)
    for sign in (-1.0, 1.0):
        inside = (np.abs(along - sign * opening / 2) <= gripper.finger_thickness / 2) & (
            side <= gripper.finger_width / 2
        )
        if inside.any():
            return True
    return False


def view_grasps(
    objects: list[SampledObject],
    poses: np.ndarray,
    view: RenderedView,
    gripper: ParallelGripperSpec = DEFAULT_GRIPPER,
    *,
    clearance: float = CLEARANCE,
    max_tilt: float = MAX_TILT,
    free_angles: int = 4,
    depth_tolerance: float = 0.002,
    with_trials: bool = False,
) -> list[np.ndarray] | tuple[list[np.ndarray], list[list[GraspTrial]]]:
    """Grasp rectangles (M_i, 5) in pixels of each object `i` as seen in `view`.

    `poses` are T_world_object (N, 4, 4) of the objects shown in `view` (object i has id
    i + 1 in `view.objects`). The jaws are taken to approach along the camera's optical axis
    (top-down execution for a top-down view). The rectangle spans the object's width plus
    `clearance` (metres) each side; its jaw is the gripper's `finger_width`; closing
    directions may leave the image plane by at most `max_tilt` (radians). `free_angles`
    closing directions are tried for
    spheres and for cylinders seen end on. `depth_tolerance` (metres) absorbs depth noise.
    With `with_trials`, returns ``(labels, trials)`` where ``trials[i][k]`` is the
    `GraspTrial` of row k of ``labels[i]``.
    """
    eye = view.pose[:3, 3]
    to_camera = view.pose[:3, :3].T
    shape = view.depth.shape
    focal = float(view.K[0, 0])
    points = _camera_points(view)
    approach = tuple(float(v) for v in view.pose[:3, 2])
    labels, trials = [], []
    for index, (obj, pose) in enumerate(zip(objects, poses, strict=True)):
        rotation, translation = pose[:3, :3], pose[:3, 3]
        rows, object_trials = [], []
        candidates = grasp_candidates(obj, max_opening=gripper.max_opening, clearance=clearance)
        for candidate in candidates:
            centre = rotation @ np.array(candidate.centre) + translation
            ray = centre - eye
            ray /= np.linalg.norm(ray)
            direction = rotation @ np.array(candidate.direction)
            opening = candidate.width + 2 * clearance
            for closing in _closing_directions(
                candidate.kind, direction, ray, max_tilt, free_angles
            ):
                ends = np.stack([centre - closing * opening / 2, centre + closing * opening / 2])
                grasped = np.stack(
                    [centre + closing * candidate.width * f for f in (-0.25, 0.0, 0.25)]
                )
                pixels, depths = project(np.concatenate([ends, grasped]), view.K, view.pose)
                if np.any(depths <= 0):
                    continue
                inside, index_rc = _pixels_inside(pixels[2:], shape)
                if not inside.all():
                    continue
                if np.any(view.objects[index_rc[:, 0], index_rc[:, 1]] != index + 1):
                    continue  # the object is not what the camera sees at the grasp
                centre_camera = to_camera @ (centre - eye)
                if _jaws_collide(
                    points,
                    centre_camera,
                    to_camera @ closing,
                    opening,
                    gripper,
                    focal,
                    depth_tolerance,
                ):
                    continue
                delta = pixels[1] - pixels[0]
                theta = float(wrap_angle(math.atan2(-delta[1], delta[0])))
                rows.append(
                    [
                        pixels[3, 0],
                        pixels[3, 1],
                        theta,
                        float(np.hypot(*delta)),
                        gripper.finger_width * focal / float(depths[3]),
                    ]
                )
                object_trials.append(
                    GraspTrial(
                        index,
                        tuple(float(v) for v in centre),
                        tuple(float(v) for v in closing),
                        approach,
                        float(opening),
                    )
                )
        labels.append(np.array(rows, dtype=np.float64) if rows else empty_grasps())
        trials.append(object_trials)
    return (labels, trials) if with_trials else labels


def label_order(rows: np.ndarray, trials: list, pose: np.ndarray) -> np.ndarray:
    """Indices of an object's label `rows` nearest its frame origin (`pose`'s translation)
    first, by their 3-D grasp centres (`trials`, `semgrasp.sim.grasp_labels.GraspTrial`)."""
    if not len(rows):
        return np.zeros(0, dtype=int)
    centres = np.array([trial.centre for trial in trials])
    return np.argsort(np.linalg.norm(centres - pose[:3, 3], axis=1), kind="stable")
