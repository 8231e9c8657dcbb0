"""The eye-in-hand robot in SAPIEN: observing, a scripted grasp, and seeded trials."""

import math
from dataclasses import replace

import numpy as np
import pytest

from semgrasp.datasets.catalogue import Part, SampledObject, load_catalogue
from semgrasp.sim.camera_geometry import project
from semgrasp.sim.grasp_methods import OracleMethod, observation_truth
from semgrasp.sim.grasp_trials import (
    FAILURES,
    GraspPlan,
    GraspSettings,
    Rehearsal,
    draw_target,
    execute_plan,
    grasp_trial,
    judge_outcome,
    plan_grasp,
)
from semgrasp.sim.robot import DEFAULT_MOUNT, EyeInHandRobot, home_pose, tool_pose
from semgrasp.sim.viewpoint_trials import ViewpointSettings, viewpoint_trial

pytestmark = pytest.mark.sim

SIZE = (160, 120)
BOX = SampledObject(
    "small_box",
    2,
    (Part("box", (0.05, 0.02, 0.015), (0.0, 0.0, 0.0)),),
    (0.2, 0.6, 0.9),
    "plain",
    0.5,
    0.0,
    0.1,
    0.7,
)
ON_TABLE = np.array([np.eye(4)])
ON_TABLE[0, 2, 3] = 0.015


@pytest.fixture(scope="module")
def renderer():
    from semgrasp.sim.clutter_scene import ClutterRenderer

    return ClutterRenderer(*SIZE, math.radians(50.0))


@pytest.fixture
def robot(renderer):
    robot = EyeInHandRobot(renderer)
    home = home_pose((0.0, 0.0), 0.4, robot.hand_eye)
    robot.load_scene([BOX], ON_TABLE, home, np.random.default_rng(0))
    return robot


def test_observe_sees_the_box_under_the_camera(robot):
    observation = robot.observe()
    mask = observation.segmentation == 1
    assert mask.sum() > 100 and np.all(observation.semantic[mask] == BOX.class_id)
    rows, cols = np.nonzero(mask)
    expected, _ = project(np.array([0.0, 0.0, 0.03]), observation.K, observation.true_camera_pose)
    assert [cols.mean(), rows.mean()] == pytest.approx(expected[0], abs=1.5)
    # Depth: the box top is 0.4 − 0.03 = 0.37 m below the camera (small tilt aside).
    assert np.median(observation.depth[mask]) == pytest.approx(0.37, abs=0.01)
    assert observation.camera_pose == pytest.approx(robot.tool_pose @ DEFAULT_MOUNT)


@pytest.mark.parametrize("close", [True, False])
def test_scripted_grasp_lifts_the_box_only_when_the_fingers_close(robot, close):
    yaw = math.pi / 2  # closing along world y, across the box's 4 cm
    start = float(robot.tool_pose[2, 3])
    robot.open(0.07)
    robot.move_to(tool_pose([0.0, 0.0, start], yaw))
    robot.move_to(tool_pose([0.0, 0.0, 0.1], yaw))
    robot.move_to(tool_pose([0.0, 0.0, 0.015], yaw), 0.6)
    if close:
        robot.close()
    robot.move_to(tool_pose([0.0, 0.0, 0.165], yaw), 1.0)
    robot.wait(1.0)
    rise = robot.object_poses()[0, 2, 3] - 0.015
    if close:
        assert rise > 0.14 and robot.gripper.opening == pytest.approx(0.04, abs=3e-3)
    else:
        assert abs(rise) < 0.005


def test_oracle_grasp_through_the_camera_succeeds(robot):
    observation = robot.observe()
    truth = observation_truth(observation, "small_box")
    result = OracleMethod()(observation.rgb, observation.depth, "small_box", truth)
    assert result.grasp is not None and result.mask.sum() > 100
    plan = plan_grasp(result.grasp, observation)
    assert plan.position[:2] == pytest.approx([0.0, 0.0], abs=0.01)  # the middle of the box
    outcome = execute_plan(robot, plan, "small_box", GraspSettings())
    assert outcome["outcome"] == "success" and outcome["lifted"] == [0]


def test_a_too_narrow_opening_lands_on_the_box(robot):
    plan = GraspPlan(np.array([0.0, 0.0, 0.012]), math.pi / 2, 0.025, np.zeros(3))
    outcome = execute_plan(robot, plan, "small_box", GraspSettings())
    assert outcome["outcome"] == "collision" and not outcome["lifted"]


def test_lifting_a_box_of_another_class_is_the_wrong_object(robot):
    observation = robot.observe()
    truth = observation_truth(observation, "small_box")
    result = OracleMethod()(observation.rgb, observation.depth, "small_box", truth)
    outcome = execute_plan(robot, plan_grasp(result.grasp, observation), "can", GraspSettings())
    assert outcome["outcome"] == "wrong_object"


def test_a_rehearsal_predicts_the_trial_and_leaves_the_scene_alone(robot):
    home = robot.tool_pose.copy()
    observation = robot.observe()
    rehearsal = Rehearsal(robot, ON_TABLE, home, observation, GraspSettings())
    truth = observation_truth(observation, "small_box")  # no rehearsal: the first label
    grasp = OracleMethod()(observation.rgb, observation.depth, "small_box", truth).grasp
    narrow = grasp.copy()
    narrow[3] = 2.0  # 2 px apart: the fingers land on the box
    assert rehearsal(grasp, "small_box") == "success" and rehearsal.executed == 1
    assert rehearsal(grasp, "small_box") == "success" and rehearsal.executed == 1  # remembered
    assert rehearsal(grasp, "can") == "wrong_object"
    assert rehearsal(narrow, "small_box") == "collision"
    assert rehearsal.outcome(narrow, "small_box") == "collision"
    assert rehearsal.outcome(narrow + 1, "small_box") is None
    # what one rehearsal learnt, another of the same state takes as rehearsed (stored scenes)
    again = Rehearsal(robot, ON_TABLE, home, observation, GraspSettings(), rehearsal.known())
    assert again(narrow, "small_box") == "collision" and again(grasp, "can") == "wrong_object"
    assert again.executed == 0 and len(again.known()) == 3
    # the robot's own scene was not touched: the trial then gives the rehearsed outcomes
    assert np.array_equal(robot.tool_pose, home) and robot.steps == 0
    for pixel_grasp, expected in ((grasp, "success"), (narrow, "collision")):
        robot.load_physics([BOX], ON_TABLE, home)
        outcome = execute_plan(
            robot, plan_grasp(pixel_grasp, observation), "small_box", GraspSettings()
        )
        assert outcome["outcome"] == expected


class _ScriptedRehearsal:
    """Rehearses 'success' only on the labels of object `good`."""

    def __init__(self, good):
        self.good, self.calls = good, []
        self.observation, self.robot = None, EyeInHandRobot(None)

    def __call__(self, grasp, target_class):
        self.calls.append(int(grasp[0]))
        return "success" if int(grasp[0]) == self.good else "collision"


def test_the_target_is_drawn_among_objects_with_a_grasp_that_executes(monkeypatch):
    import semgrasp.sim.grasp_trials as trials

    # object i's labels: i (no labels for object 3); at most `rehearsals` of them are tried
    labels = [(0.1, np.full((4, 5), float(i))) for i in range(3)] + [(-np.inf, np.zeros((0, 5)))]
    monkeypatch.setattr(trials, "oracle_labels", lambda observation, spec: labels)
    objects = [BOX] * 4
    settings = GraspSettings(rehearsals=2)
    for seed in range(5):
        rehearsal = _ScriptedRehearsal(good=1)
        order = [int(i) for i in np.random.default_rng(seed).permutation([0, 1, 2, 3])]
        index, rejected = draw_target(
            [0, 1, 2, 3], objects, settings, np.random.default_rng(seed), rehearsal
        )
        assert index == 1 and rejected == order.index(1)
        tried = [i for i in order[: order.index(1)] if i != 3]
        assert rehearsal.calls == [i for i in tried for _ in range(2)] + [1]
    assert draw_target(
        [0, 2, 3], objects, settings, np.random.default_rng(0), _ScriptedRehearsal(1)
    ) == (None, 3)
    assert draw_target([], objects, settings, np.random.default_rng(0), _ScriptedRehearsal(1)) == (
        None,
        0,
    )
    seen = GraspSettings(targets="seen")
    assert draw_target([0, 2], objects, seen, np.random.default_rng(0), None)[0] in (0, 2)


def _without_times(result):
    return {k: v for k, v in result.items() if not k.endswith("_s") and k != "method_times"}


def test_a_stored_scene_replays_its_trial_exactly(renderer, tmp_path):
    import json

    from semgrasp.sim.grasp_trials import draw_grasp_scene
    from semgrasp.sim.trial_scenes import scene_from_json, scene_json

    settings = GraspSettings(objects=5, size=SIZE, hold_time=0.5)
    catalogue = load_catalogue()
    robot = EyeInHandRobot(renderer)
    live = grasp_trial(1, 7, settings, OracleMethod(), robot, catalogue)
    scene = draw_grasp_scene(1, 7, settings, robot, catalogue)
    stored = scene_from_json(json.loads(json.dumps(scene_json(scene))))
    replayed = grasp_trial(1, 7, settings, OracleMethod(), robot, catalogue, scene=stored)
    assert _without_times(replayed) == _without_times(live)
    assert live["target_object"] == scene.target_object and live["outcome"] == "success"
    # the oracle's grasp is the target draw's first success, stored: nothing rehearsed again
    assert stored.rehearsed == scene.rehearsed and any(o == "success" for *_, o in scene.rehearsed)
    assert live["rehearsals_executed"] == 0 and live["rehearsed_outcome"] == "success"
    # what the stored rehearsals spare is what rehearsing afresh gives
    fresh = grasp_trial(
        1, 7, settings, OracleMethod(), robot, catalogue, scene=replace(stored, rehearsed=())
    )
    assert fresh["rehearsals_executed"] >= 1
    skip = {"rehearsals_executed"}
    assert {k: v for k, v in _without_times(fresh).items() if k not in skip} == {
        k: v for k, v in _without_times(live).items() if k not in skip
    }
    nudged = grasp_trial(
        1, 7, replace(settings, perturbation=1e-6), OracleMethod(), robot, catalogue, scene=stored
    )
    assert nudged["target_object"] == live["target_object"]  # the same trial, nudged
    assert nudged["rehearsals_executed"] >= 1  # the stored rehearsals are not the nudged state's


def test_a_grasp_trial_is_deterministic_for_a_seed(renderer):
    settings = GraspSettings(objects=5, size=SIZE, hold_time=0.5)
    catalogue = load_catalogue()
    results = [
        grasp_trial(1, 7, settings, OracleMethod(), EyeInHandRobot(renderer), catalogue)
        for _ in range(2)
    ]
    assert _without_times(results[0]) == _without_times(results[1])
    # The oracle lifts its target in this seeded scene: a broken grasp geometry, plan or
    # gripper cannot pass (a check for "any outcome" could).
    assert results[0]["outcome"] == "success" and results[0]["success"] is True
    assert results[0]["objects"] >= 1


def test_a_viewpoint_trial_is_deterministic_and_consistent(renderer):
    settings = ViewpointSettings(size=SIZE, max_steps=12)
    catalogue = load_catalogue()
    results = [
        viewpoint_trial(2, 0, settings, EyeInHandRobot(renderer), catalogue, keep_images=True)
        for _ in range(2)
    ]
    first = results[0]
    figure = first.pop("figure")
    results[1].pop("figure")
    assert _without_times(first) == _without_times(results[1])
    assert figure.shape == (SIZE[1], 3 * SIZE[0], 3)
    assert first["steps"] == len(first["phases"]) - 1 >= 1
    # Trial 2 of seed 0 starts with objects on the border; with the ground truth the strategy
    # brings them all into view and centres them in 7 moves. Reading the border vector the
    # wrong way, or centring the wrong way, never reaches "final".
    assert first["phases"][0] == "border"
    assert first["success"] is True and first["final_phase"] == "final"
    assert first["objects_not_fully_in_view"] == 0 and first["steps"] <= 12


def test_a_stored_viewpoint_scene_replays_its_trial_exactly(renderer):
    import json

    from semgrasp.sim.trial_scenes import scene_from_json, scene_json
    from semgrasp.sim.viewpoint_trials import draw_viewpoint_scene

    settings = ViewpointSettings(size=SIZE, max_steps=12)
    catalogue = load_catalogue()
    live = viewpoint_trial(2, 0, settings, EyeInHandRobot(renderer), catalogue)
    scene = draw_viewpoint_scene(2, 0, settings, EyeInHandRobot(renderer), catalogue)
    stored = scene_from_json(json.loads(json.dumps(scene_json(scene))))
    assert stored.target_object is None and live["scene_draws"] == stored.rejected_targets + 1
    replayed = viewpoint_trial(2, 0, settings, EyeInHandRobot(renderer), catalogue, scene=stored)
    assert _without_times(replayed) == _without_times(live) and live["success"] is True


class _RaisedSurface:
    """A scripted grasp 'network': quality 1 where the depth channel stands 2.5 cm above the
    median (the box, not the slightly tilted table), closing along image +x, opening
    0.3 × 150 px."""

    def __call__(self, x):
        import torch

        quality = (x[:, :1] > 0.25).float()
        ones = torch.ones_like(quality)
        return torch.cat([quality, ones, 0 * ones, 0.3 * ones], dim=1)

    def eval(self):
        return self

    def to(self, device):
        return self


@pytest.mark.parametrize("variant", ["mask", "alone", "box", "gt-mask", "gt-box"])
def test_pipeline_methods_grasp_through_the_robot(robot, variant):
    from semgrasp.datasets.grasp_dataset import ViewSettings
    from semgrasp.pipelines.methods import GroundTruthMethod, PipelineMethod, mask_box
    from semgrasp.pipelines.task_grasp import BoxCropPipeline, GraspNet, TaskGraspPipeline
    from semgrasp.sim.grasp_methods import observation_truth

    observation = robot.observe()
    classes = ["_background_", *load_catalogue().class_names]
    net = GraspNet(_RaisedSurface(), ViewSettings(size=64, inputs="rgbd"))
    segmenting = TaskGraspPipeline(
        lambda rgb: observation.semantic, net, "blank", class_names=classes
    )
    method = {
        "mask": PipelineMethod(segmenting),
        "alone": PipelineMethod(TaskGraspPipeline(None, net, "none")),
        "box": PipelineMethod(
            BoxCropPipeline(
                net, lambda rgb, depth, t: mask_box(segmenting.target_mask(observation.semantic, t))
            )
        ),
        "gt-mask": GroundTruthMethod(net),
        "gt-box": GroundTruthMethod(net, box=True),
    }[variant]
    truth = observation_truth(observation, "small_box")
    result = method(observation.rgb, observation.depth, "small_box", truth)
    assert result.grasp is not None and result.times["total"] > 0
    cx, cy = (int(round(v)) for v in result.grasp[:2])
    assert observation.segmentation[cy, cx] == 1  # on the box, the only raised surface
    plan = plan_grasp(result.grasp, observation)
    assert plan is not None and plan.position[:2] == pytest.approx([0.0, 0.0], abs=0.06)
    outcome = execute_plan(robot, plan, "small_box", GraspSettings(hold_time=0.5))
    assert outcome["outcome"] in ("success", *FAILURES)


@pytest.mark.parametrize(
    ("lifted", "classes", "held_at_end", "expected"),
    [
        ([3], ["cup"], [3], "success"),
        ([3, 5], ["cup", "cup"], [3, 5], "wrong_object"),  # two lifted, even of the target class
        ([3, 5], ["cup", "pen"], [3], "wrong_object"),
        ([4], ["pen"], [4], "wrong_object"),
        ([3], ["cup"], [], "slipped"),  # risen but not between the fingers at the end: not held
    ],
)
def test_success_is_one_object_of_the_target_class_lifted_and_held(
    lifted, classes, held_at_end, expected
):
    outcome = judge_outcome(
        lifted,
        classes,
        held_at_end,
        "cup",
        held_after_close=[3],
        rose_with_lift=True,
        blocked=False,
    )
    assert outcome == expected


def test_a_blocked_approach_is_a_collision_and_nothing_held_is_a_miss():
    args = {"held_after_close": [], "rose_with_lift": False}
    assert judge_outcome([], [], [], "cup", blocked=True, **args) == "collision"
    assert judge_outcome([], [], [], "cup", blocked=False, **args) == "missed"
    assert judge_outcome([], [], [], "cup", blocked=False, held_after_close=[2],
                         rose_with_lift=False) == "slipped"  # fmt: skip
