"""`semgrasp predict grasp`: folders, the mask mode of the checkpoint, depth checked, output
under --out (issue #17)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from semgrasp.checkpoint import save_checkpoint
from semgrasp.cli import main
from semgrasp.image_io import write_depth, write_image
from semgrasp.models import build_model


def _checkpoint(path, mask_mode: str):
    model = build_model("grconvnet", input_channels=4, channel_size=4)
    return save_checkpoint(
        path,
        task="grasp",
        builder="grconvnet",
        model_options={"input_channels": 4, "channel_size": 4},
        classes=[],
        state_dict=model.state_dict(),
        grasp_view={"size": 32, "inputs": "rgbd", "mask_mode": mask_mode},
    )


@pytest.fixture
def scenes(tmp_path):
    images, depth = tmp_path / "JPEGImages", tmp_path / "depth"
    rng = np.random.default_rng(0)
    for stem in ("a", "b"):
        write_image(images / f"{stem}.png", rng.integers(0, 255, (24, 32, 3), dtype=np.uint8))
        write_depth(depth / f"{stem}.tiff", np.full((24, 32), 0.6, np.float32))
    return images, depth


def test_a_folder_of_images_with_the_checkpoints_mask_mode(tmp_path, scenes, capsys, monkeypatch):
    images, depth = scenes
    grasp = _checkpoint(tmp_path / "plain.pt", "none")
    monkeypatch.chdir(tmp_path)
    assert (
        main(["predict", "grasp", str(images), "--depth", str(depth), "--grasp", str(grasp)]) == 0
    )
    printed = capsys.readouterr().out
    assert "no grasp: no grasp" not in printed and "2 prediction(s) in predictions" in printed
    for stem in ("a", "b"):
        saved = json.loads((tmp_path / "predictions" / f"{stem}.grasp.json").read_text())
        assert saved["mask_mode"] == "none" and saved["depth"].endswith(f"{stem}.tiff")
        assert (tmp_path / "predictions" / f"{stem}.grasp.png").is_file()
    assert sorted(p.name for p in images.iterdir()) == ["a.png", "b.png"]  # nothing in the data


def test_a_mask_guided_network_asks_for_the_segmenter(tmp_path, scenes, capsys):
    images, depth = scenes
    grasp = _checkpoint(tmp_path / "blank.pt", "blank")
    argv = ["predict", "grasp", str(images / "a.png"), "--depth", str(depth / "a.tiff")]
    assert main([*argv, "--grasp", str(grasp), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "mask mode 'blank'" in err and "pass --seg" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_an_8_bit_image_is_not_a_depth_map(tmp_path, scenes, capsys):
    images, _ = scenes
    grey = tmp_path / "grey.png"
    Image.new("L", (32, 24), 100).save(grey)
    grasp = _checkpoint(tmp_path / "plain.pt", "none")
    argv = ["predict", "grasp", str(images / "a.png"), "--depth", str(grey), "--grasp", str(grasp)]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 1
    captured = capsys.readouterr()
    assert "a L image, not a depth map" in captured.out + captured.err
    assert "nothing was predicted" in captured.err
