"""Task-oriented grasp trials: observe → method → best grasp → 3-D → approach, close, lift, hold.

One trial (`grasp_trial`), after the main paper's section IV-E and Fig. 15:

1. Scene: `GraspSettings.objects` objects of random classes dropped in the preset's layout
   and settled (``dense``: the synthetic pile of `clutter_scene.initial_poses`; ``stacked``:
   the same drop over a disc a third as wide, so objects land on one another; ``discrete``:
   apart). The eye-in-hand camera starts `camera_height` metres above the table centre
   (placed there through the robot's hand-eye *estimate*).
2. Target: one object seen by the camera (at least `min_target_pixels` pixels) is drawn at
   random; its class name is the task. Under ``GraspSettings.targets = "executable"`` (the
   default) only an object that can be grasped from this view is kept: one of its first
   `rehearsals` geometric labels (`semgrasp.sim.grasp_methods.oracle_labels`) must succeed
   in rehearsal (`Rehearsal`: the label turned into a plan and executed, as in steps 4–6,
   in a fresh copy of the scene); otherwise the next seen object is drawn, and the record
   counts the draws rejected (``rejected_targets``). ``"seen"``: any seen object (v1).
   The draw's rehearsals go with the scene (`TrialScene.rehearsed`): the trial takes them as
   rehearsed (the oracle's grasp is usually the draw's first success) unless it is nudged or
   executes grasps otherwise (`SceneSet.execution`).
3. The method `(rgb, depth, target_class, observation) → result` (registered by name in
   `semgrasp.sim.grasp_methods`) returns a pixel grasp ``(cx, cy, theta, opening, jaw)`` or None.
4. Pixel to 3-D (`plan_grasp`): the depth at the grasp centre (median of the valid depths in
   a 5×5 window), the intrinsics, and equation 15: p_tool = T_tool^cam · p_cam with the
   *estimated* hand-eye transform, then p_world = T_world_tool · p_tool with the tool pose the
   robot reads. The closing direction goes the same way; the predicted width becomes metres
   at that depth, and the gripper opens before descending by `GraspSettings.opening`:
   ``predicted`` (exactly that width), ``margin`` (that width + `opening_margin`, the default:
   real grippers open wider than the object before they descend, and the labels already
   carry 1 cm of clearance per side, so a few pixels of under-estimate would otherwise be a
   collision) or ``full`` (the gripper's whole stroke). The same for every method, the oracle
   included. The tool goes `grasp_depth` below the seen surface (at most half
   way down to the table, fingertips at least `table_margin` above it).
5. Execution with the robot interface: open to the opening, move over the grasp at the
   start height, turn to the grasp yaw, descend to `approach_height` above the grasp, approach,
   close, lift `lift` metres, hold `hold_time` seconds.
6. Outcome: ``success`` when exactly one object rose more than `lift_threshold`, it is of
   the target class, and it touches both fingers at the end. Failures, checked in this
   order: ``no_grasp`` (the method found none), ``unreachable`` (no valid depth at the grasp,
   or the point is off the table), ``wrong_object`` (something other than one object of the
   target class was lifted), ``collision`` (by the end of the approach, before closing, the
   hand stopped more than 1 cm short of its goal or pushed an object more than 1 cm),
   ``slipped`` (something was held between the fingers after closing or rose with the lift,
   but nothing stayed up to the end of the hold), ``missed`` (the fingers closed on
   nothing).

Lengths in metres, times in seconds, angles in radians; pixels as in docs/conventions.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.core.parallel import LOCAL, Backend
from semgrasp.pipelines.methods import METHODS, Method, ModelCache, build_method, zoo_options
from semgrasp.sim.clutter_scene import TABLE_HALF_SIZE
from semgrasp.sim.grasp_methods import REHEARSALS, observation_truth, oracle_labels
from semgrasp.sim.gripper import DEFAULT_GRIPPER, ParallelGripperSpec
from semgrasp.sim.robot import Observation, home_pose, tool_pose
from semgrasp.sim.trial_scenes import TrialScene

OPENINGS = ("predicted", "margin", "full")
TARGET_RULES = ("executable", "seen")
FAILURES = ("no_grasp", "unreachable", "wrong_object", "collision", "slipped", "missed")
# the scene layouts of `clutter_scene.LAYOUTS`; discrete objects kept within the camera's view
LAYOUT_OPTIONS = {"dense": {}, "stacked": {}, "discrete": {"area_half_size": 0.14}}
# the presets of `semgrasp synth` too: a layout, or ``demo`` (even trials dense, odd discrete)
PRESETS = (*LAYOUT_OPTIONS, "demo")


def trial_layout(preset: str, index: int) -> tuple[str, dict[str, float]]:
    """(layout, its options) of trial `index` under `preset`."""
    layout = ("dense", "discrete")[index % 2] if preset == "demo" else preset
    return layout, LAYOUT_OPTIONS[layout]


@dataclass(frozen=True)
class GraspSettings:
    """How grasp trials are run (metres, seconds, pixels); see the module docstring."""

    preset: str = "dense"
    objects: int = 10
    size: tuple[int, int] = (160, 120)  # clutter-v1's image size, so the zoo sees its own view
    opening: str = "margin"
    opening_margin: float = 0.02
    fovy_deg: float = 50.0
    camera_height: float = 0.45
    camera_jitter: float = 0.02
    min_target_pixels: int = 80
    grasp_depth: float = 0.03
    approach_height: float = 0.10
    approach_time: float = 0.6
    close_time: float = 0.5
    lift: float = 0.15
    lift_time: float = 1.0
    hold_time: float = 2.0
    lift_threshold: float = 0.075
    table_margin: float = 0.002
    collision_tolerance: float = 0.01
    targets: str = "executable"  # `TARGET_RULES`: an object with a grasp that executes, or "seen"
    rehearsals: int = REHEARSALS  # labels per object tried in rehearsal (target draw, oracle)
    shader: str = "forward"  # the camera shader pack (`semgrasp.sim.clutter_scene.SHADERS`)
    perturbation: float = 0.0  # > 0: settled poses nudged by this much (m, rad), a sensitivity test


@dataclass(frozen=True)
class GraspPlan:
    """A pixel grasp turned into a tool motion: the TCP `position` (world), `yaw` of the
    closing direction about world z, the pad `opening`, and the seen `surface` point."""

    position: np.ndarray
    yaw: float
    opening: float
    surface: np.ndarray


# -- pixel grasp → tool motion ---------------------------------------------------------------


def plan_grasp(
    grasp: np.ndarray,
    observation: Observation,
    settings: GraspSettings = GraspSettings(),
    spec: ParallelGripperSpec = DEFAULT_GRIPPER,
) -> GraspPlan | None:
    """The tool motion for pixel `grasp` (cx, cy, theta, opening, jaw) seen in
    `observation`, through its depth, intrinsics and hand-eye estimate (equation 15);
    None when the depth at the grasp is invalid or the point is off the table."""
    cx, cy, theta, opening_px = (float(v) for v in np.asarray(grasp)[:4])
    depth = observation.depth
    height, width = depth.shape
    col, row = int(round(cx)), int(round(cy))
    if not (0 <= col < width and 0 <= row < height):
        return None
    window = depth[max(row - 2, 0) : row + 3, max(col - 2, 0) : col + 3]
    valid = window[np.isfinite(window) & (window > 0)]
    if valid.size == 0:
        return None
    z = float(np.median(valid))
    K = observation.K
    p_cam = np.array([(cx - K[0, 2]) / K[0, 0] * z, (cy - K[1, 2]) / K[1, 1] * z, z])
    # Equation 15: the point in the tool frame is T_tool^cam · p_cam (estimated transform);
    # the robot's reading of its tool pose then places it in the world (base) frame.
    x_tool_cam, tool = observation.hand_eye, observation.tool_pose
    p_tool = x_tool_cam[:3, :3] @ p_cam + x_tool_cam[:3, 3]
    surface = tool[:3, :3] @ p_tool + tool[:3, 3]
    # Closing direction: image (cos θ, −sin θ) (θ counter-clockwise on screen, y down).
    closing_cam = np.array([math.cos(theta), -math.sin(theta), 0.0])
    closing = tool[:3, :3] @ (x_tool_cam[:3, :3] @ closing_cam)
    yaw = math.atan2(closing[1], closing[0])
    half = np.array(TABLE_HALF_SIZE)
    if np.any(np.abs(surface[:2]) > half) or surface[2] < -0.005:
        return None
    opening = opening_px * z / float(K[0, 0])
    if settings.opening == "margin":
        opening += settings.opening_margin
    elif settings.opening == "full":
        opening = spec.max_opening
    elif settings.opening != "predicted":
        raise ValueError(f"opening must be one of {', '.join(OPENINGS)}, not {settings.opening!r}")
    opening = min(opening, spec.max_opening)
    height_above = max(float(surface[2]), 0.0)
    tcp_z = surface[2] - min(settings.grasp_depth, height_above / 2)
    tcp_z = max(tcp_z, spec.tip_depth + settings.table_margin)
    return GraspPlan(np.array([surface[0], surface[1], tcp_z]), yaw, opening, surface)


def judge_outcome(
    lifted: list[int],
    classes: list[str],
    held_at_end: list[int],
    target_class: str,
    *,
    held_after_close: list[int],
    rose_with_lift: bool,
    blocked: bool,
) -> str:
    """Step 6 of the module docstring: the outcome of an executed grasp from the objects
    `lifted` at the end of the hold (their `classes`), those between the fingers then
    (`held_at_end`) and after closing (`held_after_close`), whether anything rose with the
    lift, and whether the approach was `blocked` (the hand stopped short or pushed an object
    more than the collision tolerance)."""
    if len(lifted) == 1 and classes[0] == target_class and lifted[0] in held_at_end:
        return "success"
    if lifted and (len(lifted) > 1 or classes[0] != target_class):
        return "wrong_object"
    if blocked:
        return "collision"
    if held_after_close or rose_with_lift or lifted:
        return "slipped"
    return "missed"


def execute_plan(robot, plan: GraspPlan, target_class: str, settings: GraspSettings) -> dict:
    """Run `plan` with `robot` (an `EyeInHandRobot` with a loaded scene) and judge it; returns
    ``outcome`` (``success`` or a failure of the module docstring) and what it rests on."""
    start_poses = robot.object_poses()
    start_height = float(robot.tool_pose[2, 3])
    x, y, z = (float(v) for v in plan.position)
    robot.open(plan.opening)
    robot.move_to(tool_pose([x, y, start_height], plan.yaw))
    robot.move_to(tool_pose([x, y, z + settings.approach_height], plan.yaw))
    goal = tool_pose([x, y, z], plan.yaw)
    robot.move_to(goal, settings.approach_time)
    shortfall = float(np.linalg.norm(robot.tool_pose[:3, 3] - goal[:3, 3]))
    pushed = float(
        np.max(np.linalg.norm(robot.object_poses()[:, :3, 3] - start_poses[:, :3, 3], axis=1))
    )
    robot.close(settings.close_time)
    held = robot.held()
    robot.move_to(tool_pose([x, y, z + settings.lift], plan.yaw), settings.lift_time)
    rose_with_lift = robot.object_poses()[:, 2, 3] - start_poses[:, 2, 3]
    robot.wait(settings.hold_time)
    rise = robot.object_poses()[:, 2, 3] - start_poses[:, 2, 3]
    lifted = [int(i) for i in np.flatnonzero(rise > settings.lift_threshold)]
    classes = [robot.objects[i].class_name for i in lifted]
    outcome = judge_outcome(
        lifted,
        classes,
        robot.held(),
        target_class,
        held_after_close=held,
        rose_with_lift=bool(np.any(rose_with_lift > settings.lift_threshold)),
        blocked=max(shortfall, pushed) > settings.collision_tolerance,
    )
    return {
        "outcome": outcome,
        "lifted": lifted,
        "lifted_classes": classes,
        "held_after_close": held,
        "approach_shortfall_m": shortfall,
        "pushed_before_close_m": pushed,
        "max_rise_m": float(rise.max()) if rise.size else 0.0,
    }


class Rehearsal:
    """Pixel grasps of a trial's first view executed before the trial, each in a fresh copy
    of its scene (`EyeInHandRobot.blind_copy`: the objects at their settled `poses`, the tool
    at `home`), by the trial's own `plan_grasp` and `execute_plan`: the outcome the trial
    would have with that grasp (PhysX repeats a fresh scene exactly on one machine).
    ``rehearsal(grasp, target_class)`` returns the outcome; outcomes are remembered, so one
    rehearsal never executes a grasp twice; `executed` counts those run here (a grasp with no
    plan is not). `known` (`known()` of an earlier rehearsal of the same state with the same
    execution settings — the target draw's, stored with the scene) are taken as rehearsed:
    the trial does not execute them again."""

    def __init__(
        self, robot, poses: np.ndarray, home: np.ndarray, observation, settings, known=()
    ) -> None:
        self.robot, self.poses, self.home = robot, poses, home
        self.observation, self.settings = observation, settings
        self.outcomes: dict[tuple[bytes, str], str] = {}
        self.grasps: dict[tuple[bytes, str], tuple[float, ...]] = {}
        for grasp, target_class, outcome in known:
            key = self._key(grasp, target_class)
            self.outcomes[key], self.grasps[key] = outcome, tuple(grasp)
        self.executed = 0

    @staticmethod
    def _key(grasp, target_class: str) -> tuple[bytes, str]:
        return np.asarray(grasp, np.float64).tobytes(), target_class

    def outcome(self, grasp: np.ndarray, target_class: str) -> str | None:
        """The outcome of `grasp` if it was rehearsed, else None."""
        return self.outcomes.get(self._key(grasp, target_class))

    def known(self) -> tuple[tuple[tuple[float, ...], str, str], ...]:
        """Every rehearsed (grasp (5 floats, pixels and radians), target class, outcome)."""
        return tuple((self.grasps[k], k[1], self.outcomes[k]) for k in self.outcomes)

    def __call__(self, grasp: np.ndarray, target_class: str) -> str:
        key = self._key(grasp, target_class)
        if key not in self.outcomes:
            plan = plan_grasp(grasp, self.observation, self.settings, self.robot.spec)
            if plan is None:
                self.outcomes[key] = "unreachable"
            else:
                copy = self.robot.blind_copy()
                copy.load_physics(self.robot.objects, self.poses, self.home)
                self.outcomes[key] = execute_plan(copy, plan, target_class, self.settings)[
                    "outcome"
                ]
                self.executed += 1
            self.grasps[key] = tuple(float(v) for v in np.asarray(grasp, np.float64))
        return self.outcomes[key]


def draw_target(
    seen: list[int], objects, settings: GraspSettings, rng, rehearsal: Rehearsal
) -> tuple[int | None, int]:
    """The target object drawn among `seen` by `settings.targets` (module docstring, step
    2), or None when no seen object qualifies; and the number of draws rejected."""
    if settings.targets not in TARGET_RULES:
        raise ValueError(f"targets must be one of {', '.join(TARGET_RULES)}")
    if not seen:
        return None, 0
    if settings.targets == "seen":
        return int(rng.choice(seen)), 0
    ranked = oracle_labels(rehearsal.observation, rehearsal.robot.spec)
    for rejected, index in enumerate(int(i) for i in rng.permutation(seen)):
        name = objects[index].class_name
        rows = ranked[index][1][: settings.rehearsals]
        if any(rehearsal(row, name) == "success" for row in rows):
            return index, rejected
    return None, len(seen)


# -- one trial -------------------------------------------------------------------------------


def draw_trial(rgb: np.ndarray, grasp: np.ndarray | None, outcome: str, target: str):
    """The trial's view with its grasp (green on success, red otherwise) and a caption."""
    import cv2

    from semgrasp.grasps.geometry import to_corners
    from semgrasp.sim.trial_runner import draw_caption

    canvas = np.ascontiguousarray(rgb.copy())
    colour = (40, 200, 60) if outcome == "success" else (230, 40, 40)
    if grasp is not None:
        corners = np.round(to_corners(np.asarray(grasp, float).reshape(1, 5))[0]).astype(np.int32)
        cv2.polylines(canvas, [corners], True, colour, 2, cv2.LINE_AA)
        for a, b in ((1, 2), (3, 0)):
            cv2.line(canvas, tuple(map(int, corners[a])), tuple(map(int, corners[b])), colour, 3)
    draw_caption(canvas, f"{target}: {outcome}", colour)
    return canvas


def seen_objects(observation: Observation, min_pixels: int) -> list[int]:
    """Indices of the objects with at least `min_pixels` pixels in `observation`."""
    ids, counts = np.unique(observation.segmentation, return_counts=True)
    return [int(i) - 1 for i, c in zip(ids, counts, strict=True) if i > 0 and c >= min_pixels]


def draw_grasp_scene(
    index: int, seed: int, settings: GraspSettings, robot, catalogue
) -> TrialScene:
    """Steps 1–2 of trial `index` of a run seeded `seed` (module docstring): the settled
    scene, the tool's start pose, the look and the target, as a `TrialScene`. Leaves `robot`
    loaded with the scene."""
    from semgrasp.sim.clutter_scene import scene_objects, settled_scene

    rng = np.random.default_rng([seed, index])
    layout, options = trial_layout(settings.preset, index)
    objects, poses = settled_scene(
        scene_objects(catalogue, settings.objects, rng), layout, rng, **options
    )
    jitter = rng.uniform(-settings.camera_jitter, settings.camera_jitter, 2)
    home = home_pose(jitter, settings.camera_height, robot.hand_eye, rng.uniform(-math.pi, math.pi))
    look = rng.bit_generator.state
    robot.load_scene(objects, poses, home, rng)
    observation = robot.observe()
    rehearsal = Rehearsal(robot, poses, home, observation, settings)
    seen = seen_objects(observation, settings.min_target_pixels)
    target_object, rejected = draw_target(seen, objects, settings, rng, rehearsal)
    known = rehearsal.known()
    return TrialScene(index, tuple(objects), poses, home, look, target_object, rejected, known)


def grasp_trial(
    index: int,
    seed: int,
    settings: GraspSettings,
    method: Method,
    robot,
    catalogue,
    *,
    keep_image: bool = False,
    scene: TrialScene | None = None,
) -> dict[str, Any]:
    """Run trial `index` of a run seeded `seed` (module docstring) — from the stored `scene`
    when given (`semgrasp.sim.trial_scenes`), else from the scene `draw_grasp_scene` draws;
    returns its result as a JSON-ready dict (with ``"figure"``, the drawn view, when
    `keep_image`)."""
    from semgrasp.sim.clutter_scene import perturb_poses

    start = time.perf_counter()
    if scene is None:
        scene = draw_grasp_scene(index, seed, settings, robot, catalogue)
    objects, poses, home = list(scene.objects), scene.poses, scene.home
    if settings.perturbation > 0:  # drawn apart: the scene's own draws stay as without it
        poses = perturb_poses(poses, settings.perturbation, np.random.default_rng([seed, index, 1]))
    robot.load_scene(objects, poses, home, scene.look_rng())
    observation = robot.observe()
    result: dict[str, Any] = {
        "index": index,
        "objects": len(objects),
        "rejected_targets": scene.rejected_targets,
    }
    target_object = scene.target_object
    if target_object is None:
        result.update(outcome="no_target", success=False, trial_s=time.perf_counter() - start)
        return result
    # the draw's rehearsals hold for the stored state, not for a nudged one
    known = scene.rehearsed if settings.perturbation == 0 else ()
    rehearsal = Rehearsal(robot, poses, home, observation, settings, known)
    target = objects[target_object].class_name
    detect_start = time.perf_counter()
    truth = observation_truth(
        observation, target, lambda grasp: rehearsal(grasp, target), settings.rehearsals
    )
    prediction = method(observation.rgb, observation.depth, target, truth)
    detection_s = time.perf_counter() - detect_start
    grasp = None if prediction.grasp is None else np.asarray(prediction.grasp, float)
    result.update(
        rehearsals_executed=rehearsal.executed,
        target_class=target,
        target_object=target_object,
        detection_s=detection_s,
        method_times=dict(getattr(prediction, "times", {}) or {}),
        grasp_px=None if grasp is None else grasp.tolist(),
        quality=float(getattr(prediction, "quality", 0.0) or 0.0),
    )
    if grasp is None:
        result.update(outcome="no_grasp", reason=getattr(prediction, "reason", None))
    else:
        plan = plan_grasp(grasp, observation, settings, robot.spec)
        if plan is None:
            result.update(outcome="unreachable")
        else:
            result.update(
                plan={
                    "position": plan.position.tolist(),
                    "yaw": plan.yaw,
                    "opening": plan.opening,
                    "surface": plan.surface.tolist(),
                }
            )
            result.update(execute_plan(robot, plan, target, settings))
            # the rehearsal's outcome of this grasp, where it had one (the oracle's): the two
            # differ only where PhysX does not repeat a fresh scene exactly
            result["rehearsed_outcome"] = rehearsal.outcome(grasp, target)
    result["success"] = result["outcome"] == "success"
    result["physics_steps"] = robot.steps
    result["trial_s"] = time.perf_counter() - start
    if keep_image:
        result["figure"] = draw_trial(observation.rgb, grasp, result["outcome"], target)
    return result


def summarise(trials: list[dict[str, Any]]) -> dict[str, Any]:
    """The numbers of a run from its trial results: success rate with its 95 % Wilson
    interval, failure counts, detection and trial times (seconds)."""
    from semgrasp.sim.trial_runner import rate_summary, value_stats

    scored = [t for t in trials if t["outcome"] != "no_target"]
    successes = sum(t["success"] for t in scored)
    failures = {name: sum(t["outcome"] == name for t in scored) for name in FAILURES}
    detection = [t["detection_s"] for t in scored if "detection_s" in t]
    trial_times = [t["trial_s"] for t in trials]
    return {
        **rate_summary(successes, len(scored)),
        "failures": failures,
        "no_target": len(trials) - len(scored),
        "detection_s": value_stats(detection),
        "trial_s": value_stats(trial_times),
    }


# -- a run -----------------------------------------------------------------------------------


def scene_models(method_options: dict[str, Any], catalogue: str | None) -> ModelCache:
    """A `ModelCache` that pairs every model with the classes the scenes are rendered with
    (the catalogue's, `semgrasp.datasets.catalogue.Catalogue.label_names`) by name."""
    from semgrasp.datasets.catalogue import load_catalogue

    shipped = "the scenes' catalogue" + (f" {catalogue}" if catalogue else " (the shipped one)")
    return ModelCache(
        method_options.get("device", "cpu"),
        classes=load_catalogue(catalogue).label_names,
        classes_from=shipped,
    )


def _grasp_worker(index: int) -> dict[str, Any]:
    """One trial in a worker process: the method, robot and catalogue are made on first use."""
    from semgrasp.core.parallel import worker_state
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.sim.trial_runner import settings_robot

    state = worker_state()
    settings: GraspSettings = state["settings"]
    if "method" not in state:
        state["method"] = build_method(state["method_name"], state["method_options"])
        state["catalogue"] = load_catalogue(state["catalogue_path"])
    robot = settings_robot(settings, state["hand_eye"])
    return grasp_trial(
        index,
        state["seed"],
        settings,
        state["method"],
        robot,
        state["catalogue"],
        keep_image=index in state["figure_trials"],
        scene=state["scenes"].get(index),
    )


def figure_grid(images: list[np.ndarray], columns: int = 3) -> np.ndarray:
    """Images of one size tiled `columns` wide (white where the grid is not full)."""
    height, width = images[0].shape[:2]
    rows = math.ceil(len(images) / columns)
    grid = np.full((rows * height, columns * width, 3), 255, np.uint8)
    for k, image in enumerate(images):
        r, c = divmod(k, columns)
        grid[r * height : (r + 1) * height, c * width : (c + 1) * width] = image
    return grid


def run_grasp_trials(
    method: str = "oracle",
    *,
    settings: GraspSettings = GraspSettings(),
    trials: int = 100,
    seed: int = 0,
    workers: int = 1,
    backend: Backend = LOCAL,
    shard: tuple[int, int] = (0, 1),
    method_options: dict[str, Any] | None = None,
    calibration_views: int = 15,
    calibration_noise_px: float = 0.2,
    calibration_method: str = "tsai",
    catalogue: str | None = None,
    figure_trials: int = 6,
    progress=None,
    scene_set=None,
    scenes_from: dict[str, str] | None = None,
) -> tuple[dict[str, Any], np.ndarray | None]:
    """Run the trials of `shard` out of `trials`; returns (record fields, Fig. 15-style
    figure of the first `figure_trials` trials of the shard, or None).

    With `scene_set` (a `semgrasp.sim.trial_scenes.SceneSet`), the trials start from its
    stored scenes: its scene settings, seed and hand-eye estimate replace those given (no
    calibration is run), `trials` counts its first scenes, and `scenes_from` (the file and
    its sha256) goes in the record."""
    from semgrasp.sim.trial_runner import run_trials, trial_record, trial_start

    if method not in METHODS:
        build_method(method)  # raises the error that names the known methods
    method_options = dict(method_options or {})
    method_options.update(zoo_options(METHODS[method], method_options))  # named in the record
    # fail early, before workers start, on bad options and on models of other classes
    build_method(method, method_options, scene_models(method_options, catalogue))
    settings, seed, hand_eye, calibration, stored, indices = trial_start(
        settings,
        seed,
        trials,
        shard,
        scene_set,
        scenes_from,
        catalogue,
        (calibration_views, calibration_noise_px, calibration_method),
    )
    state = {
        "settings": settings,
        "seed": seed,
        "method_name": method,
        "method_options": dict(method_options or {}),
        "catalogue_path": catalogue,
        "hand_eye": hand_eye.tolist(),
        "figure_trials": set(indices[:figure_trials]),
        "scenes": stored,
    }
    start = time.perf_counter()
    results = run_trials(
        _grasp_worker, indices, workers=workers, state=state, progress=progress, backend=backend
    )
    wall = time.perf_counter() - start
    images = [r.pop("figure") for r in results if "figure" in r]
    head = {
        "method": method,
        "method_options": {k: str(v) for k, v in (method_options or {}).items()},
        "scenes": scenes_from,
    }
    record = trial_record(
        head,
        results,
        summarise(results),
        seed=seed,
        trials=trials,
        shard=shard,
        workers=workers,
        settings=settings,
        calibration=calibration,
        wall=wall,
    )
    return record, (figure_grid(images) if images else None)
