"""The rectangle metric: strict thresholds, angle wrap, top-k, the Cornell rule, records."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.eval import RectangleMetric

GT = np.array([[50.0, 50.0, 0.0, 10.0, 2.0]])


def grasp(cx=50.0, cy=50.0, deg=0.0, opening=10.0, jaw=2.0) -> np.ndarray:
    return np.array([[cx, cy, math.radians(deg), opening, jaw]])


def test_iou_threshold_is_strict():
    # a 10 x 2 rectangle shifted 6 px along its opening: IoU = 8 / 32 = 0.25 exactly
    metric = RectangleMetric()
    assert metric.update(grasp(cx=56.0), None, GT) is False
    assert metric.update(grasp(cx=55.9), None, GT) is True
    assert metric.compute()["best_iou"][0] == pytest.approx(0.25, abs=1e-12)


def test_angle_threshold_is_strict_and_wraps():
    metric = RectangleMetric()
    assert metric.update(grasp(deg=29.999), None, GT) is True
    assert metric.update(grasp(deg=-30.001), None, GT) is False
    gt = grasp(deg=89.0, opening=40, jaw=20)
    assert metric.update(grasp(deg=-89.0, opening=40, jaw=20), None, gt) is True  # 2 degrees
    assert metric.update(grasp(deg=180.0), None, GT) is True
    # the reference code's abs(a - b) % pi would call +89 vs -89 178 degrees and reject it


def test_exactly_30_degrees_apart_fails_for_every_integer_angle():
    """The issue's case, gt (100, 100, 0, 60, 30) against a prediction 30° off, and all 360
    integer-degree pairs exactly 30° apart (floating point puts some one ulp below 30°)."""
    metric = RectangleMetric()
    gt = np.array([[100.0, 100.0, 0.0, 60.0, 30.0]])
    assert (
        metric.update(np.array([[100.0, 100.0, math.radians(30), 60.0, 30.0]]), None, gt) is False
    )
    for degrees in range(360):
        gt = np.array([[100.0, 100.0, math.radians(degrees), 60.0, 30.0]])
        wrong = np.array([[100.0, 100.0, math.radians(degrees + 30), 60.0, 30.0]])
        right = np.array([[100.0, 100.0, math.radians(degrees + 29.9), 60.0, 30.0]])
        assert metric.update(wrong, None, gt) is False, degrees
        assert metric.update(right, None, gt) is True, degrees


def test_opening_error_is_against_the_nearest_ground_truth():
    metric = RectangleMetric()
    gts = np.array([[50.0, 50.0, 0.0, 20.0, 4.0], [90.0, 50.0, 0.0, 40.0, 4.0]])
    metric.update(np.array([[52.0, 50.0, 0.0, 10.0, 2.0]]), None, gts)  # half the near one
    metric.update(np.array([[88.0, 50.0, 0.0, 60.0, 2.0]]), None, gts)  # 1.5 × the far one
    result = metric.compute()
    assert result["opening_error_mean"] == pytest.approx(0.5)
    assert result["opening_ratio_median"] == pytest.approx(1.0)


def test_top_k_and_scores_order_the_predictions():
    good, bad = grasp(), grasp(cx=200.0)
    pred = np.concatenate([bad, good])
    assert RectangleMetric().update(pred, np.array([0.9, 0.1]), GT) is False
    assert RectangleMetric().update(pred, np.array([0.1, 0.9]), GT) is True
    assert RectangleMetric().update(pred, None, GT) is False  # None: given order is the rank
    assert RectangleMetric(top_k=2).update(pred, np.array([0.9, 0.1]), GT) is True
    with pytest.raises(DataError, match="scores"):
        RectangleMetric().update(pred, np.array([1.0]), GT)


def test_any_ground_truth_counts():
    gts = np.concatenate([grasp(cx=10), GT, grasp(cx=90, deg=45)])
    assert RectangleMetric().update(grasp(), None, gts) is True


def test_cornell_rule_is_overlap_over_predicted_area():
    # a small prediction inside a large ground truth: IoU 0.04, overlap / predicted area 1
    large = np.array([[50.0, 50.0, 0.0, 50.0, 20.0]])
    small = np.array([[50.0, 50.0, 0.0, 10.0, 4.0]])
    assert RectangleMetric().update(small, None, large) is False
    assert RectangleMetric(rule="cornell").update(small, None, large) is True
    assert RectangleMetric(rule="cornell").update(small, None, grasp(cx=500.0)) is False
    with pytest.raises(DataError, match="rule"):
        RectangleMetric(rule="area")


def test_rectangles_partly_outside_the_image_use_full_polygons():
    gt = np.array([[-5.0, 10.0, 0.0, 60.0, 20.0]])
    metric = RectangleMetric(iou_threshold=0.59)
    assert metric.update(np.array([[10.0, 10.0, 0.0, 60.0, 20.0]]), None, gt) is True
    assert metric.compute()["best_iou"][0] == pytest.approx(45 / 75)


def test_compute_counts_and_skips():
    metric = RectangleMetric()
    metric.update(grasp(), None, GT, image_id="a")
    metric.update(grasp(cx=300), None, GT, image_id="b")
    metric.update(np.zeros((0, 5)), None, GT, image_id="c")  # no prediction: wrong
    assert metric.update(grasp(), None, np.zeros((0, 5)), image_id="d") is None
    result = metric.compute()
    assert result["n"] == 3 and result["correct"] == 1
    assert result["accuracy"] == pytest.approx(1 / 3)
    assert result["per_image"] == {"a": True, "b": False, "c": False}
    assert result["skipped"] == ["d"]
    assert result["settings"]["iou_threshold"] == 0.25
    record = json.loads(json.dumps(metric.record(dataset="x")))
    assert record["kind"] == "eval.rectangle" and record["dataset"] == "x"
    assert record["accuracy"] == pytest.approx(1 / 3)
    empty = RectangleMetric()
    assert math.isnan(empty.compute()["accuracy"])
    assert empty.record()["accuracy"] is None
    metric.reset()
    assert metric.compute()["n"] == 0


def test_every_metric_follows_the_one_protocol():
    from semgrasp.eval import SegmentationMetric
    from semgrasp.eval.detection_metric import DetectionMetric
    from semgrasp.eval.metric import Metric
    from semgrasp.eval.task_grasp import TaskGraspMetric

    for metric in (
        RectangleMetric(),
        SegmentationMetric(3),
        DetectionMetric(2, ["_background_", "a"]),
        TaskGraspMetric(),
    ):
        assert isinstance(metric, Metric), type(metric).__name__


def test_totals_add_up_across_processes_and_merge_keeps_every_image():
    """Two metrics that scored disjoint images: the sum of their states is the metric of all
    the images (what the engine's all-reduce does), and merge keeps the per-image tables."""
    pred_right, pred_wrong = GT[:1], np.array([[50.0, 50.0, 1.2, 20.0, 10.0]])
    first, second, whole = RectangleMetric(), RectangleMetric(), RectangleMetric()
    for metric, pairs in (
        (first, [(pred_right, "a")]),
        (second, [(pred_wrong, "b"), (pred_right, "c")]),
    ):
        for pred, name in pairs:
            metric.update(pred, None, GT, image_id=name)
            whole.update(pred, None, GT, image_id=name)
    first.update(GT[:1], None, np.zeros((0, 5)), image_id="empty")
    whole.update(GT[:1], None, np.zeros((0, 5)), image_id="empty")
    summed = {k: first.state_dict()[k] + second.state_dict()[k] for k in first.state_dict()}
    loaded = RectangleMetric()
    loaded.load_state_dict(summed)
    assert loaded.summary() == whole.summary()
    assert whole.summary()["n"] == 3 and whole.summary()["correct"] == 2
    assert whole.summary()["skipped"] == 1
    first.merge(second)
    assert first.compute()["per_image"] == whole.compute()["per_image"]
    assert first.summary() == whole.summary()
    first.reset()
    assert first.summary()["n"] == 0 and first.summary()["accuracy"] is None
