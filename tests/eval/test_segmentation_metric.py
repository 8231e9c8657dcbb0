"""SegmentationMetric against confusion matrices computed by hand (equations 16 and 17)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch

from semgrasp.eval import SegmentationMetric


def test_hand_computed_three_class_case():
    target = np.array([[0, 0, 1, 1], [2, 2, 2, 255]])
    pred = np.array([[0, 1, 1, 1], [2, 0, 2, 1]])  # the last pixel is ignored
    metric = SegmentationMetric(3)
    metric.update(pred, target)
    result = metric.compute()
    # rows = truth, columns = prediction
    expected = np.array([[1, 1, 0], [0, 2, 0], [1, 0, 2]])
    np.testing.assert_array_equal(result["confusion"], expected)
    iou = [1 / (2 + 2 - 1), 2 / (2 + 3 - 2), 2 / (3 + 2 - 2)]  # p_ii / (row + column - p_ii)
    acc = [1 / 2, 2 / 2, 2 / 3]  # p_ii / row
    np.testing.assert_allclose(result["iou"], iou)
    np.testing.assert_allclose(result["acc"], acc)
    assert result["miou"] == pytest.approx(sum(iou) / 3)
    assert result["mpa"] == pytest.approx(sum(acc) / 3)
    assert result["aacc"] == pytest.approx(5 / 7)
    assert result["pixels"] == 7
    assert result["excluded"] == []


def test_absent_classes_are_excluded_not_scored_zero():
    # The toy case of the notes: with class 2 absent from truth and prediction, dividing by
    # max(denominator, 1) would give mIoU 0.444; excluding it gives 0.667.
    target = np.array([0, 0, 1, 1])
    pred = np.array([0, 0, 1, 0])
    metric = SegmentationMetric(3, class_names=["_background_", "cup", "box"])
    metric.update(pred, target)
    result = metric.compute()
    assert math.isnan(result["iou"][2]) and math.isnan(result["acc"][2])
    assert result["excluded"] == [2] and result["excluded_names"] == ["box"]
    assert result["miou"] == pytest.approx((2 / 3 + 1 / 2) / 2)
    assert result["mpa"] == pytest.approx((1 + 1 / 2) / 2)


def test_class_predicted_but_never_true_counts_in_miou_not_mpa():
    metric = SegmentationMetric(3)
    metric.update(np.array([0, 2, 1]), np.array([0, 0, 1]))
    result = metric.compute()
    assert result["iou"][2] == 0.0
    assert math.isnan(result["acc"][2])
    assert result["miou"] == pytest.approx((1 / 2 + 1 + 0) / 3)
    assert result["mpa"] == pytest.approx((1 / 2 + 1) / 2)
    assert result["excluded"] == []


def test_torch_inputs_any_batch_shape_and_accumulation():
    metric = SegmentationMetric(2)
    target = torch.tensor([[[0, 1], [1, 1]], [[0, 0], [255, 1]]])
    metric.update(target.clone(), target)  # a 2×2×2 batch, one ignored pixel
    metric.update(np.array([1]), np.array([0]))
    result = metric.compute()
    np.testing.assert_array_equal(result["confusion"], [[3, 1], [0, 4]])
    assert result["aacc"] == pytest.approx(7 / 8)


def test_merge_and_state_dict_add_up():
    a, b, whole = SegmentationMetric(2), SegmentationMetric(2), SegmentationMetric(2)
    a.update(np.array([0, 1]), np.array([0, 0]))
    b.update(np.array([1, 1]), np.array([1, 0]))
    whole.update(np.array([0, 1, 1, 1]), np.array([0, 0, 1, 0]))
    a.merge(b)
    np.testing.assert_array_equal(a.confusion, whole.confusion)
    c = SegmentationMetric(2)
    c.load_state_dict(whole.state_dict())
    assert c.compute()["miou"] == whole.compute()["miou"]


def test_bad_inputs_are_refused():
    metric = SegmentationMetric(2)
    with pytest.raises(ValueError, match="shape"):
        metric.update(np.zeros((2, 2), int), np.zeros((2, 3), int))
    with pytest.raises(ValueError, match="outside"):
        metric.update(np.array([2]), np.array([0]))
    with pytest.raises(ValueError, match="outside"):
        metric.update(np.array([0]), np.array([7]))
    with pytest.raises(TypeError, match="integer"):
        metric.update(np.array([0.5]), np.array([0]))


def test_empty_metric_and_summary_are_json_ready():
    metric = SegmentationMetric(2, class_names=["_background_", "cup"])
    assert math.isnan(metric.compute()["miou"])
    metric.update(np.array([0, 0]), np.array([0, 0]))
    summary = metric.summary()
    text = json.dumps(summary, allow_nan=False)  # NaN became null
    assert summary["miou"] == 1.0 and summary["per_class"][1]["iou"] is None
    assert "excluded" in text and summary["excluded_names"] == ["cup"]
