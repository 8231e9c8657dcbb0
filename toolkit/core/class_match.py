"""Pairing two class lists by name: a model's classes with a dataset's, or with another model's.

Class ids are positions in a class list (``[_background_, class 1, …]``; label maps use 255
for void). Two lists are paired by their names, never by their length:

- the same names in the same order: nothing to do;
- the same set in another order: `ClassMatch.ids` moves ids of the `found` list (the data's)
  into the id space of the `expected` list (the model's), so predictions and labels are
  compared in one space; a `ClassOrderNote` warning says so in one line (the command line
  prints it as ``note: …``);
- a different set: `ClassMismatch`, naming the classes each side has alone.

`match_classes` is the one function every pairing calls (evaluation, training with ``--init``
or ``--resume``, the task-grasp pipelines, simulated methods).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from semgrasp.core.errors import ClassOrderNote, SemgraspError

__all__ = ["ClassMatch", "ClassMismatch", "ClassOrderNote", "match_classes"]

VOID = 255  # the label value of ignored pixels: it maps to itself
_SHOWN = 6  # class names listed in a message before "and N more"


class ClassMismatch(SemgraspError):
    """Two class lists that hold different names (a model and data of other classes)."""


@dataclass(frozen=True)
class ClassMatch:
    """How ids of `found` map onto `expected` (both ``[_background_, …]`` name lists).

    `lut`: a 256-entry uint8 table, ``lut[found id] = expected id`` (255 → 255, ids past the
    list map to 255); None when the lists are identical."""

    expected: tuple[str, ...]
    found: tuple[str, ...]
    lut: np.ndarray | None = None

    @property
    def identical(self) -> bool:
        return self.lut is None

    def ids(self, values: np.ndarray) -> np.ndarray:
        """`values` (a label map, or an array of class ids of `found`) in `expected`'s ids."""
        values = np.asarray(values)
        if self.lut is None:
            return values
        return self.lut[values.astype(np.intp, copy=False)].astype(values.dtype, copy=False)

    def id(self, value: int) -> int:
        """One class id of `found` in `expected`'s ids."""
        return int(value) if self.lut is None else int(self.lut[int(value)])

    def inverse(self) -> ClassMatch:
        """The match the other way: ids of `expected` into `found`'s."""
        if self.lut is None:
            return ClassMatch(self.found, self.expected)
        lut = np.full(256, VOID, np.uint8)
        for index, name in enumerate(self.expected):
            lut[index] = self.found.index(name)
        return ClassMatch(self.found, self.expected, lut)


def _listed(names: Sequence[str]) -> str:
    shown = ", ".join(repr(name) for name in names[:_SHOWN])
    extra = len(names) - _SHOWN
    return shown + (f" and {extra} more" if extra > 0 else "")


def match_classes(
    expected: Sequence[str],
    found: Sequence[str],
    *,
    expected_from: str,
    found_from: str,
    hint: str = "",
) -> ClassMatch:
    """Pair `found` (e.g. a dataset's classes, named `found_from` in messages) with `expected`
    (e.g. a checkpoint's, `expected_from`) by name; see the module docstring. `hint` ends the
    error of a different set (what the user can do about it)."""
    expected, found = tuple(str(n) for n in expected), tuple(str(n) for n in found)
    if expected == found:
        return ClassMatch(expected, found)
    for names, where in ((expected, expected_from), (found, found_from)):
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise ClassMismatch(f"{where}: class names repeat ({_listed(repeated)})")
    only_found = [name for name in found if name not in expected]
    only_expected = [name for name in expected if name not in found]
    if only_found or only_expected:
        parts = []
        if only_found:
            parts.append(f"only {found_from} has {_listed(only_found)}")
        if only_expected:
            parts.append(f"only {expected_from} has {_listed(only_expected)}")
        reason = (
            f"{found_from} and {expected_from} have different classes "
            f"({len(found)} and {len(expected)}, background included): {'; '.join(parts)}"
        )
        raise ClassMismatch(reason + (f"; {hint}" if hint else ""))
    lut = np.full(256, VOID, np.uint8)
    for index, name in enumerate(found):
        lut[index] = expected.index(name)
    moved = next(name for index, name in enumerate(found) if expected[index] != name)
    warnings.warn(
        ClassOrderNote(
            f"{found_from} lists the classes of {expected_from} in another order "
            f"({moved!r} is class {found.index(moved)} in {found_from}, "
            f"{expected.index(moved)} in {expected_from}): matched by name"
        ),
        stacklevel=2,
    )
    return ClassMatch(expected, found, lut)
