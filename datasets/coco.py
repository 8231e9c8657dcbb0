"""COCO instances JSON: reader and writer (masks through pycocotools).

Written layout: ``annotations.json`` and ``JPEGImages/<stem>.jpg``; ``file_name`` is relative
to the JSON's folder. Categories are the classes 1..N with their class index as id (no
``_background_`` category), so class maps survive VOC → COCO → VOC. Each annotation holds
``segmentation`` (compressed RLE, or polygons traced from the mask with
``segmentation=polygon``), ``area`` and ``bbox`` computed from the mask by pycocotools
(`mask.area`, `mask.toBbox`: pixels, ``[x, y, w, h]``) and ``iscrowd: 0``.

Extra keys (ignored by pycocotools and other COCO tools):

* annotation ``grasps``: the instance's grasps, a list of ``[cx, cy, theta, opening, jaw]``
  (pixels, radians, the convention of ``docs/conventions.md``);
* image ``grasps`` / ``negative_grasps``: grasps tied to no instance, and labelled negatives;
* image ``ignore_mask``: compressed RLE of the void (255) pixels of the label map;
* annotation ``object_id`` / image ``scene``: the physical object an instance is and the scene
  a view shows, where known (`semgrasp synth` writes both), for object-wise and scene-grouped
  splits (`semgrasp.datasets.splits`).

Reading: polygons, compressed and uncompressed RLE are accepted; crowd annotations
(``iscrowd: 1``) become void (255) in the label map rather than instances; a category named
``_background_`` is skipped; the label map is the instances painted in annotation order.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_image_size
from semgrasp.core.paths import resolve_data_path
from semgrasp.datasets.coordinates import check_grasps, check_points, json_numbers
from semgrasp.datasets.formats import Option, Reader, Writer, read_labels_file
from semgrasp.datasets.image_output import write_sample_image
from semgrasp.datasets.sample import (
    BACKGROUND,
    IGNORE_INDEX,
    DataWarning,
    Instance,
    Sample,
    as_grasps,
)

ANNOTATIONS = "annotations.json"


def encode_rle(mask: np.ndarray) -> dict[str, Any]:
    """Compressed COCO RLE of an HxW bool mask, JSON-ready (``counts`` as text)."""
    from pycocotools import mask as mask_utils

    rle = mask_utils.encode(np.asfortranarray(mask.astype(np.uint8)))
    return {"size": [int(n) for n in rle["size"]], "counts": rle["counts"].decode("ascii")}


def rle_counts(counts: str) -> list[int]:
    """The run lengths of a compressed COCO RLE string (pycocotools' ``rleFrString`` format:
    5 bits a character from ``"0"`` on, 0x20 = more to come, 0x10 = sign, each count from the
    third on stored as the difference to the one two before). `ValueError` for characters
    outside the alphabet or a truncated value."""
    values: list[int] = []
    position = 0
    while position < len(counts):
        value, shift, more = 0, 0, True
        while more:
            if position >= len(counts):
                raise ValueError("the counts string ends inside a number")
            code = ord(counts[position]) - 48
            if not 0 <= code < 64:
                raise ValueError(f"character {counts[position]!r} is not RLE text")
            value |= (code & 0x1F) << shift
            more = bool(code & 0x20)
            position += 1
            shift += 5
            if not more and code & 0x10:
                value |= -1 << shift
        if len(values) > 2:
            value += values[-2]
        values.append(value)
    return values


def _check_runs(runs: list[int] | np.ndarray, height: int, width: int, file: Path, field: str):
    """Run lengths must be ≥ 0 and cover the image exactly (pycocotools' decoder trusts them:
    longer runs would write past its buffer)."""
    if any(run < 0 for run in runs):
        raise DataError(file, field, "holds a negative run length")
    total = int(sum(int(run) for run in runs))
    if total != height * width:
        raise DataError(
            file,
            field,
            f"run lengths sum to {total}, not to the image's {height}x{width} = "
            f"{height * width} pixels",
        )


def decode_segmentation(
    segmentation: Any, height: int, width: int, *, file: Path, where: str
) -> np.ndarray:
    """HxW bool mask of a COCO segmentation (polygons, RLE or uncompressed RLE).

    Every number is checked before pycocotools sees it (`semgrasp.datasets.coordinates`;
    run lengths must cover the image exactly), so no file can make it allocate more than the
    image and a bounded outline."""
    from pycocotools import mask as mask_utils

    field = f"{where}.segmentation"
    if isinstance(segmentation, list):
        polygons = []
        for index, polygon in enumerate(segmentation):
            spot = f"{field}[{index}]"
            if not isinstance(polygon, list) or len(polygon) < 6 or len(polygon) % 2:
                raise DataError(
                    file, spot, "a polygon needs at least 3 points (a list of x, y numbers)"
                )
            points = json_numbers(polygon, file=file, field=spot, shape=(-1, 2))
            check_points(points, size=(height, width), file=file, field=spot)
            polygons.append(points.reshape(-1).tolist())
        if not polygons:
            return np.zeros((height, width), dtype=bool)
        rle = mask_utils.merge(mask_utils.frPyObjects(polygons, height, width))
    elif isinstance(segmentation, dict):
        size = segmentation.get("size")
        if not isinstance(size, list) or size != [height, width]:
            raise DataError(
                file, f"{field}.size", f"{size!r} does not match the image [{height}, {width}]"
            )
        counts = segmentation.get("counts")
        if isinstance(counts, list):
            runs = json_numbers(counts, file=file, field=f"{field}.counts", integer=True)
            _check_runs(runs, height, width, file, f"{field}.counts")
            rle = mask_utils.frPyObjects({"size": size, "counts": runs.tolist()}, height, width)
        elif isinstance(counts, str):
            try:
                runs = rle_counts(counts)
            except ValueError as error:
                raise DataError(file, f"{field}.counts", f"not compressed RLE ({error})") from None
            _check_runs(runs, height, width, file, f"{field}.counts")
            rle = {"size": [height, width], "counts": counts.encode("ascii")}
        else:
            raise DataError(file, f"{field}.counts", "must be a list of run lengths or RLE text")
    else:
        raise DataError(file, field, "must be polygons or an RLE object")
    with warnings.catch_warnings():
        # pycocotools' decoder trips a numpy 2 DeprecationWarning (copy=False) inside.
        warnings.simplefilter("ignore", DeprecationWarning)
        return mask_utils.decode(rle).astype(bool)


def _whole_number(value: Any, file: Path, field: str, *, minimum: int | None = None) -> int:
    """A JSON integer (not a boolean, not a string), at least `minimum`."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise DataError(file, field, f"must be a whole number, got {value!r:.40}")
    if minimum is not None and value < minimum:
        raise DataError(file, field, f"must be at least {minimum}, got {value}")
    return value


def _unique_id(value: Any, seen: dict[int, int], index: int, file: Path, key: str) -> int:
    """The whole-number id of ``key[index]``, not used before in `seen` (id → index)."""
    number = _whole_number(value, file, f"{key}[{index}].id")
    if number in seen:
        raise DataError(file, f"{key}[{index}].id", f"id {number} repeats {key}[{seen[number]}]")
    seen[number] = index
    return number


def _grasps(value: Any, file: Path, field: str, size: tuple[int, int]) -> np.ndarray:
    """A ``grasps`` key: JSON numbers in rows of 5, finite and not absurd."""
    if value is None:
        return as_grasps(None)
    json_numbers(value, file=file, field=field)  # numbers only, before any shape is read
    rows = as_grasps(value, file=str(file), field_name=field)
    return check_grasps(rows, size=size, file=file, field=field)


class COCOReader(Reader):
    """A COCO instances file: `source` is the JSON, or a folder holding ``annotations.json``.

    Items are image ids (as text) in file order; stems are the ``file_name`` stems.
    """

    format_name = "coco"
    OPTIONS = (
        Option("images", "folder that file_name is relative to (default: the JSON's folder)"),
    )

    def __init__(self, source: str | Path, **kwargs: Any) -> None:
        super().__init__(source, **kwargs)
        self.json_file = self.source / ANNOTATIONS if self.source.is_dir() else self.source
        self._index: dict[str, Any] | None = None

    @property
    def image_root(self) -> Path:
        images = self.options["images"]
        return Path(images) if images else self.json_file.parent

    def _data(self) -> dict[str, Any]:
        if self._index is not None:
            return self._index
        path = self.json_file
        try:
            data = json.loads(path.read_text(encoding="utf-8-sig"))
        except OSError as error:
            raise DataError(path, None, f"cannot read the file ({error.strerror})") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise DataError(path, None, f"malformed JSON ({error})") from None
        for key in ("images", "annotations", "categories"):
            if not isinstance(data.get(key), list):
                raise DataError(path, key, "missing or not a list (not a COCO instances file)")
        images: dict[str, dict[str, Any]] = {}
        image_ids: dict[int, int] = {}
        for index, image in enumerate(data["images"]):
            where = f"images[{index}]"
            if not isinstance(image, dict) or "id" not in image or "file_name" not in image:
                raise DataError(path, where, "needs 'id' and 'file_name'")
            key = str(_unique_id(image["id"], image_ids, index, path, "images"))
            if not isinstance(image["file_name"], str):
                raise DataError(path, f"{where}.file_name", "must be a string")
            for name in ("height", "width"):
                if image.get(name) is not None:
                    _whole_number(image[name], path, f"{where}.{name}", minimum=1)
            images[key] = {**image, "_index": index}
        annotations: dict[str, list[tuple[int, dict[str, Any]]]] = {key: [] for key in images}
        annotation_ids: dict[int, int] = {}
        for index, annotation in enumerate(data["annotations"]):
            where = f"annotations[{index}]"
            if not isinstance(annotation, dict):
                raise DataError(path, where, "must be an object")
            if "id" in annotation:
                _unique_id(annotation["id"], annotation_ids, index, path, "annotations")
            key = str(_whole_number(annotation.get("image_id"), path, f"{where}.image_id"))
            if key not in annotations:
                raise DataError(path, f"{where}.image_id", f"{key} names no image")
            annotations[key].append((index, annotation))
        category_ids: dict[int, int] = {}
        for index, category in enumerate(data["categories"]):
            where = f"categories[{index}]"
            if not isinstance(category, dict) or "id" not in category:
                raise DataError(path, where, "needs an 'id'")
            _unique_id(category["id"], category_ids, index, path, "categories")
            if "name" in category and not isinstance(category["name"], str):
                raise DataError(path, f"{where}.name", "must be a string")
        self._index = {
            "images": images,
            "annotations": annotations,
            "categories": data["categories"],
        }
        return self._index

    def items(self) -> list[str]:
        return list(self._data()["images"])

    def stem(self, item: str) -> str:
        return Path(str(self._data()["images"][item]["file_name"]).replace("\\", "/")).stem

    def _categories(self) -> list[dict[str, Any]]:
        """The categories sorted by id, without a ``_background_`` one."""
        categories = [
            c
            for c in self._data()["categories"]
            if isinstance(c, dict) and "id" in c and c.get("name") != BACKGROUND
        ]
        return sorted(categories, key=lambda c: c["id"])

    def _category_classes(self) -> dict[Any, int]:
        """COCO category id → class index, by the labels file or by sorted category id."""
        categories = self._categories()
        if self.labels is None:
            return {c["id"]: position for position, c in enumerate(categories, 1)}
        index = {name: i for i, name in enumerate(self.class_names())}
        unknown = [c.get("name") for c in categories if c.get("name") not in index]
        if unknown:
            raise DataError(self.json_file, "categories", f"not in the labels file: {unknown[:5]}")
        return {c["id"]: index[c["name"]] for c in categories}

    def _find_class_names(self) -> list[str]:
        if self.labels is not None:
            return read_labels_file(self.labels)
        return [BACKGROUND, *(str(c.get("name", c["id"])) for c in self._categories())]

    def read(self, item: str) -> Sample:
        data = self._data()
        image = data["images"][item]
        path = self.json_file
        where = f"images[{image['_index']}]"
        image_file = resolve_data_path(
            str(image["file_name"]),
            base=self.image_root,
            root=self.image_root,
            allow_escape=self.allow_outside_root,
            file=path,
            field=f"{where}.file_name",
        )
        if not image_file.is_file():
            raise DataError(path, f"{where}.file_name", f"image file not found: {image_file}")
        height, width = read_image_size(image_file, max_pixels=self.max_pixels)
        if (image.get("height"), image.get("width")) not in ((height, width), (None, None)):
            raise DataError(
                path,
                f"{where}.height",
                f"{image.get('width')}x{image.get('height')} does not match the image "
                f"({width}x{height})",
            )
        classes = self._category_classes()
        sample = Sample(
            stem=self.stem(item),
            image_file=image_file,
            image_size=(height, width),
            class_names=list(self.class_names()),
            source=str(path),
            meta={
                "coco_image_id": image["id"],
                **({"scene_id": str(image["scene"])} if "scene" in image else {}),
            },
        )
        ignore = np.zeros((height, width), dtype=bool)
        if image.get("ignore_mask") is not None:
            ignore |= decode_segmentation(
                image["ignore_mask"], height, width, file=path, where=f"{where}.ignore_mask"
            )
        for index, annotation in data["annotations"][item]:
            spot = f"annotations[{index}]"
            mask = decode_segmentation(
                annotation.get("segmentation"), height, width, file=path, where=spot
            )
            if _whole_number(annotation.get("iscrowd", 0), path, f"{spot}.iscrowd", minimum=0):
                ignore |= mask
                continue
            category = annotation.get("category_id")
            if (
                not isinstance(category, int)
                or isinstance(category, bool)
                or category not in classes
            ):
                raise DataError(path, f"{spot}.category_id", f"{category!r} is not a category")
            if not mask.any():
                sample.warnings.append(DataWarning(str(path), spot, "empty mask", "empty_mask"))
                continue
            sample.instances.append(
                Instance(
                    mask=mask,
                    class_id=classes[category],
                    grasps=_grasps(
                        annotation.get("grasps"), path, f"{spot}.grasps", (height, width)
                    ),
                    attributes={
                        "coco_id": annotation.get("id"),
                        "category_id": category,
                        **(
                            {"object_id": str(annotation["object_id"])}
                            if "object_id" in annotation
                            else {}
                        ),
                    },
                )
            )
        sample.numbered_instances()
        semantic = sample.semantic_from_instances()
        semantic[ignore] = IGNORE_INDEX
        sample.semantic = semantic
        sample.grasps = _grasps(image.get("grasps"), path, f"{where}.grasps", (height, width))
        sample.negative_grasps = _grasps(
            image.get("negative_grasps"), path, f"{where}.negative_grasps", (height, width)
        )
        return sample


def mask_polygons(mask: np.ndarray) -> list[list[float]]:
    """Outer contours of a mask as COCO polygons ``[x0, y0, x1, y1, ...]`` (pixel centres)."""
    import cv2

    contours, _ = cv2.findContours(
        mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE
    )
    return [c[:, 0, :].astype(float).flatten().tolist() for c in contours if len(c) >= 3]


class COCOWriter(Writer):
    """``annotations.json`` + ``JPEGImages/`` (see the module docstring)."""

    format_name = "coco"
    OPTIONS = (
        Option("segmentation", "rle (exact) or polygon (outer contours, approximate)", "rle"),
    )

    def __init__(self, dest: str | Path, class_names: list[str], **options: Any) -> None:
        super().__init__(dest, class_names, **options)
        if self.options["segmentation"] not in ("rle", "polygon"):
            raise DataError(None, "segmentation", "must be 'rle' or 'polygon'")

    def write(self, sample: Sample) -> dict[str, Any]:
        from pycocotools import mask as mask_utils

        file_name = f"JPEGImages/{sample.stem}.jpg"
        write_sample_image(sample, self.dest / file_name, max_pixels=self.max_pixels)
        height, width = sample.size
        annotations = []
        for instance in sample.numbered_instances():
            if not instance.mask.any():
                continue
            rle = encode_rle(instance.mask)
            binary = {"size": rle["size"], "counts": rle["counts"].encode("ascii")}
            segmentation: Any = rle
            if self.options["segmentation"] == "polygon":
                segmentation = mask_polygons(instance.mask) or rle
            annotation = {
                "category_id": int(instance.class_id),
                "segmentation": segmentation,
                "area": float(mask_utils.area(binary)),
                "bbox": [float(v) for v in mask_utils.toBbox(binary)],
                "iscrowd": 0,
            }
            if instance.grasps.size:
                annotation["grasps"] = as_grasps(instance.grasps).tolist()
            if "object_id" in instance.attributes:
                annotation["object_id"] = str(instance.attributes["object_id"])
            annotations.append(annotation)
        image: dict[str, Any] = {"file_name": file_name, "height": height, "width": width}
        if "scene_id" in sample.meta:
            image["scene"] = str(sample.meta["scene_id"])
        if sample.semantic is not None and (sample.semantic == IGNORE_INDEX).any():
            image["ignore_mask"] = encode_rle(sample.semantic == IGNORE_INDEX)
        if sample.grasps.size:
            image["grasps"] = as_grasps(sample.grasps).tolist()
        if sample.negative_grasps.size:
            image["negative_grasps"] = as_grasps(sample.negative_grasps).tolist()
        sample.warn_if_instances_lose_pixels("COCO")
        return {"files": [file_name], "image": image, "annotations": annotations}

    def finish(self, parts: list[tuple[str, dict[str, Any]]]) -> list[Path]:
        from semgrasp.core.atomic import atomic_write_json

        images, annotations = [], []
        for image_id, (_, part) in enumerate(parts, 1):
            images.append({"id": image_id, **part["image"]})
            for annotation in part["annotations"]:
                annotations.append({"id": len(annotations) + 1, "image_id": image_id, **annotation})
        document = {
            "info": {"description": "written by semgrasp", "version": "1.0"},
            "licenses": [],
            "images": images,
            "annotations": annotations,
            "categories": [
                {"id": index, "name": name, "supercategory": ""}
                for index, name in enumerate(self.class_names)
                if index > 0
            ],
        }
        target = self.dest / ANNOTATIONS
        atomic_write_json(target, document, indent=None)
        return [target]
