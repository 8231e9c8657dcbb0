import math

import numpy as np
import pytest

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.augment import (
    RECIPES,
    Recipe,
    augment_sample,
    get_recipes,
    photometric,
    random_geometry,
    sample_rng,
    warp_sample,
)
from semgrasp.datasets.sample import Instance, Sample
from semgrasp.grasps.geometry import angle_diff, rotation_matrix


def _scene(height=48, width=64):
    """Two rectangular objects, each with grasps across it, plus depth and label maps."""
    image = np.zeros((height, width, 3), np.uint8)
    semantic = np.zeros((height, width), np.uint8)
    instances = []
    boxes = [(8, 10, 28, 22, 1), (36, 20, 56, 40, 2)]  # x0, y0, x1, y1, class
    for number, (x0, y0, x1, y1, cls) in enumerate(boxes, start=1):
        mask = np.zeros((height, width), bool)
        mask[y0:y1, x0:x1] = True
        image[mask] = (60 * cls, 200, 30 * number)
        semantic[mask] = cls
        cx, cy = (x0 + x1 - 1) / 2, (y0 + y1 - 1) / 2
        grasps = np.array([[cx - 3, cy, 0.0, 14.0, 4.0], [cx + 3, cy, 0.1, 14.0, 4.0]])
        instances.append(Instance(mask=mask, class_id=cls, instance_id=number, grasps=grasps))
    depth = np.full((height, width), 0.6, np.float32)
    instance_map = np.zeros((height, width), np.uint16)
    for instance in instances:
        instance_map[instance.mask] = instance.instance_id
    return Sample(
        stem="scene",
        image=image,
        depth=depth,
        semantic=semantic,
        instances=instances,
        class_names=["_background_", "a", "b"],
        instance_map=instance_map,
    )


def _grasps_on_their_instances(sample):
    for instance in sample.instances:
        for cx, cy, *_ in instance.grasps:
            row, col = int(round(cy)), int(round(cx))
            assert instance.mask[row, col], (instance.instance_id, cx, cy)
            assert sample.instance_map[row, col] == instance.instance_id


def test_rotation_keeps_grasps_on_their_objects():
    sample = _scene()
    angle = math.radians(90)
    matrix = rotation_matrix(angle, (31.5, 23.5))
    rotated = warp_sample(sample, matrix, sample.size)
    assert len(rotated.instances) == 2
    _grasps_on_their_instances(rotated)
    for before, after in zip(sample.instances, rotated.instances, strict=True):
        kept = after.grasps
        assert len(kept) > 0
        expected = before.grasps[:, 2] + angle
        assert np.all(angle_diff(kept[:, 2, None], expected[None, :]).min(axis=1) < 1e-9)
        assert set(np.unique(rotated.semantic[after.mask])) == {after.class_id}


def test_letterbox_scales_without_distortion_and_pads_with_ignore():
    sample = _scene(height=48, width=64)
    matrix, size = random_geometry(
        [Recipe("box", "", letterbox=(32, 32))], sample.size, np.random.default_rng(0)
    )
    assert size == (32, 32)
    np.testing.assert_allclose(matrix[:2, :2], 0.5 * np.eye(2))
    moved = warp_sample(sample, matrix, size, pad_value=114)
    assert moved.image.shape == (32, 32, 3)
    assert (moved.semantic[:3] == 255).all() and (moved.semantic[-3:] == 255).all()
    assert (moved.image[0] == 114).all()
    assert set(np.unique(moved.semantic)) <= {0, 1, 2, 255}
    assert moved.depth[16, 16] == pytest.approx(0.6) and moved.depth[0, 0] == 0.0
    for before, after in zip(sample.instances, moved.instances, strict=True):
        np.testing.assert_allclose(after.grasps[:, 3], before.grasps[:, 3] * 0.5)


def test_what_leaves_the_image_is_dropped():
    sample = _scene()
    shift = np.array([[1.0, 0, -40], [0, 1.0, 0], [0, 0, 1.0]])
    moved = warp_sample(sample, shift, sample.size)
    # The left object (x 8..27) leaves entirely; the right one (x 36..55) moves to x -4..15
    # and its grasps' rectangles (14 px wide) now cross the left border or stay inside.
    assert [i.instance_id for i in moved.instances] == [2]
    for g in moved.instances[0].grasps:
        assert g[0] - 7 >= -0.5


def test_augmented_copies_are_reproducible_and_keep_grasps_on_objects():
    sample = _scene()
    recipes = get_recipes(["paper", "colour"])
    for copy in range(6):
        first = augment_sample(sample, recipes, sample_rng(7, "scene", copy), stem=f"s{copy}")
        second = augment_sample(sample, recipes, sample_rng(7, "scene", copy), stem=f"s{copy}")
        assert np.array_equal(first.image, second.image)
        assert first.stem == f"s{copy}"
        _grasps_on_their_instances(first)
    other = augment_sample(sample, recipes, sample_rng(8, "scene", 0))
    assert not np.array_equal(other.image, first.image)


def test_photometric_changes_pixels_only():
    image = np.random.default_rng(1).integers(40, 200, (10, 12, 3)).astype(np.uint8)
    jittered = photometric(image, [RECIPES["colour"]], np.random.default_rng(0))
    assert jittered.shape == image.shape and jittered.dtype == np.uint8
    assert not np.array_equal(jittered, image)
    noisy = photometric(image, [RECIPES["paper"]], np.random.default_rng(3))
    assert np.abs(noisy.astype(int) - image).mean() > 2  # std-8 noise, applied half the time


def test_unknown_recipe():
    with pytest.raises(SemgraspError, match="unknown recipe"):
        get_recipes(["paper", "nope"])
