"""`semgrasp synth`: determinism, format validity, and labels that agree with the geometry."""

import json

import numpy as np
import pytest
from PIL import Image

from semgrasp.cli import main
from semgrasp.core.image_io import read_depth
from semgrasp.sim.camera_geometry import back_project

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def _files(folder):
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != "synth.json"
    }


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    from semgrasp.sim.synth import generate

    out = tmp_path_factory.mktemp("synth") / "demo"
    summary = generate(out, "demo", scenes=4, seed=3, size=(160, 120), workers=1)
    assert summary.images == 8 and summary.instances > 0 and summary.grasps > 0
    return out


def test_same_seed_same_bytes_whatever_the_workers(dataset, tmp_path):
    from semgrasp.sim.synth import generate

    again = tmp_path / "again"
    generate(again, "demo", scenes=4, seed=3, size=(160, 120), workers=2)
    first, second = _files(dataset), _files(again)
    assert first.keys() == second.keys()
    assert [name for name in first if first[name] != second[name]] == []
    other = tmp_path / "other"
    generate(other, "demo", scenes=1, seed=4, size=(160, 120))
    assert _files(other)["JPEGImages/demo_00000_t.jpg"] != first["JPEGImages/demo_00000_t.jpg"]


def test_outputs_pass_check(dataset, capsys):
    assert main(["check", str(dataset), "--format", "voc"]) == 0
    assert main(["check", str(dataset / "annotations.json"), "--format", "coco"]) == 0
    assert "0 error(s)" in capsys.readouterr().out


def test_split_is_by_scene(dataset):
    folder = dataset / "ImageSets" / "Segmentation"
    train = folder.joinpath("train.txt").read_text().split()
    val = folder.joinpath("val.txt").read_text().split()
    assert val and train and not set(train) & set(val)
    scene = lambda stem: stem.rsplit("_", 1)[0]  # noqa: E731
    assert not {scene(s) for s in train} & {scene(s) for s in val}


def test_labels_agree_with_masks_and_classes(dataset):
    from pycocotools import mask as mask_utils

    document = json.loads((dataset / "annotations.json").read_text())
    names = (dataset / "class_names.txt").read_text().split()
    assert [c["name"] for c in document["categories"]] == names[1:]
    images = {image["id"]: image for image in document["images"]}
    for annotation in document["annotations"]:
        image = images[annotation["image_id"]]
        stem = image["file_name"].split("/")[-1][:-4]
        rle = dict(annotation["segmentation"])
        rle["counts"] = rle["counts"].encode("ascii")
        mask = mask_utils.decode(rle).astype(bool)
        semantic = np.array(Image.open(dataset / "SegmentationClass" / f"{stem}.png"))
        # Segmentation ids map to the right class: the class map says the same under the mask.
        assert set(np.unique(semantic[mask])) == {annotation["category_id"]}
        for cx, cy, *_ in annotation.get("grasps", []):
            assert mask[int(round(cy)), int(round(cx))], (stem, cx, cy)


def test_depth_agrees_with_the_camera_geometry(dataset):
    for camera_file in sorted((dataset / "cameras").glob("*.json")):
        camera = json.loads(camera_file.read_text())
        K, pose = np.array(camera["K"]), np.array(camera["T_world_camera"])
        stem = camera_file.stem
        depth = read_depth(dataset / "depth" / f"{stem}.tiff")
        semantic = np.array(Image.open(dataset / "SegmentationClass" / f"{stem}.png"))
        rows, cols = np.nonzero((semantic == 0) & (depth > 0))
        points = back_project(np.column_stack([cols, rows]), depth[rows, cols], K, pose)
        on_table = (np.abs(points[:, 0]) < 0.3) & (np.abs(points[:, 1]) < 0.3)
        # Background pixels over the table back-project onto the table plane z = 0.
        assert on_table.sum() > 100
        assert np.abs(points[on_table, 2]).max() < 3e-3
        rows, cols = np.nonzero(semantic > 0)
        objects = back_project(np.column_stack([cols, rows]), depth[rows, cols], K, pose)
        assert objects[:, 2].min() > -3e-3 and objects[:, 2].max() < 0.4


def test_refuses_a_non_empty_folder(dataset):
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.synth import generate

    with pytest.raises(SemgraspError, match="not empty"):
        generate(dataset, "demo", scenes=1)


def test_an_interrupted_run_resumes_to_the_bytes_of_an_uninterrupted_one(dataset, tmp_path):
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.synth import JOURNAL, generate

    out = tmp_path / "demo"

    def stop_after_two(done, total):
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        generate(out, "demo", scenes=4, seed=3, size=(160, 120), progress=stop_after_two)
    assert sorted(p.name for p in (out / JOURNAL / "parts").iterdir()) == [
        "00000.json",
        "00001.json",
    ]
    assert not (out / "annotations.json").exists()
    with pytest.raises(SemgraspError, match="not empty.*--resume"):
        generate(out, "demo", scenes=4, seed=3, size=(160, 120))
    with pytest.raises(SemgraspError, match="differs in seed"):
        generate(out, "demo", scenes=4, seed=5, size=(160, 120), resume=True)
    summary = generate(out, "demo", scenes=4, seed=3, size=(160, 120), resume=True)
    assert summary.resumed == 2 and summary.images == 8 and not (out / JOURNAL).exists()
    ledger = ".semgrasp-owned"
    first, second = _files(dataset), _files(out)
    first.pop(ledger), second.pop(ledger)
    assert first.keys() == second.keys()
    assert [name for name in first if first[name] != second[name]] == []
    with pytest.raises(SemgraspError, match="no interrupted synth run to resume"):
        generate(out, "demo", scenes=4, seed=3, size=(160, 120), resume=True)


@pytest.mark.parametrize("extra", [[], ["--object-wise"]], ids=["plain", "object-wise"])
def test_kfold_keeps_each_scene_in_one_fold_with_no_rule(dataset, tmp_path, capsys, extra):
    from semgrasp.datasets.splits import read_split

    document = json.loads((dataset / "annotations.json").read_text())
    assert all("object_id" in a for a in document["annotations"])
    assert all("scene" in image for image in document["images"])
    out = tmp_path / "split.json"
    argv = ["split", str(dataset), "--format", "coco", "--kind", "kfold", "--folds", "2"]
    assert main([*argv, *extra, "--out", str(out)]) == 0
    scene = lambda stem: stem.rsplit("_", 1)[0]  # noqa: E731
    folds = read_split(out)
    assert len(folds) == 2
    for train, val in folds:
        assert val and not {scene(s) for s in train} & {scene(s) for s in val}
    assert json.loads(out.read_text())["object_disjoint"] is True
    capsys.readouterr()


def test_offset_views_come_after_the_others_and_look_down_off_the_pile():
    import math
    from dataclasses import replace

    from semgrasp.sim.synth import PRESETS, camera_poses

    plain = PRESETS["dense"]
    with_offsets = replace(plain, offset_views=2)
    before = camera_poses(plain, np.random.default_rng(5))
    after = camera_poses(with_offsets, np.random.default_rng(5))
    # the views a preset had before are drawn exactly as before (v1 regenerates unchanged)
    assert [name for name, _ in after] == ["t", "o1", "o2", "s1", "s2"]
    for (name, pose), (same, again) in zip(before, after, strict=False):
        assert name == same and np.array_equal(pose, again)
    centre = before[0][1][:2, 3]  # the top-down view is above the scene's centre
    for _, pose in after[3:]:
        np.testing.assert_allclose(pose[:3, 2], [0.0, 0.0, -1.0], atol=1e-9)  # looking down
        assert 0.5 <= pose[2, 3] <= 0.6
        assert 0.10 <= math.dist(pose[:2, 3], centre) <= 0.22
