"""Reading grasp prediction files (JSON, Cornell text, Jacquard text) and scoring them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.cornell import write_rectangles
from semgrasp.datasets.jacquard import write_jacquard_grasps
from semgrasp.eval import RectangleMetric
from semgrasp.eval.grasp_files import read_predictions, score_predictions

G1 = [[20.0, 20.0, 0.3, 20.0, 8.0], [40.0, 30.0, -1.2, 15.0, 6.0]]


def test_json_predictions(tmp_path):
    path = tmp_path / "pred.json"
    path.write_text(json.dumps({"a": {"grasps": G1, "scores": [0.2, 0.8]}, "b": G1[:1]}))
    predictions = read_predictions(path)
    grasps, scores = predictions["a"]
    assert grasps.shape == (2, 5) and scores.tolist() == [0.2, 0.8]
    assert predictions["b"][1] is None
    path.write_text(json.dumps({"a": {"grasps": G1, "scores": [1.0]}}))
    with pytest.raises(DataError, match="a.scores"):
        read_predictions(path)
    path.write_text(json.dumps({"a": {"grasps": [[1, 2, 3]]}}))
    with pytest.raises(DataError, match=r"a\.grasps"):
        read_predictions(path)


def test_text_predictions(tmp_path):
    write_rectangles(tmp_path / "pcd0100cpos.txt", np.array(G1))
    write_rectangles(tmp_path / "pcd0101.txt", np.array(G1[:1]))
    cornell = read_predictions(tmp_path, "cornell")
    assert sorted(cornell) == ["pcd0100", "pcd0101"]
    assert np.allclose(cornell["pcd0100"][0], G1, atol=1e-5)
    folder = tmp_path / "jac"
    folder.mkdir()
    write_jacquard_grasps(folder / "0_x_grasps.txt", np.array(G1))
    jacquard = read_predictions(folder, "jacquard")
    assert list(jacquard) == ["0_x"] and np.allclose(jacquard["0_x"][0], G1, atol=1e-6)
    with pytest.raises(DataError, match="folder"):
        read_predictions(tmp_path / "pcd0100cpos.txt", "cornell")


def test_score_predictions_lists_missing_and_unmatched():
    gt = np.array(G1)
    predictions = {"a": (gt[:1], None), "z": (gt, None)}
    metric = RectangleMetric()
    extra = score_predictions(predictions, [("a", gt), ("b", gt)], metric)
    assert extra == {"missing": ["b"], "unmatched": ["z"]}
    assert metric.compute()["per_image"] == {"a": True, "b": False}
