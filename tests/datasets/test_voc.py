import shutil

import numpy as np
import pytest
from PIL import Image

from semgrasp.core.errors import DataError
from semgrasp.datasets.convert import convert
from semgrasp.datasets.sample import IGNORE_INDEX, Instance, Sample
from semgrasp.datasets.splits import image_wise_split
from semgrasp.datasets.voc import VOCReader, VOCWriter, voc_colormap, write_palette_png


@pytest.fixture
def instance_voc(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "instance"
    out = tmp_path / "VOCdevkit" / "VOC2012"
    convert(
        root / "data_annotated",
        out,
        from_format="labelme",
        to_format="voc",
        labels=root / "labels.txt",
        write_options={"viz": True},
    )
    return out


def test_palette_is_the_voc_colormap():
    colours = voc_colormap()
    assert colours[0].tolist() == [0, 0, 0]
    assert colours[1].tolist() == [128, 0, 0]
    assert colours[15].tolist() == [192, 128, 128]  # person
    assert colours[255].tolist() == [224, 224, 192]  # void


def test_labelme_to_voc_matches_the_labelme_app(labelme_fixtures, instance_voc):
    expected = labelme_fixtures / "instance" / "expected_voc"
    for folder in ("SegmentationClass", "SegmentationObject"):
        for path in sorted((expected / folder).glob("*.png")):
            ours = Image.open(instance_voc / folder / path.name)
            assert ours.mode == "P"
            diff = np.count_nonzero(np.asarray(ours) != np.asarray(Image.open(path)))
            assert diff <= 2, (folder, path.name, diff)
    names = (instance_voc / "class_names.txt").read_text().splitlines()
    assert names[0] == "_background_" and names[15] == "person" and len(names) == 21
    assert sorted(p.name for p in (instance_voc / "SegmentationClassVisualization").iterdir()) == [
        "2011_000003.jpg",
        "2011_000006.jpg",
        "2011_000025.jpg",
    ]


def test_semantic_example_matches_the_labelme_app(labelme_fixtures, tmp_path):
    root = labelme_fixtures / "semantic"
    convert(
        root / "data_annotated",
        tmp_path / "v",
        from_format="labelme",
        to_format="voc",
        labels=root / "labels.txt",
    )
    for path in sorted((root / "expected_voc" / "SegmentationClass").glob("*.png")):
        ours = np.asarray(Image.open(tmp_path / "v" / "SegmentationClass" / path.name))
        assert np.count_nonzero(ours != np.asarray(Image.open(path))) <= 2
    assert (tmp_path / "v" / "class_names.txt").read_text() == (
        root / "expected_voc" / "class_names.txt"
    ).read_text().rstrip("\n") + "\n"


def test_torchvision_loads_the_output(instance_voc):
    torchvision = pytest.importorskip("torchvision")
    for split in ("train", "val", "trainval"):
        dataset = torchvision.datasets.VOCSegmentation(
            str(instance_voc.parents[1]), year="2012", image_set=split
        )
        stems = (instance_voc / "ImageSets" / "Segmentation" / f"{split}.txt").read_text().split()
        assert len(dataset) == len(stems)
    image, target = dataset[0]
    assert target.mode == "P" and image.size == target.size
    assert set(np.unique(np.asarray(target))) <= set(range(21)) | {255}


def test_image_sets_follow_the_seeded_image_wise_split(instance_voc, labelme_fixtures, tmp_path):
    stems = ["2011_000003", "2011_000006", "2011_000025"]
    train, val = image_wise_split(stems, 0.1, 0)
    folder = instance_voc / "ImageSets" / "Segmentation"
    assert folder.joinpath("train.txt").read_text().split() == train
    assert folder.joinpath("val.txt").read_text().split() == val
    assert folder.joinpath("trainval.txt").read_text().split() == stems
    root = labelme_fixtures / "instance"
    other = tmp_path / "seeded"
    convert(
        root / "data_annotated",
        other,
        from_format="labelme",
        to_format="voc",
        labels=root / "labels.txt",
        write_options={"val_fraction": 0.5, "seed": 7},
    )
    train, val = image_wise_split(stems, 0.5, 7)
    assert (other / "ImageSets/Segmentation/val.txt").read_text().split() == val


def test_reader_round_trip_and_instances_reproduce_the_class_map(instance_voc):
    reader = VOCReader(instance_voc)
    assert reader.items() == ["2011_000003", "2011_000006", "2011_000025"]
    assert reader.class_names()[15] == "person"
    for stem in reader.items():
        sample = reader.read(stem)
        assert sample.uncovered_pixels() == 0
        objects = np.asarray(Image.open(instance_voc / "SegmentationObject" / f"{stem}.png"))
        assert np.array_equal(sample.painted_instance_map(), objects)
    train = VOCReader(instance_voc, split="train").items()
    assert train == (instance_voc / "ImageSets/Segmentation/train.txt").read_text().split()


def test_reader_without_object_maps_makes_one_instance_per_class(instance_voc):
    shutil.rmtree(instance_voc / "SegmentationObject")
    sample = VOCReader(instance_voc).read("2011_000003")
    assert sorted(i.class_id for i in sample.instances) == [5, 15]
    assert sample.uncovered_pixels() == 0


def test_an_object_spanning_two_classes_becomes_two_instances(tmp_path):
    semantic = np.zeros((8, 8), np.uint8)
    semantic[:, :4], semantic[:, 4:] = 1, 2
    objects = np.ones((8, 8), np.uint8)
    root = tmp_path / "voc"
    (root / "JPEGImages").mkdir(parents=True)
    Image.new("RGB", (8, 8)).save(root / "JPEGImages" / "x.jpg")
    write_palette_png(root / "SegmentationClass" / "x.png", semantic)
    write_palette_png(root / "SegmentationObject" / "x.png", objects)
    (root / "class_names.txt").write_text("_background_\na\nb\n")
    sample = VOCReader(root).read("x")
    assert [(i.class_id, i.instance_id, int(i.mask.sum())) for i in sample.instances] == [
        (1, 1, 32),
        (2, 2, 32),
    ]


def test_reader_errors_name_the_file(instance_voc):
    (instance_voc / "class_names.txt").write_text("_background_\ncat\n")
    with pytest.raises(DataError, match="not classes of class_names.txt") as info:
        VOCReader(instance_voc).read("2011_000003")
    assert info.value.file.endswith("2011_000003.png")
    Image.new("RGB", (10, 10)).save(instance_voc / "JPEGImages" / "2011_000006.jpg")
    with pytest.raises(DataError, match="does not match the image"):
        VOCReader(instance_voc, labels=None).read("2011_000006")
    (instance_voc / "JPEGImages" / "2011_000025.jpg").unlink()
    with pytest.raises(DataError, match="image file not found"):
        VOCReader(instance_voc).read("2011_000025")


def test_split_file_naming_a_missing_stem_is_a_dataset_problem(instance_voc):
    path = instance_voc / "ImageSets" / "Segmentation" / "val.txt"
    path.write_text("2011_000003\nno_such_image\n")
    reader = VOCReader(instance_voc)
    problems = reader.dataset_problems(reader.items())
    assert len(problems) == 1 and "no_such_image" in problems[0].reason
    assert problems[0].file == str(path)


def test_more_than_254_classes_is_a_clear_error(tmp_path):
    names = ["_background_", *(f"c{i}" for i in range(255))]
    with pytest.raises(DataError, match="255 classes do not fit"):
        VOCWriter(tmp_path / "v", names)


def test_writer_drops_grasps_with_a_warning(tmp_path):
    mask = np.zeros((6, 6), bool)
    mask[1:4, 1:4] = True
    sample = Sample(
        stem="g",
        image=np.zeros((6, 6, 3), np.uint8),
        instances=[Instance(mask=mask, class_id=1, grasps=np.array([[2.0, 2, 0, 3, 1]]))],
        class_names=["_background_", "mug"],
    )
    writer = VOCWriter(tmp_path / "v", sample.class_names)
    writer.prepare()
    writer.write(sample)
    assert [w.code for w in sample.warnings] == ["lost"]
    label = np.asarray(Image.open(tmp_path / "v" / "SegmentationClass" / "g.png"))
    assert label[2, 2] == 1 and label[0, 0] == 0
    objects = np.asarray(Image.open(tmp_path / "v" / "SegmentationObject" / "g.png"))
    assert objects[2, 2] == 1


def test_void_pixels_are_255_in_class_maps_and_0_in_object_maps(instance_voc):
    label = np.asarray(Image.open(instance_voc / "SegmentationClass" / "2011_000003.png"))
    objects = np.asarray(Image.open(instance_voc / "SegmentationObject" / "2011_000003.png"))
    assert (label == IGNORE_INDEX).any()
    assert not objects[label == IGNORE_INDEX].any()


@pytest.mark.parametrize("to", ["voc", "coco"])
def test_primitives_and_tutorial_convert(labelme_fixtures, tmp_path, to):
    for example in ("primitives", "tutorial"):
        out = tmp_path / f"{example}_{to}"
        summary = convert(labelme_fixtures / example, out, from_format="labelme", to_format=to)
        assert summary.converted == 1 and summary.skipped == []
    if to == "voc":
        label = np.asarray(Image.open(tmp_path / "tutorial_voc/SegmentationClass/apc2016_obj3.png"))
        expected = np.asarray(Image.open(labelme_fixtures / "tutorial/expected/label.png"))
        assert np.count_nonzero(label != expected) <= 8  # see fixtures/README.md
        names = (tmp_path / "tutorial_voc/class_names.txt").read_text().split()
        assert names == (labelme_fixtures / "tutorial/expected/label_names.txt").read_text().split()
        image = Image.open(tmp_path / "tutorial_voc/JPEGImages/apc2016_obj3.jpg")
        assert image.size == (1210, 907)
