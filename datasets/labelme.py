"""LabelMe JSON: reader and writer (our own code; the labelme app is GPL and not imported).

Format facts (``docs/formats.md`` has the full list): a JSON per image with ``shapes`` in
paint order (later shapes overwrite earlier ones), ``imagePath`` relative to the JSON's folder
(Windows backslashes allowed) and ``imageData`` (base64 of the image file, or null). Pixel
coordinates ``(x, y)`` refer to the EXIF-rotated image. Shapes are rasterised as the labelme
app does (Pillow ImageDraw): polygon fill + outline; rectangle inclusive of both corners;
circle = disc of radius ``|p1 − p0|``; line / linestrip 10 px wide; point = disc of radius 5;
mask = a base64 PNG patch pasted at the rounded first corner, clipped to the image.
``points`` shapes cannot be rasterised and are refused.

Labels: ``__ignore__`` paints 255, ``_background_`` paints 0, others their index in the
labels file: ``--labels FILE``, else the ``labels.txt`` in the folder (the file the writer
puts there, so class ids survive a round trip), else none and the ids follow the sorted list
of labels found in the data. An instance is
a ``(label, group_id)`` pair; a null group_id makes every shape its own instance. Instance
masks are the union of their shapes (unoccluded, as COCO wants); `Sample.instance_map` holds
the visible instance per pixel in paint order (ignore and background shapes paint 0).

Grasps: ``oriented_rectangle`` shapes (unless ``oriented_rectangle_grasps=false``) and 4-point
polygons whose label is one of ``grasp_labels`` become grasps through
`semgrasp.grasps.geometry.from_corners` (``p0 → p1`` is the opening edge). A grasp joins the
instance with its group_id, else the instance its rectangle overlaps most (among instances of
its label when the label is a class), else the image. Labels in ``negative_grasp_labels`` are
negatives.
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.atomic import atomic_write_json
from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_image_size
from semgrasp.core.paths import resolve_data_path
from semgrasp.datasets.coordinates import check_points, json_numbers
from semgrasp.datasets.formats import (
    Option,
    Reader,
    Writer,
    parse_bool,
    parse_list,
    read_labels_file,
    write_labels_file,
)
from semgrasp.datasets.image_output import write_sample_image
from semgrasp.datasets.sample import (
    BACKGROUND,
    IGNORE,
    IGNORE_INDEX,
    DataWarning,
    Instance,
    Sample,
    as_grasps,
)

LINE_WIDTH = 10
POINT_RADIUS = 5
SHAPE_TYPES = (
    "polygon",
    "rectangle",
    "oriented_rectangle",
    "circle",
    "line",
    "linestrip",
    "point",
    "points",
    "mask",
)
_MIN_POINTS = {
    "polygon": 3,
    "rectangle": 2,
    "oriented_rectangle": 4,
    "circle": 2,
    "line": 2,
    "linestrip": 2,
    "point": 1,
    "mask": 2,
}


def load_json(path: Path) -> dict[str, Any]:
    """Parse a LabelMe JSON file; `DataError` for unreadable, non-UTF-8 or malformed files."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except OSError as error:
        raise DataError(path, None, f"cannot read the file ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise DataError(path, None, "not UTF-8 text (LabelMe writes UTF-8 JSON)") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise DataError(
            path, None, f"malformed JSON: {error.msg} at line {error.lineno} column {error.colno}"
        ) from None
    if not isinstance(data, dict):
        raise DataError(path, None, "a LabelMe file must hold a JSON object")
    shapes = data.setdefault("shapes", [])
    if not isinstance(shapes, list) or not all(isinstance(s, dict) for s in shapes):
        raise DataError(path, "shapes", "must be a list of shape objects")
    return data


def _points(shape: dict[str, Any], path: Path, where: str, size: tuple[int, int]) -> np.ndarray:
    """(N, 2) points of a shape: JSON numbers, finite, not absurdly far outside the image."""
    field = f"{where}.points"
    raw = shape.get("points", [])
    if not isinstance(raw, list) or not all(isinstance(p, list) and len(p) == 2 for p in raw):
        raise DataError(path, field, "must be a list of [x, y] pairs")
    points = json_numbers(raw, file=path, field=field, shape=(-1, 2))
    return check_points(points, size=size, file=path, field=field)


def decode_mask_patch(
    encoded: Any, path: Path, where: str, max_pixels: int = 100_000_000
) -> np.ndarray:
    """The bool patch of a ``mask`` shape (base64 PNG), at most `max_pixels` pixels (checked
    before the pixels are decoded)."""
    from PIL import Image

    if not isinstance(encoded, str) or not encoded:
        raise DataError(path, f"{where}.mask", "a mask shape needs its base64 PNG patch")
    try:
        data = base64.b64decode(encoded, validate=True)
        with Image.open(io.BytesIO(data)) as image:
            if image.width * image.height > max_pixels:
                raise ValueError(
                    f"a {image.width}x{image.height} patch is larger than the image "
                    f"({max_pixels} pixels)"
                )
            return np.asarray(image.convert("L")) > 0
    except (binascii.Error, OSError, ValueError, Image.DecompressionBombError) as error:
        raise DataError(path, f"{where}.mask", f"the patch does not decode ({error})") from None


def encode_mask_patch(patch: np.ndarray) -> str:
    """Base64 PNG of a bool patch, as the labelme app stores it."""
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(patch.astype(np.uint8) * 255, mode="L").save(buffer, format="PNG")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


Window = tuple[slice, slice]
"""Rows and columns of an image, as ``image[window]`` takes them."""


def rasterise_region(
    shape_type: str, points: np.ndarray, size: tuple[int, int], patch: np.ndarray | None = None
) -> tuple[Window, np.ndarray]:
    """The pixels of one shape, drawn as the labelme app draws it (see the module docstring),
    as ``(window, mask)``: the bool `mask` covers ``image[window]``, the shape's bounding box
    within the image (an empty window when it covers no pixel).

    `points` are (N, 2) pixel coordinates ``(x, y)``; parts outside the image are cut off.
    Region-sized masks keep the per-shape work in proportion to the shape, not the image.
    """
    from PIL import Image, ImageDraw

    height, width = size
    if shape_type == "mask":
        x0, y0 = (int(round(v)) for v in points[0])
        ph, pw = patch.shape  # type: ignore[union-attr]
        top, left = max(y0, 0), max(x0, 0)
        bottom, right = max(min(y0 + ph, height), top), max(min(x0 + pw, width), left)
        window = (slice(top, bottom), slice(left, right))
        return window, patch[top - y0 : bottom - y0, left - x0 : right - x0]  # type: ignore[index]
    canvas = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(canvas)
    xy = [(float(x), float(y)) for x, y in points]
    if shape_type == "rectangle":
        (xa, ya), (xb, yb) = xy[:2]
        draw.rectangle([min(xa, xb), min(ya, yb), max(xa, xb), max(ya, yb)], outline=1, fill=1)
    elif shape_type == "circle":
        (cx, cy), (px, py) = xy[:2]
        radius = math.hypot(px - cx, py - cy)
        draw.ellipse([cx - radius, cy - radius, cx + radius, cy + radius], outline=1, fill=1)
    elif shape_type in ("line", "linestrip"):
        draw.line(xy, fill=1, width=LINE_WIDTH)
    elif shape_type == "point":
        cx, cy = xy[0]
        r = POINT_RADIUS
        draw.ellipse([cx - r, cy - r, cx + r, cy + r], outline=1, fill=1)
    else:  # polygon, oriented_rectangle drawn as a region
        draw.polygon(xy, outline=1, fill=1)
    # The box of the drawn pixels (not of the points): exact whatever Pillow's rounding.
    box = canvas.getbbox()
    if box is None:
        return (slice(0, 0), slice(0, 0)), np.zeros((0, 0), dtype=bool)
    left, top, right, bottom = box
    window = (slice(top, bottom), slice(left, right))
    return window, np.asarray(canvas.crop(box), dtype=np.uint8) > 0


def rasterise_shape(
    shape_type: str, points: np.ndarray, size: tuple[int, int], patch: np.ndarray | None = None
) -> np.ndarray:
    """HxW bool mask of one shape (`rasterise_region` pasted into the whole image)."""
    window, region = rasterise_region(shape_type, points, size, patch)
    mask = np.zeros(size, dtype=bool)
    mask[window] = region
    return mask


LABELS_FILE = "labels.txt"  # the class list beside the JSONs (written here, read when present)


class LabelMeReader(Reader):
    """A folder of LabelMe JSON files (searched recursively; hidden folders skipped)."""

    format_name = "labelme"
    OPTIONS = (
        Option(
            "grasp_labels",
            "comma-separated labels whose 4-point polygons are grasp rectangles",
            (),
            parse_list,
        ),
        Option(
            "negative_grasp_labels",
            "comma-separated labels of negative (bad) grasp rectangles",
            (),
            parse_list,
        ),
        Option(
            "oriented_rectangle_grasps",
            "oriented_rectangle shapes are grasps (false: regions)",
            True,
            parse_bool,
        ),
    )

    def __init__(self, source: str | Path, **options: Any) -> None:
        super().__init__(source, **options)
        beside = self.source / LABELS_FILE
        if self.labels is None and beside.is_file():  # the class list semgrasp writes
            self.labels = self.confined(beside)

    def items(self) -> list[str]:
        if self.source.is_file():
            raise DataError(self.source, None, "LabelMe input must be a folder of JSON files")
        if not self.source.is_dir():
            raise DataError(self.source, None, "folder not found")
        found = []
        for path in self.source.rglob("*.json"):
            relative = path.relative_to(self.source)
            if not any(part.startswith(".") for part in relative.parts):
                found.append(relative.as_posix())
        return sorted(found)

    # -- labels --------------------------------------------------------------------------

    def _grasp_kind(self, shape: dict[str, Any]) -> str | None:
        """``"positive"`` / ``"negative"`` for a grasp shape, None for a region."""
        label = shape.get("label")
        shape_type = shape.get("shape_type") or "polygon"
        if label in self.options["negative_grasp_labels"]:
            return "negative"
        if label in self.options["grasp_labels"]:
            return "positive"
        if shape_type == "oriented_rectangle" and self.options["oriented_rectangle_grasps"]:
            return "positive"
        return None

    def _find_class_names(self) -> list[str]:
        if self.labels is not None:
            return read_labels_file(self.labels)
        found: set[str] = set()
        for item in self.items():
            try:
                data = load_json(self.source / item)
            except DataError:
                continue  # reported when the item itself is read
            for shape in data["shapes"]:
                label = shape.get("label")
                if isinstance(label, str) and self._grasp_kind(shape) is None:
                    found.add(label)
        grasp_names = set(self.options["grasp_labels"]) | set(self.options["negative_grasp_labels"])
        return [BACKGROUND, *sorted(found - {BACKGROUND, IGNORE} - grasp_names)]

    # -- one file ------------------------------------------------------------------------

    def _image(self, data: dict[str, Any], path: Path) -> Sample:
        """A Sample with its image (embedded pixels, or the file and its displayed size)."""
        stem = self.stem(path.relative_to(self.source).as_posix())
        encoded = data.get("imageData")
        if encoded:
            if not isinstance(encoded, str):
                raise DataError(path, "imageData", "must be a base64 string or null")
            try:
                raw = base64.b64decode(encoded, validate=True)
            except (binascii.Error, ValueError):
                raise DataError(path, "imageData", "not valid base64") from None
            try:
                size = read_image_size(raw, max_pixels=self.max_pixels)
            except DataError as error:
                raise DataError(path, "imageData", error.reason) from None
            return Sample(stem=stem, image_data=raw, image_size=size, source=str(path))
        reference = data.get("imagePath")
        if not isinstance(reference, str) or not reference.strip():
            raise DataError(path, "imagePath", "no image: imageData is null and imagePath is empty")
        image_file = resolve_data_path(
            reference,
            base=path.parent,
            root=self.source,
            allow_escape=self.allow_outside_root,
            file=path,
            field="imagePath",
        )
        if not image_file.is_file():
            raise DataError(path, "imagePath", f"image file not found: {image_file}")
        size = read_image_size(image_file, max_pixels=self.max_pixels)
        return Sample(stem=stem, image_file=image_file, image_size=size, source=str(path))

    def read(self, item: str) -> Sample:
        path = self.confined(self.source / item)
        data = load_json(path)
        sample = self._image(data, path)
        height, width = sample.size
        for key, actual in (("imageHeight", height), ("imageWidth", width)):
            stored = data.get(key)
            if stored is not None and stored != actual:
                hint = ""
                if (data.get("imageHeight"), data.get("imageWidth")) == (width, height):
                    hint = " (the file's size before its EXIF rotation: re-save it in LabelMe)"
                raise DataError(
                    path, key, f"{stored} does not match the image ({width}x{height}){hint}"
                )
        sample.class_names = list(self.class_names())
        sample.semantic = np.zeros((height, width), dtype=np.uint8)
        sample.instance_map = np.zeros((height, width), dtype=np.uint16)
        by_key: dict[Any, Instance] = {}
        numbers: dict[Any, int] = {}
        grasp_shapes: list[tuple[str, dict[str, Any], np.ndarray]] = []
        for index, shape in enumerate(data["shapes"]):
            where = f"shapes[{index}]"
            label, shape_type, points = self._parse_shape(shape, path, where, (height, width))
            grasp_kind = self._grasp_kind(shape)
            if grasp_kind is not None:
                if len(points) != 4 or shape_type not in ("polygon", "oriented_rectangle"):
                    raise DataError(
                        path,
                        where,
                        f"grasp label {label!r} needs an oriented_rectangle or a 4-point polygon, "
                        f"got a {shape_type} with {len(points)} points",
                    )
                grasp_shapes.append((grasp_kind, shape, points))
                continue
            class_id = self._class_id(label, path, where)
            drawn = self._region(shape, shape_type, points, sample, path, where)
            if drawn is None:
                continue
            window, mask = drawn
            sample.semantic[window][mask] = class_id
            group_id = shape.get("group_id")
            try:
                key = (label, group_id) if group_id is not None else (None, index)
                hash(key)
            except TypeError:
                raise DataError(path, f"{where}.group_id", "must be an integer or null") from None
            # Like the labelme app, ignore and background shapes use up an instance number
            # (so ids match its SegmentationObject PNGs) but paint no instance.
            number = numbers.setdefault(key, len(numbers) + 1)
            if class_id in (0, IGNORE_INDEX):
                sample.instance_map[window][mask] = 0
                continue
            instance = by_key.get(key)
            if instance is None:
                instance = Instance(
                    mask=np.zeros((height, width), dtype=bool),
                    class_id=class_id,
                    instance_id=number,
                    attributes={"label": label, "group_id": group_id},
                )
                by_key[key] = instance
                sample.instances.append(instance)
            instance.mask[window] |= mask
            sample.instance_map[window][mask] = instance.instance_id
        sample.meta["labelme"] = {
            key: value for key, value in data.items() if key not in ("shapes", "imageData")
        }
        self._attach_grasps(sample, grasp_shapes, path)
        return sample

    @staticmethod
    def _parse_shape(
        shape: dict[str, Any], path: Path, where: str, size: tuple[int, int]
    ) -> tuple[str, str, np.ndarray]:
        """(label, shape type, (N, 2) points) of a shape in an image of `size` (height, width),
        or `DataError`."""
        label = shape.get("label")
        if not isinstance(label, str):
            raise DataError(path, f"{where}.label", "must be a string")
        shape_type = shape.get("shape_type") or "polygon"
        if shape_type not in SHAPE_TYPES:
            raise DataError(path, f"{where}.shape_type", f"unknown shape type {shape_type!r}")
        if shape_type == "points":
            raise DataError(
                path,
                f"{where}.shape_type",
                "'points' shapes are unconnected points and cannot be rasterised; "
                "change them to 'point' or 'polygon' shapes",
            )
        return label, shape_type, _points(shape, path, where, size)

    def _class_id(self, label: str, path: Path, where: str) -> int:
        if label == IGNORE:
            return IGNORE_INDEX
        try:
            return self.class_names().index(label)
        except ValueError:
            named = f" {self.labels}" if self.labels else ""
            raise DataError(
                path, f"{where}.label", f"label {label!r} is not in the labels file{named}"
            ) from None

    def _region(
        self,
        shape: dict[str, Any],
        shape_type: str,
        points: np.ndarray,
        sample: Sample,
        path: Path,
        where: str,
    ) -> tuple[Window, np.ndarray] | None:
        """``(window, mask)`` of a region shape (`rasterise_region`; None, with a warning, when
        it covers no pixel)."""
        needed = _MIN_POINTS[shape_type]
        at_least = shape_type in ("polygon", "linestrip")
        if len(points) < needed or (not at_least and len(points) != needed):
            raise DataError(
                path,
                f"{where}.points",
                f"a {shape_type} needs {'at least' if at_least else 'exactly'} {needed} "
                f"points, got {len(points)}",
            )
        height, width = sample.size
        outside = (
            (points[:, 0] < 0)
            | (points[:, 0] > width)
            | (points[:, 1] < 0)
            | (points[:, 1] > height)
        )
        if outside.any() and shape_type != "mask":
            sample.warnings.append(
                DataWarning(
                    str(path),
                    f"{where}.points",
                    f"{int(outside.sum())} point(s) outside the {width}x{height} image; "
                    "the shape is clipped to it",
                    "clipped",
                )
            )
        if shape_type == "polygon":
            self._check_polygon(points, path, where, sample.warnings)
        patch = None
        if shape_type == "mask":
            patch = decode_mask_patch(shape.get("mask"), path, where, height * width)
        window, mask = rasterise_region(shape_type, points, (height, width), patch)
        if not mask.any():
            sample.warnings.append(
                DataWarning(str(path), where, "the shape covers no pixel", "degenerate")
            )
            return None
        return window, mask

    @staticmethod
    def _check_polygon(points: np.ndarray, path: Path, where: str, warnings: list) -> None:
        import shapely

        polygon = shapely.Polygon(points)
        if polygon.is_valid:
            return
        if shapely.make_valid(polygon).area == 0:
            warnings.append(DataWarning(str(path), where, "the polygon has no area", "degenerate"))
        else:
            reason = shapely.is_valid_reason(polygon)
            warnings.append(
                DataWarning(
                    str(path),
                    where,
                    f"the polygon is self-intersecting ({reason})",
                    "self_intersecting",
                )
            )

    def _attach_grasps(
        self, sample: Sample, shapes: list[tuple[str, dict[str, Any], np.ndarray]], path: Path
    ) -> None:
        from semgrasp.grasps.geometry import from_corners

        image_grasps: list[np.ndarray] = []
        negatives: list[np.ndarray] = []
        per_instance: dict[int, list[np.ndarray]] = {}
        for kind, shape, points in shapes:
            grasp = from_corners(points[None], file=str(path))[0]
            if kind == "negative":
                negatives.append(grasp)
                continue
            owner = self._owner(sample, shape, points)
            if owner is None:
                image_grasps.append(grasp)
            else:
                per_instance.setdefault(owner, []).append(grasp)
        for position, instance in enumerate(sample.instances):
            if position in per_instance:
                instance.grasps = as_grasps(per_instance[position])
        sample.grasps = as_grasps(image_grasps)
        sample.negative_grasps = as_grasps(negatives)

    @staticmethod
    def _owner(sample: Sample, shape: dict[str, Any], points: np.ndarray) -> int | None:
        """Index of the instance a grasp belongs to (see the module docstring), or None."""
        candidates = list(range(len(sample.instances)))
        group_id = shape.get("group_id")
        if group_id is not None:
            same_group = [
                i for i in candidates if sample.instances[i].attributes.get("group_id") == group_id
            ]
            if same_group:
                candidates = same_group
        same_label = [
            i for i in candidates if sample.instances[i].attributes.get("label") == shape["label"]
        ]
        candidates = same_label or candidates
        if not candidates:
            return None
        window, area = rasterise_region("polygon", points, sample.size)
        overlaps = [int((sample.instances[i].mask[window] & area).sum()) for i in candidates]
        best = int(np.argmax(overlaps))
        if overlaps[best] == 0 and group_id is None:
            return None
        return candidates[best]


def _mask_shapes(mask: np.ndarray, label: str, group_id: int | None, style: str) -> list[dict]:
    """LabelMe shapes that paint `mask` exactly: outer-contour polygons, or one ``mask`` shape
    when the mask has holes or specks a polygon cannot draw (or `style` is ``"mask"``)."""
    import cv2
    import shapely

    shapes: list[dict[str, Any]] = []
    if style == "polygon":
        contours, hierarchy = cv2.findContours(
            mask.astype(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE
        )
        has_holes = hierarchy is not None and bool((hierarchy[0][:, 3] >= 0).any())
        if not has_holes and all(len(c) >= 3 for c in contours):
            polygons = [c[:, 0, :].astype(float).tolist() for c in contours]
            # Exact and valid (a contour that touches itself would read back with a
            # self-intersection warning), else the mask shape below.
            if all(shapely.is_valid(shapely.Polygon(p)) for p in polygons) and all(
                np.array_equal(rasterise_shape("polygon", np.asarray(p), mask.shape), part)
                for p, part in zip(polygons, _components(mask, contours), strict=True)
            ):
                for polygon in polygons:
                    shapes.append(_shape(label, polygon, group_id, "polygon"))
                return shapes
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    y0, y1, x0, x1 = int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])
    shape = _shape(label, [[x0, y0], [x1, y1]], group_id, "mask")
    shape["mask"] = encode_mask_patch(mask[y0 : y1 + 1, x0 : x1 + 1])
    return [shape]


def _components(mask: np.ndarray, contours: Any) -> list[np.ndarray]:
    """The part of `mask` each outer contour encloses (for the exactness check)."""
    import cv2

    parts = []
    for contour in contours:
        filled = np.zeros(mask.shape, dtype=np.uint8)
        cv2.drawContours(filled, [contour], -1, 1, thickness=cv2.FILLED)
        parts.append((filled > 0) & mask)
    return parts


def _shape(label: str, points: list, group_id: Any, shape_type: str) -> dict[str, Any]:
    return {
        "label": label,
        "points": points,
        "group_id": group_id,
        "description": "",
        "shape_type": shape_type,
        "flags": {},
        "mask": None,
    }


class LabelMeWriter(Writer):
    """``<stem>.json`` + ``<stem>.jpg`` per sample and ``labels.txt`` (labelme layout).

    Instances become polygons (one per outer contour, group_id = instance id) or, where a
    polygon cannot paint the mask exactly (holes, one-pixel specks) or touches itself, a
    ``mask`` shape, so the masks read back unchanged; 255 (ignore) regions become
    ``__ignore__`` shapes painted last.
    Grasps become ``oriented_rectangle`` shapes labelled `grasp_label` (instance grasps carry
    the instance's group_id), negatives `negative_grasp_label`.
    """

    format_name = "labelme"
    OPTIONS = (
        Option("grasp_label", "label of written grasp rectangles", "grasp"),
        Option("negative_grasp_label", "label of written negative grasps", "grasp_negative"),
        Option("shapes", "instance shapes: polygon (mask where needed) or mask", "polygon"),
        Option("embed_image", "store the image in imageData too", False, parse_bool),
    )

    def __init__(self, dest: str | Path, class_names: list[str], **options: Any) -> None:
        super().__init__(dest, class_names, **options)
        if self.options["shapes"] not in ("polygon", "mask"):
            raise DataError(None, "shapes", "must be 'polygon' or 'mask'")

    def write(self, sample: Sample) -> dict[str, Any]:
        from semgrasp.grasps.geometry import to_corners

        style = self.options["shapes"]
        image_path = self.dest / f"{sample.stem}.jpg"
        json_path = self.dest / f"{sample.stem}.json"
        write_sample_image(sample, image_path, max_pixels=self.max_pixels)
        height, width = sample.size
        shapes: list[dict[str, Any]] = []
        for instance in sample.numbered_instances():
            if instance.mask.any():
                name = self.class_names[instance.class_id]
                shapes.extend(_mask_shapes(instance.mask, name, instance.instance_id, style))
        if sample.semantic is not None and (sample.semantic == IGNORE_INDEX).any():
            shapes.extend(_mask_shapes(sample.semantic == IGNORE_INDEX, IGNORE, None, style))

        def grasp_shapes(grasps: np.ndarray, label: str, group_id: int | None) -> None:
            for corners in to_corners(grasps):
                shapes.append(_shape(label, corners.tolist(), group_id, "oriented_rectangle"))

        for instance in sample.instances:
            grasp_shapes(instance.grasps, self.options["grasp_label"], instance.instance_id)
        grasp_shapes(sample.grasps, self.options["grasp_label"], None)
        grasp_shapes(sample.negative_grasps, self.options["negative_grasp_label"], None)
        sample.warn_if_instances_lose_pixels("LabelMe")
        document = {
            "version": "5.5.0",
            "flags": dict(sample.meta.get("labelme", {}).get("flags", {})),
            "shapes": shapes,
            "imagePath": image_path.name,
            "imageData": (
                base64.b64encode(image_path.read_bytes()).decode("ascii")
                if self.options["embed_image"]
                else None
            ),
            "imageHeight": height,
            "imageWidth": width,
        }
        atomic_write_json(json_path, document)
        return {"files": [image_path.name, json_path.name]}

    def finish(self, parts: list[tuple[str, dict[str, Any]]]) -> list[Path]:
        target = self.dest / LABELS_FILE
        write_labels_file(target, self.class_names)
        return [target]
