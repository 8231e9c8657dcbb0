import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.catalogue import (
    SIDES,
    grasp_candidates,
    load_catalogue,
)


def test_bundled_catalogue_has_enough_classes():
    catalogue = load_catalogue()
    assert len(catalogue.classes) >= 12
    assert len(set(catalogue.class_names)) == len(catalogue.class_names)
    shapes = {part.shape for spec in catalogue.classes for part in spec.parts}
    assert shapes == {"box", "cylinder", "sphere", "capsule"}


def test_samples_respect_their_distributions():
    catalogue = load_catalogue()
    rng = np.random.default_rng(0)
    for index, spec in enumerate(catalogue.classes):
        for _ in range(20):
            obj = catalogue.sample(index, rng)
            assert obj.class_id == index + 1 and obj.class_name == spec.name
            assert obj.mass > 0 and spec.friction[0] <= obj.friction <= spec.friction[1]
            assert all(0.0 <= c <= 1.0 for c in obj.colour)
            first = obj.parts[0]
            if first.shape == "box":
                for extent, key in zip(first.half_size, "xyz", strict=True):
                    low, high = spec.parts[0].size[key]
                    assert low / 2 - 1e-12 <= extent <= high / 2 + 1e-12


def test_attached_parts_touch_their_parent():
    catalogue = load_catalogue()
    rng = np.random.default_rng(1)
    for index, spec in enumerate(catalogue.classes):
        obj = catalogue.sample(index, rng)
        for part_spec, part in zip(spec.parts, obj.parts, strict=True):
            if part_spec.attach is None:
                continue
            parent = obj.parts[part_spec.attach[0]]
            axis, sign = SIDES[part_spec.attach[1]]
            gap = sign * (part.centre[axis] - parent.centre[axis])
            assert gap == pytest.approx(parent.half_extents[axis] + part.half_extents[axis])
            assert axis in part.joined_axes and axis in parent.joined_axes


def test_same_seed_same_objects():
    catalogue = load_catalogue()
    first = [catalogue.sample(i % 14, np.random.default_rng(5)) for i in range(14)]
    second = [catalogue.sample(i % 14, np.random.default_rng(5)) for i in range(14)]
    assert first == second


def test_grasp_candidates_fit_the_gripper():
    catalogue = load_catalogue()
    rng = np.random.default_rng(2)
    for index in range(len(catalogue.classes)):
        obj = catalogue.sample(index, rng)
        candidates = grasp_candidates(obj, max_opening=0.10, clearance=0.01)
        assert candidates, obj.class_name
        for candidate in candidates:
            assert 0 < candidate.width <= 0.08 + 1e-12
            assert obj.parts[candidate.part].graspable
            assert np.isclose(np.linalg.norm(candidate.direction), 1.0)
            # The grasp point is inside the part's box.
            part = obj.parts[candidate.part]
            offset = np.abs(np.array(candidate.centre) - np.array(part.centre))
            assert np.all(offset <= part.half_extents + 1e-12)


def test_box_candidates_close_across_faces():
    catalogue = load_catalogue()
    obj = catalogue.sample(catalogue.class_names.index("ruler"), np.random.default_rng(3))
    candidates = grasp_candidates(obj, max_opening=0.10, clearance=0.01)
    half = obj.parts[0].half_extents
    widths = sorted({round(c.width, 9) for c in candidates})
    # A ruler is too long to grasp end to end: only across its width and its thickness.
    assert widths == sorted({round(2 * half[1], 9), round(2 * half[2], 9)})


def test_no_closing_along_a_joint():
    catalogue = load_catalogue()
    obj = catalogue.sample(catalogue.class_names.index("hammer"), np.random.default_rng(4))
    for candidate in grasp_candidates(obj):
        if candidate.kind == "axis":
            assert abs(candidate.direction[0]) < 1e-12  # never along the handle's axis


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("classes: []\n", "classes"),
        (
            "classes:\n  - {name: a, parts: [{shape: cone, size: {x: 1}}], colours: [[1,1,1]],"
            " density: 1}\n",
            "classes[0].parts[0].shape",
        ),
        (
            "classes:\n  - {name: a, parts: [{shape: box, size: {x: 0.1, y: 0.1}}],"
            " colours: [[1,1,1]], density: 1}\n",
            "classes[0].parts[0].size",
        ),
        (
            "classes:\n  - {name: a, parts: [{shape: sphere, size: {diameter: 0.1},"
            " attach: {to: 0, side: +x}}], colours: [[1,1,1]], density: 1}\n",
            "classes[0].parts[0].attach",
        ),
        (
            "classes:\n  - {name: a, parts: [{shape: sphere, size: {diameter: [0.2, 0.1]}}],"
            " colours: [[1,1,1]], density: 1}\n",
            "classes[0].parts[0].size.diameter",
        ),
        (
            "classes:\n  - {name: a, parts: [{shape: sphere, size: {diameter: 0.1}}],"
            " colours: [[1,1,1]], density: 0}\n",
            "classes[0].density",
        ),
    ],
)
def test_bad_catalogue_names_the_field(tmp_path, text, field):
    path = tmp_path / "catalogue.yaml"
    path.write_text(text)
    with pytest.raises(DataError) as info:
        load_catalogue(path)
    assert info.value.field == field and info.value.file == str(path)
