import base64
import io
import json
import math

import numpy as np
import pytest
from PIL import Image

from semgrasp.core.errors import DataError
from semgrasp.datasets.convert import convert
from semgrasp.datasets.labelme import (
    LabelMeReader,
    LabelMeWriter,
    decode_mask_patch,
    encode_mask_patch,
    rasterise_region,
    rasterise_shape,
)
from semgrasp.datasets.sample import IGNORE_INDEX, Instance, Sample
from semgrasp.grasps.geometry import to_corners
from tests.helpers.labelme_folder import jpeg_bytes

SQUARE = [[10, 10], [30, 10], [30, 30], [10, 30]]


def png(path):
    return np.asarray(Image.open(path))


# -- golden tests against the labelme app's own outputs ------------------------------------


@pytest.mark.parametrize("example", ["semantic", "instance"])
def test_class_maps_match_the_labelme_app(labelme_fixtures, example):
    root = labelme_fixtures / example
    reader = LabelMeReader(root / "data_annotated", labels=root / "labels.txt")
    assert [reader.stem(i) for i in reader.items()] == ["2011_000003", "2011_000006", "2011_000025"]
    for item in reader.items():
        sample = reader.read(item)
        expected = png(root / "expected_voc" / "SegmentationClass" / f"{sample.stem}.png")
        # fixtures/README.md: the app itself differs by 1 pixel on 2011_000006.
        assert np.count_nonzero(sample.semantic != expected) <= 2, sample.stem
        if example == "instance":
            objects = png(root / "expected_voc" / "SegmentationObject" / f"{sample.stem}.png")
            assert np.count_nonzero(sample.painted_instance_map() != objects) <= 2, sample.stem


def test_tutorial_with_embedded_image_data_matches_label_png(labelme_fixtures):
    root = labelme_fixtures / "tutorial"
    reader = LabelMeReader(root)
    names = (root / "expected" / "label_names.txt").read_text().split()
    assert reader.class_names() == names  # collected labels, sorted, as the example's order
    sample = reader.read(reader.items()[0])
    # The embedded JPEG is kept as its bytes (its header read for the size), decoded on demand.
    assert sample.image is None and sample.size == (907, 1210)
    assert sample.load_image().shape == (907, 1210, 3)
    expected = png(root / "expected" / "label.png")
    # fixtures/README.md: label.png was made by an older labelme; the current rasterisation
    # differs from it by 8 of its 1.1 M pixels. Allow exactly that, never more.
    assert np.count_nonzero(sample.semantic != expected) <= 8


def test_primitives_every_shape_type(labelme_fixtures):
    reader = LabelMeReader(labelme_fixtures / "primitives")
    sample = reader.read(reader.items()[0])
    by_label = {reader.class_names()[i.class_id]: i for i in sample.instances}
    assert set(by_label) == {
        "rectangle",
        "circle",
        "polygon",
        "line",
        "point",
        "line_strip",
        "octagon",
    }
    rectangles = [i for i in sample.instances if reader.class_names()[i.class_id] == "rectangle"]
    # (32,35)-(132,135) inclusive of both corners: 101 x 101 pixels.
    assert rectangles[0].mask.sum() == 101 * 101
    assert rectangles[0].mask_bbox() == (32.0, 35.0, 101.0, 101.0)
    # circle: radius |p1 - p0| = hypot(30, 41) around (195, 84)
    radius = math.hypot(30, 41)
    assert abs(by_label["circle"].mask.sum() - math.pi * radius**2) / (math.pi * radius**2) < 0.03
    # point: a disc of radius 5 (97 pixels as Pillow draws it)
    assert by_label["point"].mask.sum() == 97
    assert by_label["point"].mask[174, 345]
    # mask shape: the patch pasted at the rounded first corner (417, 305)
    octagon = by_label["octagon"].mask
    x, y, w, h = by_label["octagon"].mask_bbox()
    assert x >= 417 and y >= 305 and x + w <= 417 + 100 and y + h <= 305 + 100
    assert octagon.sum() > 0.7 * 100 * 100
    # line: 10 px wide
    line = by_label["line"].mask
    length = math.hypot(188 - 160, 178 - 224)
    assert 8 * length < line.sum() < 12 * (length + 10)


# -- shapes, labels, instances ------------------------------------------------------------


def test_rasterise_rectangle_corners_in_any_order():
    a = rasterise_shape("rectangle", np.array([[5, 6], [9, 8]], float), (20, 20))
    b = rasterise_shape("rectangle", np.array([[9, 8], [5, 6]], float), (20, 20))
    assert np.array_equal(a, b) and a.sum() == 5 * 3


def test_paint_order_later_shapes_overwrite(labelme_folder):
    labelme_folder.add(
        "a",
        [
            labelme_folder.shape("cat", [[0, 0], [40, 0], [40, 40], [0, 40]]),
            labelme_folder.shape("dog", SQUARE),
        ],
    )
    reader = LabelMeReader(labelme_folder.root, labels=labelme_folder.labels("cat", "dog"))
    sample = reader.read("a.json")
    assert sample.semantic[20, 20] == 2 and sample.semantic[35, 35] == 1
    # instance masks stay whole (COCO), the instance map shows the visible one
    assert sample.instances[0].mask[20, 20]
    assert sample.painted_instance_map()[20, 20] == 2


def test_group_id_joins_shapes_into_one_instance(labelme_folder):
    labelme_folder.add(
        "a",
        [
            labelme_folder.shape("cat", [[0, 0], [8, 0], [8, 8]], group_id=1),
            labelme_folder.shape("cat", [[30, 30], [40, 30], [40, 40]], group_id=1),
            labelme_folder.shape("cat", [[50, 0], [60, 0], [60, 8]]),
            labelme_folder.shape("cat", [[50, 30], [60, 30], [60, 40]]),
        ],
    )
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert len(sample.instances) == 3
    assert sample.instances[0].mask[1, 6] and sample.instances[0].mask[35, 38]


def test_ignore_and_background_labels(labelme_folder):
    labelme_folder.add(
        "a",
        [
            labelme_folder.shape("cat", [[0, 0], [40, 0], [40, 40], [0, 40]]),
            labelme_folder.shape("__ignore__", SQUARE),
            labelme_folder.shape("_background_", [[0, 0], [5, 0], [5, 5], [0, 5]]),
        ],
    )
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert sample.semantic[20, 20] == IGNORE_INDEX and sample.semantic[2, 2] == 0
    assert sample.semantic[35, 35] == 1
    assert sample.class_names == ["_background_", "cat"]
    assert sample.painted_instance_map()[20, 20] == 0


def test_labels_collected_from_the_data_are_sorted(labelme_folder):
    labelme_folder.add(
        "a", [labelme_folder.shape("zebra", SQUARE), labelme_folder.shape("apple", SQUARE)]
    )
    labelme_folder.add("b", [labelme_folder.shape("mango", SQUARE)])
    reader = LabelMeReader(labelme_folder.root)
    assert reader.class_names() == ["_background_", "apple", "mango", "zebra"]


def test_the_folders_labels_txt_sets_the_class_ids(labelme_folder, tmp_path):
    labelme_folder.add(
        "a", [labelme_folder.shape("zebra", SQUARE), labelme_folder.shape("apple", SQUARE)]
    )
    (labelme_folder.root / "labels.txt").write_text(
        "__ignore__\n_background_\nzebra\napple\nunused\n"
    )
    reader = LabelMeReader(labelme_folder.root)
    assert reader.labels == labelme_folder.root / "labels.txt"
    assert reader.class_names() == ["_background_", "zebra", "apple", "unused"]
    assert reader.read("a.json").semantic[20, 20] == 2  # apple, painted last
    # --labels still wins over the folder's file
    other = tmp_path / "other.txt"
    other.write_text("apple\nzebra\n")
    assert LabelMeReader(labelme_folder.root, labels=other).class_names()[1:] == ["apple", "zebra"]


def test_a_label_missing_from_the_folders_labels_txt_names_that_file(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("mango", SQUARE)])
    (labelme_folder.root / "labels.txt").write_text("apple\n")
    with pytest.raises(DataError, match=r"label 'mango' is not in the labels file .*labels.txt"):
        LabelMeReader(labelme_folder.root).read("a.json")


def test_windows_separators_and_non_ascii_names(labelme_folder):
    sub = labelme_folder.root / "images"
    sub.mkdir()
    (sub / "café_图像.jpg").write_bytes(labelme_folder.jpeg())
    document = {
        "shapes": [labelme_folder.shape("cat", SQUARE)],
        "imagePath": "images\\café_图像.jpg",
        "imageData": None,
        "imageHeight": 48,
        "imageWidth": 64,
    }
    (labelme_folder.root / "标注.json").write_text(json.dumps(document), encoding="utf-8")
    reader = LabelMeReader(labelme_folder.root)
    sample = reader.read("标注.json")
    assert sample.stem == "标注" and sample.image_file.name == "café_图像.jpg"


def test_exif_orientation_is_applied_before_drawing(labelme_folder):
    # A 64x48 JPEG tagged "rotate 90° clockwise" (6) is displayed 48 wide and 64 high.
    labelme_folder.add(
        "a",
        [labelme_folder.shape("cat", [[0, 50], [47, 50], [47, 63], [0, 63]])],
        width=48,
        height=64,
        image=labelme_folder.jpeg(64, 48, orientation=6),
    )
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert sample.size == (64, 48)
    assert sample.semantic[60, 10] == 1
    assert sample.load_image().shape == (64, 48, 3)


def test_size_stored_before_exif_rotation_is_refused_with_a_hint(labelme_folder):
    labelme_folder.add(
        "a", [], width=64, height=48, image=labelme_folder.jpeg(64, 48, orientation=6)
    )
    with pytest.raises(DataError, match="EXIF"):
        LabelMeReader(labelme_folder.root).read("a.json")


# -- bad input ------------------------------------------------------------------------------


def test_malformed_json(labelme_folder):
    (labelme_folder.root / "bad.json").write_text('{"shapes": [', encoding="utf-8")
    with pytest.raises(DataError) as info:
        LabelMeReader(labelme_folder.root).read("bad.json")
    assert info.value.file.endswith("bad.json") and "malformed JSON" in info.value.reason


def test_missing_image(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    (labelme_folder.root / "a.jpg").unlink()
    with pytest.raises(DataError) as info:
        LabelMeReader(labelme_folder.root).read("a.json")
    assert info.value.field == "imagePath" and "not found" in info.value.reason


@pytest.mark.parametrize("payload", ["not base64!!", base64.b64encode(b"garbage").decode()])
def test_corrupt_image_data(labelme_folder, payload):
    path = labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)], embed=True)
    document = json.loads(path.read_text())
    document["imageData"] = payload
    path.write_text(json.dumps(document))
    with pytest.raises(DataError) as info:
        LabelMeReader(labelme_folder.root).read("a.json")
    assert info.value.field == "imageData"


def test_a_truncated_embedded_jpeg_is_named_when_its_pixels_are_needed(labelme_folder, tmp_path):
    data = jpeg_bytes(64, 48)
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)], image=data[:-300], embed=True)
    labelme_folder.add("b", [labelme_folder.shape("cat", SQUARE)], image=data, embed=True)
    sample = LabelMeReader(labelme_folder.root).read("a.json")  # the header is sound
    with pytest.raises(DataError) as info:
        sample.load_image()
    assert info.value.field == "imageData" and "corrupt" in info.value.reason
    summary = convert(labelme_folder.root, tmp_path / "voc", from_format="labelme", to_format="voc")
    assert summary.converted == 1 and [s.item for s in summary.skipped] == ["a.json"]
    assert "imageData" in summary.skipped[0].reason
    # the sound one is copied byte for byte: no second JPEG generation
    assert (tmp_path / "voc" / "JPEGImages" / "b.jpg").read_bytes() == data


def test_regions_are_the_tight_box_of_the_drawn_pixels(labelme_fixtures):
    path = labelme_fixtures / "primitives" / "primitives.json"
    data = json.loads(path.read_text())
    size = (data["imageHeight"], data["imageWidth"])
    kinds = set()
    for shape in data["shapes"]:
        kind, points = shape["shape_type"], np.asarray(shape["points"], dtype=float)
        patch = decode_mask_patch(shape["mask"], path, "mask") if kind == "mask" else None
        window, region = rasterise_region(kind, points, size, patch)
        full = rasterise_shape(kind, points, size, patch)
        kinds.add(kind)
        rows, cols = np.flatnonzero(full.any(axis=1)), np.flatnonzero(full.any(axis=0))
        assert window == (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
        assert np.array_equal(full[window], region) and full.sum() == region.sum()
    assert {"polygon", "rectangle", "circle", "line", "linestrip", "point"} <= kinds
    outside = np.array([[-40.0, -40.0], [-20.0, -40.0], [-30.0, -20.0]])
    window, region = rasterise_region("polygon", outside, size)
    assert region.size == 0 and rasterise_shape("polygon", outside, size).sum() == 0


def test_size_mismatch(labelme_folder):
    path = labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    document = json.loads(path.read_text())
    document["imageWidth"] = 100
    path.write_text(json.dumps(document))
    with pytest.raises(DataError) as info:
        LabelMeReader(labelme_folder.root).read("a.json")
    assert info.value.field == "imageWidth" and "does not match" in info.value.reason


def test_unknown_label(labelme_folder):
    labelme_folder.add(
        "a", [labelme_folder.shape("cat", SQUARE), labelme_folder.shape("unicorn", SQUARE)]
    )
    reader = LabelMeReader(labelme_folder.root, labels=labelme_folder.labels("cat"))
    with pytest.raises(DataError) as info:
        reader.read("a.json")
    assert info.value.field == "shapes[1].label" and "'unicorn'" in info.value.reason


def test_polygon_with_fewer_than_three_points(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", [[1, 1], [5, 5]])])
    with pytest.raises(DataError, match="at least 3 points, got 2"):
        LabelMeReader(labelme_folder.root).read("a.json")


def test_points_outside_are_clipped_with_a_warning(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", [[-20, -20], [30, 0], [30, 30], [0, 30]])])
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert [w.code for w in sample.warnings] == ["clipped"]
    assert sample.warnings[0].field == "shapes[0].points"
    assert sample.semantic[0, 0] == 1 and sample.semantic.shape == (48, 64)


def test_bad_mask_patch(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", [[2, 2], [10, 10]], "mask", mask="AAAA")])
    with pytest.raises(DataError) as info:
        LabelMeReader(labelme_folder.root).read("a.json")
    assert info.value.field == "shapes[0].mask" and "does not decode" in info.value.reason


def test_mask_patch_is_pasted_and_clipped(labelme_folder):
    patch = np.ones((10, 10), dtype=bool)
    labelme_folder.add(
        "a",
        [
            labelme_folder.shape(
                "cat", [[58.4, 40.2], [67, 49]], "mask", mask=encode_mask_patch(patch)
            )
        ],
    )
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert sample.instances[0].mask.sum() == 6 * 8  # columns 58..63, rows 40..47


def test_image_path_escaping_the_root(labelme_folder, tmp_path):
    (tmp_path / "outside.jpg").write_bytes(labelme_folder.jpeg())
    path = labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    document = json.loads(path.read_text())
    document["imagePath"] = "../outside.jpg"
    path.write_text(json.dumps(document))
    with pytest.raises(DataError, match="escapes the dataset root") as info:
        LabelMeReader(labelme_folder.root).read("a.json")
    assert "--allow-outside-root" in info.value.reason
    sample = LabelMeReader(labelme_folder.root, allow_outside_root=True).read("a.json")
    assert sample.image_file.name == "outside.jpg"


def test_image_over_the_pixel_limit(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", SQUARE)])
    with pytest.raises(DataError, match="exceeds the limit"):
        LabelMeReader(labelme_folder.root, max_pixels=1000).read("a.json")


def test_points_shapes_are_refused(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", [[1, 1], [5, 5], [9, 1]], "points")])
    with pytest.raises(DataError, match="cannot be rasterised"):
        LabelMeReader(labelme_folder.root).read("a.json")


def test_self_intersecting_polygon_warns(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("cat", [[0, 0], [30, 30], [30, 0], [0, 30]])])
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert [w.code for w in sample.warnings] == ["self_intersecting"]


# -- grasps -------------------------------------------------------------------------------


def test_oriented_rectangles_become_grasps_of_the_instance_they_overlap(labelme_folder):
    grasp = np.array([[20.0, 20.0, 0.3, 16.0, 6.0]])
    corners = to_corners(grasp)[0].tolist()
    labelme_folder.add(
        "a",
        [
            labelme_folder.shape("cat", [[0, 0], [8, 0], [8, 8], [0, 8]]),
            labelme_folder.shape("mug", SQUARE),
            labelme_folder.shape("grasp", corners, "oriented_rectangle"),
            labelme_folder.shape(
                "grasp", to_corners([[55, 40, 0, 6, 3]])[0].tolist(), "oriented_rectangle"
            ),
        ],
    )
    sample = LabelMeReader(labelme_folder.root).read("a.json")
    assert sample.class_names == ["_background_", "cat", "mug"]  # grasp labels are no class
    assert sample.instances[0].grasps.shape == (0, 5)
    np.testing.assert_allclose(sample.instances[1].grasps, grasp, atol=1e-9)
    np.testing.assert_allclose(sample.grasps, [[55, 40, 0, 6, 3]], atol=1e-9)


def test_four_point_polygons_with_a_grasp_label_and_negatives(labelme_folder):
    labelme_folder.add(
        "a",
        [
            labelme_folder.shape("mug", SQUARE, group_id=3),
            labelme_folder.shape(
                "handle", to_corners([[12, 12, 0.5, 8, 4]])[0].tolist(), group_id=3
            ),
            labelme_folder.shape("bad", to_corners([[40, 40, -1.0, 8, 4]])[0].tolist()),
        ],
    )
    reader = LabelMeReader(
        labelme_folder.root, grasp_labels="handle", negative_grasp_labels=("bad",)
    )
    sample = reader.read("a.json")
    assert reader.class_names() == ["_background_", "mug"]
    np.testing.assert_allclose(sample.instances[0].grasps, [[12, 12, 0.5, 8, 4]], atol=1e-9)
    np.testing.assert_allclose(sample.negative_grasps, [[40, 40, -1.0, 8, 4]], atol=1e-9)


def test_a_grasp_label_on_a_circle_is_refused(labelme_folder):
    labelme_folder.add("a", [labelme_folder.shape("grasp", [[5, 5], [9, 9]], "circle")])
    with pytest.raises(DataError, match="oriented_rectangle or a 4-point polygon"):
        LabelMeReader(labelme_folder.root, grasp_labels="grasp").read("a.json")


# -- the writer -------------------------------------------------------------------------


def _sample_with_hole(jpeg) -> Sample:
    mask = np.zeros((48, 64), dtype=bool)
    mask[5:30, 5:40] = True
    mask[12:20, 15:25] = False  # a hole: written as a mask shape
    blob = np.zeros((48, 64), dtype=bool)
    blob[30:45, 42:60] = True
    blob[44, 42] = False
    semantic = np.zeros((48, 64), dtype=np.uint8)
    semantic[mask] = 1
    semantic[blob] = 2
    semantic[0:3, 0:3] = IGNORE_INDEX
    image = np.asarray(Image.open(io.BytesIO(jpeg())))
    return Sample(
        stem="s",
        image=image,
        semantic=semantic,
        instances=[
            Instance(mask=mask, class_id=1, grasps=np.array([[20.0, 8.0, 0.2, 10.0, 4.0]])),
            Instance(mask=blob, class_id=2),
        ],
        grasps=np.array([[50.0, 10.0, -0.7, 12.0, 5.0]]),
        negative_grasps=np.array([[10.0, 40.0, 1.0, 9.0, 3.0]]),
        class_names=["_background_", "ring", "box"],
    )


def test_writer_round_trip_is_exact_for_masks_and_grasps(tmp_path, labelme_folder):
    sample = _sample_with_hole(labelme_folder.jpeg)
    writer = LabelMeWriter(tmp_path / "out", sample.class_names)
    writer.prepare()
    part = writer.write(sample)
    writer.finish([("s", part)])
    document = json.loads((tmp_path / "out" / "s.json").read_text())
    types = [(s["label"], s["shape_type"]) for s in document["shapes"]]
    assert ("ring", "mask") in types and ("box", "polygon") in types
    assert ("__ignore__", "polygon") in types
    assert ("grasp", "oriented_rectangle") in types
    assert ("grasp_negative", "oriented_rectangle") in types
    reader = LabelMeReader(
        tmp_path / "out",
        labels=tmp_path / "out" / "labels.txt",
        negative_grasp_labels="grasp_negative",
    )
    back = reader.read("s.json")
    assert np.array_equal(back.semantic, sample.semantic)
    for a, b in zip(back.instances, sample.instances, strict=True):
        assert np.array_equal(a.mask, b.mask) and a.class_id == b.class_id
    np.testing.assert_allclose(back.instances[0].grasps, sample.instances[0].grasps, atol=1e-9)
    np.testing.assert_allclose(back.grasps, sample.grasps, atol=1e-9)
    np.testing.assert_allclose(back.negative_grasps, sample.negative_grasps, atol=1e-9)


def test_writer_round_trip_of_the_real_instance_example(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    reader = LabelMeReader(root / "data_annotated", labels=root / "labels.txt")
    writer = LabelMeWriter(tmp_path / "out", reader.class_names())
    writer.prepare()
    for item in reader.items():
        original = reader.read(item)
        writer.write(original)
        back = LabelMeReader(tmp_path / "out", labels=root / "labels.txt").read(item)
        assert np.array_equal(back.semantic, original.semantic)
        assert len(back.instances) == len(original.instances)
        for a, b in zip(back.instances, original.instances, strict=True):
            assert np.array_equal(a.mask, b.mask)


def test_voc_to_labelme_reproduces_class_maps_and_checks_clean(labelme_fixtures, tmp_path):
    from semgrasp.datasets.check import check_dataset
    from semgrasp.datasets.convert import convert
    from semgrasp.datasets.voc import VOCReader

    root = labelme_fixtures / "instance"
    voc, out = tmp_path / "voc", tmp_path / "labelme"
    convert(
        root / "data_annotated",
        voc,
        from_format="labelme",
        to_format="voc",
        labels=root / "labels.txt",
    )
    convert(voc, out, from_format="voc", to_format="labelme")
    report = check_dataset(out, labels=out / "labels.txt")
    assert report.findings == []  # polygons we write are valid, masks exact
    reader = LabelMeReader(out, labels=out / "labels.txt")
    for stem in VOCReader(voc).items():
        assert np.array_equal(
            reader.read(f"{stem}.json").semantic, VOCReader(voc).read(stem).semantic
        )
