import math

import numpy as np
import pytest
import torch

from semgrasp.datasets.grasp_dataset import ViewSettings
from semgrasp.models import build_model
from semgrasp.models.detector import Detector
from semgrasp.pipelines.task_grasp import GraspNet
from semgrasp.pipelines.yolo_gg import YoloGGPipeline, fuse_at_box
from tests.helpers.grasp_scenes import CLASSES, make_scene


def _maps(size=32, scale=2.0):
    """Maps of a view that magnifies the image `scale` times; quality peaks at view (20, 12)."""
    rows, cols = np.mgrid[0:size, 0:size]
    quality = np.exp(-((cols - 20) ** 2 + (rows - 12) ** 2) / 8.0).astype(np.float32)
    angle = np.full((size, size), 0.3, np.float32)
    angle[12, 20] = -1.0
    width = np.full((size, size), 6.0, np.float32)
    matrix = np.diag([scale, scale, 1.0])
    return {"quality": quality, "angle": angle, "width": width, "matrix": matrix}


def test_fusion_takes_the_detector_centre_or_the_best_quality_near_it():
    maps = _maps()
    box = (6.5, 2.5, 8.0, 8.0)  # image centre (10, 6) → view (20, 12)
    grasp, quality = fuse_at_box(maps, (2.5, 2.5, 8.0, 8.0), search_radius=0.0)
    assert grasp[:2] == pytest.approx([6.0, 6.0])  # the centre itself, in image pixels
    assert grasp[2] == pytest.approx(0.3) and grasp[3] == pytest.approx(3.0)  # view px / 2
    assert grasp[4] == pytest.approx(1.5)
    near, near_quality = fuse_at_box(maps, (4.5, 2.5, 8.0, 8.0), search_radius=0.5)
    assert near[:2] == pytest.approx([10.0, 6.0])  # moved to the quality peak, in the box
    assert near[2] == pytest.approx(-1.0) and near_quality > quality
    exact, _ = fuse_at_box(maps, box, search_radius=0.0)
    assert exact[:2] == pytest.approx([10.0, 6.0])


def test_the_parallel_runner_returns_what_running_one_after_the_other_does():
    torch.manual_seed(0)
    detector = Detector(build_model("ssdlite", num_classes=len(CLASSES), size=96), CLASSES, 96)
    net = GraspNet(
        build_model("grconvnet", input_channels=4, channel_size=8), ViewSettings(size=64)
    )
    parallel = YoloGGPipeline(detector, net, parallel=True)
    serial = YoloGGPipeline(detector, net, parallel=False)
    found = 0
    for seed in range(3):
        scene = make_scene(seed, objects=2)
        for target in CLASSES[1:]:
            a = parallel.predict(scene.image, scene.depth, target)
            b = serial.predict(scene.image, scene.depth, target)
            assert (a.grasp is None) == (b.grasp is None)
            if a.grasp is not None:
                found += 1
                np.testing.assert_array_equal(a.grasp, b.grasp)
                assert a.quality == b.quality
                assert -math.pi / 2 <= a.grasp[2] < math.pi / 2
            assert set(a.times) == {"detection", "grasp_net", "fusion", "total"}
    assert found > 0
    parallel.close()
    serial.close()
