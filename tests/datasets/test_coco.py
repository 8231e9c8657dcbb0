import contextlib
import io
import json

import numpy as np
import pytest
from PIL import Image
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval

from semgrasp.core.errors import DataError
from semgrasp.datasets.coco import COCOReader, COCOWriter
from semgrasp.datasets.convert import convert
from semgrasp.datasets.sample import Instance, Sample

# pycocotools' decoder (annToMask) trips a numpy 2 DeprecationWarning inside its C code.
pytestmark = pytest.mark.filterwarnings("ignore:__array__ implementation:DeprecationWarning")


@pytest.fixture
def instance_coco(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    out = tmp_path / "coco"
    convert(
        root / "data_annotated",
        out,
        from_format="labelme",
        to_format="coco",
        labels=root / "labels.txt",
    )
    return out


def quiet_coco(path):
    with contextlib.redirect_stdout(io.StringIO()):
        return COCO(str(path))


def self_evaluation(path) -> float:
    with contextlib.redirect_stdout(io.StringIO()):
        gt = COCO(str(path))
        results = [{**a, "score": 1.0} for a in gt.dataset["annotations"]]
        evaluation = COCOeval(gt, gt.loadRes(results), "segm")
        evaluation.evaluate()
        evaluation.accumulate()
        evaluation.summarize()
    return float(evaluation.stats[0])


def by_file_name(document):
    files = {image["id"]: image["file_name"] for image in document["images"]}
    names = {c["id"]: c["name"] for c in document["categories"]}
    out = {}
    for a in document["annotations"]:
        out.setdefault(files[a["image_id"]], []).append((names[a["category_id"]], a["area"]))
    return out


def test_output_loads_and_scores_ap_1_against_itself(instance_coco):
    coco = quiet_coco(instance_coco / "annotations.json")
    assert len(coco.getImgIds()) == 3 and len(coco.getAnnIds()) == 12
    assert "_background_" not in [c["name"] for c in coco.loadCats(coco.getCatIds())]
    assert self_evaluation(instance_coco / "annotations.json") == 1.0
    for image in coco.loadImgs(coco.getImgIds()):
        assert (instance_coco / image["file_name"]).is_file()


def test_categories_and_areas_agree_with_the_labelme_app(instance_coco, labelme_fixtures):
    ours = by_file_name(json.loads((instance_coco / "annotations.json").read_text()))
    expected_path = labelme_fixtures / "instance" / "expected_coco" / "annotations.json"
    expected = by_file_name(json.loads(expected_path.read_text()))
    assert set(ours) == set(expected)  # the app's image order differs: compare by file_name
    for name, annotations in expected.items():
        assert [c for c, _ in ours[name]] == [c for c, _ in annotations]
        for (_, a), (_, b) in zip(ours[name], annotations, strict=True):
            assert abs(a - b) <= 0.01 * b


def test_area_and_bbox_come_from_the_mask(instance_coco):
    coco = quiet_coco(instance_coco / "annotations.json")
    for annotation in coco.loadAnns(coco.getAnnIds()):
        mask = coco.annToMask(annotation).astype(bool)
        assert annotation["area"] == mask.sum()
        rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
        assert annotation["bbox"] == [
            cols[0],
            rows[0],
            cols[-1] - cols[0] + 1,
            rows[-1] - rows[0] + 1,
        ]


def test_polygon_segmentation_also_loads(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    out = tmp_path / "poly"
    convert(
        root / "data_annotated",
        out,
        from_format="labelme",
        to_format="coco",
        labels=root / "labels.txt",
        write_options={"segmentation": "polygon"},
    )
    document = json.loads((out / "annotations.json").read_text())
    assert all(isinstance(a["segmentation"], list) for a in document["annotations"])
    assert self_evaluation(out / "annotations.json") == 1.0


def test_voc_to_coco_to_voc_is_lossless_for_class_maps(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    voc = tmp_path / "voc"
    convert(
        root / "data_annotated",
        voc,
        from_format="labelme",
        to_format="voc",
        labels=root / "labels.txt",
    )
    convert(voc, tmp_path / "coco", from_format="voc", to_format="coco")
    convert(tmp_path / "coco", tmp_path / "back", from_format="coco", to_format="voc")
    for path in sorted((voc / "SegmentationClass").glob("*.png")):
        before = np.asarray(Image.open(path))
        after = np.asarray(Image.open(tmp_path / "back" / "SegmentationClass" / path.name))
        assert np.array_equal(before, after), path.name
        assert (before == 255).any() or path.stem == "2011_000025"
    assert (voc / "class_names.txt").read_text() == (tmp_path / "back/class_names.txt").read_text()


def _grasp_sample() -> Sample:
    mask = np.zeros((20, 30), bool)
    mask[2:12, 3:15] = True
    semantic = np.where(mask, 1, 0).astype(np.uint8)
    semantic[15:, 25:] = 255
    return Sample(
        stem="g",
        image=np.full((20, 30, 3), 100, np.uint8),
        semantic=semantic,
        instances=[Instance(mask=mask, class_id=1, grasps=np.array([[8.0, 7, 0.4, 9, 3]]))],
        grasps=np.array([[20.0, 5, -1.2, 6, 2]]),
        negative_grasps=np.array([[25.0, 15, 0.0, 4, 2]]),
        class_names=["_background_", "mug"],
    )


def test_grasps_and_void_round_trip_through_the_extra_keys(tmp_path):
    sample = _grasp_sample()
    writer = COCOWriter(tmp_path / "c", sample.class_names)
    writer.prepare()
    writer.finish([("g", writer.write(sample))])
    document = json.loads((tmp_path / "c" / "annotations.json").read_text())
    assert document["annotations"][0]["grasps"] == [[8.0, 7.0, 0.4, 9.0, 3.0]]
    assert document["images"][0]["grasps"] == [[20.0, 5.0, -1.2, 6.0, 2.0]]
    back = COCOReader(tmp_path / "c").read(COCOReader(tmp_path / "c").items()[0])
    assert np.array_equal(back.semantic, sample.semantic)
    np.testing.assert_array_equal(back.instances[0].grasps, sample.instances[0].grasps)
    np.testing.assert_array_equal(back.grasps, sample.grasps)
    np.testing.assert_array_equal(back.negative_grasps, sample.negative_grasps)


def _coco_file(tmp_path, annotation, image_extra=None, file_name="a.jpg"):
    Image.new("RGB", (30, 20)).save(tmp_path / "a.jpg")
    document = {
        "images": [
            {"id": 7, "file_name": file_name, "height": 20, "width": 30, **(image_extra or {})}
        ],
        "annotations": [{"id": 1, "image_id": 7, "category_id": 3, "iscrowd": 0, **annotation}],
        "categories": [{"id": 3, "name": "mug"}],
    }
    path = tmp_path / "instances.json"
    path.write_text(json.dumps(document))
    return path


def test_reader_accepts_polygons_and_maps_categories_to_classes(tmp_path):
    path = _coco_file(tmp_path, {"segmentation": [[2, 2, 12, 2, 12, 10, 2, 10]]})
    reader = COCOReader(path)
    assert reader.class_names() == ["_background_", "mug"] and reader.items() == ["7"]
    sample = reader.read("7")
    assert sample.stem == "a" and sample.instances[0].class_id == 1
    assert sample.semantic[5, 5] == 1 and sample.semantic[15, 20] == 0


def test_crowd_annotations_become_void(tmp_path):
    path = _coco_file(tmp_path, {"segmentation": [[2, 2, 12, 2, 12, 10, 2, 10]], "iscrowd": 1})
    sample = COCOReader(path).read("7")
    assert sample.instances == [] and sample.semantic[5, 5] == 255


@pytest.mark.parametrize(
    ("annotation", "message"),
    [
        ({"segmentation": [[1, 1, 5, 5]]}, "at least 3 points"),
        ({"segmentation": {"size": [5, 5], "counts": "x"}}, "does not match the image"),
        ({"segmentation": [[2, 2, 12, 2, 12, 10]], "category_id": 9}, "is not a category"),
        ({"segmentation": [[2, 2, 12, 2, 12, 10]], "grasps": [[1, 2, 3]]}, "grasps must be"),
    ],
)
def test_reader_errors_name_the_field(tmp_path, annotation, message):
    path = _coco_file(tmp_path, annotation)
    with pytest.raises(DataError, match=message) as info:
        COCOReader(path).read("7")
    assert info.value.file == str(path) and info.value.field.startswith("annotations[0]")


def test_file_name_escaping_the_root_is_refused(tmp_path):
    path = _coco_file(tmp_path, {"segmentation": [[2, 2, 12, 2, 12, 10]]}, file_name="../a.jpg")
    with pytest.raises(DataError, match="escapes the dataset root"):
        COCOReader(path).read("7")


def test_malformed_coco_file(tmp_path):
    path = tmp_path / "x.json"
    path.write_text('{"images": []')
    with pytest.raises(DataError, match="malformed JSON"):
        COCOReader(path).items()


def test_the_labelme_apps_coco_file_maps_to_the_same_classes(labelme_fixtures):
    root = labelme_fixtures / "instance"
    path = root / "expected_coco" / "annotations.json"
    plain, named = COCOReader(path), COCOReader(path, labels=root / "labels.txt")
    assert plain.class_names() == named.class_names()  # _background_ (id 0) skipped
    assert plain.class_names()[15] == "person"
    assert plain.stem(plain.items()[0]) == "2011_000003"
    with pytest.raises(DataError, match="image file not found"):  # images are not in fixtures
        plain.read(plain.items()[0])
