import json

import numpy as np
import pytest
import torch

from semgrasp.core.errors import SemgraspError
from semgrasp.pipelines.task_grasp import GraspNet
from semgrasp.training.engine import Engine
from semgrasp.training.grasp_task import GraspTask, grasp_config, view_pictures
from tests.helpers.grasp_scenes import make_scene


def config(epochs, *extra):
    return grasp_config(
        "quick",
        [
            "data.size=64",
            "model.options={channel_size: 8}",
            f"train.phases=[{{epochs: {epochs}, batch_size: 8}}]",
            "train.optimizer.lr=0.005",
            *extra,
        ],
    )


def test_legacy_crop_is_recorded_in_metrics_and_checkpoint(tmp_path):
    cfg = config(1, "data.legacy_gt_crop=true")
    task = GraspTask(
        cfg, train_source=[make_scene(i) for i in range(8)], val_source=[make_scene(99)]
    )
    line = Engine(cfg, task, tmp_path / "run").fit()
    assert line["val"]["legacy_gt_crop"] is True
    saved = json.loads((tmp_path / "run" / "metrics.jsonl").read_text().splitlines()[-1])
    assert saved["val"]["legacy_gt_crop"] is True
    net = GraspNet.from_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")
    assert net.legacy_gt_crop and net.view.size == 64
    assert net.model(torch.zeros(1, 4, 64, 64)).shape == (1, 4, 64, 64)


class _Targets:
    def __init__(self, maps):
        self.targets = {"maps": maps}


def test_positive_weight_and_grasp_pixel_width_loss():
    """Quality positives count `quality_positive_weight` times; with ``width_loss_pixels:
    grasp`` the width map's loss ignores every pixel outside the drawn grasps."""
    maps = torch.zeros(1, 4, 8, 8)
    maps[0, 0, 2:4, 2:4] = 1.0  # 4 positive pixels of 64
    maps[0, 3, 2:4, 2:4] = 0.5  # their width
    outputs = torch.zeros(1, 4, 8, 8)
    outputs[0, 3] = 0.5  # right on the grasp pixels, wrong (0.5 for 0) everywhere else

    def loss(*extra):
        cfg = config(1, *extra)
        task = GraspTask(cfg, train_source=[make_scene(0)], val_source=None)
        return float(task.loss(outputs, _Targets(maps)))

    missed, wide = 0.5, 0.5 * 0.5**2  # smooth L1 of errors 1 (quality) and 0.5 (width)
    plain = loss()
    assert plain == pytest.approx(4 * missed / 64 + 60 * wide / 64)  # quality + width
    weighted = loss("quality_positive_weight=10")
    assert weighted == pytest.approx(40 * missed / 64 + 60 * wide / 64)
    assert loss("width_loss_pixels=grasp") == pytest.approx(4 * missed / 64)
    with pytest.raises(SemgraspError, match="width_loss_pixels"):
        loss("width_loss_pixels=some")


def test_width_scale_and_mask_centre_travel_with_the_checkpoint(tmp_path):
    cfg = config(1, "data.width_scale=40", "data.mask_mode=blank", "data.centre_on_mask=true")
    cfg["data"]["crop_size"] = 32
    task = GraspTask(cfg, train_source=[make_scene(i) for i in range(8)], val_source=None)
    Engine(cfg, task, tmp_path / "run").fit()
    net = GraspNet.from_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")
    assert net.view.width_scale == 40.0 and net.view.centre_on_mask
    mask = torch.zeros(64, 64, dtype=torch.bool).numpy()
    mask[40:50, 10:20] = True
    matrix = net.view.matrix((64, 64), mask=mask)
    centre = matrix @ [14.5, 44.5, 1.0]  # the mask's centroid lands at the view's centre
    assert centre[:2] == pytest.approx([31.5, 31.5])


@pytest.mark.slow
def test_grconvnet_learns_generated_scenes(tmp_path):
    """240 steps on 64 scenes of 64 px reach >= 70 % rectangle accuracy on 24 held-out scenes."""
    torch.set_num_threads(2)
    cfg = config(30, "data.rotation_deg=180")
    task = GraspTask(
        cfg,
        train_source=[make_scene(i) for i in range(64)],
        val_source=[make_scene(1000 + i) for i in range(24)],
    )
    line = Engine(cfg, task, tmp_path / "run").fit()
    assert line["step"] == 240
    assert line["val"]["accuracy"] >= 0.7, line["val"]


def rem_config(epochs, *extra):
    return grasp_config(
        "rem-quick",
        ["data.size=64", f"train.phases=[{{epochs: {epochs}, batch_size: 8}}]", *extra],
    )


@pytest.mark.slow
def test_rem_learns_generated_scenes(tmp_path):
    """160 steps on 64 scenes of 64 px reach >= 80 % rectangle accuracy on 24 held-out scenes."""
    torch.set_num_threads(1)  # 2 threads on 2 shared cores spin
    cfg = rem_config(20)
    task = GraspTask(
        cfg,
        train_source=[make_scene(i) for i in range(64)],
        val_source=[make_scene(1000 + i) for i in range(24)],
    )
    assert len(task.model_options()["anchor_sizes"]) == 3  # "auto" resolved from the data
    line = Engine(cfg, task, tmp_path / "run").fit()
    assert line["step"] == 160
    assert line["val"]["accuracy"] >= 0.8, line["val"]
    net = GraspNet.from_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")
    assert net.codec.grid == task.codec.grid and net.classes == []


@pytest.mark.slow
def test_multitask_rem_class_selects_the_targets_grasps(tmp_path):
    """Trained on two-object scenes (a bar and a block), asked for one class, the detector
    grasps that object: >= 80 % of 24 queries on 12 held-out scenes match the target's own
    rectangles, and the two targets of a scene get grasps on different objects."""
    from semgrasp.eval.rectangle_metric import RectangleMetric
    from semgrasp.pipelines.task_grasp import TaskGraspPipeline

    torch.set_num_threads(1)  # 2 threads on 2 shared cores spin
    cfg = rem_config(20, "model.name=rem_multitask")
    scenes = [make_scene(i, objects=2) for i in range(64)]
    task = GraspTask(cfg, train_source=scenes, val_source=scenes[:8])
    Engine(cfg, task, tmp_path / "run").fit()
    net = GraspNet.from_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")
    assert net.classes == ["_background_", "bar", "block"]
    pipeline = TaskGraspPipeline(None, net, "none")
    metric, other = RectangleMetric(), RectangleMetric()
    for seed in range(2000, 2012):
        scene = make_scene(seed, objects=2)
        for k, target in ((0, "bar"), (1, "block")):
            result = pipeline.predict(scene.image, scene.depth, target)
            assert result.found, result.reason
            own, wrong = scene.instances[k].grasps, scene.instances[1 - k].grasps
            metric.update(result.grasp[None], None, own, image_id=f"{seed}{target}")
            other.update(result.grasp[None], None, wrong, image_id=f"{seed}{target}")
    assert metric.compute()["accuracy"] >= 0.8, metric.compute()
    assert other.compute()["accuracy"] <= 0.1, other.compute()


def _first_batch(dataset, count):
    from torch.utils.data import DataLoader

    return next(iter(DataLoader(dataset, batch_size=count)))


@pytest.mark.parametrize("recipe", ["grconvnet", "rem"])
def test_preview_shows_truth_prediction_and_quality(recipe):
    """The TensorBoard previews: view with its labels | with the top prediction | quality map
    (grasp-map networks; an anchor detector has no quality map)."""
    cfg = config(1) if recipe == "grconvnet" else rem_config(1)
    task = GraspTask(cfg, train_source=[make_scene(i) for i in range(2)], val_source=None)
    model = task.build_model().eval()
    with torch.no_grad():
        pictures = task.preview(model, _first_batch(task.train_dataset(), 2), torch.device("cpu"))
    panels = 3 if recipe == "grconvnet" else 2
    assert [tag for tag, _ in pictures] == ["0", "1"]
    for _, picture in pictures:
        assert picture.shape == (64, panels * 64, 3) and picture.dtype == np.uint8
    view = view_pictures(_first_batch(task.train_dataset(), 1)["input"], "rgbd")[0]
    assert (pictures[0][1][:, :64] != view).any()  # the labelled grasps are drawn on the view
