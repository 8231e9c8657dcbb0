"""A dataset's samples in a model's class ids: the data side of `semgrasp.core.class_match`.

`match_source(source, classes, …)` pairs a source of `Sample`s (anything with ``len()``,
``[i]`` and ``class_names()``: `VOCSource`, `ClutterSource`, …) with a model's class names:
identical lists give the source back; the same names in another order give a `MatchedSource`
whose samples carry the model's ids (a note says so); other names are a `ClassMismatch`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from semgrasp.core.class_match import ClassMatch, match_classes
from semgrasp.datasets.sample import Sample


class MatchedSource:
    """`source` with every sample relabeled into `match.expected`'s ids (`Sample.relabeled`);
    other attributes are the source's."""

    def __init__(self, source: Any, match: ClassMatch) -> None:
        self.source = source
        self.match = match

    def __len__(self) -> int:
        return len(self.source)

    def __getitem__(self, index: int) -> Sample:
        return self.source[index].relabeled(self.match)

    def class_names(self) -> list[str]:
        return list(self.match.expected)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name in ("source", "match"):  # unpickling: not set yet
            raise AttributeError(name)
        return getattr(self.source, name)


def source_classes(source: Any) -> list[str]:
    """The class names of `source`: its ``class_names()``, else its first sample's."""
    names = getattr(source, "class_names", None)
    if callable(names):
        return list(names())
    return list(source[0].class_names) if len(source) else []


def match_source(
    source: Any,
    classes: Sequence[str],
    *,
    classes_from: str,
    source_from: str,
    hint: str = "",
) -> Any:
    """`source` in the ids of `classes` (module docstring); `classes_from` / `source_from` name
    the two sides in messages, `hint` ends the error of a different set."""
    match = match_classes(
        classes,
        source_classes(source),
        expected_from=classes_from,
        found_from=source_from,
        hint=hint,
    )
    return source if match.identical else MatchedSource(source, match)
