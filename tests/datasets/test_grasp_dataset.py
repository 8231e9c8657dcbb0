import math

import numpy as np
import pytest
import torch

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.grasp_dataset import (
    GraspDataset,
    ViewSettings,
    blank_outside,
    decode_outputs,
    network_input,
    support_plane,
    view_matrix,
)
from semgrasp.eval.rectangle_metric import RectangleMetric
from semgrasp.grasps.codecs import MapsCodec
from semgrasp.training.grasp_task import GraspTargets
from tests.helpers.grasp_scenes import make_scene, table_depth


def test_ground_truth_maps_decode_back_to_correct_grasps_in_image_pixels():
    scenes = [make_scene(i, size=80) for i in range(6)]
    # a window smaller than the image and a different network size: the matrix must undo both
    dataset = GraspDataset(scenes, ViewSettings(size=48, inputs="rgbd", crop_size=70), train=False)
    batch = torch.utils.data.default_collate([dataset[i] for i in range(len(dataset))])
    metric, targets = RectangleMetric(), GraspTargets(batch, "cpu")
    decoded = decode_outputs(MapsCodec(), batch["targets"]["maps"], batch["matrix"])
    for k, (grasps, scores) in enumerate(decoded):
        metric.update(grasps, scores, targets.ground_truth(k))
    assert metric.summary()["accuracy"] == 1.0
    assert batch["input"].shape == (6, 4, 48, 48)


def test_items_per_instance_with_masks():
    scenes = [make_scene(i, objects=2) for i in range(3)]
    per_image = GraspDataset(scenes, ViewSettings(size=32), train=False)
    blank = GraspDataset(scenes, ViewSettings(size=32, mask_mode="blank"), train=False)
    channel = GraspDataset(
        scenes, ViewSettings(size=32, mask_mode="channel", inputs="rgbd-mask"), train=False
    )
    assert len(per_image) == 3 and len(blank) == len(channel) == 6
    item = channel[0]
    assert item["input"].shape == (5, 32, 32)
    assert set(np.unique(item["input"][4].numpy())) <= {0.0, 1.0} and item["input"][4].sum() > 0
    assert item["count"] == 3  # only that instance's grasps
    with pytest.raises(SemgraspError, match="rgbd-mask"):
        GraspDataset(scenes, ViewSettings(size=32, mask_mode="channel"), train=False)


def test_support_plane_recovers_a_tilted_table_under_objects():
    scene = make_scene(3, objects=2)
    plane = support_plane(scene.depth, scene.semantic == 0)
    table = table_depth(64)
    assert np.abs(plane - table).max() < 1e-5  # metres; the objects (3 cm proud) are gone
    # with no background given, the trimmed fit still drops the objects as outliers
    assert np.abs(support_plane(scene.depth) - table).max() < 2e-3


def test_blank_keeps_only_the_target():
    scene = make_scene(4, objects=2)
    target = scene.instances[1].mask
    image, depth = blank_outside(scene.image, scene.depth, target, scene.semantic == 0)
    assert (image[~target] == 128).all() and (image[target] == scene.image[target]).all()
    other = scene.instances[0].mask
    assert depth[other].mean() > scene.depth[other].mean() + 0.02  # the other object is flattened


def test_depth_normalisation_is_height_above_the_median_in_depth_scale_units():
    depth = np.full((8, 8), 0.5, np.float32)
    depth[0, 0] = 0.45
    depth[0, 1] = 0.0  # invalid
    x = network_input(np.zeros((8, 8, 3), np.uint8), depth, None, "depth", depth_scale=0.1)
    assert x.shape == (1, 8, 8)
    assert x[0, 0, 0] == pytest.approx(0.5) and x[0, 0, 1] == 0 and x[0, 5, 5] == 0


def test_the_test_view_never_looks_at_labels_unless_legacy():
    scene = make_scene(5)
    moved = scene.all_grasps() + np.array([10.0, -7.0, 0, 0, 0])
    fair = ViewSettings(size=32)
    assert np.array_equal(fair.matrix((64, 64), scene.all_grasps()), fair.matrix((64, 64), moved))
    legacy = ViewSettings(size=32, legacy_gt_crop=True, crop_size=40)
    m = legacy.matrix((64, 64), moved)
    centre = moved[:, :2].mean(0)
    assert np.allclose(m @ [*centre, 1.0], [15.5, 15.5, 1.0])


def test_view_matrix_rotation_and_zoom_about_the_window_centre():
    m = view_matrix((60, 80), 40, rotation=math.pi / 2, zoom=2.0)
    centre = np.array([39.5, 29.5, 1.0])
    assert np.allclose(m @ centre, [19.5, 19.5, 1.0])
    step = m @ (centre + [1.0, 0, 0]) - m @ centre
    assert np.allclose(step[:2], [0.0, -1.0])  # 1 px → 40/80 · 2 = 1 px, turned upward
