"""Cornell: rectangle files (real NaN files, multi-object files), images, depth, point clouds."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_depth, write_image
from semgrasp.datasets.cornell import (
    CornellReader,
    CornellWriter,
    depth_from_point_cloud,
    inpaint_depth,
    read_rectangles,
    write_rectangles,
)
from semgrasp.datasets.formats import reader_class, writer_class
from semgrasp.datasets.sample import DataWarning, Instance, Sample
from semgrasp.grasps.geometry import angle_diff, polygons


def file_corners(path) -> np.ndarray:
    rows = [line.split() for line in path.read_text().splitlines() if line.strip()]
    return np.asarray(rows, dtype=float).reshape(-1, 4, 2)


def assert_grasps_follow_corners(grasps: np.ndarray, corners: np.ndarray) -> None:
    """Centre = mean corner, p0 -> p1 = the opening (length and direction), |p2 - p1| = jaw."""
    edge = corners[:, 1] - corners[:, 0]
    assert np.allclose(grasps[:, :2], corners.mean(axis=1))
    assert np.allclose(grasps[:, 3], np.hypot(edge[:, 0], edge[:, 1]))
    assert np.allclose(grasps[:, 4], np.linalg.norm(corners[:, 2] - corners[:, 1], axis=1))
    assert np.all(angle_diff(grasps[:, 2], np.arctan2(-edge[:, 1], edge[:, 0])) < 1e-9)
    assert grasps[:, 2].min() >= -np.pi / 2 and grasps[:, 2].max() < np.pi / 2


@pytest.mark.parametrize(
    ("name", "total", "dropped"), [("pcd0132", 5, [2, 3]), ("pcd0165", 3, [2])]
)
def test_real_nan_files_drop_whole_rectangles(shared_fixtures, name, total, dropped):
    path = shared_fixtures / "cornell" / f"{name}cpos.txt"
    corners = file_corners(path)
    assert len(corners) == total
    problems: list[DataWarning] = []
    grasps = read_rectangles(path, problems=problems)
    kept = [i for i in range(total) if i not in dropped]
    assert grasps.shape == (len(kept), 5) and np.isfinite(grasps).all()
    assert [p.field for p in problems] == [f"line {4 * i + 1}" for i in dropped]
    assert all("NaN" in p.reason and p.file == str(path) for p in problems)
    assert_grasps_follow_corners(grasps, corners[kept])  # the kept ones are the file's own


def test_nan_drop_warns_without_a_problem_list(shared_fixtures):
    with pytest.warns(UserWarning, match="has a NaN; dropped"):
        read_rectangles(shared_fixtures / "cornell" / "pcd0165cpos.txt")


def test_twenty_multi_object_files(shared_fixtures):
    files = sorted((shared_fixtures / "multiobject_cornell_format").glob("*.txt"))
    assert len(files) == 20
    total = 0
    for path in files:
        corners = file_corners(path)
        grasps = read_rectangles(path)
        assert grasps.shape == (len(corners), 5)
        assert_grasps_follow_corners(grasps, corners)
        # hand-annotated near-rectangles: the rebuilt rectangle covers the annotated polygon
        drawn = shapely.polygons(corners)
        rebuilt = polygons(grasps)
        overlap = shapely.area(shapely.intersection(drawn, rebuilt))
        iou = overlap / shapely.area(shapely.union(drawn, rebuilt))
        assert np.all(iou > 0.95)
        total += len(grasps)
    assert total == 2144 // 4


def test_write_read_round_trip(shared_fixtures, tmp_path):
    for path in sorted((shared_fixtures / "multiobject_cornell_format").glob("*.txt"))[:5]:
        grasps = read_rectangles(path)
        target = tmp_path / path.name
        write_rectangles(target, grasps)
        again = read_rectangles(target)
        assert np.allclose(again[:, [0, 1, 3, 4]], grasps[:, [0, 1, 3, 4]], atol=1e-5)
        assert np.all(angle_diff(again[:, 2], grasps[:, 2]) < 1e-6)
        first = target.read_bytes()
        write_rectangles(target, again)
        write_rectangles(target, read_rectangles(target))
        assert len(target.read_bytes()) == len(first)


def test_bad_rectangle_files(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("1 2\n3 4\n5 x\n7 8\n", encoding="utf-8")
    with pytest.raises(DataError, match="line 3"):
        read_rectangles(bad)
    bad.write_text("1 2\n3 4\n5 6\n", encoding="utf-8")
    with pytest.raises(DataError, match="whole number of rectangles"):
        read_rectangles(bad)
    empty = tmp_path / "empty.txt"
    empty.write_text("", encoding="utf-8")
    assert read_rectangles(empty).shape == (0, 5)


def test_real_images_and_depth(shared_fixtures):
    reader = reader_class("cornell")(shared_fixtures / "cornell")
    assert reader.items() == ["pcd0100", "pcd0101"]
    for item in reader.items():
        sample = reader.read(item)
        image = sample.load_image()
        assert image.shape == (480, 640, 3) and image.dtype == np.uint8
        assert sample.depth.shape == (480, 640) and sample.depth.dtype == np.float32
        tiff = read_depth(shared_fixtures / "cornell" / f"{item}d.tiff")
        assert np.array_equal(sample.depth, tiff)
        assert np.nanmin(sample.depth) > 0.0 and np.nanmax(sample.depth) < 3.0  # metres
        # the fixture holds no cpos.txt for these two images: read, and said
        assert sample.grasps.shape == (0, 5)
        assert any("no positive rectangle file" in w.reason for w in sample.warnings)


def _sample(stem: str, seed: int = 0) -> Sample:
    rng = np.random.default_rng(seed)
    image = rng.integers(0, 255, (48, 64, 3), dtype=np.uint8)
    depth = rng.uniform(0.5, 1.0, (48, 64)).astype(np.float32)
    grasps = np.array([[20.0, 20.0, 0.3, 20.0, 8.0], [40.0, 30.0, -1.2, 15.5, 6.25]])
    return Sample(
        stem=stem,
        image=image,
        depth=depth,
        grasps=grasps,
        negative_grasps=np.array([[10.0, 10.0, 1.0, 12.0, 5.0]]),
        meta={"object_id": "7", "category": "mug"},
    )


def test_writer_reader_round_trip(tmp_path):
    samples = [_sample("pcd0100"), _sample("pcd0101", 1)]
    samples[1].instances.append(
        Instance(mask=np.ones((48, 64), bool), class_id=1, grasps=np.array([[5, 5, 0, 4, 2.0]]))
    )
    samples[1].class_names.append("mug")
    writer = writer_class("cornell")(tmp_path / "out", ["_background_", "mug"])
    writer.prepare()
    parts = [(s.stem, writer.write(s)) for s in samples]
    assert any(w.code == "lost" for w in samples[1].warnings)
    assert writer.finish(parts) == [tmp_path / "out" / "z.txt"]
    reader = CornellReader(tmp_path / "out")
    assert reader.items() == ["pcd0100", "pcd0101"]
    for original in samples:
        back = reader.read(original.stem)
        assert np.array_equal(back.load_image(), original.image)  # PNG: lossless
        assert np.array_equal(back.depth, original.depth)
        assert np.allclose(back.grasps, original.all_grasps(), atol=1e-5)
        assert np.allclose(back.negative_grasps, original.negative_grasps, atol=1e-5)
        assert back.meta["object_id"] == "7" and back.meta["category"] == "mug"
    first = (tmp_path / "out" / "pcd0100cpos.txt").read_bytes()
    writer.write(samples[0])
    assert (tmp_path / "out" / "pcd0100cpos.txt").read_bytes() == first


def _write_point_cloud(path, xyz: np.ndarray, index: np.ndarray) -> None:
    header = [
        "# .PCD v.7 - Point Cloud Data file format",
        "FIELDS x y z rgb index",
        "SIZE 4 4 4 4 4",
        "TYPE F F F F U",
        "COUNT 1 1 1 1 1",
        f"WIDTH {len(index)}",
        "HEIGHT 1",
        "VIEWPOINT 0 0 0 1 0 0 0",
        f"POINTS {len(index)}",
        "DATA ascii",
    ]
    rows = [
        f"{x:.4f} {y:.4f} {z:.4f} 4.2108e+06 {i}" for (x, y, z), i in zip(xyz, index, strict=True)
    ]
    path.write_text("\n".join(header + rows) + "\n", encoding="utf-8")


def _plane_cloud(height: int, width: int, holes: set[int]):
    rows, cols = np.divmod(np.arange(height * width), width)
    z = np.full(rows.shape, 800.0)
    x = (cols - width / 2) * z / 500.0
    y = (rows - height / 2) * z / 500.0
    keep = np.array([i not in holes for i in range(height * width)])
    return np.column_stack([x, y, z])[keep], np.arange(height * width)[keep]


def test_point_cloud_to_depth(tmp_path):
    height, width = 24, 32
    holes = {5 * width + 7, 5 * width + 8, 12 * width + 20}
    xyz, index = _plane_cloud(height, width, holes)
    cloud = tmp_path / "pcd0100.txt"
    _write_point_cloud(cloud, xyz, index)
    depth = depth_from_point_cloud(cloud, (height, width))
    assert depth.dtype == np.float32 and depth.shape == (height, width)
    xyz_back = np.round(xyz, 4)  # as written
    expected = np.sqrt((xyz_back**2).sum(axis=1)) / 1000
    assert np.allclose(depth.reshape(-1)[index], expected, atol=1e-6)
    for hole in holes:  # inpainted from the neighbours, not left at 0
        row, col = divmod(hole, width)
        neighbours = depth[row - 1 : row + 2, col - 1 : col + 2]
        assert neighbours.min() - 1e-3 <= depth[row, col] <= neighbours.max() + 1e-3
        assert depth[row, col] > 0.7
    along_axis = depth_from_point_cloud(cloud, (height, width), measure="z")
    assert np.allclose(along_axis.reshape(-1)[index], 0.8, atol=1e-6)
    with pytest.raises(DataError, match="outside"):
        depth_from_point_cloud(cloud, (10, 10))


def test_cornell_pcd_reader_makes_depth_and_cornell_writes_it(tmp_path):
    height, width = 24, 32
    source = tmp_path / "src" / "01"
    source.mkdir(parents=True)
    write_image(source / "pcd0100r.png", np.zeros((height, width, 3), np.uint8))
    _write_point_cloud(source / "pcd0100.txt", *_plane_cloud(height, width, {40}))
    write_rectangles(source / "pcd0100cpos.txt", np.array([[16.0, 12.0, 0.0, 10.0, 4.0]]))
    (tmp_path / "src" / "backgrounds").mkdir()
    write_image(tmp_path / "src" / "backgrounds" / "pcdb0001r.png", np.zeros((4, 4, 3), np.uint8))
    reader = reader_class("cornell-pcd")(tmp_path / "src")
    assert reader.items() == ["01/pcd0100"]  # background images are not samples
    sample = reader.read("01/pcd0100")
    assert sample.stem == "pcd0100" and sample.depth.shape == (height, width)
    assert sample.depth.min() > 0.7
    assert reader_class("cornell")(tmp_path / "src").read("01/pcd0100").depth is None
    writer = CornellWriter(tmp_path / "out", ["_background_"])
    writer.prepare()
    writer.write(sample)
    assert np.array_equal(read_depth(tmp_path / "out" / "pcd0100d.tiff"), sample.depth)


def test_inpaint_leaves_complete_maps_alone():
    depth = np.full((5, 5), 0.5, np.float32)
    assert np.array_equal(inpaint_depth(depth), depth)
    depth[2, 2] = np.nan
    assert inpaint_depth(depth)[2, 2] == pytest.approx(0.5, abs=1e-3)


def test_bad_point_clouds(tmp_path):
    cloud = tmp_path / "c.txt"
    cloud.write_text("FIELDS x y z\nDATA ascii\n1 2 3\n", encoding="utf-8")
    with pytest.raises(DataError, match="index"):
        depth_from_point_cloud(cloud, (4, 4))
    cloud.write_text("FIELDS x y z index\nDATA binary\n", encoding="utf-8")
    with pytest.raises(DataError, match="ASCII"):
        depth_from_point_cloud(cloud, (4, 4))
    cloud.write_text("FIELDS x y z index\nDATA ascii\n1 2 3 0.5\n", encoding="utf-8")
    with pytest.raises(DataError, match="integers"):
        depth_from_point_cloud(cloud, (4, 4))
