"""`semgrasp split`, `semgrasp eval grasp-files` and `semgrasp bench rectangle-metric`."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semgrasp.cli import main
from semgrasp.core.image_io import write_image
from semgrasp.datasets.cornell import write_rectangles

GT = np.array([[20.0, 20.0, 0.3, 20.0, 8.0], [40.0, 30.0, -1.2, 15.0, 6.0]])


def cornell_dataset(root, count: int = 10):
    folder = root / "01"
    folder.mkdir(parents=True)
    for i in range(count):
        stem = f"pcd{100 + i:04d}"
        write_image(folder / f"{stem}r.png", np.zeros((48, 64, 3), np.uint8))
        write_rectangles(folder / f"{stem}cpos.txt", GT)
    (root / "processedData").mkdir()
    lines = [f"{100 + i} {i // 2} thing{i // 2}" for i in range(count)]
    (root / "processedData" / "z.txt").write_text("\n".join(lines) + "\n")
    return [f"pcd{100 + i:04d}" for i in range(count)]


def test_split_object_wise_uses_z_txt(tmp_path, capsys):
    stems = cornell_dataset(tmp_path / "data")
    out = tmp_path / "split.json"
    args = ["split", str(tmp_path / "data"), "--format", "cornell", "--kind", "object"]
    assert main([*args, "--val-fraction", "0.3", "--seed", "1", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    train, val = record["folds"][0]["train"], record["folds"][0]["val"]
    assert sorted(train + val) == stems and record["object_disjoint"] is True
    assert not {int(s[3:]) // 2 for s in train} & {int(s[3:]) // 2 for s in val}


def test_split_kfold_lists_and_legacy_warning(tmp_path, capsys):
    stems_file = tmp_path / "stems.txt"
    stems_file.write_text("\n".join(f"s{i:02d}" for i in range(12)) + "\n")
    out = tmp_path / "k.json"
    lists = tmp_path / "lists"
    assert main(["split", "--stems", str(stems_file), "--kind", "kfold", "--folds", "3",
                 "--out", str(out), "--lists", str(lists)]) == 0  # fmt: skip
    folds = json.loads(out.read_text())["folds"]
    assert sorted(s for f in folds for s in f["val"]) == [f"s{i:02d}" for i in range(12)]
    assert (lists / "fold2" / "val.txt").read_text().split() == folds[2]["val"]
    assert main(["split", "--stems", str(stems_file), "--kind", "object", "--legacy-sequential",
                 "--out", str(out)]) == 0  # fmt: skip
    assert "NOT object-disjoint" in capsys.readouterr().err
    assert json.loads(out.read_text())["legacy_sequential"] is True
    assert main(["split", "--stems", str(stems_file), "--kind", "object"]) == 1
    assert "object ids" in capsys.readouterr().err


def test_eval_grasp_files_with_a_split(tmp_path, capsys):
    stems = cornell_dataset(tmp_path / "data")
    split = tmp_path / "split.json"
    assert main(["split", str(tmp_path / "data"), "--format", "cornell", "--val-fraction", "0.5",
                 "--out", str(split)]) == 0  # fmt: skip
    val = json.loads(split.read_text())["folds"][0]["val"]
    wrong = GT.copy()
    wrong[:, 2] += 1.0  # 57 degrees off
    predictions = {
        stem: {"grasps": (GT if i % 2 else wrong).tolist()} for i, stem in enumerate(val)
    }
    del predictions[val[-1]]
    pred = tmp_path / "pred.json"
    pred.write_text(json.dumps(predictions))
    out = tmp_path / "record.json"
    assert main(["eval", "grasp-files", str(pred), str(tmp_path / "data"), "--split", str(split),
                 "--out", str(out)]) == 0  # fmt: skip
    record = json.loads(out.read_text())
    expected = sum(1 for i in range(len(val) - 1) if i % 2)
    assert record["n"] == len(val) and record["correct"] == expected
    assert record["missing"] == [val[-1]] and record["split"] == str(split)
    assert set(record["per_image"]) == set(val) and set(val) <= set(stems)
    assert "no prediction" in capsys.readouterr().err


def test_eval_grasp_files_cornell_text_without_split(tmp_path):
    stems = cornell_dataset(tmp_path / "data", 3)
    pred = tmp_path / "pred"
    pred.mkdir()
    for stem in stems:
        write_rectangles(pred / f"{stem}cpos.txt", GT[::-1])
    out = tmp_path / "r.json"
    args = ["eval", "grasp-files", str(pred), str(tmp_path / "data"), "--pred-format", "cornell"]
    assert main([*args, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["accuracy"] == pytest.approx(1.0)


def test_bench_rectangle_metric_writes_a_record(tmp_path):
    out = tmp_path / "bench.json"
    args = ["bench", "rectangle-metric", "--images", "30", "--raster-images", "3"]
    assert main([*args, "--repeats", "1", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["kind"] == "bench.rectangle_metric"
    assert record["exact_iou"]["pairs"] == 30 * 5 * 8
    assert record["raster_iou"]["pairs"] == 3 * 5 * 8
    assert record["analytic"]["max_abs_error"] < 1e-9
    assert record["raster_vs_exact"]["max_abs_difference_inside_image"] < 0.2
    assert record["exact_iou"]["pairs_per_s"] > 0 and record["metric"]["images_per_s"] > 0


def test_split_object_wise_jacquard_names(tmp_path):
    root = tmp_path / "jac"
    root.mkdir()
    for view in range(3):
        for obj in ("aaa111", "bbb222", "ccc333"):
            write_image(root / f"{view}_{obj}_RGB.png", np.zeros((8, 8, 3), np.uint8))
    out = tmp_path / "s.json"
    args = ["split", str(root), "--format", "jacquard", "--kind", "kfold", "--folds", "3"]
    assert main([*args, "--object-wise", "--out", str(out)]) == 0
    for fold in json.loads(out.read_text())["folds"]:
        assert len({stem.split("_")[1] for stem in fold["val"]}) == 1
        assert len(fold["val"]) == 3
