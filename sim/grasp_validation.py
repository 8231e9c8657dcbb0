"""Execute grasp labels in physics: does the parallel-jaw gripper lift the object?

One trial (`execute_grasp`) builds a fresh physics-only SAPIEN scene — the table (ground plane
z = 0, the materials of `clutter_scene.settle`) and every object of the scene at its settled
pose — so a trial depends on its inputs only (PhysX results depend on a scene's history, see
`clutter_scene`), and trials can run in any order or process. The gripper
(`semgrasp.sim.gripper`) then:

1. starts `back_off` metres back along the approach, its pads opened to the grasp's opening;
2. moves in along the approach to the grasp point in `approach_time` seconds, and waits
   `settle_time` — stopping short where the fingertips would go below `table_margin` above
   the table, as a real controller would;
3. closes both fingers together (force-limited) for `close_time`;
4. lifts `lift` metres straight up (world +z) in `lift_time`, then holds for `hold_time`.

Success: the target object rose by more than `lift_threshold`, touches both fingers at the
end of the hold, and no other object rose by more than `lift_threshold` (nothing was lifted
with it). Distances in metres, times in seconds; the timestep is `clutter_scene.TIMESTEP`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from semgrasp.datasets.catalogue import SampledObject
from semgrasp.sim.clutter_scene import physics_scene
from semgrasp.sim.grasp_labels import GraspTrial
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripper, ParallelGripperSpec, hand_frame


@dataclass(frozen=True)
class TrialSettings:
    """How a trial is run (metres, seconds); see the module docstring."""

    back_off: float = 0.10
    approach_time: float = 0.4
    settle_time: float = 0.1
    close_time: float = 0.3
    lift: float = 0.10
    lift_time: float = 0.4
    hold_time: float = 0.3
    lift_threshold: float = 0.05
    table_margin: float = 0.002


@dataclass(frozen=True)
class TrialResult:
    """The outcome of one trial: `success` by the rule of the module docstring; `rise`: how
    far the target's centre rose (metres); `touches`: whether it touches the (left, right)
    finger at the end; `others_lifted`: indices of other objects that rose past the
    threshold; `opening`: the pad separation at the end (metres); `steps`: physics steps."""

    success: bool
    rise: float
    touches: tuple[bool, bool]
    others_lifted: tuple[int, ...]
    opening: float
    steps: int


def _reach(centre: np.ndarray, rotation: np.ndarray, opening: float, spec, margin: float):
    """How far along the approach (≤ 0: back) the TCP must stay from `centre` so that no
    fingertip corner goes below `margin` above the table."""
    corners = np.array(
        [
            [sx * (opening / 2 + spec.finger_thickness), sy * spec.finger_width / 2, spec.tip_depth]
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
    )
    lowest = float(np.min(centre[2] + corners @ rotation.T[:, 2]))
    approach_down = -float(rotation[2, 2])  # how much one metre along the approach descends
    if lowest >= margin or approach_down <= 1e-6:
        return 0.0
    return -(margin - lowest) / approach_down


def execute_grasp(
    objects: list[SampledObject],
    poses: np.ndarray,
    trial: GraspTrial,
    spec: ParallelGripperSpec = DEFAULT_GRIPPER,
    settings: TrialSettings = TrialSettings(),
) -> TrialResult:
    """Run `trial` on `objects` at `poses` (T_world_object, (N, 4, 4)); see the module
    docstring. Deterministic: the same inputs give the same result."""
    scene, entities = physics_scene(objects, poses)
    gripper = ParallelGripper(scene, spec)
    approach = np.asarray(trial.approach, dtype=np.float64)
    rotation = hand_frame(approach, trial.closing)
    approach = rotation[:, 2]
    centre = np.asarray(trial.centre, dtype=np.float64)
    opening = min(trial.opening, spec.max_opening)
    centre = centre + _reach(centre, rotation, opening, spec, settings.table_margin) * approach

    def at(point: np.ndarray) -> np.ndarray:
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rotation, point
        return pose

    gripper.reset(at(centre - settings.back_off * approach), opening)
    steps = gripper.move_to(at(centre), settings.approach_time)
    steps += gripper.wait(settings.settle_time)
    gripper.close()
    steps += gripper.wait(settings.close_time)
    steps += gripper.move_to(at(centre + np.array([0.0, 0.0, settings.lift])), settings.lift_time)
    steps += gripper.wait(settings.hold_time)
    heights = np.array([entity.pose.p[2] for entity in entities]) - poses[:, 2, 3]
    target = entities[trial.object_index]
    left, right = gripper.touching()
    touches = (target in left, target in right)
    rise = float(heights[trial.object_index])
    others = tuple(
        int(i) for i in np.flatnonzero(heights > settings.lift_threshold) if i != trial.object_index
    )
    success = rise > settings.lift_threshold and all(touches) and not others
    return TrialResult(success, rise, touches, others, gripper.opening, steps)


def validate_labels(
    objects: list[SampledObject],
    poses: np.ndarray,
    labels: list[np.ndarray],
    trials: list[list[GraspTrial]],
    spec: ParallelGripperSpec = DEFAULT_GRIPPER,
    settings: TrialSettings = TrialSettings(),
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Execute every label of `view_grasps(..., with_trials=True)`; returns, per object, the
    labels whose trial succeeded and those whose trial failed (each (M, 5), pixels)."""
    kept, failed = [], []
    for rows, object_trials in zip(labels, trials, strict=True):
        success = np.array(
            [execute_grasp(objects, poses, t, spec, settings).success for t in object_trials],
            dtype=bool,
        )
        kept.append(rows[success] if len(rows) else rows)
        failed.append(rows[~success] if len(rows) else rows)
    return kept, failed
