"""Execute grasp labels in physics, as a grasp trial would: does the gripper lift the object?

A label is a pixel rectangle of a rendered view. `execute_label` runs it exactly as a grasp
trial runs a method's grasp (`semgrasp.sim.grasp_trials`): `plan_grasp` turns it into a tool
motion through the view's depth and camera pose — the same depth window, opening policy
(the predicted width + `GraspSettings.opening_margin` by default), grasp depth and table
margin — and `execute_plan` executes it with the same motions, timing and outcome rules, on a
camera-less robot (`EyeInHandRobot.blind_copy`) in a fresh physics-only scene of the objects
at their settled poses, the tool starting straight above the grasp at the camera's height.
So a label kept here is one a method that predicted it would see succeed in a trial, and the
trial's own rehearsal (`semgrasp.sim.grasp_trials.Rehearsal`) is this same execution. Every
execution depends on its inputs only: labels can run in any order or process.

Trials grasp top-down, so a label of an oblique view is executed top-down too, at the surface
point it marks: what a network that predicts it on such a view would make the robot do.
"""

from __future__ import annotations

import numpy as np

from semgrasp.datasets.catalogue import SampledObject
from semgrasp.sim.clutter_scene import RenderedView
from semgrasp.sim.grasp_labels import label_order
from semgrasp.sim.grasp_trials import GraspSettings, execute_plan, plan_grasp
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripperSpec
from semgrasp.sim.robot import EyeInHandRobot, Observation, tool_pose

# labels of one object executed at most, nearest its middle first (the rest are dropped)
MAX_LABELS_PER_OBJECT = 8
TRIAL_SETTINGS = GraspSettings()  # the grasp trials' own settings


def view_observation(view: RenderedView) -> Observation:
    """`view` as the `Observation` `plan_grasp` reads: the camera itself is the tool (its
    pose is the view's T_world_camera, the hand-eye transform the identity), so the plan is
    where the view's depth and intrinsics put the label."""
    return Observation(
        rgb=view.rgb,
        depth=view.depth,
        segmentation=view.objects,
        semantic=np.zeros(view.objects.shape, np.uint8),
        K=view.K,
        tool_pose=view.pose,
        hand_eye=np.eye(4),
        camera_pose=view.pose,
        true_camera_pose=view.pose,
    )


def execute_label(
    objects: list[SampledObject],
    poses: np.ndarray,
    label: np.ndarray,
    view: RenderedView,
    target_class: str,
    settings: GraspSettings = TRIAL_SETTINGS,
    spec: ParallelGripperSpec = DEFAULT_GRIPPER,
) -> str:
    """The trial outcome (``success`` or a failure of `semgrasp.sim.grasp_trials.FAILURES`)
    of pixel grasp `label` (cx, cy, theta, opening, jaw) of `view` on a target of
    `target_class`, with `objects` at `poses` (T_world_object, (N, 4, 4)); see the module
    docstring. Deterministic: the same inputs give the same outcome."""
    plan = plan_grasp(np.asarray(label, np.float64), view_observation(view), settings, spec)
    if plan is None:
        return "unreachable"
    robot = EyeInHandRobot(None, np.eye(4), np.eye(4), spec)
    start = [float(plan.position[0]), float(plan.position[1]), float(view.pose[2, 3])]
    robot.load_physics(list(objects), poses, tool_pose(start, plan.yaw))
    return execute_plan(robot, plan, target_class, settings)["outcome"]


def validate_labels(
    objects: list[SampledObject],
    poses: np.ndarray,
    labels: list[np.ndarray],
    trials: list[list],
    view: RenderedView,
    settings: GraspSettings = TRIAL_SETTINGS,
    spec: ParallelGripperSpec = DEFAULT_GRIPPER,
    max_per_object: int | None = MAX_LABELS_PER_OBJECT,
) -> tuple[list[np.ndarray], list[np.ndarray], int]:
    """Execute the labels of `view_grasps(..., with_trials=True)` on `view`: per object, at
    most `max_per_object` of them (nearest its middle first; None: all). Returns, per object,
    the labels that succeeded and those that failed (each (M, 5), pixels, in the executed
    order), and how many labels were left unexecuted and dropped."""
    kept, failed, dropped = [], [], 0
    for index, (rows, object_trials) in enumerate(zip(labels, trials, strict=True)):
        order = label_order(rows, object_trials, poses[index])
        if max_per_object is not None:
            dropped += max(len(order) - max_per_object, 0)
            order = order[:max_per_object]
        name = objects[index].class_name
        success = np.array(
            [
                execute_label(objects, poses, rows[k], view, name, settings, spec) == "success"
                for k in order
            ],
            dtype=bool,
        )
        chosen = rows[order] if len(order) else rows[:0]
        kept.append(chosen[success] if len(order) else chosen)
        failed.append(chosen[~success] if len(order) else chosen)
    return kept, failed, dropped
