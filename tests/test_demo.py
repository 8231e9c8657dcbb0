import json

import pytest

from semgrasp.cli import main
from semgrasp.demo import MARKER, PROFILES, demo_steps


def test_steps_cover_every_stage_the_demo_promises(tmp_path):
    steps = demo_steps(tmp_path, PROFILES["default"])
    commands = [" ".join(step.argv[:2]) for step in steps]
    for expected in (
        "synth",
        "convert --from",
        "train seg",
        "train grasp",
        "eval seg",
        "bench model",
        "eval grasp",
        "eval task-grasp",
        "sim viewpoint",
        "sim grasp",
    ):
        assert any(c.startswith(expected) for c in commands), expected
    assert steps[-1].argv[0] == "report"
    # every record and model stays under the demo's folder
    for step in steps:
        for arg in step.argv:
            if arg.startswith("/"):
                assert arg.startswith(str(tmp_path)), (step.title, arg)


def test_overwrite_deletes_nothing_semgrasp_did_not_write(tmp_path, capsys):
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("mine")
    assert main(["demo", "--profile", "tiny", "--out", str(other)]) != 0
    assert "not empty" in capsys.readouterr().err
    # A file called demo.json is no proof that the folder is an earlier demo's.
    (other / MARKER).write_text("{}")
    assert main(["demo", "--profile", "tiny", "--out", str(other), "--overwrite"]) != 0
    err = capsys.readouterr().err
    assert "not written by semgrasp" in err and "keep.txt" in err and "Traceback" not in err
    assert sorted(p.name for p in other.iterdir()) == [MARKER, "keep.txt"]


@pytest.mark.slow
@pytest.mark.sim
def test_tiny_demo_runs_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--profile", "tiny", "--out", str(out)]) == 0
    assert f"report: {out / 'report'}" in capsys.readouterr().out
    record = json.loads((out / MARKER).read_text())
    assert record["kind"] == "demo" and len(record["stage_seconds"]) == len(
        demo_steps(out, PROFILES["tiny"])
    )
    runs = out / "runs"
    for name in ("eval-grasp-image.json", "eval-task-grasp.json", "sim-viewpoint.json"):
        assert json.loads((runs / name).read_text())["kind"]
    assert any((out / "report").iterdir())
    # Outcomes a broken model, metric or robot cannot reach (measured on this seed, clutter-v2's
    # first 2 test scenes: MIoU 0.28 and 0.29, grasp 1 of 2 image-wise, oracle 1 of 1 lifted,
    # mAP@.5 0.53; the bounds leave room for another machine's floating point, not for a zero):
    for name in ("improved-deeplabv3plus", "deeplabv3plus-mobilenetv2"):
        assert json.loads((runs / f"eval-seg-{name}.json").read_text())["miou"] > 0.2
    assert json.loads((runs / "eval-grasp-image.json").read_text())["folds"][0]["correct"] >= 1
    assert json.loads((runs / "sim-grasp-oracle.json").read_text())["successes"] == 1
    assert json.loads((runs / "eval-det-ssdlite.json").read_text())["metrics"]["map50"] > 0.2
    # the evaluation and simulation stages ran with the zoo's models
    sim = json.loads((runs / "sim-grasp-mask-grcnn.json").read_text())
    assert sim["method_options"] == {
        "segmenter": "zoo:improved-deeplabv3plus",
        "grasp_net": "zoo:grconvnet-blank",
    }
    task = json.loads((runs / "eval-task-grasp.json").read_text())
    assert task["checkpoints"]["grasp"] == "zoo:grconvnet"
    # and training from scratch and fine-tuning from the zoo both ran
    finetuned = runs / "grconvnet-finetuned" / "config.yaml"
    assert "init: zoo:grconvnet" in finetuned.read_text()
    # the conversions keep the class list (the zoo's order): COCO → LabelMe → VOC / COCO
    from semgrasp.datasets.coco import COCOReader
    from semgrasp.datasets.voc import VOCReader
    from semgrasp.models.checkpoint import load_checkpoint

    zoo = load_checkpoint("zoo:improved-deeplabv3plus")["classes"]
    data = out / "data"
    assert VOCReader(data / "demo").class_names() == zoo
    assert VOCReader(data / "voc").class_names() == zoo
    assert COCOReader(data / "coco").class_names() == zoo


def test_dry_run_prints_commands_that_paste_into_a_shell(tmp_path, capsys):
    import shlex

    assert main(["demo", "--dry-run", "--out", str(tmp_path / "d")]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("semgrasp ")]
    steps = demo_steps(tmp_path / "d", PROFILES["default"])
    assert [shlex.split(line)[1:] for line in lines] == [step.argv for step in steps]
