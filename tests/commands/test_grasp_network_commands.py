import json

import numpy as np

from semgrasp.cli import main
from semgrasp.core.image_io import write_depth, write_image
from semgrasp.training.engine import Engine
from semgrasp.training.grasp_task import GraspTask, grasp_config
from tests.helpers.grasp_scenes import make_scene


def test_predict_grasp_writes_json_and_figure_and_bench_pipeline_runs(tmp_path):
    cfg = grasp_config(
        "quick",
        [
            "data.size=64",
            "model.options={channel_size: 8}",
            "train.phases=[{epochs: 1, batch_size: 4}]",
        ],
    )
    scenes = [make_scene(i) for i in range(4)]
    Engine(cfg, GraspTask(cfg, train_source=scenes, val_source=scenes[:1]), tmp_path / "run").fit()
    checkpoint = tmp_path / "run" / "checkpoints" / "last.pt"
    write_image(tmp_path / "scene.png", scenes[0].image)
    write_depth(tmp_path / "scene.tiff", scenes[0].depth)
    predictions = tmp_path / "predictions"
    code = main(
        [
            "predict",
            "grasp",
            str(tmp_path / "scene.png"),
            "--depth",
            str(tmp_path / "scene.tiff"),
            "--grasp",
            str(checkpoint),
            "--out",
            str(predictions),
        ]
    )
    assert code == 0  # the mask mode (none) comes from the checkpoint
    out = predictions / "scene.grasp.json"
    saved = json.loads(out.read_text())
    assert saved["mask_mode"] == "none"
    assert saved["legacy_gt_crop"] is False and set(saved["times_s"]) >= {"grasp_net", "total"}
    assert (saved["grasp"] is None) == (saved["reason"] is not None)
    assert out.with_suffix(".png").stat().st_size > 0
    bench = tmp_path / "bench.json"
    code = main(
        [
            "bench",
            "pipeline",
            "--grasp",
            str(checkpoint),
            "--size",
            "64x48",
            "--seg-size",
            "64",
            "--repeats",
            "2",
            "--warmup",
            "1",
            "--out",
            str(bench),
        ]
    )
    assert code == 0
    stages = json.loads(bench.read_text())["stages"]
    assert stages["GR-ConvNet alone"]["segmentation"]["median_ms"] < 1.0
    assert np.isfinite(stages["mask-guided (blank)"]["total"]["median_ms"])


def test_train_eval_and_task_grasp_commands_on_a_clutter_folder(tmp_path, capsys):
    from tests.helpers.grasp_scenes import write_clutter_folder

    data = write_clutter_folder(tmp_path / "data")
    common = [
        "data.size=64",
        "model.options={channel_size: 8}",
        "train.phases=[{epochs: 1, batch_size: 3}]",
    ]
    assert (
        main(
            [
                "train",
                "grasp",
                "--data",
                str(data),
                "--name",
                "g",
                "--runs-dir",
                str(tmp_path / "runs"),
                *common,
            ]
        )
        == 0
    )
    assert (
        main(
            [
                "train",
                "grasp",
                "--data",
                str(data),
                "--name",
                "c",
                "--mask-mode",
                "channel",
                "--runs-dir",
                str(tmp_path / "runs"),
                "--legacy-gt-crop",
                *common,
            ]
        )
        == 0
    )
    grasp = tmp_path / "runs" / "g" / "checkpoints" / "last.pt"
    channel = tmp_path / "runs" / "c" / "checkpoints" / "last.pt"
    out = tmp_path / "eval.json"
    assert (
        main(
            [
                "eval",
                "grasp",
                "--checkpoint",
                str(grasp),
                "--data",
                str(data),
                "--split",
                "object",
                "--folds",
                "3",
                "--out",
                str(out),
                "--save-predictions",
                str(tmp_path / "shown"),
            ]
        )
        == 0
    )
    record = json.loads(out.read_text())
    assert len(record["folds"]) == 3 and record["same_checkpoint_all_folds"] is True
    for k, fold in enumerate(record["folds"]):  # one picture per scored item, per fold
        assert len(list((tmp_path / "shown" / f"fold{k}").glob("*.png"))) == fold["n"]
    assert sum(fold["n"] for fold in record["folds"]) == 9
    assert record["legacy_gt_crop"] is False
    assert record["folds"][0]["latency"]["network"]["median_ms"] > 0
    task = tmp_path / "task.json"
    assert (
        main(
            [
                "eval",
                "task-grasp",
                "--data",
                str(data),
                "--grasp",
                str(grasp),
                "--channel-grasp",
                str(channel),
                "--mask-dilation",
                "1",
                "--out",
                str(task),
            ]
        )
        == 0
    )
    record = json.loads(task.read_text())
    assert record["legacy_gt_crop"] is False  # the pipeline never crops about the labels
    assert record["trained_with_legacy_gt_crop"] == ["channel"]
    assert record["mask_dilation_px"] == 1
    methods = record["methods"]
    assert set(methods) == {
        "GR-ConvNet alone",
        "GR-ConvNet on the ground-truth box",
        "mask-guided (blank, ground-truth mask: oracle)",
        "mask-guided (channel, ground-truth mask: oracle)",
    }
    assert all(m["n"] == 6 for m in methods.values())  # 3 images × 2 target classes
    assert "| GR-ConvNet alone |" in task.with_suffix(".md").read_text()


def test_train_and_eval_grasp_on_real_cornell_files(shared_fixtures, tmp_path):
    """The Cornell path end to end on the real files: two real RGB-D views, each given one of
    the two real rectangle files (with their NaN rows), k-fold split, train, eval per fold."""
    import shutil

    source = shared_fixtures / "cornell"
    data = tmp_path / "cornell"
    data.mkdir()
    for stem, rectangles in (("pcd0100", "pcd0132"), ("pcd0101", "pcd0165")):
        for suffix in ("r.png", "d.tiff"):
            shutil.copy(source / f"{stem}{suffix}", data / f"{stem}{suffix}")
        shutil.copy(source / f"{rectangles}cpos.txt", data / f"{stem}cpos.txt")
    split = tmp_path / "split.json"
    argv = ["split", str(data), "--format", "cornell", "--kind", "kfold", "--folds", "2"]
    assert main([*argv, "--out", str(split)]) == 0
    runs = tmp_path / "runs"
    checkpoints = []
    for fold in (0, 1):
        argv = ["train", "grasp", "--recipe", "cornell", "--data", str(data)]
        argv += ["--split-file", str(split), "--fold", str(fold), "--name", f"f{fold}"]
        argv += ["--runs-dir", str(runs), "data.size=64", "model.options={channel_size: 8}"]
        assert main([*argv, "train.phases=[{epochs: 1, batch_size: 1}]"]) == 0
        checkpoints.append(str(runs / f"f{fold}" / "checkpoints" / "last.pt"))
    out = tmp_path / "eval.json"
    argv = ["eval", "grasp", "--checkpoint", *checkpoints, "--data", str(data)]
    assert main([*argv, "--split-file", str(split), "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert [fold["n"] for fold in record["folds"]] == [1, 1]  # each fold scores its held-out view
    assert record["same_checkpoint_all_folds"] is False and record["legacy_gt_crop"] is False
    for fold in record["folds"]:  # the accuracy is the count it reports, not any number
        assert fold["accuracy"] == fold["correct"] / fold["n"]
        assert sum(map(bool, fold["per_image"].values())) == fold["correct"]


def test_another_model_than_the_recipes_drops_the_recipes_builder_options(tmp_path):
    from semgrasp.models.checkpoint import load_checkpoint
    from tests.helpers.grasp_scenes import write_clutter_folder

    data = write_clutter_folder(tmp_path / "data")
    argv = ["train", "grasp", "--data", str(data), "--model", "ggcnn", "--name", "g"]
    argv += ["--runs-dir", str(tmp_path / "runs"), "data.size=64"]
    assert main([*argv, "train.phases=[{epochs: 1, batch_size: 3}]"]) == 0
    saved = load_checkpoint(tmp_path / "runs" / "g" / "checkpoints" / "last.pt")
    assert saved["builder"] == "ggcnn" and "channel_size" not in saved["model_options"]
