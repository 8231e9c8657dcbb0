import numpy as np
import pytest
import torch

from semgrasp.core.errors import DataError
from semgrasp.datasets.sample import sample_boxes
from semgrasp.training.detection_task import DetectionDataset, detection_config
from tests.helpers.grasp_scenes import make_scene


def test_items_carry_scaled_boxes_that_map_back_to_the_image():
    scene = make_scene(3, objects=2)
    boxes, labels = sample_boxes(scene)
    assert len(labels) == 2 and set(labels) == {1, 2}
    item = DetectionDataset([scene], 128)[0]
    assert item["image"].shape == (3, 128, 128) and item["count"] == 2
    xyxy = item["boxes"][:2].numpy()
    np.testing.assert_allclose(xyxy[:, :2], boxes[:, :2] * 2.0)
    np.testing.assert_allclose(xyxy[:, 2:], (boxes[:, :2] + boxes[:, 2:]) * 2.0)
    assert item["labels"][:2].tolist() == labels.tolist() and item["labels"][2:].sum() == 0


def test_flips_move_boxes_with_the_image():
    scene = make_scene(5, objects=1)
    plain = DetectionDataset([scene], 128)[0]
    torch.manual_seed(0)
    flipped = None
    for _ in range(20):  # until both flips were drawn
        item = DetectionDataset([scene], 128, hflip=True, vflip=True)[0]
        if not torch.equal(item["image"], plain["image"].flip(1).flip(2)):
            continue
        flipped = item
        break
    assert flipped is not None
    x0, y0, x1, y1 = plain["boxes"][0].tolist()
    assert flipped["boxes"][0].tolist() == pytest.approx([128 - x1, 128 - y1, 128 - x0, 128 - y0])
    # the box still frames the object's pixels (red) in the flipped image
    fx0, fy0, fx1, fy1 = (int(round(v)) for v in flipped["boxes"][0].tolist())
    inside = flipped["image"][:, fy0:fy1, fx0:fx1]
    assert (inside[0] > 0.7).sum() == (flipped["image"][0] > 0.7).sum()


def test_unknown_config_keys_are_refused():
    with pytest.raises(DataError, match="nonsense"):
        detection_config("quick", ["data.nonsense=1"])
