"""Jacquard: the real view, x;y;theta;w;h grasp files (degrees, sign), write -> read."""

from __future__ import annotations

import math

import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.formats import reader_class, writer_class
from semgrasp.datasets.jacquard import read_jacquard_grasps, write_jacquard_grasps
from semgrasp.datasets.sample import Instance, Sample
from semgrasp.grasps.geometry import angle_diff

STEM = "0_1a1ec1cfe633adcdebbf11b1629fc16a"


def test_real_view(shared_fixtures):
    reader = reader_class("jacquard")(shared_fixtures / "jacquard")
    assert reader.items() == [STEM]
    sample = reader.read(STEM)
    assert sample.load_image().shape == (1024, 1024, 3)
    assert sample.depth.shape == (1024, 1024) and sample.depth.dtype == np.float32
    assert 1.0 < float(sample.depth.min()) < float(sample.depth.max()) < 2.0  # metres
    assert sample.meta["object_id"] == "1a1ec1cfe633adcdebbf11b1629fc16a"
    assert len(sample.instances) == 1 and sample.instances[0].mask.sum() == 9560
    assert sample.class_names == ["_background_", "object"]
    assert any("no grasp file" in w.reason for w in sample.warnings)  # not in the fixture
    assert (
        reader_class("jacquard")(shared_fixtures / "jacquard", depth="none").read(STEM).depth
        is None
    )


def test_grasp_lines_degrees_and_sign(tmp_path):
    path = tmp_path / "a_grasps.txt"
    path.write_text(
        "512.5;300;30;40;20\n100;200;-90;35.5;10\n\n10;20;180;30;15;\n", encoding="utf-8"
    )
    grasps = read_jacquard_grasps(path)
    assert grasps.shape == (3, 5)
    assert np.allclose(grasps[0], [512.5, 300, math.radians(-30), 40, 20])  # clockwise in the file
    assert grasps[1, 2] == pytest.approx(-math.pi / 2)  # +90 wraps to -90
    assert float(angle_diff(grasps[2, 2], 0.0)) == pytest.approx(0.0, abs=1e-12)
    write_jacquard_grasps(tmp_path / "b_grasps.txt", grasps)
    back = read_jacquard_grasps(tmp_path / "b_grasps.txt")
    assert np.allclose(back[:, [0, 1, 3, 4]], grasps[:, [0, 1, 3, 4]])
    assert np.all(angle_diff(back[:, 2], grasps[:, 2]) < 1e-7)
    assert (tmp_path / "b_grasps.txt").read_text().splitlines()[0] == "512.5;300;30;40;20"


def test_bad_grasp_lines(tmp_path):
    path = tmp_path / "x_grasps.txt"
    path.write_text("1;2;3;4\n", encoding="utf-8")
    with pytest.raises(DataError, match="line 1"):
        read_jacquard_grasps(path)
    path.write_text("1;2;nan;4;5\n", encoding="utf-8")
    with pytest.raises(DataError, match="line 1"):
        read_jacquard_grasps(path)


def test_writer_reader_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    mask = np.zeros((40, 50), bool)
    mask[10:30, 15:35] = True
    grasps = np.array([[25.0, 20.0, 0.4, 18.0, 6.0], [24.0, 21.0, -1.0, 12.0, 5.0]])
    sample = Sample(
        stem="3_abc123",
        image=rng.integers(0, 255, (40, 50, 3), dtype=np.uint8),
        depth=rng.uniform(1.4, 1.6, (40, 50)).astype(np.float32),
        instances=[Instance(mask=mask, class_id=1, grasps=grasps)],
        class_names=["_background_", "object"],
        negative_grasps=np.array([[1.0, 1.0, 0.0, 2.0, 1.0]]),
    )
    writer = writer_class("jacquard")(tmp_path, ["_background_", "object"])
    writer.prepare()
    part = writer.write(sample)
    assert sorted(part["files"]) == sorted(
        f"3_abc123{s}" for s in ("_RGB.png", "_grasps.txt", "_mask.png", "_perfect_depth.tiff")
    )
    assert any(w.code == "lost" and "negative" in w.reason for w in sample.warnings)
    back = reader_class("jacquard")(tmp_path).read("3_abc123")
    assert np.array_equal(back.load_image(), sample.image)
    assert np.array_equal(back.instances[0].mask, mask)
    assert np.array_equal(back.depth, sample.depth)
    assert np.allclose(back.instances[0].grasps[:, [0, 1, 3, 4]], grasps[:, [0, 1, 3, 4]])
    assert np.all(angle_diff(back.instances[0].grasps[:, 2], grasps[:, 2]) < 1e-7)
    assert back.meta["object_id"] == "abc123"
