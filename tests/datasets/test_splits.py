"""Image-wise, object-wise, k-fold and legacy splits; object ids; split files."""

from __future__ import annotations

import json

import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.splits import (
    cornell_stem,
    image_wise_split,
    k_fold_split,
    legacy_sequential_split,
    make_split,
    object_groups,
    object_ids_from_names,
    object_wise_split,
    read_object_ids,
    read_split,
    read_z_file,
    read_z_table,
    write_split,
    write_split_lists,
)

STEMS = [f"pcd{i:04d}" for i in range(100, 200)]
# neighbouring Cornell ids often show the same object: 4 consecutive images per object here
OBJECTS = {stem: f"obj{(int(stem[3:]) - 100) // 4}" for stem in STEMS}


def test_image_wise_is_seeded_deterministic_and_order_free():
    train, val = image_wise_split(STEMS, 0.1, seed=3)
    assert len(val) == 10 and len(train) == 90
    assert sorted(train + val) == STEMS and not set(train) & set(val)
    assert image_wise_split(list(reversed(STEMS)), 0.1, seed=3) == (train, val)
    assert image_wise_split(STEMS, 0.1, seed=4) != (train, val)
    assert train == sorted(train) and val == sorted(val)


def test_image_wise_keeps_both_sides_non_empty():
    assert image_wise_split(["a", "b"], 0.01, 0) in ((["a"], ["b"]), (["b"], ["a"]))
    assert image_wise_split(["a", "b"], 0.99, 0)[0]
    with pytest.raises(DataError, match="val_fraction"):
        image_wise_split(STEMS, 1.0, 0)
    with pytest.raises(DataError, match="no images"):
        image_wise_split([], 0.1, 0)


def test_object_wise_split_is_disjoint():
    for seed in range(5):
        train, val = object_wise_split(STEMS, OBJECTS, 0.2, seed)
        assert sorted(train + val) == STEMS
        assert not {OBJECTS[s] for s in train} & {OBJECTS[s] for s in val}
        assert len(val) >= 20


def test_multi_object_images_join_their_objects():
    ids = {"a": ["mug", "bowl"], "b": "bowl", "c": "pen", "d": ["pen"], "e": "box", "f": "cup"}
    groups = object_groups(ids, ids)
    assert ["a", "b"] in groups and ["c", "d"] in groups
    for seed in range(10):
        train, val = object_wise_split(ids, ids, 0.3, seed)
        objects = {side: set() for side in ("train", "val")}
        for side, stems in (("train", train), ("val", val)):
            for stem in stems:
                value = ids[stem]
                objects[side] |= {value} if isinstance(value, str) else set(value)
        assert not objects["train"] & objects["val"]


def test_object_wise_needs_an_id_for_every_image():
    with pytest.raises(DataError, match="no object id"):
        object_wise_split(STEMS, {s: "x" for s in STEMS[:-1]}, 0.1, 0)
    with pytest.raises(DataError, match="two objects"):
        object_wise_split(STEMS, {s: "x" for s in STEMS}, 0.1, 0)


@pytest.mark.parametrize("object_ids", [None, OBJECTS])
def test_k_folds_cover_every_image_exactly_once(object_ids):
    folds = k_fold_split(STEMS, 5, seed=1, object_ids=object_ids)
    assert len(folds) == 5
    vals = [stem for _, val in folds for stem in val]
    assert sorted(vals) == STEMS  # each image in exactly one validation fold
    for train, val in folds:
        assert sorted(train + val) == STEMS and not set(train) & set(val)
        assert 15 <= len(val) <= 25
        if object_ids:
            assert not {OBJECTS[s] for s in train} & {OBJECTS[s] for s in val}
    assert k_fold_split(STEMS, 5, seed=1, object_ids=object_ids) == folds


def test_k_fold_needs_enough_images():
    with pytest.raises(DataError, match="folds"):
        k_fold_split(["a", "b"], 5)
    with pytest.raises(DataError, match="objects"):
        k_fold_split(STEMS, 5, object_ids={s: str(int(s[3:]) % 3) for s in STEMS})


def test_legacy_sequential_warns_and_is_not_object_disjoint():
    with pytest.warns(UserWarning, match="NOT object-disjoint"):
        train, val = legacy_sequential_split(reversed(STEMS), 0.1)
    assert val == STEMS[-10:] and train == STEMS[:-10]
    # with four images per object, the cut at image 90 splits object 22 across both sides
    assert {OBJECTS[s] for s in train} & {OBJECTS[s] for s in val} == {"obj22"}


def test_make_split_kinds_and_errors():
    folds, how = make_split(STEMS, "object", object_ids=OBJECTS, seed=2)
    assert len(folds) == 1 and how["object_disjoint"] is True
    with pytest.raises(DataError, match="--legacy-sequential"):
        make_split(STEMS, "object")
    with pytest.warns(UserWarning):
        folds, how = make_split(STEMS, "object", legacy_sequential=True)
    assert how["object_disjoint"] is False and "NOT" in how["warning"]
    folds, how = make_split(STEMS, "kfold", folds=4)
    assert len(folds) == 4 and how["fold_count"] == 4
    with pytest.raises(DataError, match="kind"):
        make_split(STEMS, "random")


def test_z_file(tmp_path):
    z = tmp_path / "z.txt"
    z.write_text("100 1 mug extra\n0101 1 mug\n\npcd0102 2 bowl\n", encoding="utf-8")
    assert read_z_table(z) == {
        "pcd0100": ("1", "mug"),
        "pcd0101": ("1", "mug"),
        "pcd0102": ("2", "bowl"),
    }
    assert read_z_file(z) == {"pcd0100": "1", "pcd0101": "1", "pcd0102": "2"}
    assert cornell_stem(100) == "pcd0100" and cornell_stem("scene_3") == "scene_3"
    bad = tmp_path / "bad.txt"
    bad.write_text("100\n", encoding="utf-8")
    with pytest.raises(DataError, match="line 1"):
        read_z_file(bad)


def test_object_ids_from_names_and_json(tmp_path):
    stems = ["0_1a1ec1cf_RGB", "3_1a1ec1cf", "1_ffee00"]
    assert object_ids_from_names(stems) == {
        "0_1a1ec1cf_RGB": "1a1ec1cf",
        "3_1a1ec1cf": "1a1ec1cf",
        "1_ffee00": "ffee00",
    }
    assert object_ids_from_names(["mug_3", "mug_4"], r"^(.+)_\d+$") == {
        "mug_3": "mug",
        "mug_4": "mug",
    }
    with pytest.raises(DataError, match="does not match"):
        object_ids_from_names(["nohash"], r"^(.+)_\d+$")
    path = tmp_path / "ids.json"
    path.write_text(json.dumps({"a": "x", "b": ["x", "y"]}), encoding="utf-8")
    assert read_object_ids(path) == {"a": "x", "b": ["x", "y"]}


def test_split_file_round_trip(tmp_path):
    folds = k_fold_split(STEMS, 3, seed=0)
    path = write_split(tmp_path / "split.json", folds, split_kind="kfold", seed=0)
    record = json.loads(path.read_text(encoding="utf-8"))
    assert record["kind"] == "split" and record["split_kind"] == "kfold"
    assert read_split(path) == folds
    written = write_split_lists(tmp_path / "lists", folds)
    assert len(written) == 6
    assert (tmp_path / "lists/fold1/val.txt").read_text().split() == folds[1][1]
    (tmp_path / "other.json").write_text('{"kind": "doctor"}', encoding="utf-8")
    with pytest.raises(DataError, match="not a semgrasp split"):
        read_split(tmp_path / "other.json")


def test_object_ids_from_a_coco_file(tmp_path):
    document = {
        "images": [
            {"id": 1, "file_name": "JPEGImages\\scene_1.jpg"},
            {"id": 2, "file_name": "scene_2.jpg"},
            {"id": 3, "file_name": "scene_3.jpg"},
        ],
        "annotations": [
            {"id": 1, "image_id": 1, "object_id": "mug_a"},
            {"id": 2, "image_id": 1, "object_id": "bowl_b"},
            {"id": 3, "image_id": 2, "object_id": "bowl_b"},
            {"id": 4, "image_id": 3, "object_id": "pen_c"},
            {"id": 5, "image_id": 3},
        ],
        "categories": [],
    }
    path = tmp_path / "annotations.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    ids = read_object_ids(path)
    assert ids == {"scene_1": ["mug_a", "bowl_b"], "scene_2": ["bowl_b"], "scene_3": ["pen_c"]}
    train, val = object_wise_split(ids, ids, 0.3, seed=0)
    assert {frozenset(train), frozenset(val)} == {
        frozenset({"scene_1", "scene_2"}),
        frozenset({"scene_3"}),
    }
    document["annotations"] = [{"id": 1, "image_id": 1}]
    path.write_text(json.dumps(document), encoding="utf-8")
    with pytest.raises(DataError, match="object_id"):
        read_object_ids(path)
