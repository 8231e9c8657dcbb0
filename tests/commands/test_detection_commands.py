import json
from pathlib import Path

import pytest

from semgrasp.cli import main
from semgrasp.commands.eval_task_grasp import SSD_GRCNN, YOLO_GG
from semgrasp.commands.synth import _object_range
from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.grasp_dataset import ClutterSource
from semgrasp.pipelines.methods import build_method
from semgrasp.training.engine import Engine
from semgrasp.training.grasp_task import GraspTask, grasp_config
from tests.helpers.grasp_scenes import write_clutter_folder

TINY_DETECTOR = [
    "model.options={size: 96, width_mult: 0.25}",
    "train.phases=[{epochs: 1, batch_size: 2}]",
    "train.device=cpu",
]


def test_train_det_eval_det_and_the_detector_rows_of_eval_task_grasp(tmp_path, monkeypatch):
    data = write_clutter_folder(tmp_path / "data", train=4, val=3, objects=2)
    runs = tmp_path / "runs"
    assert main(["train", "det", "--data", str(data), "--runs-dir", str(runs), "--name", "det",
                 *TINY_DETECTOR]) == 0  # fmt: skip
    detector = runs / "det" / "checkpoints" / "last.pt"
    assert detector.is_file()
    out = tmp_path / "det.json"
    args = ["eval", "det", "--checkpoint", str(detector), "--data", str(data), "--out", str(out)]
    assert main(args) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "eval.det" and record["split"] == "val"
    metrics = record["metrics"]
    assert metrics["images"] == 3 and metrics["objects"] == 6
    assert 0.0 <= metrics["map"] <= metrics["map50"] <= 1.0
    assert metrics["tp"] + metrics["omissions"] == metrics["objects"]
    # the rates are the counts the record holds (YOLO–GG's Table 1), not any number in [0, 1]
    assert metrics["misdetections"] == metrics["wrong_class"] + metrics["false_box"]
    assert metrics["recall"] == pytest.approx(metrics["tp"] / metrics["objects"])
    shown = metrics["tp"] + metrics["misdetections"]
    if shown:
        assert metrics["precision"] == pytest.approx(metrics["tp"] / shown)
    assert record["detection_time"]["median_ms"] > 0

    config = grasp_config(
        "quick", ["data.size=64", "model.options={channel_size: 8}", "train.phases=[{epochs: 1, "
                  "batch_size: 2}]", f"data.root={data}", "train.device=cpu"]
    )  # fmt: skip
    Engine(config, GraspTask(config), tmp_path / "grasp").fit()
    grasp = tmp_path / "grasp" / "checkpoints" / "last.pt"
    out = tmp_path / "task.json"
    args = ["eval", "task-grasp", "--data", str(data), "--grasp", str(grasp), "--det",
            str(detector), "--by-objects", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    record = json.loads(out.read_text())
    methods = record["methods"]
    alone = methods["GR-ConvNet alone"]
    for name in (SSD_GRCNN, YOLO_GG):  # the same queries, scored by the same metric
        assert methods[name]["n"] == alone["n"] == 6
        assert set(methods[name]["per_query"]) == set(alone["per_query"])
    rows = record["by_objects"]
    assert [row["objects"] for row in rows] == [2] and rows[0]["images"] == 3
    assert rows[0]["grasp_queries"] == 6
    assert rows[0]["grasp_accuracy"] == methods[YOLO_GG]["accuracy"]
    assert "YOLO–GG by number of objects" in Path(record["table"]).read_text()

    scene = ClutterSource(data, "val")[0]
    target = scene.class_names[scene.instances[0].class_id]
    monkeypatch.setenv("SEMGRASP_ZOO", str(tmp_path / "no-zoo"))  # no default detector
    for name in ("ssd-grcnn", "yolo-gg"):  # the simulator's methods, on a camera image
        with pytest.raises(SemgraspError, match="--detector"):
            build_method(name, {"grasp_net": str(grasp)})
        method = build_method(name, {"detector": str(detector), "grasp_net": str(grasp)})
        result = method(scene.load_image(), scene.depth, target, None)
        assert (result.grasp is None) == (result.reason is not None)


def test_by_objects_needs_a_detector(tmp_path, capsys):
    data = write_clutter_folder(tmp_path / "data", train=1, val=1, objects=1)
    config = grasp_config(
        "quick", ["data.size=64", "model.options={channel_size: 8}",
                  "train.phases=[{epochs: 1, batch_size: 1}]", f"data.root={data}",
                  "train.device=cpu"]
    )  # fmt: skip
    Engine(config, GraspTask(config), tmp_path / "grasp").fit()
    grasp = tmp_path / "grasp" / "checkpoints" / "last.pt"
    code = main(["eval", "task-grasp", "--data", str(data), "--grasp", str(grasp),
                 "--by-objects", "--out", str(tmp_path / "t.json")])  # fmt: skip
    assert code == 1 and "--det" in capsys.readouterr().err


def test_synth_object_counts_parse():
    assert _object_range("3") == (3, 3) and _object_range("2-4") == (2, 4)
    for bad in ("0", "4-2", "x"):
        with pytest.raises(SemgraspError, match="--objects"):
            _object_range(bad)
