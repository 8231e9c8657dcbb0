"""`semgrasp augment` through the conversion engine: COCO with grasps in, COCO out."""

import json

import numpy as np
import pytest

from semgrasp.cli import main
from semgrasp.datasets.coco import COCOReader, COCOWriter
from semgrasp.datasets.sample import Instance, Sample


@pytest.fixture
def source(tmp_path):
    """Three images, each with two box objects carrying grasps across them."""
    folder = tmp_path / "src"
    names = ["_background_", "box", "bar"]
    writer = COCOWriter(folder, names)
    writer.prepare()
    parts = []
    rng = np.random.default_rng(0)
    for index in range(3):
        image = rng.integers(0, 60, (48, 64, 3)).astype(np.uint8)
        instances = []
        for number, (x0, y0, x1, y1) in enumerate([(6, 8, 26, 22), (34, 20, 58, 40)], 1):
            mask = np.zeros((48, 64), bool)
            mask[y0:y1, x0:x1] = True
            image[mask] = (200, 40 * number, 90)
            cx, cy = (x0 + x1 - 1) / 2, (y0 + y1 - 1) / 2
            grasps = np.array([[cx, cy, 0.0, 12.0, 4.0], [cx - 2, cy, 1.2, 10.0, 4.0]])
            instances.append(Instance(mask=mask, class_id=number, grasps=grasps))
        sample = Sample(stem=f"img{index}", image=image, instances=instances, class_names=names)
        parts.append((sample.stem, writer.write(sample)))
    writer.finish(parts)
    return folder


def _run(source, dest, *extra):
    return main(
        [
            "augment",
            "--from",
            "coco",
            "--to",
            "coco",
            str(source),
            str(dest),
            "--copies",
            "2",
            "--quiet",
            *extra,
        ]
    )


def test_copies_keep_grasps_on_their_objects(source, tmp_path):
    dest = tmp_path / "out"
    assert _run(source, dest, "--recipe", "paper", "--recipe", "colour") == 0
    reader = COCOReader(dest)
    stems = sorted(reader.stem(item) for item in reader.items())
    assert stems == sorted([f"img{i}{s}" for i in range(3) for s in ("", "_aug000", "_aug001")])
    moved = 0
    for item in reader.items():
        sample = reader.read(item)
        for instance in sample.instances:
            for cx, cy, *_ in instance.grasps:
                assert instance.mask[int(round(cy)), int(round(cx))]
                moved += 1
    assert moved > 12  # most grasps survive the rotations


def test_same_seed_same_output_whatever_the_workers(source, tmp_path):
    assert _run(source, tmp_path / "a", "--augment-seed", "5") == 0
    assert _run(source, tmp_path / "b", "--augment-seed", "5", "--workers", "2") == 0
    assert _run(source, tmp_path / "c", "--augment-seed", "6") == 0
    first = json.loads((tmp_path / "a" / "annotations.json").read_text())
    second = json.loads((tmp_path / "b" / "annotations.json").read_text())
    third = json.loads((tmp_path / "c" / "annotations.json").read_text())
    assert first["annotations"] == second["annotations"]
    assert first["annotations"] != third["annotations"]
    image = "JPEGImages/img1_aug001.jpg"
    assert (tmp_path / "a" / image).read_bytes() == (tmp_path / "b" / image).read_bytes()


def test_letterbox_recipe_and_no_original(source, tmp_path):
    dest = tmp_path / "yolo"
    assert _run(source, dest, "--recipe", "yolo-gg", "--no-original") == 0
    document = json.loads((dest / "annotations.json").read_text())
    assert len(document["images"]) == 6
    assert {(i["width"], i["height"]) for i in document["images"]} == {(320, 320)}


def test_resume_continues_only_with_the_same_settings(source, tmp_path):
    image = source / "JPEGImages" / "img1.jpg"
    good = image.read_bytes()
    image.write_bytes(b"not a jpeg")
    dest = tmp_path / "out"
    assert _run(source, dest, "--strict") == 1  # stops at img1, journal kept
    image.write_bytes(good)
    assert _run(source, dest, "--resume", "--recipe", "colour") == 1  # other recipe: refused
    assert not (dest / "annotations.json").exists()
    assert _run(source, dest, "--resume") == 0
    assert _run(source, tmp_path / "whole") == 0
    resumed = json.loads((dest / "annotations.json").read_text())
    whole = json.loads((tmp_path / "whole" / "annotations.json").read_text())
    assert resumed["annotations"] == whole["annotations"]
