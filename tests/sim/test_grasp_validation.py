"""Grasp labels executed in physics, and `generate(..., validate_grasps=True)`."""

import json
import math

import numpy as np
import pytest

from semgrasp.datasets.catalogue import Part, SampledObject
from semgrasp.sim.grasp_labels import GraspTrial
from semgrasp.sim.grasp_validation import execute_grasp

pytestmark = pytest.mark.sim

DOWN = (0.0, 0.0, -1.0)


def _object(shape, half, mass=0.1):
    part = Part(shape, tuple(half), (0.0, 0.0, 0.0))
    return SampledObject("block", 1, (part,), (0.2, 0.6, 0.9), "plain", 0.5, 0.0, mass, 0.7)


def _at(x, y, z):
    pose = np.eye(4)
    pose[:3, 3] = [x, y, z]
    return pose


BOX = _object("box", (0.05, 0.02, 0.015))  # long along x, 4 cm across y, 3 cm tall
ON_TABLE = np.array([_at(0, 0, 0.015)])


def _trial(opening, centre=(0.0, 0.0, 0.015), closing=(0.0, 1.0, 0.0), approach=DOWN, index=0):
    return GraspTrial(index, centre, closing, approach, opening)


@pytest.mark.parametrize(
    "approach", [DOWN, (math.sin(0.5), 0.0, -math.cos(0.5)), (-0.3, 0.3, -0.906)]
)
def test_grasp_across_the_narrow_side_succeeds(approach):
    result = execute_grasp([BOX], ON_TABLE, _trial(0.06, approach=approach))
    assert result.success
    assert result.rise > 0.09 and result.touches == (True, True) and not result.others_lifted
    # The pads close onto the box's 4 cm; tilted, they may settle on its edges a few mm wider
    # (0.0444 for the third approach on an AMD EPYC with AVX2: PhysX's contacts depend on the
    # CPU's instruction set).
    assert result.opening == pytest.approx(0.04, abs=5e-3)


def test_opening_narrower_than_the_object_fails():
    result = execute_grasp([BOX], ON_TABLE, _trial(0.03))
    assert not result.success and result.rise < 0.01 and result.touches == (False, False)


def test_sphere_across_its_diameter_succeeds():
    ball = _object("sphere", (0.03,))
    result = execute_grasp([ball], np.array([_at(0.1, 0, 0.03)]), _trial(0.08, (0.1, 0, 0.03)))
    assert result.success and result.opening == pytest.approx(0.06, abs=3e-3)


def test_object_pinned_under_another_fails():
    # A heavy board lies on the box and overhangs it on every side: the fingers land on it.
    board = _object("box", (0.08, 0.08, 0.01), mass=1.0)
    poses = np.array([_at(0, 0, 0.015), _at(0, 0, 0.04)])
    result = execute_grasp([BOX, board], poses, _trial(0.06))
    assert not result.success and result.rise < 0.01


def test_object_lifted_with_the_target_fails():
    # A light box rests on the target's far end: grasping the near end carries it up too.
    rider = _object("box", (0.03, 0.04, 0.02), mass=0.05)
    poses = np.array([_at(0, 0, 0.015), _at(0.035, 0, 0.05)])
    result = execute_grasp([BOX, rider], poses, _trial(0.06, (-0.03, 0.0, 0.015)))
    assert result.rise > 0.05 and all(result.touches)
    assert result.others_lifted == (1,) and not result.success


def test_same_trial_same_result():
    board = _object("box", (0.03, 0.04, 0.02), mass=0.05)
    poses = np.array([_at(0, 0, 0.015), _at(0.035, 0, 0.05)])
    trial = _trial(0.06, (-0.03, 0.0, 0.015), approach=(0.2, -0.1, -0.97))
    assert execute_grasp([BOX, board], poses, trial) == execute_grasp([BOX, board], poses, trial)


def test_view_labels_come_with_their_trials():
    from semgrasp.sim.camera_geometry import project, top_down
    from semgrasp.sim.clutter_scene import ClutterRenderer
    from semgrasp.sim.grasp_labels import view_grasps
    from semgrasp.sim.grasp_validation import validate_labels

    renderer = ClutterRenderer(160, 120, math.radians(50))
    renderer.set_environment(np.random.default_rng(0))
    renderer.set_objects([BOX], ON_TABLE, np.random.default_rng(0))
    view = renderer.render(top_down((0.0, 0.0), 0.45, 0.3))
    plain = view_grasps([BOX], ON_TABLE, view)
    labels, trials = view_grasps([BOX], ON_TABLE, view, with_trials=True)
    np.testing.assert_array_equal(labels[0], plain[0])
    assert len(trials[0]) == len(labels[0]) >= 3
    for row, trial in zip(labels[0], trials[0], strict=True):
        pixel, _ = project(np.array([trial.centre]), view.K, view.pose)
        np.testing.assert_allclose(pixel[0], row[:2], atol=1e-6)
        np.testing.assert_allclose(trial.approach, view.pose[:3, 2])
        assert trial.object_index == 0 and trial.opening == pytest.approx(0.06)
    kept, failed = validate_labels([BOX], ON_TABLE, labels, trials)
    # A lone box seen from above: every label across its narrow side holds.
    np.testing.assert_array_equal(kept[0], labels[0])
    assert failed[0].shape == (0, 5)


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
    assert record["validate_grasps"] is True
    assert main(["check", str(out / "annotations.json"), "--format", "coco"]) == 0
    assert main(["check", str(out), "--format", "voc"]) == 0
    assert "0 error(s)" in capsys.readouterr().out
    # Every label of the unvalidated run was tried.
    plain = tmp_path / "plain"
    generate(plain, "demo", scenes=2, seed=3, size=(160, 120))
    unvalidated = json.loads((plain / "annotations.json").read_text())
    assert (
        sum(len(a.get("grasps", [])) for a in unvalidated["annotations"]) == positives + negatives
    )
    # Two workers write the same bytes.
    again = tmp_path / "again"
    generate(again, "demo", scenes=2, seed=3, size=(160, 120), validate_grasps=True, workers=2)
    assert (again / "annotations.json").read_bytes() == (out / "annotations.json").read_bytes()
