"""Viewpoint-adjustment trials: the strategy of `semgrasp.sim.viewpoint` driving the robot.

One trial (`viewpoint_trial`), after the main paper's section IV-C and Fig. 8:

1. Scene: 4–7 objects (`ViewpointSettings.objects`) of random classes dropped over a disc
   of `spawn_radius` (the ``dense`` layout of `clutter_scene.initial_poses`) and settled:
   they spread into a loose group (the ``discrete`` layout places fewer than half of them
   apart on a square that fits one view, so it is not used). The camera's turn about the
   vertical is drawn once and kept. Assumption 1 of the paper (the objects fit in the field
   of view), and more: that a view the trial counts as a success exists (`_goal_view`: from
   above the objects' centre, full centring moves on the true semantics reach a view with
   every object whole and the optimal pixel point centred). A scene without one is drawn
   again (up to 10 times; ``scene_draws`` in the record, ``goal_view`` False when the last
   draw had none either): when the optimal point is off the group's middle, centring on it
   can push an outlying object out, and no strategy could succeed.
2. Start: the camera at `camera_height`, displaced `start_offset` metres in a random
   direction, redrawn until the view cuts some objects and shows others whole (assumption 2:
   at least one object fully in view — seen and off the border — and at least one not).
3. Loop (at most `max_steps` moves): observe → semantic image (the simulator's ground truth,
   or a segmentation model's prediction) → `plan_move` under `ViewpointSettings.rule`
   (``bounded`` by default: a centring move stops short of pushing any object in view onto
   the border, `semgrasp.sim.viewpoint.bounded_centring`; ``paper``: the paper's rule,
   whose centring and border moves can alternate for ever). A ``border`` move goes `step`
   metres; a ``centring`` move goes the pixel distance to the optimal point (or to the
   bound) turned into metres at the median depth of the object pixels, at most `step`. The
   move is a displacement in the camera's image plane, turned into a tool motion through
   the hand-eye estimate (equation 15, `EyeInHandRobot.camera_motion`), kept at the start
   height.
4. Success: the strategy stopped (``final``) and, by the ground truth of the last view, every
   object is seen, none touches the border, and the optimal pixel point of the true
   semantic image is within the tolerance of the image centre.

Recorded per trial: success, steps (moves made), path length (metres the tool moved), time,
the phase of each decision, and — for the first trials — the first, a middle and the final
view with the move arrows drawn (red: border move, blue: centring move, green: final), as in
Fig. 8.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from semgrasp.core.class_match import ClassOrderNote
from semgrasp.core.parallel import LOCAL, Backend
from semgrasp.sim.robot import home_pose
from semgrasp.sim.trial_scenes import TrialScene
from semgrasp.sim.viewpoint import ViewpointMove, binarise, drop_small_regions, plan_move

ARROW_COLOURS = {"border": (230, 30, 30), "centring": (30, 90, 240), "final": (30, 180, 60)}


@dataclass(frozen=True)
class ViewpointSettings:
    """How viewpoint trials are run (metres, pixels, degrees); see the module docstring.
    `tolerance_px` None: 5 % of the image's shorter side."""

    objects: tuple[int, int] = (4, 7)
    spawn_radius: float = 0.05
    size: tuple[int, int] = (320, 240)
    fovy_deg: float = 50.0
    camera_height: float = 0.55
    start_offset: tuple[float, float] = (0.10, 0.22)
    step: float = 0.03
    max_steps: int = 25
    tolerance_px: float | None = None
    min_region_px: int = 0  # > 0: ignore segmented regions smaller than this (not the paper's)
    rule: str = "bounded"  # the centring rule (`semgrasp.sim.viewpoint.RULES`): or "paper"
    margin_px: float | None = None  # the bounded rule's border margin (None: 2 % of the side)
    shader: str = "forward"  # the camera shader pack (`semgrasp.sim.clutter_scene.SHADERS`)


def view_coverage(segmentation: np.ndarray, count: int) -> tuple[list[int], list[int]]:
    """(objects fully in view, objects not fully in view) of a ground-truth object map
    (0 = none, i + 1 = object i) of a scene of `count` objects: fully in view = seen and
    touching no border pixel."""
    coords = np.concatenate(
        [segmentation[0], segmentation[-1], segmentation[:, 0], segmentation[:, -1]]
    )
    on_border = {int(i) for i in np.unique(coords) if i > 0}
    seen = {int(i) for i in np.unique(segmentation) if i > 0}
    full = [i - 1 for i in sorted(seen - on_border)]
    partial = [i for i in range(count) if i not in full]
    return full, partial


def draw_move(rgb: np.ndarray, move: ViewpointMove, caption: str) -> np.ndarray:
    """The view with the decision drawn: an arrow from the image centre along the move
    (towards the target, at most half the shorter side long), the optimal point, a caption."""
    import cv2

    from semgrasp.sim.trial_runner import draw_caption

    canvas = np.ascontiguousarray(rgb.copy())
    colour = ARROW_COLOURS.get(move.phase, (120, 120, 120))
    centre = tuple(int(round(v)) for v in move.centre)
    if move.optimal is not None:
        point = tuple(int(round(v)) for v in move.optimal)
        cv2.drawMarker(canvas, point, (30, 180, 60), cv2.MARKER_CROSS, 12, 2)
    if move.direction is not None:
        length = min(move.distance, 0.5 * min(rgb.shape[:2]))
        tip = tuple(int(round(v)) for v in move.centre + move.direction * length)
        cv2.arrowedLine(canvas, centre, tip, colour, 2, cv2.LINE_AA, tipLength=0.2)
    else:
        cv2.circle(canvas, centre, 5, colour, 2, cv2.LINE_AA)
    draw_caption(canvas, caption, colour)
    return canvas


def _start_view(robot, objects, poses, settings, yaw, rng) -> tuple[np.ndarray, bool]:
    """The start tool pose (assumption 2) at `yaw` for objects already loaded; and whether
    one was found in the tries allowed."""
    centre = poses[:, :2, 3].mean(axis=0)
    pose = None
    for _ in range(30):
        angle = rng.uniform(-math.pi, math.pi)
        offset = rng.uniform(*settings.start_offset) * np.array([math.cos(angle), math.sin(angle)])
        pose = home_pose(centre + offset, settings.camera_height, robot.hand_eye, yaw)
        robot.teleport(pose)
        full, partial = view_coverage(robot.observe().segmentation, len(objects))
        if full and partial:
            return pose, True
    return pose, False


def _goal_view(robot, count: int, settings: ViewpointSettings, pose: np.ndarray):
    """A tool pose near `pose` whose view the trial would count as a success (every object
    seen whole, none on the border, the true optimal pixel point within the tolerance of the
    centre), found by up to 8 full centring moves on the true semantics with the camera
    teleported; None when there is none (the objects do not fit in a centred view: no
    strategy could succeed on the scene)."""
    for _ in range(8):
        robot.teleport(pose)
        observation = robot.observe()
        move = plan_move(observation.semantic, settings.tolerance_px)
        if move.phase == "final":
            full, _ = view_coverage(observation.segmentation, count)
            return pose if len(full) == count else None
        if move.phase != "centring":
            return None
        depths = observation.depth[binarise(observation.semantic) & (observation.depth > 0)]
        if not depths.size:
            return None
        metres = move.distance * float(np.median(depths)) / float(observation.K[0, 0])
        height = pose[2, 3]
        pose = robot.camera_motion(pose, np.array([*move.direction, 0.0]) * metres)
        pose[2, 3] = height
    return None


SCENE_DRAWS = 10  # scene draws a trial makes at most, looking for one with a goal view


def _draw_scene(robot, catalogue, settings: ViewpointSettings, yaw: float, rng):
    """Step 1 of the module docstring: (objects, poses, draws rejected for want of a goal
    view), drawing again (up to `SCENE_DRAWS` times) while a scene has none."""
    from semgrasp.sim.clutter_scene import scene_objects, settled_scene

    rejected = 0
    while rejected < SCENE_DRAWS:
        count = int(rng.integers(settings.objects[0], settings.objects[1] + 1))
        objects, poses = settled_scene(
            scene_objects(catalogue, count, rng),
            "dense",
            rng,
            spawn_radius=settings.spawn_radius,
        )
        above = home_pose(poses[:, :2, 3].mean(axis=0), settings.camera_height, robot.hand_eye, yaw)
        robot.load_scene(objects, poses, above, rng)
        if _goal_view(robot, len(objects), settings, above) is not None:
            break
        rejected += 1
    return objects, poses, rejected


def draw_viewpoint_scene(
    index: int, seed: int, settings: ViewpointSettings, robot, catalogue
) -> TrialScene:
    """Steps 1–2 of trial `index` of a run seeded `seed` (module docstring): the settled
    scene, the start pose and the look, as a `TrialScene` with no target whose
    `rejected_targets` counts the scene draws without a goal view (`SCENE_DRAWS`: none had
    one, the last is kept)."""
    rng = np.random.default_rng([seed, index])
    yaw = rng.uniform(-math.pi, math.pi)  # the camera's turn about the vertical, kept throughout
    objects, poses, rejected = _draw_scene(robot, catalogue, settings, yaw, rng)
    start_pose, _ = _start_view(robot, objects, poses, settings, yaw, rng)
    return TrialScene(
        index, tuple(objects), poses, start_pose, rng.bit_generator.state, None, rejected
    )


def viewpoint_trial(
    index: int,
    seed: int,
    settings: ViewpointSettings,
    robot,
    catalogue,
    segment=None,
    *,
    keep_images: bool = False,
    scene: TrialScene | None = None,
) -> dict[str, Any]:
    """Run trial `index` of a run seeded `seed` (module docstring) — from the stored `scene`
    when given (`semgrasp.sim.trial_scenes`), else from the one `draw_viewpoint_scene`
    draws. `segment(rgb)` → H×W label map replaces the ground-truth semantic image when
    given. Returns a JSON-ready dict (with ``"figure"``: first | middle | final view, when
    `keep_images`)."""
    start = time.perf_counter()
    if scene is None:
        scene = draw_viewpoint_scene(index, seed, settings, robot, catalogue)
    objects, poses = list(scene.objects), scene.poses
    robot.load_scene(objects, poses, scene.home, scene.look_rng())
    tolerance = settings.tolerance_px
    views: list[tuple[np.ndarray, ViewpointMove]] = []
    phases: list[str] = []
    path = 0.0
    observation = robot.observe()
    full, partial = view_coverage(observation.segmentation, len(objects))
    valid = bool(full and partial)  # assumption 2 held at the start
    goal = scene.rejected_targets < SCENE_DRAWS
    for step in range(settings.max_steps + 1):
        semantic = observation.semantic if segment is None else segment(observation.rgb)
        semantic = drop_small_regions(semantic, settings.min_region_px)
        move = plan_move(
            semantic,
            tolerance,
            rule=settings.rule,
            margin=settings.margin_px,
            depth=observation.depth,
        )
        phases.append(move.phase)
        views.append((observation.rgb, move))
        if move.direction is None or step == settings.max_steps:
            break
        if move.phase == "border":
            length = settings.step
        else:
            depths = observation.depth[binarise(semantic) & (observation.depth > 0)]
            depth = float(np.median(depths)) if depths.size else settings.camera_height
            length = min(settings.step, move.distance * depth / float(observation.K[0, 0]))
        displacement = np.array([*move.direction, 0.0]) * length
        before = observation.tool_pose
        target = robot.camera_motion(before, displacement)
        target[2, 3] = before[2, 3]
        robot.move_to(target)
        observation = robot.observe()
        path += float(np.linalg.norm(observation.tool_pose[:3, 3] - before[:3, 3]))
    moves = len(phases) - 1
    full, partial = view_coverage(observation.segmentation, len(objects))
    truth = plan_move(observation.semantic, tolerance)
    success = phases[-1] == "final" and not partial and truth.phase == "final"
    result: dict[str, Any] = {
        "index": index,
        "objects": len(objects),
        "start_valid": valid,
        "scene_draws": min(scene.rejected_targets + 1, SCENE_DRAWS),
        "goal_view": goal,  # False: none of the draws had one (no strategy could succeed)
        "success": bool(success),
        "steps": moves,
        "path_m": path,
        "phases": phases,
        "final_phase": phases[-1],
        "objects_not_fully_in_view": len(partial),
        "centre_offset_px": truth.distance if truth.optimal is not None else None,
        "trial_s": time.perf_counter() - start,
    }
    if keep_images:
        picks = [(0, "first"), (len(views) // 2, "middle"), (len(views) - 1, "final")]
        panels = [
            draw_move(views[k][0], views[k][1], f"{name} (step {k}): {views[k][1].phase}")
            for k, name in picks
        ]
        result["figure"] = np.concatenate(panels, axis=1)
    return result


def summarise(trials: list[dict[str, Any]]) -> dict[str, Any]:
    """Success rate (95 % Wilson interval), steps and path length of successful trials, and
    trial times (seconds)."""
    from semgrasp.sim.trial_runner import rate_summary, value_stats

    successes = [t for t in trials if t["success"]]
    return {
        **rate_summary(len(successes), len(trials)),
        "final_phases": {
            phase: sum(t["final_phase"] == phase for t in trials)
            for phase in sorted({t["final_phase"] for t in trials})
        },
        "steps": value_stats([t["steps"] for t in successes]),
        "path_m": value_stats([t["path_m"] for t in successes]),
        "trial_s": value_stats([t["trial_s"] for t in trials]),
    }


def _viewpoint_worker(index: int) -> dict[str, Any]:
    from semgrasp.core.parallel import worker_state
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.sim.trial_runner import settings_robot

    state = worker_state()
    settings: ViewpointSettings = state["settings"]
    if "catalogue" not in state:
        state["catalogue"] = load_catalogue(state["catalogue_path"])
        with warnings.catch_warnings():  # the run noted a class order once, before the workers
            warnings.simplefilter("ignore", ClassOrderNote)
            state["segment"] = (
                load_segmenter(state["segmenter"], state["segmenter_size"], state["catalogue_path"])
                if state["segmenter"]
                else None
            )
    robot = settings_robot(settings, state["hand_eye"])
    return viewpoint_trial(
        index,
        state["seed"],
        settings,
        robot,
        state["catalogue"],
        state["segment"],
        keep_images=index in state["figure_trials"],
        scene=state["scenes"].get(index),
    )


def load_segmenter(checkpoint: str, size: int | None = None, catalogue: str | None = None):
    """``segment(rgb) -> H×W class ids of the scenes`` of a segmentation checkpoint (CPU), at
    `size` or its training size (`semgrasp.pipelines.task_grasp.load_segmenter`): its classes
    are paired by name with those the scenes are rendered with (`catalogue`'s), its
    predictions moved into the scenes' ids when the order differs; other classes are refused."""
    from semgrasp.core.class_match import match_classes
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.pipelines.task_grasp import load_segmenter as load

    segmenter, classes = load(checkpoint, size=size, option="--segmenter")
    match = match_classes(
        load_catalogue(catalogue).label_names,
        classes,
        expected_from="the scenes' catalogue" + (f" {catalogue}" if catalogue else ""),
        found_from=f"--segmenter {checkpoint}",
    )
    if match.identical:
        return segmenter
    return lambda rgb: match.ids(segmenter(rgb))


def run_viewpoint_trials(
    *,
    settings: ViewpointSettings = ViewpointSettings(),
    trials: int = 20,
    seed: int = 0,
    workers: int = 1,
    backend: Backend = LOCAL,
    shard: tuple[int, int] = (0, 1),
    segmenter: str | None = None,
    segmenter_size: int | None = None,
    calibration_views: int = 15,
    calibration_noise_px: float = 0.2,
    calibration_method: str = "tsai",
    catalogue: str | None = None,
    figure_trials: int = 10,
    progress=None,
    scene_set=None,
    scenes_from: dict[str, str] | None = None,
) -> tuple[dict[str, Any], dict[int, np.ndarray]]:
    """Run the trials of `shard` out of `trials`; returns (record fields, {trial index:
    first | middle | final figure} for the shard's first `figure_trials` trials).

    With `scene_set` (a `semgrasp.sim.trial_scenes.SceneSet` of viewpoint scenes), the trials
    start from its stored scenes, as `semgrasp.sim.grasp_trials.run_grasp_trials` does."""
    from semgrasp.sim.trial_runner import run_trials, trial_record, trial_start

    if segmenter:
        load_segmenter(segmenter, segmenter_size, catalogue)  # fail early on a bad checkpoint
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
        "scenes": stored,
        "settings": settings,
        "seed": seed,
        "catalogue_path": catalogue,
        "segmenter": segmenter,
        "segmenter_size": segmenter_size,
        "hand_eye": hand_eye.tolist(),
        "figure_trials": set(indices[:figure_trials]),
    }
    begin = time.perf_counter()
    results = run_trials(
        _viewpoint_worker, indices, workers=workers, state=state, progress=progress, backend=backend
    )
    wall = time.perf_counter() - begin
    figures = {r["index"]: r.pop("figure") for r in results if "figure" in r}
    head = {
        "method": "segmenter" if segmenter else "oracle",
        "segmenter": segmenter,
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
    return record, figures
