"""Hostile and broken data (issue 16): nothing read or written outside the dataset and the
output, no memory blow-up, no traceback, no hang, and duplicate / mistyped COCO fields named."""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from PIL import Image

from semgrasp.cli import main
from semgrasp.core.errors import DataError
from semgrasp.core.parallel import WorkerDied
from semgrasp.datasets.coco import COCOReader
from semgrasp.datasets.convert import convert
from semgrasp.datasets.cornell import CornellReader
from semgrasp.datasets.labelme import LabelMeReader
from tests.helpers.labelme_folder import LabelMeFolder, journal_parts, tree

SQUARE = [[10, 10], [30, 10], [30, 30], [10, 30]]


def png(path: Path, size: tuple[int, int] = (32, 24), mode: str = "RGB", value: int = 90) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.new(mode, size, value).save(path)
    return path


# -- confinement: reading -------------------------------------------------------------------


def test_a_voc_split_stem_cannot_read_or_write_outside(labelme_folder, tmp_path):
    labelme_folder.add("good", [labelme_folder.shape("cat", SQUARE)])
    voc = tmp_path / "data" / "voc"
    convert(labelme_folder.root, voc, from_format="labelme", to_format="voc")
    victim = tmp_path / "victim"  # what ../../victim/x reaches from voc/JPEGImages
    victim.mkdir()
    (victim / "x.jpg").write_bytes((voc / "JPEGImages" / "good.jpg").read_bytes())
    (victim / "x.png").write_bytes((voc / "SegmentationClass" / "good.png").read_bytes())
    (victim / "x.json").write_text("precious")
    before = tree(victim)
    (voc / "ImageSets" / "Segmentation" / "train.txt").write_text("good\n../../victim/x\n")
    out = tmp_path / "data" / "deep" / "out"  # out/../../victim/x.json would be tmp/victim/x.json
    summary = convert(
        voc, out, from_format="voc", to_format="labelme", read_options={"split": "train"}
    )
    assert summary.converted == 1
    [skipped] = summary.skipped
    assert "path separator" in skipped.reason
    assert tree(victim) == before
    with pytest.raises(DataError, match="path separator"):
        from semgrasp.datasets.voc import VOCReader

        VOCReader(voc, split="train").read("../../victim/x")


def _cornell(root: Path, stem: str) -> None:
    png(root / f"{stem}r.png")
    (root / f"{stem}cpos.txt").write_text("10 10\n20 10\n20 15\n10 15\n")


def _jacquard(root: Path, stem: str) -> None:
    png(root / f"{stem}_RGB.png")
    (root / f"{stem}_grasps.txt").write_text("16;12;0;8;4\n")


def _voc(root: Path, stem: str) -> None:
    png(root / "JPEGImages" / f"{stem}.jpg")
    png(root / "SegmentationClass" / f"{stem}.png", mode="L", value=1)


def _labelme(root: Path, stem: str) -> None:
    LabelMeFolder(root).add(stem, [LabelMeFolder.shape("cat", SQUARE)])


# format, how one item is made, the file of item "b" that becomes a link out of the dataset
LINKED = [
    ("cornell", _cornell, "br.png"),
    ("jacquard", _jacquard, "b_RGB.png"),
    ("voc", _voc, "JPEGImages/b.jpg"),
    ("labelme", _labelme, "b.json"),
]


@pytest.mark.parametrize(("fmt", "make", "linked"), LINKED, ids=[f for f, *_ in LINKED])
def test_a_symlink_out_of_the_dataset_is_refused_unless_allowed(tmp_path, fmt, make, linked):
    root = tmp_path / "data"
    root.mkdir()
    outside = tmp_path / "outside"
    outside.mkdir()
    for folder, stems in ((root, "ab"), (outside, "b")):
        for stem in stems:
            make(folder, stem)
    (root / linked).unlink()
    os.symlink(outside / linked, root / linked)
    to = "coco" if fmt in ("voc", "labelme") else "cornell"
    summary = convert(root, tmp_path / "out", from_format=fmt, to_format=to)
    assert summary.converted == 1, summary.skipped
    [skipped] = summary.skipped
    assert "escapes the dataset root" in skipped.reason and "--allow-outside-root" in skipped.reason
    allowed = convert(
        root, tmp_path / "allowed", from_format=fmt, to_format=to, allow_outside_root=True
    )
    assert allowed.converted == 2 and not allowed.skipped


# -- numbers: non-finite and absurd ------------------------------------------------------------


def _coco(tmp_path: Path, polygon_text: str, images: int = 1) -> Path:
    """A COCO file whose first annotation's polygon is `polygon_text` (raw JSON)."""
    png(tmp_path / "a.jpg", (30, 20))
    document = {
        "images": [
            {
                "id": i + 1,
                "file_name": "a.jpg" if i == 0 else f"b{i}.jpg",
                "height": 20,
                "width": 30,
            }
            for i in range(images)
        ],
        "annotations": [
            {"id": 1, "image_id": 1, "category_id": 3, "segmentation": "POLYGON", "iscrowd": 0}
        ],
        "categories": [{"id": 3, "name": "mug"}],
    }
    for i in range(1, images):
        png(tmp_path / f"b{i}.jpg", (30, 20))
    path = tmp_path / "annotations.json"
    path.write_text(json.dumps(document).replace('"POLYGON"', polygon_text))
    return path


@pytest.mark.parametrize("value", ["NaN", "Infinity", "-Infinity", "1e300"])
def test_a_coco_polygon_with_a_bad_number_is_refused_in_the_reader(tmp_path, value):
    path = _coco(tmp_path, f"[[2, 2, 12, 2, {value}, 10]]")
    with pytest.raises(DataError) as info:
        COCOReader(path).read("1")
    assert info.value.field == "annotations[0].segmentation[0]"
    assert "non-finite" in info.value.reason or "absurdly far" in info.value.reason


def _limited(memory: int):
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    return limit


@pytest.mark.parametrize("command", ["convert", "check", "stats"])
def test_one_coco_line_cannot_exhaust_memory_or_hang(tmp_path, command):
    """Before: `convert`, `check` and `stats` grew to 23 GB on this file (killed by the kernel;
    under a memory limit a segfault; with --workers 2 a hang)."""
    path = _coco(tmp_path, "[[2, 2, 1e300, 2, 12, 1e300, 2, 10]]", images=2)
    argv = {
        "convert": ["convert", "--from", "coco", "--to", "voc", str(path), str(tmp_path / "o")],
        "check": ["check", str(path)],
        "stats": ["stats", str(path)],
    }[command]
    started = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-m", "semgrasp.cli", *argv, "--workers", "2"],
        capture_output=True,
        text=True,
        timeout=240,
        preexec_fn=_limited(6 * 2**30),
        cwd=tmp_path,
    )
    assert result.returncode in (0, 1), result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    output = result.stdout + result.stderr
    if command == "stats":
        assert "1 unreadable" in output
    else:
        assert "annotations[0].segmentation[0]" in output and "absurdly far" in output
    assert time.monotonic() - started < 200


@pytest.mark.parametrize(
    ("points", "reason"),
    [
        ("[[1, 1], [10, 1], [10, %s]]" % (10**400), "too large"),
        ("[[1, 1], [10, 1], [10, 1e308]]", "absurdly far"),
        ("[[1, 1], [10, 1], [10, NaN]]", "non-finite"),
        ('[[1, 1], [10, 1], [10, "5"]]', "a string"),
    ],
)
def test_labelme_points_beyond_reason_are_refused(labelme_folder, points, reason):
    path = labelme_folder.add("a", [labelme_folder.shape("cat", "POINTS")])
    path.write_text(path.read_text().replace('"POINTS"', points))
    reader = LabelMeReader(labelme_folder.root)
    with pytest.raises(DataError, match=reason) as info:
        reader.read("a.json")
    assert info.value.field == "shapes[0].points"


@pytest.mark.parametrize("value", ["1e300", "-1e300"])
def test_cornell_corners_beyond_reason_are_refused(tmp_path, value):
    root = tmp_path / "cornell"
    _cornell(root, "pcd0100")
    _cornell(root, "pcd0101")
    (root / "pcd0101cpos.txt").write_text(f"10 10\n20 10\n{value} 15\n10 15\n")
    with pytest.raises(DataError, match="absurdly far") as info:
        CornellReader(root).read("pcd0101")
    assert info.value.field == "line 1"
    out = tmp_path / "out"
    summary = convert(root, out, from_format="cornell", to_format="cornell")
    assert summary.converted == 1 and len(summary.skipped) == 1
    written = b"".join(tree(out).values()).lower()
    assert b"nan" not in written and b"inf" not in written


# -- COCO integrity -----------------------------------------------------------------------------


def _coco_document(tmp_path: Path) -> dict:
    png(tmp_path / "a.jpg", (30, 20))
    png(tmp_path / "b.jpg", (30, 20))
    png(tmp_path / "c.jpg", (30, 20))
    return {
        "images": [
            {"id": 1, "file_name": "a.jpg", "height": 20, "width": 30},
            {"id": 2, "file_name": "b.jpg", "height": 20, "width": 30},
            {"id": 3, "file_name": "c.jpg", "height": 20, "width": 30},
        ],
        "annotations": [
            {"id": 1, "image_id": 1, "category_id": 3, "segmentation": [[2, 2, 12, 2, 12, 10]]},
            {"id": 2, "image_id": 2, "category_id": 3, "segmentation": [[2, 2, 12, 2, 12, 10]]},
        ],
        "categories": [{"id": 3, "name": "mug"}],
    }


def _break_duplicate_image(d):
    d["images"][2]["id"] = 2


def _break_duplicate_annotation(d):
    d["annotations"][1]["id"] = 1


def _break_unknown_image(d):
    d["annotations"][1]["image_id"] = 9


def _break_rle_sum(d):
    d["annotations"][1]["segmentation"] = {"size": [20, 30], "counts": [100, 20, 5]}


def _break_string_height(d):
    d["images"][1]["height"] = "20"


def _break_string_coordinate(d):
    d["annotations"][1]["segmentation"] = [[2, 2, "12", 2, 12, 10]]


def _break_string_id(d):
    d["images"][1]["id"] = "2"


def _break_rle_text(d):
    # compressed text for one run of 1000 pixels: pycocotools' decoder would write past its
    # 600-pixel buffer
    d["annotations"][1]["segmentation"] = {"size": [20, 30], "counts": "Xo0"}


BROKEN = [
    (_break_duplicate_image, "images[2].id", r"repeats images\[1\]"),
    (_break_duplicate_annotation, "annotations[1].id", r"repeats annotations\[0\]"),
    (_break_unknown_image, "annotations[1].image_id", "names no image"),
    (_break_rle_sum, "annotations[1].segmentation.counts", "sum to 125"),
    (_break_string_height, "images[1].height", "whole number"),
    (_break_string_coordinate, "annotations[1].segmentation[0]", "a string"),
    (_break_string_id, "images[1].id", "whole number"),
    (_break_rle_text, "annotations[1].segmentation.counts", "sum to 1000,"),
]


@pytest.mark.parametrize(
    ("breaker", "field", "reason"), BROKEN, ids=[b.__name__ for b, *_ in BROKEN]
)
def test_coco_integrity_errors_name_file_and_field(tmp_path, capsys, breaker, field, reason):
    document = _coco_document(tmp_path)
    breaker(document)
    path = tmp_path / "annotations.json"
    path.write_text(json.dumps(document))
    with pytest.raises(DataError, match=reason) as info:
        reader = COCOReader(path)
        for item in reader.items():
            reader.read(item)
    assert info.value.file == str(path) and info.value.field == field
    # `check` reports it too (it used to pass duplicate ids), and exits non-zero
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr()
    assert field in out.out + out.err and "Traceback" not in out.err
    # a conversion never reports a silently dropped image
    code = main(["convert", "--from", "coco", "--to", "voc", str(path), str(tmp_path / "o")])
    out = capsys.readouterr()
    assert code != 0 or "skipped 1" in out.out, out.out
    assert "converted 3 of 3" not in out.out and "Traceback" not in out.err


# -- names ----------------------------------------------------------------------------------


def _bad_utf8_item(folder) -> None:
    """A LabelMe pair whose JSON file name is not valid UTF-8."""
    good = folder.add("x", [folder.shape("cat", SQUARE)])
    name = os.fsencode(folder.root) + b"/bad\xff.json"
    os.rename(good, name)


def test_a_file_name_that_is_not_utf8_is_skipped_and_the_journal_survives(
    labelme_folder, tmp_path, capsys
):
    labelme_folder.add("good", [labelme_folder.shape("cat", SQUARE)])
    _bad_utf8_item(labelme_folder)
    out = tmp_path / "out"
    record = tmp_path / "summary.json"
    argv = ["convert", "--from", "labelme", "--to", "voc", str(labelme_folder.root), str(out)]
    assert main([*argv, "--quiet", "--summary", str(record)]) == 0
    printed = capsys.readouterr()
    assert "not valid UTF-8" in printed.out and "Traceback" not in printed.err
    assert "converted 1 of 2" in printed.out
    assert json.loads(record.read_text())["skipped"][0]["reason"].count("UTF-8") == 1
    assert main([*argv, "--quiet", "--overwrite"]) == 0  # the destination is still usable
    split = ["split", str(labelme_folder.root), "--format", "labelme", "--out"]
    assert main([*split, str(tmp_path / "split.json")]) == 0
    assert "not valid UTF-8" in capsys.readouterr().err


def test_a_long_stem_converts(labelme_folder, tmp_path):
    stem = "s" * 235
    labelme_folder.add(stem, [labelme_folder.shape("cat", SQUARE)])
    for to in ("voc", "coco", "labelme"):
        out = tmp_path / f"out-{to}"
        summary = convert(labelme_folder.root, out, from_format="labelme", to_format=to)
        assert summary.converted == 1, summary.skipped


# -- dying workers --------------------------------------------------------------------------


class _KillsOneWorker:
    """A reader that kills the worker process reading `victim` (as kill -9 from outside)."""

    def __init__(self, reader, victim: str) -> None:
        self._reader, self._victim, self._parent = reader, victim, os.getpid()

    def __getattr__(self, name):
        return getattr(self._reader, name)

    def read(self, item):
        if item == self._victim and os.getpid() != self._parent:
            os.kill(os.getpid(), signal.SIGKILL)
        return self._reader.read(item)


def test_a_dead_worker_stops_the_run_then_resume_finishes(labelme_folder, tmp_path):
    for index in range(24):
        labelme_folder.add(f"img{index:02d}", [labelme_folder.shape("cat", SQUARE)])
    reference = tmp_path / "reference"
    convert(labelme_folder.root, reference, from_format="labelme", to_format="voc")
    out = tmp_path / "out"
    started = time.monotonic()
    with pytest.raises(WorkerDied, match=r"unfinished .*--resume"):
        convert(
            labelme_folder.root,
            out,
            from_format="labelme",
            to_format="voc",
            workers=2,
            wrap_reader=lambda reader: _KillsOneWorker(reader, "img05.json"),
        )
    assert time.monotonic() - started < 30
    summary = convert(labelme_folder.root, out, from_format="labelme", to_format="voc", resume=True)
    assert summary.resumed + summary.converted == 24
    assert tree(out) == tree(reference)


def test_a_dead_worker_is_one_line_at_the_command_line(labelme_folder, tmp_path):
    """kill -9 of one of ``--workers 2``: the command says so and exits within seconds (it
    used to hang forever)."""
    for index in range(200):
        labelme_folder.add(f"img{index:03d}", [labelme_folder.shape("cat", SQUARE)])
    out = tmp_path / "out"
    command = [sys.executable, "-m", "semgrasp.cli", "convert", "--from", "labelme", "--to"]
    command += ["voc", str(labelme_folder.root), str(out), "--workers", "2", "--quiet"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    parts = out / ".semgrasp-convert" / "parts"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(journal_parts(parts)) < 5:
        time.sleep(0.005)
    children = subprocess.run(
        ["pgrep", "-P", str(process.pid)], capture_output=True, text=True
    ).stdout.split()
    assert children, "no worker to kill"
    os.kill(int(children[-1]), signal.SIGKILL)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 1
    assert "worker process died" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr


def test_a_huge_coordinate_in_stats_is_an_error_line_not_a_traceback(tmp_path, capsys):
    path = _coco(tmp_path, "[[2, 2, 12, 2, 12, 1e300]]")
    assert main(["stats", str(path), "--out", str(tmp_path / "stats")]) == 0
    printed = capsys.readouterr()
    assert "1 unreadable" in printed.out and "Traceback" not in printed.err
