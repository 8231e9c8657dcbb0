import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.sample import (
    BACKGROUND,
    IGNORE_INDEX,
    DataWarning,
    Instance,
    Sample,
    as_grasps,
    empty_grasps,
)


def box(shape, rows, cols):
    mask = np.zeros(shape, dtype=bool)
    mask[rows, cols] = True
    return mask


def test_as_grasps_coerces_and_refuses_bad_shapes():
    assert as_grasps(None).shape == (0, 5) and as_grasps([]).dtype == np.float64
    assert as_grasps([[1, 2, 3, 4, 5]]).shape == (1, 5)
    with pytest.raises(DataError, match="annotations\\[2\\].grasps.*got \\(1, 3\\)") as info:
        as_grasps([[1, 2, 3]], file="x.json", field_name="annotations[2].grasps")
    assert info.value.file == "x.json"
    assert empty_grasps().shape == (0, 5)


def test_size_comes_from_whatever_is_known():
    assert Sample("a", image=np.zeros((4, 6, 3), np.uint8)).size == (4, 6)
    assert Sample("a", image_size=(7, 8)).size == (7, 8)
    assert Sample("a", semantic=np.zeros((2, 3), np.uint8)).size == (2, 3)
    assert Sample("a", instances=[Instance(np.zeros((5, 9), bool), 1)]).size == (5, 9)
    with pytest.raises(DataError, match="no known image size"):
        _ = Sample("a", source="s.json").size


def test_mask_bbox_is_tight_in_whole_pixels():
    assert Instance(box((10, 10), slice(2, 5), slice(3, 9)), 1).mask_bbox() == (3, 2, 6, 3)
    assert Instance(np.zeros((3, 3), bool), 1).mask_bbox() is None


def test_numbering_keeps_given_ids_and_fills_the_rest():
    instances = [Instance(np.zeros((2, 2), bool), 1, instance_id=i) for i in (0, 2, 0, 0)]
    sample = Sample("a", instances=instances, class_names=[BACKGROUND, "x"])
    assert [i.instance_id for i in sample.numbered_instances()] == [1, 2, 3, 4]


def test_later_instances_paint_over_earlier_ones():
    a = Instance(box((4, 4), slice(0, 4), slice(0, 4)), 1)
    b = Instance(box((4, 4), slice(1, 3), slice(1, 3)), 2)
    sample = Sample("a", instances=[a, b], class_names=[BACKGROUND, "x", "y"])
    label = sample.semantic_from_instances()
    assert label[0, 0] == 1 and label[1, 1] == 2
    assert sample.painted_instance_map()[1, 1] == 2 and sample.painted_instance_map()[0, 0] == 1


def test_uncovered_pixels_counts_what_instances_cannot_reproduce():
    semantic = np.zeros((4, 4), np.uint8)
    semantic[0, 0] = 1
    semantic[3, 3] = IGNORE_INDEX
    sample = Sample("a", semantic=semantic, class_names=[BACKGROUND, "x"])
    assert sample.uncovered_pixels() == 1  # the class pixel; void is carried separately
    sample.instances = [Instance(box((4, 4), 0, 0), 1)]
    assert sample.uncovered_pixels() == 0


def test_all_grasps_joins_image_and_instance_grasps():
    sample = Sample(
        "a",
        image_size=(4, 4),
        grasps=np.array([[1.0, 1, 0, 2, 1]]),
        instances=[Instance(np.zeros((4, 4), bool), 1, grasps=np.array([[2.0, 2, 0, 2, 1]]))],
    )
    assert sample.all_grasps().tolist() == [[1, 1, 0, 2, 1], [2, 2, 0, 2, 1]]


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda s: setattr(s, "semantic", np.zeros((3, 3), np.uint8)), "semantic"),
        (lambda s: setattr(s, "semantic", np.zeros((4, 4), np.int32)), "semantic"),
        (lambda s: setattr(s, "class_names", ["cat"]), "class_names"),
        (lambda s: setattr(s, "class_names", [BACKGROUND, *map(str, range(255))]), "class_names"),
        (
            lambda s: s.instances.append(Instance(np.zeros((4, 4), bool), 5)),
            "instances[0].class_id",
        ),
        (lambda s: s.instances.append(Instance(np.zeros((2, 2), bool), 1)), "instances[0].mask"),
        (lambda s: setattr(s, "image", np.zeros((4, 4), np.uint8)), "image"),
        (lambda s: setattr(s, "instance_map", np.zeros((2, 4), np.uint16)), "instance_map"),
    ],
)
def test_validate_names_the_bad_field(change, field):
    sample = Sample("a", image_size=(4, 4), class_names=[BACKGROUND, "x"], source="f.json")
    sample.validate()
    change(sample)
    with pytest.raises(DataError) as info:
        sample.validate()
    assert info.value.field == field and info.value.file == "f.json"


def test_load_image_decodes_the_file_once(tmp_path):
    from PIL import Image

    Image.new("RGB", (5, 3), (10, 20, 30)).save(tmp_path / "x.png")
    sample = Sample("x", image_file=tmp_path / "x.png")
    image = sample.load_image()
    assert image.shape == (3, 5, 3) and image[0, 0].tolist() == [10, 20, 30]
    assert sample.load_image() is image
    with pytest.raises(DataError, match="no image"):
        Sample("y").load_image()


def test_data_warning_reads_like_a_data_error():
    warning = DataWarning("a.json", "shapes[1].points", "clipped to the image", "clipped")
    assert str(warning) == "a.json: shapes[1].points: clipped to the image"


def test_the_data_model_is_exported_from_the_package():
    import semgrasp.datasets as datasets

    assert datasets.Sample is Sample and datasets.Instance is Instance
