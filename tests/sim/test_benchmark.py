"""Named benchmarks: clutter-v1's definition, its splits, slices that are byte-identical."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.sim.benchmark import benchmark_names, load_benchmark


def test_clutter_v1_is_shipped_with_disjoint_scene_splits():
    assert "clutter-v1" in benchmark_names()
    bench = load_benchmark("clutter-v1")
    assert bench.version == 1 and bench.preset.size == (160, 120)
    assert bench.preset.layout.split(",") == ["dense", "stacked", "dense", "discrete"]
    train, val, test = (set(bench.splits[s].scenes()) for s in ("train", "val", "test"))
    assert not (train & val or train & test or val & test)
    # the image-wise split: the training scenes' third view, never a training image
    iw = bench.splits["test_iw"]
    assert set(iw.scenes()) == train and not set(iw.views) & set(bench.splits["train"].views)
    stems = [f"clutter-v1_{s:05d}_{v}" for s in (0, 359, 360, 400) for v in ("t", "o1", "o2")]
    sets = bench.image_sets(stems)
    assert sets["train"] == [
        "clutter-v1_00000_o1",
        "clutter-v1_00000_t",
        "clutter-v1_00359_o1",
        "clutter-v1_00359_t",
    ]
    assert sets["test_iw"] == ["clutter-v1_00000_o2", "clutter-v1_00359_o2"]
    assert sets["val"] == [f"clutter-v1_00360_{v}" for v in ("o1", "o2", "t")]
    assert sets["test"] == [f"clutter-v1_00400_{v}" for v in ("o1", "o2", "t")]


def test_clutter_v2_validates_its_labels_shows_start_views_and_stores_its_trials():
    from semgrasp.sim.benchmark import scene_file
    from semgrasp.sim.trial_scenes import read_scene_set

    bench = load_benchmark("clutter-v2")
    assert bench.version == 2 and bench.validate_grasps and bench.preset.shader == "forward"
    v1 = load_benchmark("clutter-v1")
    assert not v1.validate_grasps and not v1.trials and v1.preset.shader == "default"
    assert v1.image_scenes is None and "scenes" not in v1.to_json()
    assert "validate_grasps" not in v1.to_json()  # v1's definition reads as it always did
    train, val, test = (set(bench.splits[s].scenes()) for s in ("train", "val", "test"))
    assert not (train & val or train & test or val & test)
    assert len(train) >= 4 * len(v1.splits["train"].scenes())
    for split in ("train", "val", "test"):  # the viewpoint trials' start views
        assert "s1" in bench.splits[split].views
    assert set(bench.splits["test_iw"].scenes()) <= train
    assert not set(bench.splits["test_iw"].views) & set(bench.splits["train"].views)
    grasp = {"dense-s0", "dense-s1", "stacked-s0", "stacked-s1"}
    assert set(bench.trials) == grasp | {"viewpoint-s0", "viewpoint-s1"}
    for name, trial in bench.trials.items():
        path, sha256 = scene_file(f"clutter-v2:{name}")
        assert path == trial.path() and sha256 == trial.sha256
        kind = "grasp" if name in grasp else "viewpoint"
        scenes = read_scene_set(path, sha256, kind)  # the shipped file has the definition's hash
        assert len(scenes.scenes) == (200 if name in grasp else 100)
        assert scenes.seed == int(name[-1]) and scenes.settings["size"] == [160, 120]
        if name in grasp:
            assert scenes.settings["preset"] == name.split("-")[0]
    # every image's scene, settled once: the definition's hash, all 1,680 scenes
    images = read_scene_set(bench.image_scenes.path(), bench.image_scenes.sha256, "images")
    assert sorted(images.scenes) == bench.scene_indices() == list(range(1680))
    assert images.settings == {"benchmark": "clutter-v2", "version": 2}
    assert all(scene.home is None for scene in images.scenes.values())
    with pytest.raises(SemgraspError, match="no trial set 'nope'"):
        scene_file("clutter-v2:nope")
    assert scene_file("my/scenes.json") == (Path("my/scenes.json"), None)


def test_unknown_and_broken_definitions_are_clear_errors(tmp_path):
    with pytest.raises(SemgraspError, match="unknown benchmark 'nope'.*clutter-v1"):
        load_benchmark("nope")
    broken = tmp_path / "b.yaml"
    broken.write_text("name: b\nversion: 1\nseed: 0\npreset: {layout: dense}\nsplits: {}\n")
    with pytest.raises(DataError, match="not a benchmark definition"):
        load_benchmark(broken)


@pytest.mark.sim
@pytest.mark.slow
def test_a_slice_is_byte_identical_to_the_same_scenes_of_a_larger_run(tmp_path):
    from semgrasp.cli import main

    small, large = tmp_path / "small", tmp_path / "large"
    assert (
        main(
            ["synth", "--benchmark", "clutter-v1", str(small), "--splits", "test"]
            + ["--limit", "1", "--quiet"]
        )
        == 0
    )
    assert (
        main(
            ["synth", "--benchmark", "clutter-v1", str(large), "--splits", "val,test"]
            + ["--limit", "2", "--workers", "2", "--quiet"]
        )
        == 0
    )
    for view in ("t", "o1", "o2"):
        for folder, ext in (("JPEGImages", "jpg"), ("SegmentationClass", "png"), ("depth", "tiff")):
            name = f"{folder}/clutter-v1_00400_{view}.{ext}"
            assert (small / name).read_bytes() == (large / name).read_bytes(), name
    lists = small / "ImageSets" / "Segmentation"
    assert (lists / "test.txt").read_text().split() == [
        f"clutter-v1_00400_{v}" for v in ("o1", "o2", "t")
    ]
    record = json.loads((small / "synth.json").read_text())
    assert record["benchmark"]["name"] == "clutter-v1" and record["limit"] == 1
    assert json.loads((small / "benchmark.json").read_text())["version"] == 1
    # the benchmark fixes what it is: no other preset options
    code = main(["synth", "--benchmark", "clutter-v1", str(tmp_path / "x"), "--validate-grasps"])
    assert code == 1 and not (tmp_path / "x").exists()


@pytest.mark.sim
@pytest.mark.slow
def test_clutter_v2_renders_its_stored_scenes_as_it_renders_them_settled_afresh(tmp_path):
    """The stored settled scenes give the images (and labels) that settling them here gives."""
    from semgrasp.sim.benchmark import make_benchmark, stored_scenes
    from semgrasp.sim.synth import generate

    bench = load_benchmark("clutter-v2")
    stored = make_benchmark("clutter-v2", tmp_path / "stored", splits=["test"], limit=1)
    assert stored.images == 4 and stored.grasp_trials > 0
    scene = stored_scenes(bench, [1520])
    generate(
        tmp_path / "afresh", bench.preset, scenes=[1520], seed=bench.seed, validate_grasps=True
    )
    for view in ("t", "o1", "o2", "s1"):
        for folder, ext in (
            ("JPEGImages", "jpg"),
            ("SegmentationObject", "png"),
            ("depth", "tiff"),
        ):
            name = f"{folder}/clutter-v2_01520_{view}.{ext}"
            assert (tmp_path / "stored" / name).read_bytes() == (
                tmp_path / "afresh" / name
            ).read_bytes(), name
    annotations = [
        json.loads((tmp_path / f / "annotations.json").read_text())["annotations"]
        for f in ("stored", "afresh")
    ]
    assert annotations[0] == annotations[1]
    assert len(scene[1520].objects) == len(
        json.loads((tmp_path / "stored" / "cameras" / "clutter-v2_01520_t.json").read_text())[
            "objects"
        ]
    )


def test_a_stored_scene_file_of_another_benchmark_or_with_scenes_missing_is_refused(tmp_path):
    import numpy as np

    from semgrasp.sim.benchmark import Benchmark, SceneFile, stored_scenes
    from semgrasp.sim.trial_scenes import SceneSet, TrialScene, write_scene_set

    bench = load_benchmark("clutter-v2")
    look = np.random.default_rng(0).bit_generator.state
    scene = TrialScene(0, (), np.zeros((0, 4, 4)), None, look)
    for settings, field, reason in (
        ({"benchmark": "clutter-v9", "version": 2}, "settings", "not of clutter-v2 version 2"),
        ({"benchmark": "clutter-v2", "version": 2}, "scenes", "1 scenes missing (the first: 1)"),
    ):
        path = tmp_path / "scenes.json"
        digest = write_scene_set(
            path, SceneSet(settings, bench.seed, np.eye(4), {0: scene}, kind="images")
        )
        mine = Benchmark(**{**bench.__dict__, "image_scenes": SceneFile(str(path), digest)})
        with pytest.raises(DataError) as error:
            stored_scenes(mine, [0, 1])
        assert error.value.field == field and reason in str(error.value)
