"""train seg → eval seg → predict seg → export, on a generated VOC folder, through the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from semgrasp.cli import main
from tests.commands.conftest import write_shapes_voc

TINY = [
    "model.options={width_mult: 0.5, decoder_channels: 32, low_project_channels: 16}",
    "data.size=48",
    "train.phases=[{epochs: 2, batch_size: 4}]",
]


@pytest.fixture(scope="module")
def voc(tmp_path_factory):
    return write_shapes_voc(tmp_path_factory.mktemp("voc"), 16)


@pytest.mark.slow
def test_train_eval_predict_export(voc, tmp_path, capsys):
    runs = tmp_path / "runs"
    args = [
        "train",
        "seg",
        "--data",
        str(voc),
        "--name",
        "r",
        "--runs-dir",
        str(runs),
        "--device",
        "cpu",
    ]
    assert main([*args, "--recipe", "quick", *TINY]) == 0
    checkpoint = runs / "r" / "checkpoints" / "last.pt"
    assert checkpoint.is_file()
    # Resuming a finished run trains nothing more and succeeds.
    assert main([*args, "--resume"]) == 0

    capsys.readouterr()
    shown = tmp_path / "shown"
    argv = ["eval", "seg", "--checkpoint", str(checkpoint), "--data", str(voc)]
    assert main([*argv, "--save-predictions", str(shown)]) == 0
    printed = capsys.readouterr().out
    val = (voc / "ImageSets" / "Segmentation" / "val.txt").read_text().split()
    assert sorted(p.name for p in shown.glob("*_overlay.png")) == sorted(
        f"{stem}_overlay.png" for stem in val
    )
    record = json.loads((runs / "r" / "eval-val.json").read_text())
    for row in record["per_class"]:  # the per-class table, as in the record
        shown = "-" if row["iou"] is None else f"{100 * row['iou']:.2f}"
        assert any(row["name"] in line and shown in line for line in printed.splitlines())
    assert record["kind"] == "eval.seg" and record["split"] == "val" and record["images"] == 4
    assert len(record["confusion"]) == 3
    # the record's MIoU / MPA are the paper's equations 16 and 17 over its own confusion
    # matrix (classes absent from truth and prediction excluded), not just any number in [0, 1]
    confusion = np.asarray(record["confusion"], dtype=float)
    present = (confusion.sum(0) + confusion.sum(1)) > 0
    diagonal = np.diag(confusion)[present]
    union = (confusion.sum(0) + confusion.sum(1))[present] - diagonal
    assert record["miou"] == pytest.approx((diagonal / union).mean())
    truth = confusion.sum(1)[present]
    scored = truth > 0  # a class only predicted has no accuracy (NaN, left out of the mean)
    assert record["mpa"] == pytest.approx((diagonal[scored] / truth[scored]).mean())
    assert record["pixels"] == 4 * 48 * 48  # scored at the label's own size
    assert (runs / "r" / "eval-val.png").stat().st_size > 0

    image = voc / "JPEGImages" / "shapes_0000.jpg"
    out = tmp_path / "pred"
    assert (
        main(["predict", "seg", str(image), "--checkpoint", str(checkpoint), "--out", str(out)])
        == 0
    )
    mask = Image.open(out / "shapes_0000.png")
    assert mask.mode == "P" and mask.size == (48, 48)
    assert set(np.unique(np.asarray(mask)).tolist()) <= {0, 1, 2}
    assert (out / "shapes_0000_overlay.png").is_file()
    missing = main(
        [
            "predict",
            "seg",
            str(tmp_path / "nope.jpg"),
            "--checkpoint",
            str(checkpoint),
            "--out",
            str(out),
        ]
    )
    assert missing == 1  # skipped with a reason, not a traceback
    folder = tmp_path / "pred_folder"  # a folder of images stands for its images
    argv = ["predict", "seg", str(voc / "JPEGImages"), "--checkpoint", str(checkpoint)]
    assert main([*argv, "--out", str(folder)]) == 0
    count = len(list((voc / "JPEGImages").glob("*.jpg")))
    assert len(list(folder.glob("*_overlay.png"))) == count
    assert f"{count} predicted, 0 skipped" in capsys.readouterr().out

    onnx = tmp_path / "model.onnx"
    assert (
        main(["export", "--format", "onnx", "--checkpoint", str(checkpoint), "--out", str(onnx)])
        == 0
    )
    assert "max |difference|" in capsys.readouterr().out
    out_onnx = tmp_path / "pred_onnx"
    assert (
        main(
            [
                "predict",
                "seg",
                str(image),
                "--checkpoint",
                str(checkpoint),
                "--onnx",
                str(onnx),
                "--out",
                str(out_onnx),
            ]
        )
        == 0
    )
    np.testing.assert_array_equal(
        np.asarray(Image.open(out_onnx / "shapes_0000.png")), np.asarray(mask)
    )


def test_user_errors_exit_1_without_traceback(voc, tmp_path, capsys):
    assert main(["eval", "seg", "--checkpoint", str(tmp_path / "x.pt"), "--data", str(voc)]) == 1
    assert "checkpoint file not found" in capsys.readouterr().err
    assert main(["train", "seg", "--data", str(voc), "--resume", "--runs-dir", str(tmp_path)]) == 1
    assert (
        main(["train", "seg", "--data", str(voc), "train.sead=1", "--runs-dir", str(tmp_path)]) == 1
    )
    assert "unknown key" in capsys.readouterr().err


def test_bench_model_writes_a_record(tmp_path):
    out = tmp_path / "bench.json"
    options = ["--option", "width_mult=0.5", "--option", "decoder_channels=16"]
    assert (
        main(
            [
                "bench",
                "model",
                "improved_deeplabv3plus",
                "--size",
                "32",
                "--warmup",
                "1",
                "--iterations",
                "2",
                "--threads",
                "1",
                "--out",
                str(out),
                *options,
            ]
        )
        == 0
    )
    record = json.loads(out.read_text())
    assert record["kind"] == "bench.model" and record["protocol"]["batch"] == 1
    assert record["models"][0]["timing"]["network"]["fps"] > 0


@pytest.mark.parametrize(
    ("flags", "speedups"),
    [
        (["--amp", "bf16", "--channels-last"], {"amp": "bfloat16", "channels_last": True}),
        pytest.param(["--compile"], {"compile": True}, marks=pytest.mark.slow),  # ~70 s here
    ],
    ids=["amp-channels-last", "compile"],
)
def test_bench_model_gpu_speedups_run_and_are_recorded(tmp_path, flags, speedups):
    """AMP, channels-last and torch.compile (the GPU recipe of docs/segmentation.md) run on
    the CPU too, and the record says which were on."""
    out = tmp_path / "bench.json"
    small = ["--option", "width_mult=0.5", "--option", "decoder_channels=16"]
    args = ["bench", "model", "improved_deeplabv3plus", "--size", "32", "--warmup", "1",
            "--iterations", "2", "--threads", "1", "--out", str(out), *small, *flags]  # fmt: skip
    assert main(args) == 0
    record = json.loads(out.read_text())
    recorded = record["protocol"]["speedups"]
    assert {key: recorded[key] for key in speedups} == speedups
    assert record["models"][0]["timing"]["network"]["fps"] > 0
    assert record["target"] is None  # the FPS target is for 512², batch 1
