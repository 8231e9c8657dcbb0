import numpy as np
import pytest
import torch

from semgrasp.datasets.sample import sample_boxes
from semgrasp.models import build_model, list_models, model_info
from semgrasp.models.detector import Detector, boxes_to_image, target_box
from semgrasp.training.detection_task import DetectionTask, detection_config
from semgrasp.training.engine import Engine
from tests.helpers.grasp_scenes import CLASSES, make_scene


def test_ssdlite_is_registered_with_its_reference_parameter_count():
    assert "ssdlite" in list_models("detection")
    info = model_info("ssdlite")
    reference = info.reference
    model = build_model(
        "ssdlite", num_classes=reference["num_classes"], width_mult=reference["width_mult"]
    )
    assert sum(p.numel() for p in model.parameters()) == reference["params"]
    with pytest.raises(ValueError, match="96"):
        build_model("ssdlite", num_classes=3, size=64)


def test_detector_boxes_come_back_in_image_pixels():
    assert boxes_to_image(np.array([[10.0, 20.0, 30.0, 60.0]]), (2.0, 4.0)).tolist() == [
        [5.0, 5.0, 10.0, 10.0]
    ]
    torch.manual_seed(0)
    detector = Detector(build_model("ssdlite", num_classes=3, size=96), CLASSES, 96)
    rgb = np.zeros((48, 80, 3), np.uint8)
    found = detector(rgb)
    assert len(found.boxes) > 0 and np.all(np.diff(found.scores) <= 0)
    assert found.boxes[:, 0].min() >= 0 and (found.boxes[:, 0] + found.boxes[:, 2]).max() <= 80.01
    assert (found.boxes[:, 1] + found.boxes[:, 3]).max() <= 48.01
    best = detector.best_box(rgb, "bar")
    assert best == tuple(found.boxes[np.flatnonzero(found.labels == 1)[0]])
    assert target_box(found, 1, min_score=1.0) is None


@pytest.mark.slow
def test_ssdlite_learns_easy_scenes_from_scratch(tmp_path):
    """A short CPU run on small generated scenes (one or two bars) reaches mAP@.5 ≥ 0.5 on
    held-out scenes."""
    torch.set_num_threads(1)
    config = detection_config(
        "quick",
        [
            "model.options={size: 128, width_mult: 0.5, min_ratio: 0.2, bn_momentum: 0.1}",
            "train.phases=[{epochs: 18, batch_size: 4}]",
            "train.device=cpu",
        ],
    )
    train = [make_scene(i, objects=1 + i % 2) for i in range(32)]
    val = [make_scene(1000 + i, objects=1 + i % 2) for i in range(12)]
    task = DetectionTask(config, train_source=train, val_source=val, class_names=CLASSES)
    line = Engine(config, task, tmp_path / "run").fit()
    assert line["val"]["map50"] >= 0.5, line["val"]
    detector = Detector.from_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")
    boxes, labels = sample_boxes(val[0])
    best = detector.best_box(val[0].image, CLASSES[labels[0]])
    assert best is not None


def test_preview_draws_truth_and_detections():
    """The TensorBoard previews: the network's input with its boxes | with the detections."""
    from torch.utils.data import DataLoader

    config = detection_config("quick", ["model.options={size: 96, width_mult: 0.5}"])
    scenes = [make_scene(i) for i in range(2)]
    task = DetectionTask(config, train_source=scenes, val_source=scenes, class_names=CLASSES)
    torch.manual_seed(0)
    model = task.build_model().eval()
    batch = next(iter(DataLoader(task.val_dataset(), batch_size=2)))
    with torch.no_grad():
        pictures = task.preview(model, batch, torch.device("cpu"))
    assert [tag for tag, _ in pictures] == ["0", "1"]
    picture = pictures[0][1]
    assert picture.shape == (96, 2 * 96, 3) and picture.dtype == np.uint8
    plain = np.round(batch["image"][0].numpy().transpose(1, 2, 0) * 255).astype(np.uint8)
    assert (picture[:, :96] != plain).any()  # the ground-truth box is drawn
