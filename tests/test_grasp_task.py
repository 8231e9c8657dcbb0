import json
import sys
from pathlib import Path

import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent / "models"))
from grasp_scenes import make_scene  # noqa: E402

from semgrasp.engine import Engine  # noqa: E402
from semgrasp.grasp_task import GraspTask, grasp_config  # noqa: E402
from semgrasp.task_grasp_pipeline import GraspNet  # noqa: E402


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
