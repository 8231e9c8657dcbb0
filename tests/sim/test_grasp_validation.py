"""Grasp labels executed as a grasp trial would, and `generate(..., validate_grasps=True)`."""

import json
import math

import numpy as np
import pytest

from semgrasp.datasets.catalogue import Part, SampledObject
from semgrasp.sim.grasp_labels import label_order
from semgrasp.sim.grasp_validation import execute_label, validate_labels

pytestmark = pytest.mark.sim


def _object(shape, half, mass=0.1):
    part = Part(shape, tuple(half), (0.0, 0.0, 0.0))
    return SampledObject("block", 1, (part,), (0.2, 0.6, 0.9), "plain", 0.5, 0.0, mass, 0.7)


def _at(x, y, z):
    pose = np.eye(4)
    pose[:3, 3] = [x, y, z]
    return pose


BOX = _object("box", (0.05, 0.02, 0.015))  # long along x, 4 cm across y, 3 cm tall
ON_TABLE = np.array([_at(0, 0, 0.015)])


@pytest.fixture(scope="module")
def renderer():
    from semgrasp.sim.clutter_scene import ClutterRenderer

    return ClutterRenderer(160, 120, math.radians(50))


def _view(renderer, objects, poses):
    from semgrasp.sim.camera_geometry import top_down

    renderer.set_environment(np.random.default_rng(0))
    renderer.set_objects(objects, poses, np.random.default_rng(0))
    return renderer.render(top_down((0.0, 0.0), 0.45, 0.3))


def _labels(view, objects=(BOX,), poses=ON_TABLE):
    from semgrasp.sim.grasp_labels import view_grasps

    return view_grasps(list(objects), poses, view, with_trials=True)


def test_every_label_across_a_lone_box_lifts_it(renderer):
    view = _view(renderer, [BOX], ON_TABLE)
    labels, trials = _labels(view)
    assert len(labels[0]) >= 3
    outcomes = [execute_label([BOX], ON_TABLE, row, view, "block") for row in labels[0]]
    assert outcomes == ["success"] * len(labels[0])
    # the trial's rules: the object must be of the target class
    assert execute_label([BOX], ON_TABLE, labels[0][0], view, "can") == "wrong_object"


def test_a_label_narrower_than_the_box_lands_on_it(renderer):
    view = _view(renderer, [BOX], ON_TABLE)
    narrow = _labels(view)[0][0][0].copy()
    narrow[3] = 1.0  # pads 1 px apart (plus the opening margin): less than the box is wide
    assert execute_label([BOX], ON_TABLE, narrow, view, "block") == "collision"


def test_a_box_pinned_under_a_board_is_not_lifted(renderer):
    board = _object("box", (0.08, 0.08, 0.01), mass=1.0)
    view = _view(renderer, [BOX], ON_TABLE)  # planned on the box alone, executed under a board
    poses = np.array([_at(0, 0, 0.015), _at(0, 0, 0.04)])
    label = _labels(view)[0][0][0]
    assert execute_label([BOX, board], poses, label, view, "block") != "success"


def test_the_same_label_gives_the_same_outcome(renderer):
    rider = _object("box", (0.03, 0.04, 0.02), mass=0.05)
    poses = np.array([_at(0, 0, 0.015), _at(0.035, 0, 0.05)])
    view = _view(renderer, [BOX, rider], poses)
    labels, _ = _labels(view, [BOX, rider], poses)
    rows = [row for object_rows in labels for row in object_rows]
    first = [execute_label([BOX, rider], poses, row, view, "block") for row in rows]
    again = [execute_label([BOX, rider], poses, row, view, "block") for row in rows]
    assert first == again and len(rows) >= 1


def test_validation_keeps_what_lifts_and_drops_past_the_cap(renderer):
    view = _view(renderer, [BOX], ON_TABLE)
    labels, trials = _labels(view)
    kept, failed, dropped = validate_labels([BOX], ON_TABLE, labels, trials, view)
    assert dropped == 0 and failed[0].shape == (0, 5)
    order = label_order(labels[0], trials[0], ON_TABLE[0])
    np.testing.assert_array_equal(kept[0], labels[0][order])
    kept, failed, dropped = validate_labels([BOX], ON_TABLE, labels, trials, view, max_per_object=1)
    assert dropped == len(labels[0]) - 1 and len(kept[0]) + len(failed[0]) == 1
    np.testing.assert_array_equal(kept[0][0], labels[0][order[0]])  # nearest the middle


def test_view_labels_come_with_their_trials(renderer):
    from semgrasp.sim.camera_geometry import project
    from semgrasp.sim.grasp_labels import view_grasps

    view = _view(renderer, [BOX], ON_TABLE)
    plain = view_grasps([BOX], ON_TABLE, view)
    labels, trials = _labels(view)
    np.testing.assert_array_equal(labels[0], plain[0])
    assert len(trials[0]) == len(labels[0]) >= 3
    for row, trial in zip(labels[0], trials[0], strict=True):
        pixel, _ = project(np.array([trial.centre]), view.K, view.pose)
        np.testing.assert_allclose(pixel[0], row[:2], atol=1e-6)
        np.testing.assert_allclose(trial.approach, view.pose[:3, 2])
        assert trial.object_index == 0 and trial.opening == pytest.approx(0.06)


@pytest.mark.slow
def test_generate_validates_every_label(tmp_path, capsys):
    from semgrasp.cli import main
    from semgrasp.sim.synth import generate

    out = tmp_path / "validated"
    arguments = ["--scenes", "2", "--seed", "3", "--size", "160x120", "--quiet"]
    assert main(["synth", str(out), "--preset", "demo", *arguments, "--validate-grasps"]) == 0
    record = json.loads((out / "synth.json").read_text())
    document = json.loads((out / "annotations.json").read_text())
    positives = sum(len(a.get("grasps", [])) for a in document["annotations"])
    negatives = sum(len(i.get("negative_grasps", [])) for i in document["images"])
    assert record["grasps"] == positives > 0 and record["negative_grasps"] == negatives > 0
    assert record["grasp_trials"] == positives + negatives
    assert record["validate_grasps"] is True and record["grasps_dropped"] >= 0
    assert main(["check", str(out / "annotations.json"), "--format", "coco"]) == 0
    assert main(["check", str(out), "--format", "voc"]) == 0
    assert "0 error(s)" in capsys.readouterr().out
    # Every label of the unvalidated run was tried.
    plain = tmp_path / "plain"
    generate(plain, "demo", scenes=2, seed=3, size=(160, 120))
    unvalidated = json.loads((plain / "annotations.json").read_text())
    assert (
        sum(len(a.get("grasps", [])) for a in unvalidated["annotations"])
        == positives + negatives + record["grasps_dropped"]
    )
    # Two workers write the same bytes.
    again = tmp_path / "again"
    generate(again, "demo", scenes=2, seed=3, size=(160, 120), validate_grasps=True, workers=2)
    assert (again / "annotations.json").read_bytes() == (out / "annotations.json").read_bytes()
