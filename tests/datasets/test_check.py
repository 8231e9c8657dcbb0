import json

import pytest

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.check import check_dataset, detect_format
from semgrasp.datasets.convert import convert

SQUARE = [[10, 10], [30, 10], [30, 30], [10, 30]]


def codes(report):
    return sorted((f.level, f.code) for f in report.findings)


def test_the_real_examples_check_clean_apart_from_warnings(labelme_fixtures):
    root = labelme_fixtures / "instance"
    report = check_dataset(root / "data_annotated", labels=root / "labels.txt")
    assert report.format == "labelme" and report.items == 3 and report.errors == []
    # the app's own example holds two self-intersecting polygons and a point off the image
    assert codes(report) == [
        ("warning", "clipped"),
        ("warning", "self_intersecting"),
        ("warning", "self_intersecting"),
    ]
    assert check_dataset(root / "data_annotated", labels=root / "labels.txt", strict=True).errors


def test_every_kind_of_problem_is_found(labelme_folder):
    s = labelme_folder.shape
    labelme_folder.add("ok", [s("cat", SQUARE)])
    labelme_folder.add("unknown", [s("unicorn", SQUARE)])
    labelme_folder.add("flat", [s("cat", [[1, 1], [5, 5], [9, 9]])])
    labelme_folder.add("nothing", [s("cat", [[100, 100], [120, 100], [120, 120]])])
    path = labelme_folder.add("size", [s("cat", SQUARE)])
    document = json.loads(path.read_text())
    document["imageHeight"] = 10
    path.write_text(json.dumps(document))
    (labelme_folder.root / "corrupt.jpg").write_bytes(labelme_folder.jpeg()[:200])
    labelme_folder.root.joinpath("corrupt.json").write_text(
        json.dumps({"shapes": [], "imagePath": "corrupt.jpg", "imageData": None})
    )
    sub = labelme_folder.root / "sub"
    sub.mkdir()
    (sub / "ok.jpg").write_bytes(labelme_folder.jpeg())
    (sub / "ok.json").write_text((labelme_folder.root / "ok.json").read_text())
    report = check_dataset(labelme_folder.root, labels=labelme_folder.labels("cat"))
    found = {(f.code, f.file.rsplit("/", 1)[-1]) for f in report.findings if f.level == "error"}
    assert ("unreadable", "unknown.json") in found
    assert ("unreadable", "size.json") in found
    assert ("unreadable", "corrupt.jpg") in found or ("unreadable", "corrupt.json") in found
    assert ("degenerate", "flat.json") in found
    assert ("degenerate", "nothing.json") in found
    assert ("duplicate_stem", "ok.json") in found
    assert len(report.errors) == 6


def test_voc_split_files_naming_missing_stems(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    voc = tmp_path / "voc"
    convert(
        root / "data_annotated",
        voc,
        from_format="labelme",
        to_format="voc",
        labels=root / "labels.txt",
    )
    assert detect_format(voc) == "voc"
    assert check_dataset(voc).errors == []
    (voc / "ImageSets/Segmentation/train.txt").write_text("ghost\n")
    (voc / "SegmentationClass" / "2011_000025.png").unlink()
    report = check_dataset(voc)
    assert {f.code for f in report.errors} == {"missing_stem"}
    by_file = {f.file.rsplit("/", 1)[-1]: f.reason for f in report.errors}
    assert "ghost" in by_file["train.txt"] and "2011_000025" in by_file["trainval.txt"]


def test_coco_is_detected_and_checked(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    out = tmp_path / "coco"
    convert(
        root / "data_annotated",
        out,
        from_format="labelme",
        to_format="coco",
        labels=root / "labels.txt",
    )
    assert detect_format(out) == "coco" and detect_format(out / "annotations.json") == "coco"
    (out / "JPEGImages" / "2011_000006.jpg").unlink()
    report = check_dataset(out, workers=2)
    assert len(report.errors) == 1 and "image file not found" in report.errors[0].reason


def test_unknown_layout(tmp_path):
    with pytest.raises(SemgraspError, match="--format"):
        detect_format(tmp_path)
