import pytest
import torch
from torch import nn

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.grasp_dataset import ViewSettings
from semgrasp.eval.task_grasp import evaluate_task_grasp, task_queries
from semgrasp.pipelines.task_grasp import (
    STAGES,
    BoxCropPipeline,
    GraspNet,
    TaskGraspPipeline,
)
from tests.helpers.grasp_scenes import CLASSES, make_scene


class RaisedSurface(nn.Module):
    """A scripted 'network' for plumbing tests: quality 1 wherever the depth channel says the
    surface stands above the median (the objects), closing along +x, opening 15 px."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        quality = (x[:, :1] > 0.1).float()
        ones = torch.ones_like(quality)
        return torch.cat([quality, ones, 0 * ones, 0.1 * ones], dim=1)


def net(inputs="rgbd"):
    return GraspNet(RaisedSurface(), ViewSettings(size=64, inputs=inputs))


def segmenter_for(scene):
    return lambda rgb: scene.semantic  # the scene's own labels stand in for a segmenter


@pytest.mark.parametrize("mode", ["blank", "channel"])
def test_pipeline_grasps_the_target_and_reports_stage_times(mode):
    scene = make_scene(7, objects=2)
    inputs = "rgbd-mask" if mode == "channel" else "rgbd"
    pipeline = TaskGraspPipeline(segmenter_for(scene), net(inputs), mode, class_names=CLASSES)
    for target, class_id in (("bar", 1), ("block", 2)):
        result = pipeline.predict(scene.image, scene.depth, target)
        assert result.found and result.reason is None
        cx, cy = result.grasp[:2]
        assert scene.semantic[int(round(cy)), int(round(cx))] == class_id
        assert result.mask.sum() == (scene.semantic == class_id).sum()
        assert 0 < result.quality <= 1
        assert set(result.times) == set(STAGES) and result.times["total"] > 0


def test_absent_target_gives_no_grasp_and_a_reason():
    scene = make_scene(8, objects=1)  # only a bar
    pipeline = TaskGraspPipeline(segmenter_for(scene), net(), "blank", class_names=CLASSES)
    result = pipeline.predict(scene.image, scene.depth, "block")
    assert result.grasp is None and not result.found
    assert "'block' not found" in result.reason
    with pytest.raises(SemgraspError, match="not a class"):
        pipeline.predict(scene.image, scene.depth, "mug")


def test_alone_and_box_variants_are_called_the_same_way():
    scene = make_scene(9, objects=2)
    alone = TaskGraspPipeline(None, net(), "none")
    assert alone.predict(scene.image, scene.depth, "bar").found
    box_of = {"block": scene.instances[1].mask_bbox(), "bar": scene.instances[0].mask_bbox()}
    boxed = BoxCropPipeline(net(), lambda rgb, depth, target: box_of.get(target))
    result = boxed.predict(scene.image, scene.depth, "block")
    x, y, w, h = box_of["block"]
    assert (
        x - 0.1 * w <= result.grasp[0] <= x + 1.1 * w
        and y - 0.1 * h <= result.grasp[1] <= y + 1.1 * h
    )
    assert BoxCropPipeline(net(), lambda *a: None).predict(scene.image, scene.depth, "x").reason


def test_mask_mode_must_match_the_network_inputs():
    with pytest.raises(SemgraspError, match="rgbd-mask"):
        TaskGraspPipeline(None, net("rgbd"), "channel")


def test_task_scoring_counts_only_grasps_on_the_target_class():
    scene = make_scene(10, objects=2)
    guided = TaskGraspPipeline(segmenter_for(scene), net(), "blank", class_names=CLASSES)

    def on_other(rgb, depth, target, truth):  # always grasp the *other* class
        other = "block" if target == "bar" else "bar"
        return guided.predict(rgb, depth, other)

    metric = evaluate_task_grasp(
        [scene],
        {
            "guided": lambda rgb, depth, target, truth: guided.predict(rgb, depth, target),
            "wrong object": on_other,
        },
    )
    results = metric.compute()
    assert len(task_queries(scene)) == 2
    assert results["guided"]["n"] == 2
    assert results["wrong object"]["correct"] == 0
    assert results["guided"]["correct"] >= 1


def test_mask_dilation_grows_only_the_predicted_mask():
    scene = make_scene(7, objects=2)
    target = scene.semantic == 1
    grown = TaskGraspPipeline(
        segmenter_for(scene), net(), "blank", class_names=CLASSES, mask_dilation=2
    )
    result = grown.predict(scene.image, scene.depth, "bar")
    assert result.mask[target].all() and result.mask.sum() > target.sum()
    assert not result.mask[2:-2, 2:-2][~_grown(target, 3)[2:-2, 2:-2]].any()  # by ≤ 2 px
    given = grown.predict(scene.image, scene.depth, "bar", mask=target)  # the oracle's mask
    assert given.mask.sum() == target.sum()
    with pytest.raises(SemgraspError, match="mask_dilation"):
        TaskGraspPipeline(None, net(), "blank", mask_dilation=-1)


def _grown(mask, radius):
    import numpy as np

    out = mask.copy()
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            out |= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


def test_a_segmenter_beside_a_multitask_network_must_know_its_classes(tmp_path):
    from semgrasp.core.class_match import ClassMismatch
    from semgrasp.datasets.catalogue import load_catalogue
    from semgrasp.datasets.shapes import SHAPE_CLASSES
    from semgrasp.pipelines.task_grasp import GraspNet, TaskGraspPipeline, load_segmenter
    from tests.helpers.class_lists import segmentation_checkpoint

    rem = GraspNet.from_checkpoint("zoo:rem-multitask")
    assert rem.classes == load_catalogue().label_names
    segmenter, classes = load_segmenter(segmentation_checkpoint(tmp_path / "s.pt", SHAPE_CLASSES))
    with pytest.raises(ClassMismatch, match=r"only the segmenter has 'disc', 'square'"):
        TaskGraspPipeline(segmenter, rem, "none", class_names=classes)
    assert TaskGraspPipeline(segmenter, rem, "none", class_names=rem.classes).grasp_net is rem
