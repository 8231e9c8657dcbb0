"""A user's mistake on the command line ends in one or two lines saying what is wrong, never a
traceback, and leaves nothing behind (issue #17's cases)."""

from __future__ import annotations

import pytest

from semgrasp.checkpoint import save_checkpoint
from semgrasp.cli import main
from semgrasp.models import build_model


@pytest.fixture
def grasp_checkpoint(tmp_path):
    model = build_model("grconvnet", input_channels=4, channel_size=4)
    return save_checkpoint(
        tmp_path / "grasp.pt",
        task="grasp",
        builder="grconvnet",
        model_options={"input_channels": 4, "channel_size": 4},
        classes=[],
        state_dict=model.state_dict(),
        grasp_view={"size": 32},
    )


def _fails_cleanly(argv, capsys, *expected):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 2, err
    for text in expected:
        assert text in err, err


def test_training_mistakes_say_what_to_do_and_leave_no_run_folder(tmp_path, capsys):
    runs = tmp_path / "runs"
    data = tmp_path / "data"
    data.mkdir()
    base = ["--data", str(data), "--runs-dir", str(runs)]
    _fails_cleanly(["train", "seg", *base, "--model", "deeplab"], capsys, "improved_deeplabv3plus")
    _fails_cleanly(["train", "seg", *base, "--model", "grconvnet"], capsys, "is a grasp model")
    _fails_cleanly(
        ["train", "seg", "--data", str(tmp_path / "nope"), "--runs-dir", str(runs)],
        capsys,
        "no such file or folder",
    )
    _fails_cleanly(["train", "grasp", *base, "--device", "cuda:7"], capsys, "--device")
    assert not runs.exists() or not any(runs.iterdir())


def test_wrong_kind_checkpoints_and_bad_sizes(tmp_path, grasp_checkpoint, capsys):
    _fails_cleanly(
        ["eval", "seg", "--checkpoint", str(grasp_checkpoint), "--data", str(tmp_path)],
        capsys,
        "a grasp checkpoint, not a segmentation one",
    )
    _fails_cleanly(
        ["eval", "seg", "--checkpoint", str(grasp_checkpoint), "--data", str(tmp_path)]
        + ["--size", "-5"],
        capsys,
        "--size -5",
    )
    _fails_cleanly(["check", str(tmp_path / "nonexist")], capsys, "no such file or folder")


def test_an_unknown_suite_lists_the_shipped_ones(capsys):
    _fails_cleanly(["score", "--suite", "nosuch"], capsys, "shipped: sample")
