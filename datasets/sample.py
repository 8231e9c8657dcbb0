"""The one data model every format is read into and written from.

A `Sample` is one image with everything known about it: pixels (or the file they are in),
optional depth, a semantic label map, instances (mask + class), grasps, class names and where
it came from. Conventions (pixels, RGB, metres, label values, the grasp array) are those of
``docs/conventions.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_image
from semgrasp.core.preprocessing import IGNORE_INDEX
from semgrasp.grasps.geometry import grasp_array

if TYPE_CHECKING:
    from semgrasp.core.class_match import ClassMatch

BACKGROUND = "_background_"
IGNORE = "__ignore__"
GRASP_COLUMNS = ("cx", "cy", "theta", "opening", "jaw")


@dataclass(frozen=True)
class DataWarning:
    """A recoverable oddity found while reading or writing: file, field, reason and a code.

    Codes: ``clipped`` (points outside the image), ``self_intersecting``, ``degenerate`` (a
    shape that covers no pixel), ``empty_mask``, ``lost`` (the target format cannot hold
    something), ``other``. `semgrasp check` reports ``clipped``, ``lost`` and
    ``self_intersecting`` as warnings, every other code as an error.
    """

    file: str | None
    field: str | None
    reason: str
    code: str = "other"

    def __str__(self) -> str:
        return str(DataError(self.file, self.field, self.reason))


def empty_grasps() -> np.ndarray:
    """A (0, 5) float64 grasp array."""
    return np.zeros((0, 5), dtype=np.float64)


def as_grasps(values: Any, *, file: str | None = None, field_name: str = "grasps") -> np.ndarray:
    """Coerce to an (N, 5) float64 grasp array (`semgrasp.grasps.geometry.grasp_array`), or raise
    `DataError` naming the file and field."""
    return grasp_array(values, field_name, file=file)


@dataclass
class Instance:
    """One object in an image.

    `mask` is HxW bool; `class_id` indexes `Sample.class_names` (1..N); `instance_id` is 1..K
    within the sample (0 until numbered); `bbox` is (x, y, w, h) in pixels, None meaning
    "derive it from the mask"; `grasps` is (N, 5) in the grasp convention; `attributes`
    carries format-specific facts worth keeping (LabelMe group_id, an object id).
    """

    mask: np.ndarray
    class_id: int
    instance_id: int = 0
    bbox: tuple[float, float, float, float] | None = None
    grasps: np.ndarray = field(default_factory=empty_grasps)
    attributes: dict[str, Any] = field(default_factory=dict)

    def mask_bbox(self) -> tuple[float, float, float, float] | None:
        """Tight (x, y, w, h) of the mask in whole pixels, or None for an empty mask."""
        rows = np.flatnonzero(self.mask.any(axis=1))
        cols = np.flatnonzero(self.mask.any(axis=0))
        if rows.size == 0:
            return None
        return (
            float(cols[0]),
            float(rows[0]),
            float(cols[-1] - cols[0] + 1),
            float(rows[-1] - rows[0] + 1),
        )


@dataclass
class Sample:
    """One image and its annotations.

    `stem` names the sample uniquely within its dataset (the output file stem). `image` is
    HxWx3 uint8 RGB, or None when only `image_file` or `image_data` (the encoded file's
    bytes, as LabelMe embeds them) is known: decoded on demand by `load_image`, and copied
    byte for byte by writers where they can (`semgrasp.datasets.image_output`).
    `image_size` is (height, width). `depth` is HxW float32 metres.
    `semantic` is HxW uint8 with 0 = background and 255 = ignore. `grasps` holds grasps not
    tied to an instance (Cornell's per-image positives), `negative_grasps` the labelled
    negatives. `class_names[0]` is always ``_background_``. `source` is the file the sample
    was read from; `meta` holds the rest (camera intrinsics and pose, Cornell object ids…).
    `instance_map` is an optional HxW uint16 map of the visible instance (`instance_id`, 0 =
    none) as the source painted it (LabelMe paint order, VOC SegmentationObject); when None,
    writers paint it from the instances in order. `warnings` collects `DataWarning`s.
    """

    stem: str
    image: np.ndarray | None = None
    image_file: Path | None = None
    image_data: bytes | None = None
    image_size: tuple[int, int] | None = None
    depth: np.ndarray | None = None
    semantic: np.ndarray | None = None
    instances: list[Instance] = field(default_factory=list)
    grasps: np.ndarray = field(default_factory=empty_grasps)
    negative_grasps: np.ndarray = field(default_factory=empty_grasps)
    class_names: list[str] = field(default_factory=lambda: [BACKGROUND])
    source: str | None = None
    meta: dict[str, Any] = field(default_factory=dict)
    instance_map: np.ndarray | None = None
    warnings: list[DataWarning] = field(default_factory=list)

    @property
    def size(self) -> tuple[int, int]:
        """(height, width) from whatever is known: image, image_size, semantic, depth, masks."""
        if self.image is not None:
            return int(self.image.shape[0]), int(self.image.shape[1])
        if self.image_size is not None:
            return int(self.image_size[0]), int(self.image_size[1])
        for array in (self.semantic, self.depth):
            if array is not None:
                return int(array.shape[0]), int(array.shape[1])
        if self.instances:
            return tuple(int(n) for n in self.instances[0].mask.shape[:2])  # type: ignore[return-value]
        raise DataError(self.source, None, f"sample {self.stem!r} has no known image size")

    def load_image(self, *, max_pixels: int | None = None) -> np.ndarray:
        """The RGB pixels, decoding `image_data` or `image_file` (with EXIF orientation) when
        needed."""
        if self.image is None:
            if self.image_data is not None:
                try:
                    self.image = read_image(self.image_data, max_pixels=max_pixels)
                except DataError as error:
                    raise DataError(self.source, "imageData", error.reason) from None
            elif self.image_file is None:
                raise DataError(self.source, "image", f"sample {self.stem!r} has no image")
            else:
                self.image = read_image(self.image_file, max_pixels=max_pixels)
        return self.image

    def all_grasps(self) -> np.ndarray:
        """Positive grasps of the whole image: per-image ones, then each instance's."""
        parts = [self.grasps, *(instance.grasps for instance in self.instances)]
        return np.concatenate([as_grasps(part) for part in parts], axis=0)

    def relabeled(self, match: ClassMatch) -> Sample:
        """This sample with its class ids moved into `match.expected`'s ids by name (label
        map, instance classes, class names); itself when the lists are identical."""
        if match.identical:
            return self
        instances = [
            dataclasses.replace(instance, class_id=match.id(instance.class_id))
            for instance in self.instances
        ]
        semantic = None if self.semantic is None else match.ids(self.semantic)
        return dataclasses.replace(
            self, semantic=semantic, instances=instances, class_names=list(match.expected)
        )

    def numbered_instances(self) -> list[Instance]:
        """Instances with ids 1..K assigned in order where they are still 0."""
        used = {instance.instance_id for instance in self.instances if instance.instance_id}
        next_id = 1
        for instance in self.instances:
            if instance.instance_id == 0:
                while next_id in used:
                    next_id += 1
                instance.instance_id = next_id
                used.add(next_id)
        return self.instances

    def painted_instance_map(self) -> np.ndarray:
        """`instance_map`, or one painted from the numbered instances in order (uint16)."""
        if self.instance_map is not None:
            return self.instance_map
        height, width = self.size
        painted = np.zeros((height, width), dtype=np.uint16)
        for instance in self.numbered_instances():
            painted[instance.mask] = instance.instance_id
        return painted

    def semantic_from_instances(self) -> np.ndarray:
        """A label map painted from the instances in order (later ones over earlier ones)."""
        height, width = self.size
        label = np.zeros((height, width), dtype=np.uint8)
        for instance in self.instances:
            label[instance.mask] = instance.class_id
        return label

    def uncovered_pixels(self) -> int:
        """Pixels where `semantic` differs from the instances painted in order (255 kept).

        Zero when the instances (plus the ignore region) reproduce the label map, i.e. when a
        format that stores only instances loses nothing of it.
        """
        if self.semantic is None:
            return 0
        painted = self.semantic_from_instances()
        painted[self.semantic == IGNORE_INDEX] = IGNORE_INDEX
        return int(np.count_nonzero(painted != self.semantic))

    def warn_if_instances_lose_pixels(self, format_name: str) -> None:
        """Add a ``lost`` warning when a format that stores only instances cannot reproduce
        this sample's label map (`uncovered_pixels`)."""
        lost = self.uncovered_pixels()
        if lost:
            self.warnings.append(
                DataWarning(
                    self.source,
                    "semantic",
                    f"{lost} label-map pixels belong to no instance; {format_name} keeps "
                    "instances only",
                    "lost",
                )
            )

    def validate(self) -> None:
        """Check the stem is a safe file name, shapes, dtypes and class ids agree and grasps
        are finite and not absurd; raise `DataError` naming the field."""
        from semgrasp.core.paths import check_name
        from semgrasp.datasets.coordinates import check_grasps

        height, width = self.size
        where = self.source
        check_name(self.stem, file=where, field="stem")
        if self.image is not None and (
            self.image.dtype != np.uint8 or self.image.ndim != 3 or self.image.shape[2] != 3
        ):
            raise DataError(
                where, "image", f"must be HxWx3 uint8, got {self.image.shape} {self.image.dtype}"
            )
        for name in ("semantic", "depth", "instance_map"):
            array = getattr(self, name)
            if array is not None and tuple(array.shape[:2]) != (height, width):
                raise DataError(
                    where, name, f"shape {array.shape} does not match the image {height}x{width}"
                )
        if self.semantic is not None and self.semantic.dtype != np.uint8:
            raise DataError(where, "semantic", f"must be uint8, got {self.semantic.dtype}")
        if not self.class_names or self.class_names[0] != BACKGROUND:
            raise DataError(where, "class_names", f"class 0 must be {BACKGROUND!r}")
        if len(self.class_names) > IGNORE_INDEX:
            raise DataError(
                where,
                "class_names",
                f"{len(self.class_names) - 1} classes do not fit a uint8 label map "
                f"(at most {IGNORE_INDEX - 1} besides the background)",
            )
        for index, instance in enumerate(self.instances):
            if tuple(instance.mask.shape) != (height, width) or instance.mask.dtype != bool:
                raise DataError(
                    where,
                    f"instances[{index}].mask",
                    f"must be a {height}x{width} bool array, got "
                    f"{instance.mask.shape} {instance.mask.dtype}",
                )
            if not 1 <= instance.class_id < len(self.class_names):
                raise DataError(
                    where,
                    f"instances[{index}].class_id",
                    f"{instance.class_id} is not a class (1..{len(self.class_names) - 1})",
                )
            name = f"instances[{index}].grasps"
            grasps = as_grasps(instance.grasps, file=where, field_name=name)
            check_grasps(grasps, size=(height, width), file=where, field=name)
        for name in ("grasps", "negative_grasps"):
            grasps = as_grasps(getattr(self, name), file=where, field_name=name)
            check_grasps(grasps, size=(height, width), file=where, field=name)


def sample_boxes(sample: Sample) -> tuple[np.ndarray, np.ndarray]:
    """A sample's ground truth: ``(boxes (K, 4) x, y, w, h pixels, class ids (K,))``; an
    instance's ``bbox`` if it has one, else its mask's; empty boxes are left out."""
    boxes, labels = [], []
    for instance in sample.instances:
        box = instance.bbox if instance.bbox is not None else instance.mask_bbox()
        if box is not None and box[2] > 0 and box[3] > 0:
            boxes.append([float(v) for v in box])
            labels.append(int(instance.class_id))
    return np.asarray(boxes, np.float64).reshape(-1, 4), np.asarray(labels, np.int64)
