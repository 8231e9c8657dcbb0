"""Every command that pairs a checkpoint with data matches classes by name: the same list
goes, another order is remapped (and noted), other classes are refused naming them."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from semgrasp.cli import main
from semgrasp.datasets.shapes import SHAPE_CLASSES
from semgrasp.models.checkpoint import load_checkpoint
from tests.commands.conftest import write_shapes_voc
from tests.helpers.class_lists import (
    TINY_SEGMENTER,
    renamed_voc,
    reordered_voc,
    segmentation_checkpoint,
)
from tests.helpers.grasp_scenes import CLASSES, write_clutter_folder

REORDERED = ["_background_", "square", "disc"]
RENAMED = ["_background_", "disc", "star"]


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("classes")
    voc = write_shapes_voc(root / "voc", 12)
    return {
        "voc": voc,
        "reordered": reordered_voc(voc, root / "reordered", REORDERED),
        "renamed": renamed_voc(voc, root / "renamed", RENAMED),
        "checkpoint": segmentation_checkpoint(root / "seg.pt", SHAPE_CLASSES),
    }


def _eval_seg(folders, data, out, capsys, *extra):
    argv = ["eval", "seg", "--checkpoint", str(folders["checkpoint"]), "--data", str(data)]
    code = main([*argv, "--out", str(out), "--device", "cpu", *extra])
    return code, capsys.readouterr()


def test_eval_seg_scores_reordered_classes_by_name(folders, tmp_path, capsys):
    shown = {name: tmp_path / f"shown-{name}" for name in ("voc", "reordered")}
    code, _ = _eval_seg(
        folders,
        folders["voc"],
        tmp_path / "a.json",
        capsys,
        "--save-predictions",
        str(shown["voc"]),
    )
    assert code == 0
    code, printed = _eval_seg(
        folders,
        folders["reordered"],
        tmp_path / "b.json",
        capsys,
        "--save-predictions",
        str(shown["reordered"]),
    )
    assert code == 0
    assert "note: the data" in printed.err and "matched by name" in printed.err
    same = json.loads((tmp_path / "a.json").read_text())
    moved = json.loads((tmp_path / "b.json").read_text())
    assert moved["miou"] == pytest.approx(same["miou"]) and moved["mpa"] == pytest.approx(
        same["mpa"]
    )
    assert moved["per_class"] == same["per_class"]
    # saved predictions are in each folder's own ids: the same classes, painted per its list
    for saved in sorted(shown["voc"].glob("*[0-9].png")):
        ours = np.array(Image.open(saved))
        theirs = np.array(Image.open(shown["reordered"] / saved.name))
        assert np.array_equal(np.array(REORDERED)[theirs], np.array(SHAPE_CLASSES)[ours])


def test_eval_seg_refuses_other_classes_naming_them(folders, tmp_path, capsys):
    code, printed = _eval_seg(folders, folders["renamed"], tmp_path / "c.json", capsys)
    assert code == 1 and "Traceback" not in printed.err
    assert "only the data" in printed.err and "'star'" in printed.err and "'square'" in printed.err
    assert not (tmp_path / "c.json").exists()


# -- training: --init, --new-head, --resume ---------------------------------------------------

TINY_TRAIN = [
    "train.phases=[{epochs: 1, batch_size: 4}]",
    "train.device=cpu",
]


def _train_seg(data, runs, name, *extra):
    argv = ["train", "seg", "--data", str(data), "--runs-dir", str(runs), "--name", name]
    return main([*argv, "--recipe", "quick", *extra, *TINY_TRAIN])


@pytest.mark.slow
def test_init_on_reordered_data_trains_in_the_checkpoints_ids(folders, tmp_path, capsys):
    runs = tmp_path / "runs"
    assert _train_seg(folders["reordered"], runs, "r", "--init", str(folders["checkpoint"])) == 0
    printed = capsys.readouterr()
    assert "matched by name" in printed.err
    # the view follows the checkpoint (48 px) rather than the quick recipe's 96, said in a line
    assert "note: data.size: 48 from --init" in printed.err and "the recipe has 96" in printed.err
    saved = load_checkpoint(runs / "r" / "checkpoints" / "last.pt")
    assert saved["classes"] == SHAPE_CLASSES  # the names its weights learned, not the data's order
    assert saved["input_size"] == 48 and saved["model_options"] == TINY_SEGMENTER
    assert saved["init"]["checkpoint"] == str(folders["checkpoint"])
    assert saved["init"]["new_head"] is False and saved["init"]["fresh"] == []


@pytest.mark.slow
def test_init_on_other_classes_is_refused_unless_new_head(folders, tmp_path, capsys):
    runs = tmp_path / "runs"
    init = ["--init", str(folders["checkpoint"])]
    assert _train_seg(folders["renamed"], runs, "n", *init) == 1
    err = capsys.readouterr().err
    assert "'star'" in err and "--new-head" in err
    assert not (runs / "n").exists()

    assert _train_seg(folders["renamed"], runs, "n", *init, "--new-head", "data.size=64") == 0
    err = capsys.readouterr().err
    assert "data.size" not in err  # set on the command line: not the checkpoint's
    saved = load_checkpoint(runs / "n" / "checkpoints" / "last.pt")
    assert saved["classes"] == RENAMED and saved["input_size"] == 64
    assert saved["init"]["new_head"] is True and saved["init"]["classes"] == SHAPE_CLASSES
    assert saved["init"]["fresh"] and all(k.startswith("head.") for k in saved["init"]["fresh"])
    assert (runs / "n" / "config.yaml").read_text().count("new_head: true") == 1

    # resuming the run on data of yet other classes is refused, pointing at a new run
    other = renamed_voc(folders["voc"], tmp_path / "other", ["_background_", "disc", "mug"])
    argv = ["train", "seg", "--data", str(other), "--runs-dir", str(runs), "--name", "n"]
    assert main([*argv, "--resume"]) == 1
    err = capsys.readouterr().err
    assert "'mug'" in err and "start a new run" in err


@pytest.mark.slow
def test_options_given_on_the_command_line_win_over_the_checkpoints(folders, tmp_path, capsys):
    options = "model.options={width_mult: 0.5, decoder_channels: 16, low_project_channels: 16}"
    init = ["--init", str(folders["checkpoint"])]
    assert _train_seg(folders["voc"], tmp_path, "o", *init, options) == 1  # the weights' shapes
    err = capsys.readouterr().err
    assert "has shape" in err and "model.options" not in err


def test_onnx_of_other_classes_than_the_checkpoint_is_refused(folders, tmp_path, capsys):
    onnx = tmp_path / "seg.onnx"
    argv = [
        "export",
        "--checkpoint",
        str(folders["checkpoint"]),
        "--out",
        str(onnx),
        "--size",
        "48",
    ]
    assert main(argv) == 0
    four = segmentation_checkpoint(tmp_path / "four.pt", [*SHAPE_CLASSES, "star"])
    image = str(next((folders["voc"] / "JPEGImages").iterdir()))
    argv = ["predict", "seg", "--checkpoint", str(four), "--onnx", str(onnx), image]
    assert main([*argv, "--out", str(tmp_path / "p")]) == 1
    assert "predicts 3 classes, but --checkpoint" in capsys.readouterr().err


def test_new_head_needs_init(folders, tmp_path, capsys):
    assert _train_seg(folders["voc"], tmp_path / "runs", "x", "--new-head") == 1
    assert "--new-head needs --init" in capsys.readouterr().err


def test_init_of_another_task_or_model_is_refused(folders, tmp_path, capsys):
    init = ["--init", str(folders["checkpoint"])]
    argv = ["train", "grasp", "--data", str(folders["voc"]), "--runs-dir", str(tmp_path), *init]
    assert main(argv) == 1
    assert "a segmentation checkpoint" in capsys.readouterr().err
    assert _train_seg(folders["voc"], tmp_path, "m", *init, "--model", "deeplabv3plus") == 1
    assert "holds a improved_deeplabv3plus" in capsys.readouterr().err


# -- detection ----------------------------------------------------------------------------------

TINY_DETECTOR = [
    "model.options={size: 96, width_mult: 0.25}",
    "train.phases=[{epochs: 1, batch_size: 2}]",
    "train.device=cpu",
]


@pytest.mark.slow
def test_eval_det_and_train_det_init_match_classes_by_name(tmp_path, capsys):
    data = write_clutter_folder(tmp_path / "data", train=3, val=2)
    swapped = write_clutter_folder(
        tmp_path / "swapped", 3, 2, classes=[CLASSES[0], *CLASSES[:0:-1]]
    )
    other = write_clutter_folder(tmp_path / "other", 3, 2, classes=[*CLASSES[:2], "mug"])
    runs = tmp_path / "runs"
    base = ["train", "det", "--runs-dir", str(runs), *TINY_DETECTOR]
    assert main([*base, "--data", str(data), "--name", "d"]) == 0
    detector = runs / "d" / "checkpoints" / "last.pt"
    scores = {}
    for name, folder in (("data", data), ("swapped", swapped)):
        out = tmp_path / f"{name}.json"
        argv = ["eval", "det", "--checkpoint", str(detector), "--data", str(folder)]
        assert main([*argv, "--out", str(out)]) == 0
        scores[name] = json.loads(out.read_text())["metrics"]
    assert "matched by name" in capsys.readouterr().err
    for key in ("map", "map50", "tp", "wrong_class", "omissions"):
        assert scores["swapped"][key] == pytest.approx(scores["data"][key]), key
    argv = ["eval", "det", "--checkpoint", str(detector), "--data", str(other)]
    assert main([*argv, "--out", str(tmp_path / "o.json")]) == 1
    assert "'mug'" in capsys.readouterr().err

    assert main([*base, "--data", str(swapped), "--name", "s", "--init", str(detector)]) == 0
    assert load_checkpoint(runs / "s" / "checkpoints" / "last.pt")["classes"] == CLASSES
    assert main([*base, "--data", str(other), "--name", "o", "--init", str(detector)]) == 1
    assert "--new-head" in capsys.readouterr().err
    assert (
        main([*base, "--data", str(other), "--name", "o", "--init", str(detector), "--new-head"])
        == 0
    )
    saved = load_checkpoint(runs / "o" / "checkpoints" / "last.pt")
    assert saved["classes"] == [*CLASSES[:2], "mug"] and saved["init"]["new_head"]


@pytest.mark.slow
def test_eval_task_grasp_pairs_the_segmenter_with_the_data_by_name(tmp_path, capsys):
    from semgrasp.training.engine import Engine
    from semgrasp.training.grasp_task import GraspTask, grasp_config

    data = write_clutter_folder(tmp_path / "data", train=2, val=2)
    swapped = write_clutter_folder(
        tmp_path / "swapped", 2, 2, classes=[CLASSES[0], *CLASSES[:0:-1]]
    )
    other = write_clutter_folder(tmp_path / "other", 2, 2, classes=[*CLASSES[:2], "mug"])
    config = grasp_config(
        "quick",
        ["data.size=64", "model.options={channel_size: 8}", f"data.root={data}",
         "train.phases=[{epochs: 1, batch_size: 2}]", "train.device=cpu"],
    )  # fmt: skip
    Engine(config, GraspTask(config), tmp_path / "grasp").fit()
    grasp = tmp_path / "grasp" / "checkpoints" / "last.pt"
    seg = segmentation_checkpoint(tmp_path / "seg.pt", CLASSES, size=64)
    results = {}
    for name, folder in (("data", data), ("swapped", swapped)):
        out = tmp_path / f"{name}.json"
        argv = ["eval", "task-grasp", "--data", str(folder), "--grasp", str(grasp)]
        assert main([*argv, "--seg", str(seg), "--out", str(out)]) == 0
        results[name] = json.loads(out.read_text())["methods"]
    assert "matched by name" in capsys.readouterr().err
    for row, scored in results["data"].items():  # the same queries, the same answers
        assert results["swapped"][row]["per_query"] == scored["per_query"], row
    argv = ["eval", "task-grasp", "--data", str(other), "--grasp", str(grasp), "--seg", str(seg)]
    assert main([*argv, "--out", str(tmp_path / "o.json")]) == 1
    err = capsys.readouterr().err
    assert f"only the segmenter {seg} has 'block'" in err and "'mug'" in err
