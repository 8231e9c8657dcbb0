"""The simulator's grasping methods: every method of `semgrasp.pipelines.methods` (the same
names and code as ``eval task-grasp``), plus the ``oracle``, which only a simulation can have.

A trial calls a method as ``method(rgb, depth, target, truth)`` with the `GroundTruth` of
`observation_truth`: the target's true mask and box from the simulator's segmentation (read by
``gt-mask-grcnn`` and ``gt-box-grcnn`` only) and the robot's `semgrasp.sim.robot.Observation`
as ``truth.scene`` (read by the ``oracle`` only).
"""

from __future__ import annotations

import time

import numpy as np

from semgrasp.eval.task_grasp import GroundTruth
from semgrasp.pipelines.methods import MethodSpec, mask_box, register_method
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripperSpec
from semgrasp.sim.robot import Observation


def observation_truth(observation: Observation, target_class: str) -> GroundTruth:
    """The `GroundTruth` of a trial: the pixels of every object of `target_class` in the
    simulator's segmentation, the box of the largest of them, the support surface (label 0)."""
    targets = [i + 1 for i, o in enumerate(observation.objects) if o.class_name == target_class]
    mask = np.isin(observation.segmentation, targets)
    return GroundTruth(
        mask=mask if mask.any() else None,
        box=mask_box(mask),
        background=observation.segmentation == 0,
        scene=observation,
    )


class OracleMethod:
    """Ground truth as a method: the target class's objects' true masks and the geometric
    grasp labels of `semgrasp.sim.grasp_labels.view_grasps` (projected with the true camera
    pose). Best: on the target object that reaches highest (the one on top of the pile, the
    least likely to be pinned), the label nearest the object's frame origin (its middle, for
    a balanced lift)."""

    def __init__(self, spec: ParallelGripperSpec = DEFAULT_GRIPPER) -> None:
        self.spec = spec

    def __call__(self, rgb, depth, target_class: str, truth: GroundTruth):
        from semgrasp.pipelines.task_grasp import GraspResult
        from semgrasp.sim.clutter_scene import RenderedView
        from semgrasp.sim.grasp_labels import view_grasps

        start = time.perf_counter()
        observation = truth.scene
        view = RenderedView(
            rgb,
            depth,
            observation.segmentation,
            observation.K,
            observation.true_camera_pose,
        )
        objects, poses = list(observation.objects), observation.object_poses
        labels, trials = view_grasps(objects, poses, view, self.spec, with_trials=True)
        targets = [i for i, o in enumerate(objects) if o.class_name == target_class]
        mask = np.isin(observation.segmentation, np.array(targets) + 1)
        best, best_key = None, None
        for index in targets:
            if not trials[index]:
                continue
            top = max(trial.centre[2] for trial in trials[index])
            origin = poses[index][:3, 3]
            for row, trial in zip(labels[index], trials[index], strict=True):
                off_centre = float(np.linalg.norm(np.array(trial.centre) - origin))
                key = (top, -off_centre)
                if best_key is None or key > best_key:
                    best, best_key = row, key
        seconds = time.perf_counter() - start
        times = {"total": seconds}
        if best is None:
            reason = "target not seen" if not mask.any() else "no collision-free label"
            return GraspResult(None, 0.0, mask, times, reason=reason)
        return GraspResult(np.asarray(best, dtype=np.float64), 1.0, mask, times)


register_method(
    MethodSpec(
        "oracle",
        "ground-truth mask + geometric labels (top object, grasp nearest its middle)",
        lambda options, models: OracleMethod(),
    )
)
