"""`semgrasp check`: find what is wrong with a dataset before it is converted or trained on.

Every item is read with the format's reader and its image decoded in full, so the report
lists as errors missing or unreadable images, sizes that do not match, labels not in the
labels file, malformed files, degenerate polygons (no area, or no pixel), empty masks,
duplicate stems and split files naming stems that do not exist. Self-intersecting polygons
(they still rasterise, by the even-odd rule, and the labelme app's own examples hold some)
and points outside the image (clipped) are warnings; ``strict`` makes every warning an error.
Works for every registered format (`detect_format` guesses it).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.datasets.convert import iter_samples, reader_state
from semgrasp.datasets.formats import output_stem, reader_class
from semgrasp.datasets.sample import DataWarning

ERROR = "error"
WARNING = "warning"
# DataWarning codes that are only warnings in a check; every other code is an error.
WARNING_CODES = frozenset({"clipped", "lost", "self_intersecting"})


@dataclass
class Finding:
    level: str
    file: str | None
    field: str | None
    reason: str
    code: str

    def __str__(self) -> str:
        return f"{self.level}: {DataError(self.file, self.field, self.reason)}"


@dataclass
class CheckReport:
    dataset: str
    format: str
    items: int = 0
    findings: list[Finding] = field(default_factory=list)

    @property
    def errors(self) -> list[Finding]:
        return [f for f in self.findings if f.level == ERROR]

    @property
    def warnings(self) -> list[Finding]:
        return [f for f in self.findings if f.level == WARNING]

    def to_json(self) -> dict[str, Any]:
        return {
            "dataset": self.dataset,
            "format": self.format,
            "items": self.items,
            "errors": len(self.errors),
            "warnings": len(self.warnings),
            "findings": [asdict(f) for f in self.findings],
        }


def detect_format(path: str | os.PathLike[str]) -> str:
    """Guess the format of a dataset path: voc, coco or labelme (else an error)."""
    root = Path(path)
    if not root.exists():
        raise SemgraspError(f"{root}: no such file or folder")
    if root.is_file() and root.suffix.lower() == ".json":
        return "coco"
    if (root / "SegmentationClass").is_dir():
        return "voc"
    if (root / "annotations.json").is_file():
        return "coco"
    if root.is_dir() and any(root.rglob("*.json")):
        return "labelme"
    raise SemgraspError(f"cannot tell the format of {root}; pass --format")


def _from_warning(warning: DataWarning) -> Finding:
    level = WARNING if warning.code in WARNING_CODES else ERROR
    return Finding(level, warning.file, warning.field, warning.reason, warning.code)


def _check_one(item: str) -> tuple[str, str | None, list[Finding]]:
    """(item, stem or None, findings) for one item: read it, decode its image."""
    reader = reader_state()
    findings: list[Finding] = []
    try:
        sample = reader.read(item)
        sample.load_image(max_pixels=reader.max_pixels)
        sample.validate()
    except DataError as error:
        return item, None, [Finding(ERROR, error.file, error.field, error.reason, "unreadable")]
    except Exception as error:  # a broken file can upset a decoder in unplanned ways
        reason = f"{type(error).__name__}: {error}"
        return item, None, [Finding(ERROR, str(reader.source / item), None, reason, "unreadable")]
    findings.extend(_from_warning(w) for w in sample.warnings)
    for index, instance in enumerate(sample.instances):
        if not instance.mask.any() and not any(w.code == "empty_mask" for w in sample.warnings):
            findings.append(
                Finding(ERROR, sample.source, f"instances[{index}]", "empty mask", "empty_mask")
            )
    return item, sample.stem, findings


def check_dataset(
    path: str | os.PathLike[str],
    *,
    format_name: str | None = None,
    labels: str | os.PathLike[str] | None = None,
    max_pixels: int | None = None,
    allow_outside_root: bool = False,
    read_options: dict[str, Any] | None = None,
    workers: int = 1,
    strict: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> CheckReport:
    """Check every item of the dataset at `path`; see the module docstring."""
    name = format_name or detect_format(path)
    reader = reader_class(name)(
        path,
        labels=labels,
        max_pixels=max_pixels,
        allow_outside_root=allow_outside_root,
        **(read_options or {}),
    )
    report = CheckReport(str(path), name)
    try:
        items = reader.items()
    except DataError as error:  # the dataset as a whole is unreadable (a broken COCO index)
        report.findings.append(Finding(ERROR, error.file, error.field, error.reason, "unreadable"))
        return report
    report.items = len(items)
    try:
        reader.class_names()
    except DataError as error:
        report.findings.append(Finding(ERROR, error.file, error.field, error.reason, "labels"))
        return report
    first: dict[str, str] = {}
    readable = []
    for item in items:
        try:
            stem = output_stem(reader, item)
        except DataError as error:
            report.findings.append(Finding(ERROR, error.file, error.field, error.reason, "name"))
            continue
        readable.append(item)
        if stem in first:
            report.findings.append(
                Finding(
                    ERROR,
                    str(reader.source / item),
                    None,
                    f"duplicate stem {stem!r} (also {first[stem]})",
                    "duplicate_stem",
                )
            )
        first.setdefault(stem, item)
    for done, (_, _, findings) in enumerate(
        iter_samples(reader, _check_one, readable, workers=workers), 1
    ):
        report.findings.extend(findings)
        if progress:
            progress(done, len(readable))
    report.findings.extend(_from_warning(w) for w in reader.dataset_problems(sorted(first)))
    if strict:
        for finding in report.findings:
            finding.level = ERROR
    return report
