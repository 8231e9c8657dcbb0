"""The training engine through the segmentation task, on the generated shapes set."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import torch

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.shapes import SHAPE_CLASSES, make_shapes
from semgrasp.models.checkpoint import load_checkpoint
from semgrasp.training.engine import Engine, cosine_lr
from semgrasp.training.segmentation_task import SegmentationTask, segmentation_config

TINY = (
    "model.options={width_mult: 0.5, decoder_channels: 32, low_project_channels: 16}",
    "data.size=48",
)

# A training run as a separate process (for kills and torchrun): arguments RUN_DIR EPOCHS RESUME.
SCRIPT = textwrap.dedent(
    f"""
    import sys
    import torch
    from semgrasp.datasets.shapes import SHAPE_CLASSES, make_shapes
    from semgrasp.training.engine import Engine
    from semgrasp.training.segmentation_task import SegmentationTask, segmentation_config

    torch.set_num_threads(1)
    run_dir, epochs, resume = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1"
    config = segmentation_config(
        "quick", [*{list(TINY)!r}, f"train.phases=[{{{{epochs: {{epochs}}, batch_size: 4}}}}]"]
    )
    task = SegmentationTask(
        config, train_source=make_shapes(16, 48, seed=1), val_source=make_shapes(6, 48, seed=2),
        class_names=SHAPE_CLASSES,
    )
    Engine(config, task, run_dir).fit(resume=resume)
    """
)


def run_script(tmp_path: Path, *args: str) -> subprocess.Popen:
    script = tmp_path / "train.py"
    script.write_text(SCRIPT, encoding="utf-8")
    return subprocess.Popen([sys.executable, str(script), *args])


def task_for(config, train=16, val=6):
    return SegmentationTask(
        config,
        train_source=make_shapes(train, 48, seed=1),
        val_source=make_shapes(val, 48, seed=2),
        class_names=SHAPE_CLASSES,
    )


def test_cosine_schedule():
    assert cosine_lr(0.007, 0.0, 0.0) == pytest.approx(0.007)
    assert cosine_lr(0.007, 0.0, 0.5) == pytest.approx(0.0035)
    assert cosine_lr(0.007, 0.001, 1.0) == pytest.approx(0.001)


def test_config_layers_and_unknown_keys():
    config = segmentation_config("paper", ["train.seed=3", "model.options.output_stride=8"])
    assert [p["epochs"] for p in config["train"]["phases"]] == [50, 150]
    assert [p["batch_size"] for p in config["train"]["phases"]] == [6, 8]
    assert config["train"]["phases"][0]["freeze"] == ["encoder"]
    assert config["train"]["optimizer"] == {
        "name": "sgd",
        "lr": 0.007,
        "momentum": 0.9,
        "weight_decay": 0.0001,
    }
    assert config["train"]["seed"] == 3 and config["model"]["options"] == {"output_stride": 8}
    from semgrasp.core.errors import DataError

    with pytest.raises(DataError, match="unknown key"):
        segmentation_config("quick", ["train.sead=1"])
    with pytest.raises(SemgraspError, match="unknown recipe"):
        segmentation_config("slow")


def test_run_directory_metrics_and_checkpoints(tmp_path):
    config = segmentation_config("quick", [*TINY, "train.phases=[{epochs: 2, batch_size: 4}]"])
    Engine(config, task_for(config), tmp_path / "run").fit()
    run = tmp_path / "run"
    assert (run / "config.yaml").is_file()
    lines = [json.loads(t) for t in (run / "metrics.jsonl").read_text().splitlines()]
    assert [line["epoch"] for line in lines] == [1, 2]
    assert {"miou", "mpa", "aacc", "confusion"} <= set(lines[-1]["val"])
    assert lines[-1]["val"]["pixels"] == 6 * 48 * 48
    last = load_checkpoint(run / "checkpoints" / "last.pt")
    assert last["builder"] == "improved_deeplabv3plus" and last["classes"] == SHAPE_CLASSES
    assert last["epoch"] == 2 and last["step"] == 2 * (16 // 4) and "optimizer" in last
    assert (run / "checkpoints" / "best.pt").is_file()
    assert not (run / "tensorboard").exists()  # only with train.tensorboard
    with pytest.raises(SemgraspError, match="already there"):
        Engine(config, task_for(config), run).fit()
    with pytest.raises(SemgraspError, match="nothing to resume"):
        Engine(config, task_for(config), tmp_path / "other").fit(resume=True)


def test_frozen_phase_leaves_the_encoder_untouched(tmp_path):
    config = segmentation_config(
        "quick", [*TINY, "train.phases=[{epochs: 1, batch_size: 4, freeze: [encoder]}]"]
    )
    task = task_for(config, train=8, val=2)
    torch.manual_seed(config["train"]["seed"])
    initial = task.build_model().state_dict()
    Engine(config, task, tmp_path / "run").fit()
    trained = load_checkpoint(tmp_path / "run" / "checkpoints" / "last.pt")["state_dict"]
    for key, value in initial.items():
        if key.startswith("encoder."):
            assert torch.equal(trained[key], value), key  # weights and BN statistics
    assert not torch.equal(trained["head.classifier.weight"], initial["head.classifier.weight"])


@pytest.mark.slow
def test_quick_recipe_learns_the_shapes_set(tmp_path):
    config = segmentation_config(
        "quick",
        [
            "model.options={width_mult: 0.5, decoder_channels: 64, low_project_channels: 24}",
            "data.size=64",
            "train.phases=[{epochs: 20, batch_size: 8}]",
        ],
    )
    task = SegmentationTask(
        config,
        train_source=make_shapes(48, 64, seed=1),
        val_source=make_shapes(16, 64, seed=2),
        class_names=SHAPE_CLASSES,
    )
    line = Engine(config, task, tmp_path / "run").fit()
    assert line["val"]["miou"] >= 0.8, line["val"]


@pytest.mark.slow
def test_resume_after_a_kill_equals_the_uninterrupted_run(tmp_path):
    epochs = "5"
    run_script(tmp_path, str(tmp_path / "whole"), epochs, "0").wait(timeout=600)
    process = run_script(tmp_path, str(tmp_path / "killed"), epochs, "0")
    metrics = tmp_path / "killed" / "metrics.jsonl"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:
        if metrics.exists() and len(metrics.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    assert process.poll() is None, "the run ended before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    done = load_checkpoint(tmp_path / "killed" / "checkpoints" / "last.pt")["epoch"]
    assert 2 <= done < int(epochs)
    assert run_script(tmp_path, str(tmp_path / "killed"), epochs, "1").wait(timeout=600) == 0
    whole = load_checkpoint(tmp_path / "whole" / "checkpoints" / "last.pt")
    resumed = load_checkpoint(tmp_path / "killed" / "checkpoints" / "last.pt")
    assert resumed["epoch"] == whole["epoch"] == int(epochs)
    assert resumed["step"] == whole["step"]
    for key, value in whole["state_dict"].items():
        assert torch.equal(resumed["state_dict"][key], value), key
    lines = [json.loads(t) for t in metrics.read_text().splitlines()]
    assert [line["epoch"] for line in lines] == list(range(1, int(epochs) + 1))


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.slow
def test_ddp_with_two_cpu_processes_gives_one_checkpoint(tmp_path):
    script = tmp_path / "train.py"
    script.write_text(SCRIPT, encoding="utf-8")
    command = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--nproc_per_node",
        "2",
        "--master_addr",
        "127.0.0.1",
        "--master_port",
        str(free_port()),
        str(script),
        str(tmp_path / "ddp"),
        "2",
        "0",
    ]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    checkpoints = sorted(p.name for p in (tmp_path / "ddp" / "checkpoints").iterdir())
    assert checkpoints == ["best.pt", "last.pt"]
    lines = [json.loads(t) for t in (tmp_path / "ddp" / "metrics.jsonl").read_text().splitlines()]
    assert [line["epoch"] for line in lines] == [1, 2]  # one writer, not two
    assert lines[-1]["val"]["pixels"] == 6 * 48 * 48  # the ranks' shares add up to the split
    last = load_checkpoint(tmp_path / "ddp" / "checkpoints" / "last.pt")
    # 16 images, 2 processes, batch 4 each: 2 steps an epoch.
    assert last["step"] == 4
    assert not any(k.startswith("module.") for k in last["state_dict"])


def test_a_run_folder_has_one_writer(tmp_path):
    from semgrasp.core.locks import FolderBusy, folder_lock

    config = segmentation_config("quick", [*TINY, "train.phases=[{epochs: 1, batch_size: 4}]"])
    run = tmp_path / "run"
    with folder_lock(run), pytest.raises(FolderBusy, match="another semgrasp process"):
        Engine(config, task_for(config), run).fit()
    assert not run.exists()


def read_events(folder: Path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(folder), size_guidance={"scalars": 0, "images": 0})
    events.Reload()
    return events


def test_tensorboard_logs_every_epoch_and_a_resume_continues_it(tmp_path, monkeypatch):
    pytest.importorskip("tensorboard")
    import semgrasp.training.engine

    noted = []
    monkeypatch.setattr(semgrasp.training.engine, "note_written", noted.append)
    options = [*TINY, "train.tensorboard=true", "train.tensorboard_images=2"]
    one = segmentation_config("quick", [*options, "train.phases=[{epochs: 1, batch_size: 4}]"])
    two = segmentation_config("quick", [*options, "train.phases=[{epochs: 2, batch_size: 4}]"])
    run = tmp_path / "run"
    Engine(one, task_for(one, train=8, val=3), run).fit()
    after_one = (run / "checkpoints" / "last.pt").read_bytes()
    Engine(two, task_for(two, train=8, val=3), run).fit(resume=True)
    # As if killed after epoch 2's events but before its checkpoint: resumed from epoch 1
    # again, the new file hides the old epoch 2 (TensorBoard's purge step).
    (run / "checkpoints" / "last.pt").write_bytes(after_one)
    Engine(two, task_for(two, train=8, val=3), run).fit(resume=True)

    board = run / "tensorboard"
    files = sorted(board.iterdir())
    assert len(files) == 3 and all(f.name.startswith("events.out.tfevents.") for f in files)
    assert set(files) <= set(noted)  # in the ledger of a folder semgrasp owns (the demo's)
    events = read_events(board)
    scalars = set(events.Tags()["scalars"])
    assert {"train/loss", "train/lr", "time/epoch_seconds", "val/miou", "val/mpa"} <= scalars
    assert "val/per_class/disc/iou" in scalars  # per-class rows by class name
    lines = [json.loads(t) for t in (run / "metrics.jsonl").read_text().splitlines()]
    for tag, key in (("train/loss", "train_loss"), ("train/lr", "lr")):
        values = events.Scalars(tag)
        assert [v.step for v in values] == [1, 2], tag  # one per epoch, continued
        assert [v.value for v in values] == pytest.approx([line[key] for line in lines])
    assert [v.value for v in events.Scalars("val/miou")] == pytest.approx(
        [line["val"]["miou"] for line in lines]
    )
    assert sorted(events.Tags()["images"]) == ["preview/0", "preview/1"]
    image = events.Images("preview/0")
    assert [v.step for v in image] == [1, 2]
    assert (image[-1].width, image[-1].height) == (3 * 48, 48)  # image | truth | prediction


def test_tensorboard_without_the_package_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)  # import fails
    config = segmentation_config(
        "quick", [*TINY, "train.phases=[{epochs: 1, batch_size: 4}]", "train.tensorboard=true"]
    )
    with pytest.raises(SemgraspError, match=r"pip install 'semgrasp\[tensorboard\]'"):
        Engine(config, task_for(config, train=4, val=1), tmp_path / "run").fit()
    assert not any(tmp_path.iterdir())


def test_new_head_keeps_every_weight_but_the_class_layers(tmp_path):
    from semgrasp.training.engine import class_layers, init_weights
    from tests.helpers.class_lists import segmentation_checkpoint

    config = segmentation_config("quick", TINY)
    task = SegmentationTask(
        config, train_source=[], class_names=["_background_", "cup", "mug", "plate"]
    )
    fresh = class_layers(task)
    assert fresh and all(key.startswith("head.") for key in fresh)
    path = segmentation_checkpoint(tmp_path / "seg.pt", SHAPE_CLASSES)  # 3 classes, not 4
    checkpoint = load_checkpoint(path)
    model = task.build_model()
    new = {key: value.clone() for key, value in model.state_dict().items()}
    facts = init_weights(model, checkpoint, str(path), fresh=fresh)
    assert facts == {
        "checkpoint": str(path),
        "new_head": True,
        "fresh": fresh,
        "classes": SHAPE_CLASSES,
    }
    for key, value in model.state_dict().items():
        kept = new[key] if key in fresh else checkpoint["state_dict"][key]
        assert torch.equal(value, kept), key
    with pytest.raises(SemgraspError, match="head.*has shape"):  # without a new head: refused
        init_weights(task.build_model(), checkpoint, str(path))
