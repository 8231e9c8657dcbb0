import json
import subprocess
import sys

import pytest

from semgrasp.cli import main


@pytest.fixture
def instance(shared_fixtures):
    return shared_fixtures / "labelme" / "instance"


def test_convert_prints_a_summary_and_writes_a_record(instance, tmp_path, capsys):
    out, record = tmp_path / "voc", tmp_path / "summary.json"
    code = main(
        [
            "convert",
            "--from",
            "labelme",
            "--to",
            "voc",
            str(instance / "data_annotated"),
            str(out),
            "--labels",
            str(instance / "labels.txt"),
            "--workers",
            "2",
            "--quiet",
            "--val-fraction",
            "0.34",
            "--seed",
            "1",
            "--summary",
            str(record),
        ]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "converted 3 of 3 item(s)" in text and "with 2 worker(s)" in text
    assert "cannot hold" not in text  # VOC holds no grasps, but these files have none
    assert "class ids follow the labels in alphabetical order" not in text  # --labels given
    assert "self-intersecting" in text and "clipped" in text
    assert f"wrote {out / 'class_names.txt'}" in text
    data = json.loads(record.read_text())
    assert data["kind"] == "convert" and data["converted"] == 3 and data["skipped"] == []
    assert len((out / "ImageSets/Segmentation/val.txt").read_text().split()) == 1


def test_skips_are_listed_and_strict_exits_non_zero(tmp_path, capsys):
    source = tmp_path / "src"
    source.mkdir()
    (source / "broken.json").write_text("{ nope")
    arguments = ["convert", "--from", "labelme", "--to", "coco", str(source), str(tmp_path / "o")]
    assert main([*arguments, "--quiet"]) == 1  # nothing converted at all
    text = capsys.readouterr().out
    assert "skipped 1" in text and "broken.json" in text and "malformed JSON" in text
    assert main([*arguments, "--quiet", "--overwrite", "--strict"]) == 1
    assert "stopped (--strict)" in capsys.readouterr().out


def test_refuses_a_non_empty_destination(instance, tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "x").write_text("x")
    code = main(
        ["convert", "--from", "labelme", "--to", "voc", str(instance / "data_annotated"), str(out)]
    )
    assert code == 1
    assert "not empty; pass --overwrite" in capsys.readouterr().err


def test_a_flag_the_formats_do_not_take_is_an_error(instance, tmp_path, capsys):
    code = main(
        [
            "convert",
            "--from",
            "labelme",
            "--to",
            "coco",
            str(instance / "data_annotated"),
            str(tmp_path / "o"),
            "--viz",
        ]
    )
    assert code == 1 and "--viz does not apply to --to coco" in capsys.readouterr().err
    code = main(
        [
            "convert",
            "--from",
            "labelme",
            "--to",
            "coco",
            str(instance / "data_annotated"),
            str(tmp_path / "o"),
            "--write-option",
            "colour=red",
        ]
    )
    assert code == 1 and "unknown option(s) colour" in capsys.readouterr().err


def test_grasp_label_flag_reaches_the_labelme_reader(tmp_path, capsys):
    from PIL import Image

    source = tmp_path / "src"
    source.mkdir()
    Image.new("RGB", (40, 30)).save(source / "a.jpg")
    shapes = [
        {"label": "mug", "points": [[2, 2], [30, 2], [30, 25], [2, 25]], "shape_type": "polygon"},
        {"label": "g", "points": [[10, 10], [20, 10], [20, 14], [10, 14]], "shape_type": "polygon"},
    ]
    (source / "a.json").write_text(json.dumps({"shapes": shapes, "imagePath": "a.jpg"}))
    out = tmp_path / "coco"
    code = main(
        [
            "convert",
            "--from",
            "labelme",
            "--to",
            "coco",
            str(source),
            str(out),
            "--grasp-label",
            "g",
            "--quiet",
        ]
    )
    assert code == 0
    document = json.loads((out / "annotations.json").read_text())
    assert [c["name"] for c in document["categories"]] == ["mug"]
    assert document["annotations"][0]["grasps"] == [[15.0, 12.0, 0.0, 10.0, 4.0]]


def test_help_lists_the_formats():
    result = subprocess.run(
        [sys.executable, "-m", "semgrasp.cli", "convert", "--help"], capture_output=True, text=True
    )
    assert result.returncode == 0
    assert "labelme" in result.stdout and "coco" in result.stdout and "--resume" in result.stdout


def test_pixel_limit_and_outside_root_flags(tmp_path, capsys):
    from PIL import Image

    source = tmp_path / "src"
    source.mkdir()
    Image.new("RGB", (40, 30)).save(tmp_path / "outside.jpg")
    (source / "a.json").write_text(json.dumps({"shapes": [], "imagePath": "../outside.jpg"}))
    arguments = ["convert", "--from", "labelme", "--to", "voc", str(source), str(tmp_path / "o")]
    assert main([*arguments, "--quiet"]) == 1
    assert "escapes the dataset root" in capsys.readouterr().out
    assert (
        main([*arguments, "--quiet", "--overwrite", "--allow-outside-root", "--max-pixels", "100"])
        == 1
    )
    assert "exceeds the limit of 100" in capsys.readouterr().out
    assert main([*arguments, "--quiet", "--overwrite", "--allow-outside-root"]) == 0


def test_notices_say_what_matters_once(tmp_path, capsys):
    """ "cannot hold" only for what the source has, warnings counted by kind with a few
    examples each, and the alphabetical class ids said when there is no labels file."""
    from tests.helpers.labelme_folder import LabelMeFolder

    folder = LabelMeFolder(tmp_path / "labelme")
    grasp = [[10, 10], [30, 10], [30, 20], [10, 20]]
    for index in range(8):  # eight files, each with one shape past the border: clipped
        shapes = [folder.shape("zebra", [[-5, 0], [20, 0], [20, 20]]), folder.shape("ant", grasp)]
        if index == 0:
            shapes.append(folder.shape("grasp", grasp))
        folder.add(f"a{index}", shapes)
    record = tmp_path / "summary.json"
    argv = ["convert", "--from", "labelme", "--to", "voc", str(folder.root), str(tmp_path / "o")]
    assert main([*argv, "--grasp-label", "grasp", "--quiet", "--summary", str(record)]) == 0
    text = capsys.readouterr().out
    assert "--to voc cannot hold: grasps" in text
    assert "9 warning(s) (8 clipped, 1 lost)" in text
    assert text.count("outside the 64x48 image") == 3
    assert "… and 5 more like them" in text
    assert "alphabetical order (1 ant, 2 zebra)" in text
    assert len(json.loads(record.read_text())["warnings"]) == 9
