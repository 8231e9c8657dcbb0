"""Class lists paired by name: identical, reordered (remapped, noted), different (refused)."""

from __future__ import annotations

import numpy as np
import pytest

from semgrasp.core.class_match import ClassMismatch, ClassOrderNote, match_classes

MODEL = ["_background_", "tea_box", "small_box", "ball"]


def test_identical_lists_need_no_remapping(recwarn):
    match = match_classes(MODEL, list(MODEL), expected_from="m", found_from="d")
    assert match.identical
    label = np.array([[0, 1], [3, 255]], np.uint8)
    assert match.ids(label) is not None and np.array_equal(match.ids(label), label)
    assert not recwarn.list


def test_another_order_is_remapped_by_name_and_noted():
    data = ["_background_", "ball", "small_box", "tea_box"]  # alphabetical, as a converter wrote
    with pytest.warns(ClassOrderNote, match=r"'ball' is class 1 in d, 3 in m.*matched by name"):
        match = match_classes(MODEL, data, expected_from="m", found_from="d")
    label = np.array([[0, 1, 2], [3, 255, 1]], np.uint8)
    moved = match.ids(label)
    assert moved.dtype == np.uint8
    assert [[MODEL[v] if v != 255 else None for v in row] for row in moved.tolist()] == [
        [data[v] if v != 255 else None for v in row] for row in label.tolist()
    ]
    assert match.id(3) == 1 and match.id(0) == 0
    assert np.array_equal(match.ids(np.array([1, 3], np.int64)), [3, 1])


def test_a_different_set_is_refused_naming_the_classes_on_each_side():
    data = ["_background_", "ball", "block", "mug"]
    with pytest.raises(ClassMismatch) as caught:
        match_classes(MODEL, data, expected_from="the checkpoint", found_from="the data", hint="H")
    message = str(caught.value)
    assert "only the data has 'block', 'mug'" in message
    assert "only the checkpoint has 'tea_box', 'small_box'" in message
    assert "(4 and 4, background included)" in message and message.endswith("; H")


def test_a_subset_is_a_different_set_too():
    with pytest.raises(ClassMismatch, match=r"only m has 'small_box', 'ball'"):
        match_classes(MODEL, MODEL[:2], expected_from="m", found_from="d")


def test_long_differences_are_shortened():
    data = ["_background_", *(f"c{i}" for i in range(20))]
    with pytest.raises(ClassMismatch, match=r"'c5' and 14 more"):
        match_classes(MODEL, data, expected_from="m", found_from="d")


def test_repeated_names_are_refused():
    with pytest.raises(ClassMismatch, match=r"d: class names repeat \('ball'\)"):
        match_classes(
            MODEL, ["_background_", "ball", "ball", "tea_box"], expected_from="m", found_from="d"
        )
