import numpy as np
import pytest

from semgrasp.eval.detection_metric import DetectionMetric, box_iou, match_counts

CLASSES = ["_background_", "cup", "pen"]
GT = [
    (np.array([[10.0, 10.0, 20.0, 30.0], [50.0, 40.0, 15.0, 15.0]]), np.array([1, 2])),
    (np.array([[5.0, 60.0, 40.0, 10.0]]), np.array([2])),
    (np.array([[30.0, 30.0, 8.0, 8.0], [70.0, 5.0, 20.0, 20.0], [0.0, 0.0, 12.0, 9.0]]),
     np.array([1, 1, 2])),
]  # fmt: skip


def _metric(**options):
    return DetectionMetric(len(GT), CLASSES, **options)


def test_ground_truth_against_itself_scores_ap_one():
    metric = _metric()
    for k, (boxes, labels) in enumerate(GT):
        metric.update(k, boxes, np.ones(len(labels)), labels, boxes, labels)
    result = metric.compute()
    assert result["map"] == pytest.approx(1.0)
    assert result["map50"] == pytest.approx(1.0)
    assert result["ap50_per_class"] == {"cup": pytest.approx(1.0), "pen": pytest.approx(1.0)}
    assert result["precision"] == result["recall"] == result["recognition_accuracy"] == 1.0
    assert result["misdetections"] == result["omissions"] == 0
    assert result["objects"] == 6 and result["images"] == 3


def test_wrong_class_false_box_and_omission_are_told_apart():
    boxes, labels = GT[0]
    detections = np.array([[10.0, 10.0, 20.0, 30.0], [50.0, 40.0, 15.0, 15.0], [0, 0, 5, 5]])
    counts = match_counts(
        detections, np.array([0.9, 0.8, 0.7]), np.array([1, 1, 2]), boxes, labels,
        score_threshold=0.5,
    )  # fmt: skip
    # the second box sits on the pen but says cup; the third covers nothing
    assert counts == {"tp": 1, "wrong_class": 1, "false_box": 1, "omissions": 1}
    below = match_counts(
        detections, np.array([0.9, 0.4, 0.4]), np.array([1, 1, 2]), boxes, labels,
        score_threshold=0.5,
    )  # fmt: skip
    assert below == {"tp": 1, "wrong_class": 0, "false_box": 0, "omissions": 1}


def test_a_shifted_box_loses_strict_ious_and_box_iou_is_exact():
    assert box_iou(np.array([[0, 0, 10, 10]]), np.array([[5, 0, 10, 10]]))[0, 0] == (
        pytest.approx(50 / 150)
    )
    metric = _metric()
    for k, (boxes, labels) in enumerate(GT):
        shifted = boxes.copy()
        if k == 0:  # every box of the first image moved by 0.3 of its width: IoU 0.54
            shifted[:, 0] += 0.3 * boxes[:, 2]
        metric.update(k, shifted, np.ones(len(labels)), labels, boxes, labels)
    result = metric.compute()
    assert result["map50"] == pytest.approx(1.0)
    assert result["map"] < 1.0


def test_states_of_disjoint_shards_add_up_to_the_whole():
    whole, first, second = _metric(), _metric(), _metric()
    rng = np.random.default_rng(0)
    for k, (boxes, labels) in enumerate(GT):
        noisy = boxes + rng.normal(0, 1.0, boxes.shape)
        scores = rng.uniform(0.3, 1.0, len(labels))
        whole.update(k, noisy, scores, labels, boxes, labels)
        (first if k % 2 else second).update(k, noisy, scores, labels, boxes, labels)
    merged = _metric()
    merged.load_state_dict(
        {key: first.state_dict()[key] + second.state_dict()[key] for key in first.state_dict()}
    )
    assert merged.compute() == whole.compute()


def test_no_detections_scores_zero_and_bad_class_ids_are_refused():
    metric = _metric()
    metric.update(0, np.zeros((0, 4)), np.zeros(0), np.zeros(0, int), *GT[0])
    result = metric.compute()
    assert result["map"] == 0.0 and result["omissions"] == 2 and result["recall"] == 0.0
    with pytest.raises(ValueError, match="class ids"):
        metric.update(1, *GT[1][:1], np.ones(1), np.array([0]), *GT[1])


def _cocoeval(images, truths, detections):
    """pycocotools' (mAP, mAP@.5) for `truths` and `detections` ([(image, class, box, score)])."""
    import contextlib
    import io

    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    truth = COCO()
    truth.dataset = {
        "images": [{"id": i} for i in range(images)],
        "annotations": [
            {"id": k + 1, "image_id": i, "category_id": c, "bbox": list(b), "area": 100.0,
             "iscrowd": 0}
            for k, (i, c, b) in enumerate(truths)
        ],
        "categories": [{"id": 1, "name": "cup"}, {"id": 2, "name": "pen"}],
    }  # fmt: skip
    results = [
        {"image_id": i, "category_id": int(c), "bbox": list(b), "score": float(s)}
        for i, c, b, s in detections
    ]
    with contextlib.redirect_stdout(io.StringIO()):
        truth.createIndex()
        evaluation = COCOeval(truth, truth.loadRes(results), iouType="bbox")
        evaluation.evaluate()
        evaluation.accumulate()
        evaluation.summarize()
    return evaluation.stats[0], evaluation.stats[1]


def test_max_detections_apply_per_image_and_class_as_in_cocoeval():
    """One image, one pen box; 100 cup detections scored 0.9 elsewhere (cups exist in another
    image) and the exact pen box at 0.5: COCOeval's maxDets=100 is per image and category, so
    pen AP is 1.0. Checked against pycocotools directly."""
    rng = np.random.default_rng(0)
    cup_boxes = np.column_stack([rng.uniform(100, 300, (100, 2)), np.full((100, 2), 10.0)])
    pen = np.array([[10.0, 10.0, 20.0, 5.0]])
    cup = np.array([[50.0, 50.0, 10.0, 10.0]])
    metric = DetectionMetric(2, CLASSES)
    boxes = np.concatenate([cup_boxes, pen])
    scores = np.concatenate([np.full(100, 0.9), [0.5]])
    labels = np.concatenate([np.ones(100, int), [2]])
    metric.update(0, boxes, scores, labels, pen, np.array([2]))
    metric.update(1, cup, np.ones(1), np.array([1]), cup, np.array([1]))
    ours = metric.coco_scores()
    assert ours["ap50_per_class"]["pen"] == pytest.approx(1.0)
    detections = [(0, c, b.tolist(), s) for b, s, c in zip(boxes, scores, labels, strict=True)]
    detections.append((1, 1, cup[0].tolist(), 1.0))
    truths = [(0, 2, pen[0].tolist()), (1, 1, cup[0].tolist())]
    assert (ours["map"], ours["map50"]) == pytest.approx(_cocoeval(2, truths, detections))


def test_the_101st_detection_of_a_class_in_an_image_is_not_scored_as_in_cocoeval():
    """100 pen detections scored 0.9 that hit nothing, then the exact pen box at 0.5: it is
    the 101st of its class in its image, past COCOeval's maxDets=100, so pen AP is 0 and the
    counts at the score threshold do not see it either (a cap of ``rank <= 100`` would count
    it a true positive)."""
    rng = np.random.default_rng(1)
    misses = np.column_stack([rng.uniform(100, 300, (100, 2)), np.full((100, 2), 10.0)])
    pen = np.array([[10.0, 10.0, 20.0, 5.0]])
    cup = np.array([[50.0, 50.0, 10.0, 10.0]])
    metric = DetectionMetric(2, CLASSES)
    boxes = np.concatenate([misses, pen])
    scores = np.concatenate([np.full(100, 0.9), [0.5]])
    metric.update(0, boxes, scores, np.full(101, 2), pen, np.array([2]))
    metric.update(1, cup, np.ones(1), np.array([1]), cup, np.array([1]))
    ours = metric.coco_scores()
    assert ours["ap50_per_class"]["pen"] == pytest.approx(0.0)
    counts = metric.threshold_counts()
    assert (counts["tp"], counts["omissions"], counts["objects"]) == (1, 1, 2)  # the cup only
    detections = [(0, 2, b.tolist(), s) for b, s in zip(boxes, scores, strict=True)]
    detections.append((1, 1, cup[0].tolist(), 1.0))
    truths = [(0, 2, pen[0].tolist()), (1, 1, cup[0].tolist())]
    assert (ours["map"], ours["map50"]) == pytest.approx(_cocoeval(2, truths, detections))


def test_merge_takes_the_other_metrics_images_and_reset_forgets():
    from semgrasp.eval.detection_metric import DetectionMetric

    box, label = np.array([[10.0, 10.0, 20.0, 20.0]]), np.array([1])
    first, second, whole = (DetectionMetric(2, ["_background_", "a"]) for _ in range(3))
    first.update(0, box, np.array([0.9]), label, box, label)
    second.update(1, box + 5, np.array([0.8]), label, box, label)
    for image, shift, score in ((0, 0, 0.9), (1, 5, 0.8)):
        whole.update(image, box + shift, np.array([score]), label, box, label)
    first.merge(second)
    assert first.summary() == whole.summary()
    first.reset()
    assert not first.seen.any() and not first.detections.any()
