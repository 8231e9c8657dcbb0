"""The simulator's grasping methods: every method of `semgrasp.pipelines.methods` (the same
names and code as ``eval task-grasp``), plus the ``oracle``, which only a simulation can have.

A trial calls a method as ``method(rgb, depth, target, truth)`` with the `GroundTruth` of
`observation_truth`: the target's true mask and box from the simulator's segmentation (read by
``gt-mask-grcnn`` and ``gt-box-grcnn`` only) and, as ``truth.scene``, a `TrialTruth`: the
robot's `semgrasp.sim.robot.Observation` and the trial's rehearsal (read by the ``oracle``
only).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from semgrasp.eval.task_grasp import GroundTruth
from semgrasp.pipelines.methods import MethodSpec, mask_box, register_method
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripperSpec
from semgrasp.sim.robot import Observation

REHEARSALS = 8  # labels of one object executed in rehearsal at most (`oracle_labels` order)


@dataclass(frozen=True)
class TrialTruth:
    """What only the simulator knows of a trial's first view: its `observation` (with the
    true camera pose, objects and poses) and `rehearse(grasp) → outcome`, which executes a
    pixel grasp of that view in a fresh copy of the scene (the trial's own plan and motions:
    `semgrasp.sim.grasp_trials.Rehearsal`), or None where there is no scene to copy;
    `rehearsals`: how many labels of one object the oracle may rehearse (the trial's
    `GraspSettings.rehearsals`)."""

    observation: Observation
    rehearse: Callable[[np.ndarray], str] | None = None
    rehearsals: int = REHEARSALS  # labels of one object the oracle may rehearse


def oracle_labels(
    observation: Observation, spec: ParallelGripperSpec = DEFAULT_GRIPPER
) -> list[tuple[float, np.ndarray]]:
    """Per object of `observation`: (the highest grasp centre of its labels, metres, or
    −inf without labels; its labels (M, 5), pixels) from
    `semgrasp.sim.grasp_labels.view_grasps` with the true camera pose, the labels ordered
    nearest the object's frame origin first (its middle, for a balanced lift)."""
    from semgrasp.sim.clutter_scene import RenderedView
    from semgrasp.sim.grasp_labels import label_order, view_grasps

    view = RenderedView(
        observation.rgb,
        observation.depth,
        observation.segmentation,
        observation.K,
        observation.true_camera_pose,
    )
    poses = observation.object_poses
    labels, trials = view_grasps(list(observation.objects), poses, view, spec, with_trials=True)
    ranked = []
    for index, (rows, object_trials) in enumerate(zip(labels, trials, strict=True)):
        top = max((trial.centre[2] for trial in object_trials), default=-np.inf)
        ranked.append((float(top), rows[label_order(rows, object_trials, poses[index])]))
    return ranked


def observation_truth(
    observation: Observation,
    target_class: str,
    rehearse: Callable[[np.ndarray], str] | None = None,
    rehearsals: int = REHEARSALS,
) -> GroundTruth:
    """The `GroundTruth` of a trial: the pixels of every object of `target_class` in the
    simulator's segmentation, the box of the largest of them, the support surface (label 0),
    and the `TrialTruth` of `observation` and `rehearse`."""
    targets = [i + 1 for i, o in enumerate(observation.objects) if o.class_name == target_class]
    mask = np.isin(observation.segmentation, targets)
    return GroundTruth(
        mask=mask if mask.any() else None,
        box=mask_box(mask),
        background=observation.segmentation == 0,
        scene=TrialTruth(observation, rehearse, rehearsals),
    )


class OracleMethod:
    """Ground truth as a method: the target class's objects' true masks and the geometric
    grasp labels of `oracle_labels`. The objects are taken top first (the one reaching
    highest: the least likely to be pinned), each one's labels nearest its middle first; with
    the trial's rehearsal, the first label that succeeds in rehearsal (at most the trial's
    `TrialTruth.rehearsals` per object), else — or without a rehearsal — the first label."""

    def __init__(self, spec: ParallelGripperSpec = DEFAULT_GRIPPER) -> None:
        self.spec = spec

    def __call__(self, rgb, depth, target_class: str, truth: GroundTruth):
        from semgrasp.pipelines.task_grasp import GraspResult

        start = time.perf_counter()
        observation, rehearse = truth.scene.observation, truth.scene.rehearse
        objects = observation.objects
        targets = [i for i, o in enumerate(objects) if o.class_name == target_class]
        mask = np.isin(observation.segmentation, np.array(targets) + 1)
        ranked = oracle_labels(observation, self.spec)
        order = sorted((i for i in targets if len(ranked[i][1])), key=lambda i: -ranked[i][0])
        best = ranked[order[0]][1][0] if order else None
        if rehearse is not None:
            limit = truth.scene.rehearsals
            tried = (row for i in order for row in ranked[i][1][:limit])
            best = next((row for row in tried if rehearse(row) == "success"), best)
        times = {"total": time.perf_counter() - start}
        if best is None:
            reason = "target not seen" if not mask.any() else "no collision-free label"
            return GraspResult(None, 0.0, mask, times, reason=reason)
        return GraspResult(np.asarray(best, dtype=np.float64), 1.0, mask, times)


register_method(
    MethodSpec(
        "oracle",
        "ground-truth mask + geometric labels (top object, the grasp nearest its middle that "
        "succeeds in rehearsal)",
        lambda options, models: OracleMethod(),
    )
)
