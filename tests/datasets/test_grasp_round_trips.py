"""Grasps through the conversion engine: Cornell text <-> LabelMe <-> COCO ``grasps``, Jacquard."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semgrasp.cli import main
from semgrasp.core.image_io import read_depth, write_image
from semgrasp.datasets.cornell import read_rectangles, write_rectangles
from semgrasp.datasets.jacquard import read_jacquard_grasps, write_jacquard_grasps
from semgrasp.grasps.geometry import angle_diff, from_corners

POSITIVES = np.array([[20.0, 20.0, 0.3, 20.0, 8.0], [40.0, 30.0, -1.2, 15.0, 6.0]])
NEGATIVES = np.array([[30.0, 25.0, 1.0, 10.0, 5.0]])


def same_grasps(a: np.ndarray, b: np.ndarray, atol: float = 1e-5) -> bool:
    return (
        a.shape == b.shape
        and np.allclose(a[:, [0, 1, 3, 4]], b[:, [0, 1, 3, 4]], atol=atol)
        and bool(np.all(angle_diff(a[:, 2], b[:, 2]) < atol))
    )


@pytest.fixture
def cornell(tmp_path):
    root = tmp_path / "cornell"
    root.mkdir()
    rng = np.random.default_rng(0)
    for i in range(2):
        stem = f"pcd{100 + i:04d}"
        write_image(root / f"{stem}r.png", rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
        write_rectangles(root / f"{stem}cpos.txt", POSITIVES + i)
        write_rectangles(root / f"{stem}cneg.txt", NEGATIVES)
    return root


def convert(source_format, target_format, source, target, *extra) -> None:
    args = ["convert", "--from", source_format, "--to", target_format, str(source), str(target)]
    assert main([*args, "--quiet", *extra]) == 0


def test_cornell_labelme_cornell(cornell, tmp_path):
    convert("cornell", "labelme", cornell, tmp_path / "lm")
    document = json.loads((tmp_path / "lm" / "pcd0100.json").read_text())
    kinds = [(s["label"], s["shape_type"]) for s in document["shapes"]]
    assert kinds.count(("grasp", "oriented_rectangle")) == 2
    corners = np.array([s["points"] for s in document["shapes"] if s["label"] == "grasp"])
    assert same_grasps(from_corners(corners), POSITIVES)  # 1e-5: the Cornell text has 6 decimals
    convert(
        "labelme", "cornell", tmp_path / "lm", tmp_path / "back",
        "--negative-grasp-label", "grasp_negative",
    )  # fmt: skip
    for i in range(2):
        assert same_grasps(
            read_rectangles(tmp_path / "back" / f"pcd{100 + i:04d}cpos.txt"), POSITIVES + i
        )
        assert same_grasps(
            read_rectangles(tmp_path / "back" / f"pcd{100 + i:04d}cneg.txt"), NEGATIVES
        )


def test_cornell_coco_cornell(cornell, tmp_path):
    convert("cornell", "coco", cornell, tmp_path / "coco")
    document = json.loads((tmp_path / "coco" / "annotations.json").read_text())
    image = next(entry for entry in document["images"] if "pcd0100" in entry["file_name"])
    assert same_grasps(np.array(image["grasps"]), POSITIVES)
    convert("coco", "cornell", tmp_path / "coco" / "annotations.json", tmp_path / "back")
    assert same_grasps(read_rectangles(tmp_path / "back" / "pcd0101cpos.txt"), POSITIVES + 1)
    assert same_grasps(read_rectangles(tmp_path / "back" / "pcd0100cneg.txt"), NEGATIVES)


def test_labelme_polygons_with_a_chosen_grasp_label(tmp_path):
    source = tmp_path / "lm"
    source.mkdir()
    write_image(source / "a.jpg", np.zeros((48, 64, 3), np.uint8))
    quad = [[10.0, 10.0], [30.0, 10.0], [30.0, 18.0], [10.0, 18.0]]
    document = {
        "version": "5.5.0",
        "flags": {},
        "shapes": [
            {
                "label": "handle",
                "points": quad,
                "group_id": None,
                "shape_type": "polygon",
                "flags": {},
                "description": "",
            },
        ],  # fmt: skip
        "imagePath": "a.jpg",
        "imageData": None,
        "imageHeight": 48,
        "imageWidth": 64,
    }
    (source / "a.json").write_text(json.dumps(document))
    convert("labelme", "cornell", source, tmp_path / "out", "--grasp-label", "handle")
    grasps = read_rectangles(tmp_path / "out" / "acpos.txt")
    assert same_grasps(grasps, np.array([[20.0, 14.0, 0.0, 20.0, 8.0]]))


def test_jacquard_coco_jacquard(tmp_path):
    source = tmp_path / "jac" / "abc123"
    source.mkdir(parents=True)
    mask = np.zeros((40, 50), np.uint8)
    mask[10:30, 15:35] = 255
    write_image(source / "0_abc123_RGB.png", np.full((40, 50, 3), 90, np.uint8))
    write_image(source / "0_abc123_mask.png", mask)
    grasps = np.array([[25.0, 20.0, 0.4, 18.0, 6.0], [24.0, 21.0, -1.0, 12.0, 5.0]])
    write_jacquard_grasps(source / "0_abc123_grasps.txt", grasps)
    convert("jacquard", "coco", tmp_path / "jac", tmp_path / "coco")
    document = json.loads((tmp_path / "coco" / "annotations.json").read_text())
    assert len(document["annotations"]) == 1
    assert same_grasps(np.array(document["annotations"][0]["grasps"]), grasps)
    convert("coco", "jacquard", tmp_path / "coco" / "annotations.json", tmp_path / "back")
    back = read_jacquard_grasps(tmp_path / "back" / "0_abc123_grasps.txt")
    assert same_grasps(back, grasps)


def test_cornell_pcd_to_cornell_writes_depth_tiffs(tmp_path):
    root = tmp_path / "src"
    root.mkdir()
    height, width = 12, 16
    write_image(root / "pcd0100r.png", np.zeros((height, width, 3), np.uint8))
    write_rectangles(root / "pcd0100cpos.txt", POSITIVES / 4)
    rows, cols = np.divmod(np.arange(height * width), width)
    lines = ["FIELDS x y z rgb index", "DATA ascii"] + [
        f"{c - 8} {r - 6} 600 0 {i}"
        for i, (r, c) in enumerate(zip(rows, cols, strict=True))
        if i != 50
    ]
    (root / "pcd0100.txt").write_text("\n".join(lines) + "\n")
    convert("cornell-pcd", "cornell", root, tmp_path / "out")
    depth = read_depth(tmp_path / "out" / "pcd0100d.tiff")
    assert depth.shape == (height, width) and depth.dtype == np.float32
    assert depth[0, 0] == pytest.approx(np.sqrt(8**2 + 6**2 + 600**2) / 1000, abs=1e-6)
    assert depth.reshape(-1)[50] > 0.59  # the missing point, inpainted
