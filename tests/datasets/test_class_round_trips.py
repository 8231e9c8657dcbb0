"""A dataset's class list travels with it: ids and names survive every round trip between the
formats that carry classes (VOC, COCO, LabelMe), unused classes included, in their own order."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from semgrasp.datasets.coco import COCOReader
from semgrasp.datasets.convert import convert
from semgrasp.datasets.labelme import LabelMeReader
from semgrasp.datasets.shapes import make_shapes
from semgrasp.datasets.voc import VOCReader, VOCWriter

# Not alphabetical, with classes no image uses: what a sorted or collected list would change.
CLASSES = ["_background_", "zebra", "square", "apple", "disc", "unused"]
SHAPE_IDS = np.array([0, 4, 2], np.uint8)  # make_shapes' disc (1) and square (2) in CLASSES
READERS = {"voc": VOCReader, "coco": COCOReader, "labelme": LabelMeReader}


def _write_voc(folder: Path) -> Path:
    writer = VOCWriter(folder, CLASSES, val_fraction=0.25)
    writer.prepare()
    parts = []
    for sample in make_shapes(4, 48, seed=3):
        sample.semantic = SHAPE_IDS[sample.semantic]
        for instance in sample.instances:
            instance.class_id = int(SHAPE_IDS[instance.class_id])
        sample.class_names = list(CLASSES)
        parts.append((sample.stem, writer.write(sample)))
    writer.finish(parts)
    return folder


@pytest.fixture(scope="module")
def sources(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("classes")
    voc = _write_voc(root / "voc")
    made = {"voc": voc}
    for name in ("coco", "labelme"):
        convert(voc, root / name, from_format="voc", to_format=name)
        made[name] = root / name
    return made


def _classes_and_labels(path: Path, fmt: str) -> tuple[list[str], dict[str, list]]:
    """The class names and, per image, its instances as (class name, pixel count), sorted."""
    reader = READERS[fmt](path)
    names = reader.class_names()
    objects = {}
    for item in reader.items():
        sample = reader.read(item)
        objects[sample.stem] = sorted(
            (names[i.class_id], int(i.mask.sum())) for i in sample.instances
        )
    return names, objects


def test_every_written_format_keeps_the_class_list(sources):
    for fmt, path in sources.items():
        assert READERS[fmt](path).class_names() == CLASSES, fmt


@pytest.mark.parametrize(
    "first, second", list(itertools.permutations(("voc", "coco", "labelme"), 2))
)
def test_a_round_trip_keeps_class_ids_and_names(sources, tmp_path, first, second):
    there, back = tmp_path / second, tmp_path / f"{first}-again"
    convert(sources[first], there, from_format=first, to_format=second)
    convert(there, back, from_format=second, to_format=first)
    assert _classes_and_labels(back, first) == _classes_and_labels(sources[first], first)
    assert READERS[first](back).class_names() == CLASSES


def test_coco_to_labelme_to_voc_to_coco_keeps_ids_and_names(sources, tmp_path):
    labelme, voc, coco = tmp_path / "labelme", tmp_path / "voc", tmp_path / "coco"
    convert(sources["coco"], labelme, from_format="coco", to_format="labelme")
    convert(labelme, voc, from_format="labelme", to_format="voc")
    convert(voc, coco, from_format="voc", to_format="coco")
    assert _classes_and_labels(coco, "coco") == _classes_and_labels(sources["coco"], "coco")
    voc_labels = {item: VOCReader(voc).read(item).semantic for item in VOCReader(voc).items()}
    for item in VOCReader(sources["voc"]).items():
        assert np.array_equal(voc_labels[item], VOCReader(sources["voc"]).read(item).semantic)


def test_a_matched_source_pickles_for_data_loader_workers():
    import pickle
    import warnings

    from semgrasp.core.class_match import ClassOrderNote, match_classes
    from semgrasp.datasets.class_matching import MatchedSource

    samples = make_shapes(2, 32, seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ClassOrderNote)
        match = match_classes(["_background_", "square", "disc"], samples[0].class_names,
                              expected_from="m", found_from="d")  # fmt: skip
    source = pickle.loads(pickle.dumps(MatchedSource(samples, match)))
    assert len(source) == 2 and source.class_names() == ["_background_", "square", "disc"]
    assert np.array_equal(source[0].semantic, match.ids(samples[0].semantic))
    assert (
        match.inverse().ids(match.ids(samples[0].semantic)).tolist() == samples[0].semantic.tolist()
    )
