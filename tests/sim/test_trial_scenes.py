"""Scenes as data: the file round-trips every value of each kind, and bad files are refused."""

import json

import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.catalogue import load_catalogue
from semgrasp.sim.clutter_scene import scene_objects
from semgrasp.sim.trial_scenes import (
    SceneSet,
    TrialScene,
    read_scene_set,
    scene_from_json,
    scene_json,
    write_scene_set,
)

SETTINGS = {
    "preset": "dense",
    "objects": 3,
    "size": [160, 120],
    "fovy_deg": 50.0,
    "camera_height": 0.45,
    "camera_jitter": 0.02,
    "min_target_pixels": 80,
    "targets": "executable",
    "rehearsals": 8,
}


EXECUTION = {
    "opening": "margin",
    "opening_margin": 0.02,
    "grasp_depth": 0.03,
    "approach_height": 0.1,
    "approach_time": 0.6,
    "close_time": 0.5,
    "lift": 0.15,
    "lift_time": 1.0,
    "hold_time": 2.0,
    "lift_threshold": 0.075,
    "table_margin": 0.002,
    "collision_tolerance": 0.01,
}


def _scene(index=0, target=1):
    rng = np.random.default_rng([3, index])
    objects = tuple(scene_objects(load_catalogue(), 3, rng))
    poses = np.stack([np.eye(4)] * 3)
    poses[:, :3, 3] = rng.uniform(-0.1, 0.1, (3, 3))  # values with all 17 digits
    home = np.eye(4)
    home[:3, 3] = [0.1 / 3, -2 / 7, 0.45]
    look = rng.bit_generator.state
    rehearsed = (((80.5, 60.25, -0.5, 20.0, 10.0), objects[0].class_name, "success"),)
    return TrialScene(index, objects, poses, home, look, target, 2, rehearsed)


def test_a_scene_round_trips_to_the_last_bit_and_its_look_replays():
    scene = _scene()
    back = scene_from_json(json.loads(json.dumps(scene_json(scene))))
    assert back.objects == scene.objects
    assert np.array_equal(back.poses, scene.poses) and np.array_equal(back.home, scene.home)
    assert (back.target_object, back.rejected_targets) == (1, 2)
    assert back.rehearsed == scene.rehearsed
    assert np.array_equal(back.look_rng().uniform(size=5), scene.look_rng().uniform(size=5))


def test_a_scene_set_file_is_a_function_of_its_scenes(tmp_path):
    scenes = SceneSet(SETTINGS, 0, np.eye(4), {0: _scene(0), 1: _scene(1, None)})
    first = write_scene_set(tmp_path / "a.json", scenes)
    second = write_scene_set(tmp_path / "b.json", scenes)
    assert (
        first == second and (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    )
    read = read_scene_set(tmp_path / "a.json", sha256=first)
    assert read.sha256 == first and sorted(read.scenes) == [0, 1]
    assert read.scenes[1].target_object is None and read.settings == SETTINGS
    assert not list(tmp_path.glob(".*.tmp"))


def _edited(tmp_path, edit):
    path = tmp_path / "scenes.json"
    write_scene_set(path, SceneSet(SETTINGS, 0, np.eye(4), {0: _scene()}))
    document = json.loads(path.read_text())
    edit(document)
    path.write_text(json.dumps(document))
    return path


@pytest.mark.parametrize(
    ("edit", "field", "reason"),
    [
        (lambda d: d.update(kind="sim.grasp"), "kind", "not a file of grasp-trial scenes"),
        (lambda d: d.update(schema=9), "schema", "this semgrasp reads 1"),
        (lambda d: d["settings"].pop("preset"), "settings", "missing preset"),
        (lambda d: d.update(scenes=[]), "scenes", "empty: no scene to run"),
        (lambda d: d["settings"].update(size="big"), "settings.size", "not a valid value"),
        (lambda d: d["settings"].update(opening="full"), "settings.opening", "not a setting of"),
        (lambda d: d["scenes"][0]["look"].update(state={}), "scenes[0]", "malformed"),
        (lambda d: d["scenes"][0].update(target_object=7), "scenes[0]", "not one of the 3"),
        (lambda d: d["scenes"][0]["poses"].pop(), "scenes[0]", "2 poses for 3 objects"),
        (lambda d: d["scenes"][0]["objects"][0].pop("mass"), "scenes[0]", "malformed"),
        (lambda d: d["scenes"][0]["rehearsed"][0][0].pop(), "scenes[0]", "not 5 finite numbers"),
        (lambda d: d["scenes"][0]["rehearsed"][0].__setitem__(2, "yes"), "scenes[0]", "'yes'"),
        (lambda d: d["scenes"][0]["objects"][0].update(class_id="3"), "scenes[0]", "'3'"),
        (lambda d: d["scenes"][0].update(rejected_targets=-3), "scenes[0]", "-3 is not a whole"),
        (lambda d: d["scenes"][0].update(target_object=1.7), "scenes[0]", "1.7 is not a whole"),
        (lambda d: d.update(scenes=[d["scenes"][0]] * 2), "scenes[1]", "index 0 is there twice"),
        (lambda d: d.update(scenes=5), "scenes", "not a list of scenes"),
        (lambda d: d.update(hand_eye=1), None, "malformed header"),
        (lambda d: d["hand_eye"][0].__setitem__(3, float("nan")), "hand_eye", "not a finite pose"),
        (lambda d: d.update(execution={"opening": "full"}), "execution", "must name opening, "),
        (
            lambda d: d.update(execution={**EXECUTION, "hold_time": "long"}),
            "execution.hold_time",
            "not a valid value",
        ),
        (
            lambda d: d["scenes"][0]["home"][0].__setitem__(3, float("nan")),
            "scenes[0]",
            "not finite",
        ),
    ],
)
def test_a_bad_scene_file_is_refused_naming_the_field(tmp_path, edit, field, reason):
    path = _edited(tmp_path, edit)
    with pytest.raises(DataError) as error:
        read_scene_set(path)
    assert error.value.field == field and reason in str(error.value)


def test_a_scene_file_with_another_hash_is_refused(tmp_path):
    path = _edited(tmp_path, lambda d: None)
    with pytest.raises(DataError, match="is not the expected"):
        read_scene_set(path, sha256="0" * 64)


def test_scenes_of_another_catalogue_are_refused_before_any_trial():
    from dataclasses import replace

    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.grasp_trials import run_grasp_trials

    scene = _scene()
    moved = replace(scene.objects[0], class_id=scene.objects[0].class_id % 19 + 1)
    other = replace(scene, objects=(moved, *scene.objects[1:]))
    scenes = SceneSet(SETTINGS, 0, np.eye(4), {0: other})
    with pytest.raises(SemgraspError, match="not in the catalogue shipped"):
        run_grasp_trials("oracle", scene_set=scenes, trials=1)


def test_viewpoint_and_image_scene_files_round_trip_and_are_told_apart(tmp_path):
    viewpoint = {
        "objects": [4, 7],
        "spawn_radius": 0.05,
        "size": [160, 120],
        "fovy_deg": 50.0,
        "camera_height": 0.55,
        "start_offset": [0.1, 0.22],
        "tolerance_px": None,
    }
    trial = _scene(0, None)
    path = tmp_path / "viewpoint.json.gz"
    digest = write_scene_set(path, SceneSet(viewpoint, 1, np.eye(4), {0: trial}, kind="viewpoint"))
    read = read_scene_set(path, digest, kind="viewpoint")
    assert read.kind == "viewpoint" and read.settings == viewpoint and read.seed == 1
    assert np.array_equal(read.scenes[0].home, trial.home)
    with pytest.raises(DataError, match="not a file of grasp-trial scenes \\(a file of viewpoint"):
        read_scene_set(path)
    scene = _scene(1)
    image = TrialScene(1, scene.objects, scene.poses, None, scene.look)
    assert set(scene_json(image)) == {"index", "objects", "poses", "look"}
    path = tmp_path / "images.json"
    settings = {"benchmark": "clutter-v2", "version": 2}
    write_scene_set(path, SceneSet(settings, 5, np.eye(4), {1: image}, kind="images"))
    back = read_scene_set(path, kind="images").scenes[1]
    assert back.home is None and back.target_object is None and back.objects == scene.objects
    assert np.array_equal(back.poses, scene.poses)
    settings["version"] = 0
    write_scene_set(path, SceneSet(settings, 5, np.eye(4), {1: image}, kind="images"))
    with pytest.raises(DataError, match="0 is not a valid value"):
        read_scene_set(path, kind="images")


def test_stored_rehearsals_go_only_to_trials_that_execute_grasps_as_they_were_made(tmp_path):
    from dataclasses import replace

    from semgrasp.sim.grasp_trials import GraspSettings
    from semgrasp.sim.trial_runner import settings_json

    defaults = {k: v for k, v in settings_json(GraspSettings()).items() if k in EXECUTION}
    assert defaults == EXECUTION  # the test's table is the trials' defaults
    path = tmp_path / "scenes.json"
    scenes = SceneSet(SETTINGS, 0, np.eye(4), {0: _scene()}, execution=EXECUTION)
    read = read_scene_set(path, write_scene_set(path, scenes))
    assert read.execution == EXECUTION
    assert read.shard(1, (0, 1), GraspSettings())[0].rehearsed == _scene().rehearsed
    for other in (replace(GraspSettings(), opening="full"), replace(GraspSettings(), lift=0.2)):
        assert read.shard(1, (0, 1), other)[0].rehearsed == ()
    # a file that does not say how its rehearsals were made: none is taken
    unsaid = SceneSet(SETTINGS, 0, np.eye(4), {0: _scene()})
    assert unsaid.shard(1, (0, 1), GraspSettings())[0].rehearsed == ()
