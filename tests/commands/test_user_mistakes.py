"""A user's mistake on the command line ends in one or two lines saying what is wrong, never a
traceback, and leaves nothing behind (issue #17's cases)."""

from __future__ import annotations

import sys

import pytest
import torch

from semgrasp.cli import main
from semgrasp.models import build_model
from semgrasp.models.checkpoint import load_checkpoint, save_checkpoint
from tests.commands.conftest import write_shapes_voc
from tests.helpers.grasp_scenes import write_clutter_folder

SEG_OPTIONS = {"width_mult": 0.5, "decoder_channels": 16, "low_project_channels": 8}
TINY_SEG = [
    "model.options={width_mult: 0.5, decoder_channels: 16, low_project_channels: 8}",
    "data.size=48",
    "train.phases=[{epochs: 1, batch_size: 4}]",
]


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


@pytest.fixture(scope="module")
def voc(tmp_path_factory):
    return write_shapes_voc(tmp_path_factory.mktemp("voc"), 8)


@pytest.fixture(scope="module")
def clutter(tmp_path_factory):
    return write_clutter_folder(tmp_path_factory.mktemp("clutter"), train=2, val=1)


def _seg_state(classes: int) -> dict[str, torch.Tensor]:
    return build_model("improved_deeplabv3plus", num_classes=classes, **SEG_OPTIONS).state_dict()


def _seg_checkpoint(path, classes: int = 3, builder: str = "improved_deeplabv3plus"):
    return save_checkpoint(
        path,
        task="segmentation",
        builder=builder,
        model_options=SEG_OPTIONS,
        classes=["_background_", *(f"c{i}" for i in range(1, classes))],
        state_dict=_seg_state(classes),
        input_size=48,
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
    for size in ("-5", "0", "160x", "96x64"):
        _fails_cleanly(
            ["eval", "seg", "--checkpoint", str(grasp_checkpoint), "--data", str(tmp_path)]
            + ["--size", size],
            capsys,
            f"--size {size}",
        )
    _fails_cleanly(["check", str(tmp_path / "nonexist")], capsys, "no such file or folder")


def test_an_unknown_suite_lists_the_shipped_ones(capsys):
    _fails_cleanly(["score", "--suite", "nosuch"], capsys, "shipped: sample")


def test_weights_of_another_shape_for_init_or_resume_name_the_first_tensor(
    tmp_path, voc, clutter, grasp_checkpoint, capsys
):
    runs = tmp_path / "runs"
    seg = ["train", "seg", "--data", str(voc), "--runs-dir", str(runs), "--device", "cpu"]
    five = _seg_checkpoint(tmp_path / "five.pt", classes=5)
    expected = "the model expects (3, 16, 1, 1): the checkpoint was made for another model"
    _fails_cleanly(  # classes are compared by name before any weight is loaded
        [*seg, "--name", "i", "--init", str(five), *TINY_SEG],
        capsys,
        f"the training data and --init {five} have different classes (3 and 5",
        "add --new-head",
    )
    assert not (runs / "i").exists()
    assert main([*seg, "--name", "r", *TINY_SEG]) == 0
    last = runs / "r" / "checkpoints" / "last.pt"
    fields = {k: v for k, v in load_checkpoint(last).items() if k != "checksum"}
    save_checkpoint(last, **{**fields, "state_dict": _seg_state(5)})  # another run's weights
    capsys.readouterr()
    _fails_cleanly(
        [*seg, "--name", "r", "--resume"],
        capsys,
        f"{last}: head.classifier.weight has shape (5, 16, 1, 1) in the file, {expected}",
    )
    grasp = ["train", "grasp", "--data", str(clutter), "--runs-dir", str(runs), "--device", "cpu"]
    _fails_cleanly(  # the checkpoint's GR-ConvNet has 4 channels, the command line asks 8
        [*grasp, "--name", "g", "--init", str(grasp_checkpoint), "model.options.channel_size=8"],
        capsys,
        f"{grasp_checkpoint}: encoder.0.0.weight has shape (4, 4, 9, 9) in the file, the model "
        "expects (8, 4, 9, 9)",
    )
    _fails_cleanly(
        [*grasp, "--name", "g", "--init", str(five)],
        capsys,
        f"--init {five}: a segmentation checkpoint; this command trains grasp models",
    )


def test_an_unknown_builder_is_refused_with_the_known_ones(tmp_path, voc, capsys):
    edited = _seg_checkpoint(tmp_path / "edited.pt", builder="deeplab_v9")
    image = str(voc / "JPEGImages" / "shapes_0000.jpg")
    known = "unknown model builder 'deeplab_v9' (known: deeplabv3plus, ggcnn"
    for argv in (
        ["eval", "seg", "--checkpoint", str(edited), "--data", str(voc)],
        ["predict", "seg", image, "--checkpoint", str(edited), "--out", str(tmp_path / "p")],
        ["export", "--checkpoint", str(edited), "--out", str(tmp_path / "x.onnx")],
        ["sim", "viewpoint", "--segmenter", str(edited), "--trials", "1", "--quiet"]
        + ["--out", str(tmp_path / "v.json")],
    ):
        _fails_cleanly(argv, capsys, f"{edited}: builder: {known}")


def test_a_grasp_checkpoint_where_a_segmenter_goes_and_the_reverse(
    tmp_path, voc, clutter, grasp_checkpoint, capsys
):
    grasp = str(grasp_checkpoint)
    image = str(voc / "JPEGImages" / "shapes_0000.jpg")
    depth = str(next((clutter / "depth").iterdir()))
    kind = f"{grasp}: a grasp checkpoint (builder grconvnet), "
    for argv, option in (
        (["sim", "viewpoint", "--segmenter", grasp, "--trials", "1"], "--segmenter"),
        (
            ["sim", "grasp", "--method", "mask-grcnn", "--segmenter", grasp, "--grasp-net", grasp]
            + ["--trials", "1"],
            "--segmenter",
        ),  # fmt: skip
        (["eval", "task-grasp", "--data", str(clutter), "--grasp", grasp, "--seg", grasp], "--seg"),
        (["predict", "grasp", image, "--depth", depth, "--grasp", grasp, "--seg", grasp], "--seg"),
        (["predict", "seg", image, "--checkpoint", grasp], "--checkpoint"),
        (["export", "--checkpoint", grasp], "--checkpoint"),
    ):
        out = ["--quiet"] if argv[0] == "sim" else []
        out += ["--out", str(tmp_path / "out")]
        _fails_cleanly(argv + out, capsys, f"{kind}{option} needs a segmentation checkpoint")
        assert not (tmp_path / "out").exists()
    seg = str(_seg_checkpoint(tmp_path / "seg.pt"))
    _fails_cleanly(
        ["eval", "task-grasp", "--data", str(clutter), "--grasp", seg],
        capsys,
        f"{seg}: task: not a grasp-network checkpoint",
    )


def test_a_flipped_bit_in_a_checkpoint_is_refused(tmp_path, voc, capsys):
    path = _seg_checkpoint(tmp_path / "x.pt")
    weights = load_checkpoint(path)["state_dict"]["encoder.low.0.0.weight"]
    data = bytearray(path.read_bytes())
    offset = data.find(weights.numpy().tobytes())  # where that tensor's bytes are in the file
    assert offset >= 0
    data[offset + 5] ^= 0x02
    path.write_bytes(bytes(data))
    _fails_cleanly(
        ["eval", "seg", "--checkpoint", str(path), "--data", str(voc)],
        capsys,
        f"{path}: checksum mismatch (the file is corrupt or was modified)",
    )


def test_tensorboard_without_its_package_says_what_to_install(
    tmp_path, voc, clutter, monkeypatch, capsys
):
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)  # as if not installed
    runs = tmp_path / "runs"
    for kind, data in (("seg", voc), ("grasp", clutter), ("det", clutter)):
        _fails_cleanly(
            ["train", kind, "--data", str(data), "--runs-dir", str(runs), "--tensorboard"],
            capsys,
            "pip install 'semgrasp[tensorboard]'",
        )
    assert not runs.exists() or not any(runs.iterdir())


@pytest.mark.parametrize(
    "argv",
    [
        ["synth", "OUT", "--seed", "-1"],
        ["split", "DATA", "--seed", "-1"],
        ["convert", "--from", "labelme", "--to", "voc", "SRC", "OUT", "--seed", "-1"],
        ["sim", "grasp", "--seed", "-1", "--out", "OUT"],
        ["sim", "viewpoint", "--seed", "x", "--out", "OUT"],
        ["demo", "--seed", str(2**63), "--out", "OUT"],
    ],
)
def test_a_seed_no_generator_takes_is_refused_before_any_work(tmp_path, capsys, argv):
    """numpy's generators take no negative seed: `convert --seed -1` used to fail in its last
    step, after converting every item."""
    argv = [str(tmp_path / a) if a in ("OUT", "SRC", "DATA") else a for a in argv]
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    assert "argument --seed: expected a whole number from 0 to 2**63 - 1" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
