"""The format registry and the Reader / Writer protocol every dataset format implements.

A conversion is a reader piped into a writer (docs/formats.md): no pairwise converter code. A format
is one `FormatSpec` in `FORMATS`, naming its reader and writer classes by import path
(``"semgrasp.datasets.voc:VOCReader"``) so that listing formats, and ``semgrasp --help``,
import nothing heavy. `reader_class(name)` / `writer_class(name)` import them on demand.

Contract for a format (what the conversion engine in `semgrasp.datasets.convert`, `check` and
`stats` rely on; follow it and a new format gets workers, ``--resume``, atomic outputs, the
skip-with-reason summary and ``--strict`` for free):

Reader (subclass `Reader`)
    ``Reader(source, *, labels=None, max_pixels=None, allow_outside_root=False, **options)``.
    `source` is the dataset folder (or file) the user named; `labels` an optional labels file
    (``__ignore__`` / ``_background_`` / classes, one a line); `options` the format's own
    options, declared in the class attribute `OPTIONS` (parsed from strings by
    `parse_options`). Construction must be cheap and must not fail on one bad item.

    ``items() -> list[str]``: every item of the dataset, sorted, as short picklable strings
    (a relative JSON path, a stem, an image id). Listing must not decode images.
    ``stem(item) -> str``: the output file stem of an item, without reading it; stems must be
    unique within a dataset (the engine skips duplicates with a reason).
    ``class_names() -> list[str]``: ``[_background_, class 1, ...]`` for the whole dataset;
    may scan every item once (it is called in the main process before workers start, and the
    result is cached on the reader, which is then sent to the workers).
    ``read(item) -> Sample``: one sample, or `DataError` naming file, field and reason. A
    reader never draws outside the image, never opens a file outside the dataset root, by a
    path in the data or a symbolic link (`semgrasp.core.paths.resolve_data_path` for paths read
    from data files, `Reader.confined` for the files it finds), never accepts a non-finite
    or absurd coordinate (`semgrasp.datasets.coordinates`) and reports recoverable oddities
    (clipped points, self-intersecting polygons) as `DataWarning`s in ``sample.warnings``.
    ``dataset_problems(stems) -> list[DataWarning]`` (optional): problems of the dataset as a
    whole that no single item shows (split files naming missing stems); used by ``check``.

Writer (subclass `Writer`)
    ``Writer(dest, class_names, *, max_pixels=None, **options)`` (options declared in
    `OPTIONS` like a reader's; `max_pixels` is the limit for images it must decode).
    ``prepare()``: once, in the main process, before any sample (create folders).
    ``write(sample) -> dict``: in a worker process; writes this sample's own files, each
    through `semgrasp.core.atomic` (so a kill leaves no half-written file), and returns a small
    JSON-serialisable *part* (the output paths it wrote under ``"files"``, plus whatever the
    aggregate files need: COCO annotations, split membership). Writing the same sample twice
    must give the same bytes (resume relies on it). Information the format cannot hold is
    reported as `DataWarning`s with code ``"lost"`` appended to ``sample.warnings``.
    ``finish(parts) -> list[Path]``: once, in the main process, with ``[(stem, part), ...]`` in
    item order for every converted sample (including those converted by an earlier,
    interrupted run); writes the aggregate files (``annotations.json``, ``ImageSets``,
    ``class_names.txt``) atomically and returns them.

`FormatSpec.holds` names what a format can carry (`CONTENTS`); `lost_information(src, dst)`
is what a conversion would drop, shown to the user before it starts.

Adding a format: write its Reader and/or Writer subclasses in ``datasets/<format>.py`` and add
one `FormatSpec` to `_BUILTIN` at the end of this file (import paths as strings, so nothing
is imported until the format is used). ``semgrasp convert --from/--to`` list the registry, and
pass ``--read-option KEY=VALUE`` / ``--write-option KEY=VALUE`` to the declared `OPTIONS`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from semgrasp.core.errors import DataError, SemgraspError

if TYPE_CHECKING:
    from semgrasp.datasets.sample import DataWarning, Sample

# What a Sample can hold; `FormatSpec.holds` is a subset of these.
CONTENTS = (
    "image",
    "depth",
    "semantic",
    "instances",
    "grasps",
    "negative_grasps",
)


@dataclass(frozen=True)
class FormatSpec:
    """One registered format.

    `reader` / `writer` are ``"module:Class"`` import paths (None where the format is read-only
    or write-only); `holds` lists the `CONTENTS` the format stores; `summary` is one line for
    ``--help``.
    """

    name: str
    summary: str
    reader: str | None
    writer: str | None
    holds: frozenset[str]


@dataclass(frozen=True)
class Option:
    """A format-specific option: its name, a help line, the default and a string parser."""

    name: str
    help: str
    default: Any = None
    parse: Callable[[str], Any] = str


FORMATS: dict[str, FormatSpec] = {}


def register_format(spec: FormatSpec) -> FormatSpec:
    """Add (or replace) a format in the registry; returns it."""
    unknown = set(spec.holds) - set(CONTENTS)
    if unknown:
        raise ValueError(f"format {spec.name!r}: unknown contents {sorted(unknown)}")
    FORMATS[spec.name] = spec
    return spec


def get_format(name: str) -> FormatSpec:
    try:
        return FORMATS[name]
    except KeyError:
        raise SemgraspError(
            f"unknown format {name!r} (known: {', '.join(sorted(FORMATS))})"
        ) from None


def _import(path: str) -> type:
    module, _, attribute = path.partition(":")
    return getattr(importlib.import_module(module), attribute)


def reader_class(name: str) -> type[Reader]:
    spec = get_format(name)
    if spec.reader is None:
        raise SemgraspError(f"format {name!r} cannot be read (it is write-only)")
    return _import(spec.reader)


def writer_class(name: str) -> type[Writer]:
    spec = get_format(name)
    if spec.writer is None:
        raise SemgraspError(f"format {name!r} cannot be written (it is read-only)")
    return _import(spec.writer)


def readable_formats() -> list[str]:
    return sorted(name for name, spec in FORMATS.items() if spec.reader)


def writable_formats() -> list[str]:
    return sorted(name for name, spec in FORMATS.items() if spec.writer)


def lost_information(source_format: str, target_format: str) -> list[str]:
    """The contents the source format can hold and the target cannot (in `CONTENTS` order)."""
    source, target = get_format(source_format), get_format(target_format)
    return [item for item in CONTENTS if item in source.holds and item not in target.holds]


def parse_options(
    declared: tuple[Option, ...], given: Mapping[str, Any], *, owner: str
) -> dict[str, Any]:
    """Defaults of `declared`, overridden by `given` (strings are parsed); unknown names fail."""
    by_name = {option.name: option for option in declared}
    unknown = sorted(set(given) - set(by_name))
    if unknown:
        known = ", ".join(sorted(by_name)) or "none"
        raise SemgraspError(f"{owner}: unknown option(s) {', '.join(unknown)} (known: {known})")
    values = {option.name: option.default for option in declared}
    for name, value in given.items():
        try:
            values[name] = by_name[name].parse(value) if isinstance(value, str) else value
        except (TypeError, ValueError) as error:
            raise SemgraspError(f"{owner}: option {name}={value!r}: {error}") from None
    return values


def parse_bool(text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise ValueError("expected true or false")


def parse_list(text: str) -> tuple[str, ...]:
    """A comma-separated list (``"grasp,handle"``), blanks dropped."""
    return tuple(part.strip() for part in text.split(",") if part.strip())


class Reader:
    """Base class of dataset readers; see the module docstring for the contract."""

    format_name: ClassVar[str] = ""
    OPTIONS: ClassVar[tuple[Option, ...]] = ()

    def __init__(
        self,
        source: str | Path,
        *,
        labels: str | Path | None = None,
        max_pixels: int | None = None,
        allow_outside_root: bool = False,
        **options: Any,
    ) -> None:
        self.source = Path(source)
        self.labels = None if labels is None else Path(labels)
        self.max_pixels = max_pixels
        self.allow_outside_root = allow_outside_root
        self.options = parse_options(
            self.OPTIONS, options, owner=f"--from {self.format_name or type(self).__name__}"
        )
        self._class_names: list[str] | None = None

    def items(self) -> list[str]:
        raise NotImplementedError

    def stem(self, item: str) -> str:
        return Path(item).stem

    @property
    def root(self) -> Path:
        """The folder no data path may leave: the source folder (or a source file's folder)."""
        return self.source if self.source.is_dir() else self.source.parent

    def confined(self, path: str | Path, *, root: Path | None = None) -> Path:
        """`path` (a file of the dataset about to be opened), unchanged when it, resolved with
        its symbolic links, lies inside `root` (default `self.root`); else `DataError`, unless
        the user passed ``--allow-outside-root``."""
        from semgrasp.core.paths import data_file

        data_file(
            path, root=self.root if root is None else root, allow_escape=self.allow_outside_root
        )
        return Path(path)

    def class_names(self) -> list[str]:
        """The dataset's classes, computed once by `_find_class_names` and cached."""
        if self._class_names is None:
            self._class_names = self._find_class_names()
        return self._class_names

    def _find_class_names(self) -> list[str]:
        raise NotImplementedError

    def read(self, item: str) -> Sample:
        raise NotImplementedError

    def dataset_problems(self, stems: list[str]) -> list[DataWarning]:
        return []


class Writer:
    """Base class of dataset writers; see the module docstring for the contract."""

    format_name: ClassVar[str] = ""
    OPTIONS: ClassVar[tuple[Option, ...]] = ()

    def __init__(
        self,
        dest: str | Path,
        class_names: list[str],
        *,
        max_pixels: int | None = None,
        **options: Any,
    ) -> None:
        self.dest = Path(dest)
        self.class_names = list(class_names)
        self.max_pixels = max_pixels
        self.options = parse_options(
            self.OPTIONS, options, owner=f"--to {self.format_name or type(self).__name__}"
        )

    def prepare(self) -> None:
        self.dest.mkdir(parents=True, exist_ok=True)

    def write(self, sample: Sample) -> dict[str, Any]:
        raise NotImplementedError

    def finish(self, parts: list[tuple[str, dict[str, Any]]]) -> list[Path]:
        return []


def output_stem(reader: Reader, item: str) -> str:
    """`reader.stem(item)` checked as an output file name (`semgrasp.core.paths.check_name`);
    `DataError` too for an item whose path is not valid UTF-8 (it could not be recorded)."""
    from semgrasp.core.errors import printable
    from semgrasp.core.paths import check_name

    if printable(item) != item:
        raise DataError(printable(item), None, "the path is not valid UTF-8; rename it")
    return check_name(reader.stem(item), file=item, field="stem")


def read_labels_file(path: str | Path) -> list[str]:
    """Class names from a labels file: one a line, ``__ignore__`` dropped, ``_background_`` first.

    The labelme convention is line 0 ``__ignore__`` (painted 255) and line 1 ``_background_``
    (painted 0); both are optional here, blank lines are skipped, duplicates are an error.
    """
    from semgrasp.datasets.sample import BACKGROUND, IGNORE, IGNORE_INDEX

    try:
        lines = Path(path).read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise DataError(path, None, f"cannot read the labels file ({error})") from None
    names = [BACKGROUND]
    seen: dict[str, int] = {}
    for number, line in enumerate(lines, 1):
        name = line.strip()
        if not name or name == IGNORE:
            continue
        if name in seen:
            raise DataError(path, f"line {number}", f"label {name!r} repeats line {seen[name]}")
        seen[name] = number
        if name != BACKGROUND:
            names.append(name)
    if len(names) > IGNORE_INDEX:
        raise DataError(
            path,
            None,
            f"{len(names) - 1} classes do not fit a uint8 label map (at most {IGNORE_INDEX - 1})",
        )
    return names


def write_labels_file(path: str | Path, class_names: list[str]) -> None:
    """Write class names in the labelme layout: ``__ignore__``, ``_background_``, classes."""
    from semgrasp.core.atomic import atomic_write_text
    from semgrasp.datasets.sample import IGNORE

    atomic_write_text(path, "\n".join([IGNORE, *class_names]) + "\n")


_BUILTIN = (
    FormatSpec(
        "labelme",
        "LabelMe JSON files (shapes, grasp rectangles, imageData embedded or null)",
        "semgrasp.datasets.labelme:LabelMeReader",
        "semgrasp.datasets.labelme:LabelMeWriter",
        frozenset({"image", "semantic", "instances", "grasps", "negative_grasps"}),
    ),
    FormatSpec(
        "voc",
        "PASCAL VOC segmentation (JPEGImages, SegmentationClass/Object, ImageSets)",
        "semgrasp.datasets.voc:VOCReader",
        "semgrasp.datasets.voc:VOCWriter",
        frozenset({"image", "semantic", "instances"}),
    ),
    FormatSpec(
        "coco",
        "COCO instances JSON (RLE or polygons; per-annotation 'grasps' key)",
        "semgrasp.datasets.coco:COCOReader",
        "semgrasp.datasets.coco:COCOWriter",
        frozenset({"image", "semantic", "instances", "grasps", "negative_grasps"}),
    ),
    FormatSpec(
        "cornell",
        "Cornell grasping (pcdXXXXr.png, d.tiff depth, cpos/cneg rectangles, z.txt objects)",
        "semgrasp.datasets.cornell:CornellReader",
        "semgrasp.datasets.cornell:CornellWriter",
        frozenset({"image", "depth", "grasps", "negative_grasps"}),
    ),
    FormatSpec(
        "cornell-pcd",
        "Cornell with depth made from the point-cloud text (write --to cornell for the TIFFs)",
        "semgrasp.datasets.cornell:CornellPcdReader",
        None,
        frozenset({"image", "depth", "grasps", "negative_grasps"}),
    ),
    FormatSpec(
        "jacquard",
        "Jacquard (_RGB.png, _mask.png, _perfect_depth.tiff, x;y;theta;w;h grasps in degrees)",
        "semgrasp.datasets.jacquard:JacquardReader",
        "semgrasp.datasets.jacquard:JacquardWriter",
        frozenset({"image", "depth", "instances", "grasps"}),
    ),
)
for _spec in _BUILTIN:
    register_format(_spec)
