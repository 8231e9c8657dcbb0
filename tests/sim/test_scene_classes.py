"""The simulated trials pair their models with the classes the scenes are rendered with (the
catalogue's) by name: another order is remapped, other classes are refused before any trial."""

from __future__ import annotations

import numpy as np
import pytest

from semgrasp.core.class_match import ClassMismatch, ClassOrderNote
from semgrasp.datasets.catalogue import load_catalogue
from semgrasp.datasets.shapes import SHAPE_CLASSES
from semgrasp.pipelines.methods import build_method
from semgrasp.pipelines.task_grasp import load_segmenter as load_pipeline_segmenter
from semgrasp.sim.grasp_trials import scene_models
from semgrasp.sim.viewpoint_trials import load_segmenter
from tests.helpers.class_lists import segmentation_checkpoint

SCENE = load_catalogue().label_names
REVERSED = [SCENE[0], *SCENE[:0:-1]]


def test_the_viewpoint_segmenter_is_moved_into_the_scenes_ids(tmp_path):
    path = segmentation_checkpoint(tmp_path / "reversed.pt", REVERSED)
    with pytest.warns(ClassOrderNote, match="matched by name"):
        segment = load_segmenter(str(path))
    raw, classes = load_pipeline_segmenter(path)
    rgb = np.random.default_rng(0).integers(0, 256, (48, 64, 3), dtype=np.uint8)
    predicted, moved = raw(rgb), segment(rgb)
    assert classes == REVERSED
    names = np.array(SCENE)
    assert np.array_equal(names[moved], np.array(REVERSED)[predicted])


def test_a_viewpoint_segmenter_of_other_classes_is_refused(tmp_path):
    path = segmentation_checkpoint(tmp_path / "shapes.pt", SHAPE_CLASSES)
    with pytest.raises(ClassMismatch, match=r"only --segmenter .* has 'disc', 'square'"):
        load_segmenter(str(path))


def test_sim_grasp_methods_are_checked_against_the_scenes_classes(tmp_path):
    shapes = segmentation_checkpoint(tmp_path / "shapes.pt", SHAPE_CLASSES)
    options = {"segmenter": str(shapes), "grasp_net": "zoo:grconvnet-blank"}
    with pytest.raises(ClassMismatch, match=r"the scenes' catalogue .*'square'"):
        build_method("mask-grcnn", options, scene_models(options, None))
    reordered = segmentation_checkpoint(tmp_path / "reversed.pt", REVERSED)
    options["segmenter"] = str(reordered)
    with pytest.warns(ClassOrderNote, match=f"the segmenter {reordered}"):
        build_method("mask-grcnn", options, scene_models(options, None))
