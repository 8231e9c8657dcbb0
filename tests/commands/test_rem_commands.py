import json

import pytest

from semgrasp.cli import main
from semgrasp.pipelines.methods import build_method
from tests.helpers.grasp_scenes import write_clutter_folder

SHORT = ["data.size=64", "train.phases=[{epochs: 1, batch_size: 3}]"]


def train(tmp_path, data, name, *args):
    runs = tmp_path / "runs"
    code = main(
        ["train", "grasp", "--data", str(data), "--name", name, "--runs-dir", str(runs), *args]
    )
    assert code == 0
    return runs / name / "checkpoints" / "last.pt"


@pytest.mark.slow  # trains three small networks
def test_train_and_eval_grasp_and_task_grasp_take_rem_checkpoints(tmp_path):
    data = write_clutter_folder(tmp_path / "data", train=6, val=3)
    rem = train(tmp_path, data, "rem", "--model", "rem", "--recipe", "rem-quick", *SHORT)
    multi = train(
        tmp_path, data, "multi", "--model", "rem_multitask", "--recipe", "rem-quick", *SHORT
    )
    grcnn = train(
        tmp_path, data, "grcnn", "--recipe", "quick", "model.options={channel_size: 8}", *SHORT
    )
    out = tmp_path / "eval.json"
    assert main(["eval", "grasp", "--checkpoint", str(rem), "--data", str(data), "--split", "val",
                 "--out", str(out)]) == 0  # fmt: skip
    record = json.loads(out.read_text())
    assert record["model"] == "rem" and record["folds"][0]["n"] == 3
    assert len(record["model_options"]["anchor_sizes"]) == 3
    assert record["folds"][0]["latency"]["network"]["median_ms"] > 0
    assert main(["eval", "grasp", "--checkpoint", str(rem), "--data", str(data), "--split",
                 "object", "--folds", "3", "--out", str(out)]) == 0  # fmt: skip
    folds = json.loads(out.read_text())["folds"]
    assert len(folds) == 3 and sum(f["n"] for f in folds) == 9
    out = tmp_path / "task.json"
    assert main(["eval", "task-grasp", "--data", str(data), "--grasp", str(grcnn), "--rem",
                 str(multi), "--out", str(out)]) == 0  # fmt: skip
    methods = json.loads(out.read_text())["methods"]
    row = methods["multi-task REM (grasp class = target)"]
    assert row["n"] == methods["GR-ConvNet alone"]["n"] > 0
    # the single-task checkpoint is refused where a class must pick the target
    assert main(["eval", "task-grasp", "--data", str(data), "--grasp", str(grcnn), "--rem",
                 str(rem), "--out", str(out)]) == 1  # fmt: skip
    method = build_method("rem", {"grasp_net": str(multi)})
    assert method.pipeline.grasp_net.classes[1:] == ["bar", "block"]
