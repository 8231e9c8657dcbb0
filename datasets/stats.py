"""`semgrasp stats`: per-class image, instance, grasp and pixel counts and the image sizes.

Pixels are counted on the label map (so occluded parts of instances are not counted twice);
``images`` is the number of images with at least one pixel or instance of the class;
``instances`` counts instances, ``grasps`` the grasp rectangles of the class's instances.
Grasps tied to no instance (Cornell's, per image) and labelled negatives are counted on their
own. Void (255) pixels are reported on their own row. Unreadable items are listed, not
counted (run ``semgrasp check`` for the reasons in full).
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError, printable
from semgrasp.datasets.check import detect_format
from semgrasp.datasets.convert import iter_samples, reader_state
from semgrasp.datasets.formats import reader_class
from semgrasp.datasets.sample import IGNORE, IGNORE_INDEX

COLUMNS = ("class_id", "class", "images", "instances", "grasps", "pixels", "pixel_share")


@dataclass
class DatasetStats:
    dataset: str
    format: str
    class_names: list[str]
    images: int = 0
    images_per_class: Counter = field(default_factory=Counter)
    instances_per_class: Counter = field(default_factory=Counter)
    pixels_per_class: Counter = field(default_factory=Counter)
    grasps_per_class: Counter = field(default_factory=Counter)
    image_grasps: int = 0  # grasps tied to no instance
    negative_grasps: int = 0
    image_sizes: Counter = field(default_factory=Counter)  # (height, width) → images
    unreadable: list[str] = field(default_factory=list)

    def rows(self) -> list[dict[str, Any]]:
        """One row per class (background first, void last) with the `COLUMNS`."""
        total = sum(self.pixels_per_class.values()) or 1
        ids = [*range(len(self.class_names)), IGNORE_INDEX]
        rows = []
        for class_id in ids:
            name = IGNORE if class_id == IGNORE_INDEX else self.class_names[class_id]
            if class_id == IGNORE_INDEX and not self.pixels_per_class[class_id]:
                continue
            rows.append(
                {
                    "class_id": class_id,
                    "class": name,
                    "images": self.images_per_class[class_id],
                    "instances": self.instances_per_class[class_id],
                    "grasps": self.grasps_per_class[class_id],
                    "pixels": self.pixels_per_class[class_id],
                    "pixel_share": round(self.pixels_per_class[class_id] / total, 6),
                }
            )
        return rows

    def to_json(self) -> dict[str, Any]:
        return {
            "dataset": self.dataset,
            "format": self.format,
            "images": self.images,
            "classes": self.rows(),
            "image_sizes": [
                {"height": h, "width": w, "images": n}
                for (h, w), n in sorted(self.image_sizes.items())
            ],
            "image_grasps": self.image_grasps,
            "negative_grasps": self.negative_grasps,
            "unreadable": self.unreadable,
        }


def _count_one(item: str) -> dict[str, Any]:
    reader = reader_state()
    try:
        sample = reader.read(item)
        sample.validate()
    except DataError as error:
        return {"error": str(error)}
    except Exception as error:  # a broken file can upset a decoder in unplanned ways
        return {"error": printable(f"{reader.source / item}: {type(error).__name__}: {error}")}
    semantic = sample.semantic if sample.semantic is not None else sample.semantic_from_instances()
    values, counts = np.unique(semantic, return_counts=True)
    pixels = {int(v): int(c) for v, c in zip(values, counts, strict=True)}
    instances = Counter(int(i.class_id) for i in sample.instances)
    grasps: Counter = Counter()
    for instance in sample.instances:
        grasps[int(instance.class_id)] += len(instance.grasps)
    return {
        "size": sample.size,
        "pixels": pixels,
        "instances": dict(instances),
        "grasps": dict(grasps),
        "image_grasps": len(sample.grasps),
        "negative_grasps": len(sample.negative_grasps),
    }


def dataset_stats(
    path: str | os.PathLike[str],
    *,
    format_name: str | None = None,
    labels: str | os.PathLike[str] | None = None,
    max_pixels: int | None = None,
    allow_outside_root: bool = False,
    read_options: dict[str, Any] | None = None,
    workers: int = 1,
) -> DatasetStats:
    name = format_name or detect_format(path)
    reader = reader_class(name)(
        path,
        labels=labels,
        max_pixels=max_pixels,
        allow_outside_root=allow_outside_root,
        **(read_options or {}),
    )
    items = reader.items()
    stats = DatasetStats(str(path), name, list(reader.class_names()))
    for result in iter_samples(reader, _count_one, items, workers=workers):
        if "error" in result:
            stats.unreadable.append(result["error"])
            continue
        stats.images += 1
        stats.image_sizes[tuple(result["size"])] += 1
        present = set(result["pixels"]) | set(result["instances"])
        for class_id in present:
            stats.images_per_class[class_id] += 1
        stats.pixels_per_class.update(result["pixels"])
        stats.instances_per_class.update(result["instances"])
        stats.grasps_per_class.update(result["grasps"])
        stats.image_grasps += result["image_grasps"]
        stats.negative_grasps += result["negative_grasps"]
    return stats


def write_csv(stats: DatasetStats, path: str | os.PathLike[str]) -> Path:
    """The per-class table as CSV (class names from the data go through `semgrasp.core.csv_safe`:
    a name that would run as a spreadsheet formula gets a leading ``'``)."""
    from semgrasp.core.atomic import atomic_write_text
    from semgrasp.core.csv_safe import csv_text

    atomic_write_text(path, csv_text(COLUMNS, stats.rows()))
    return Path(path)


def write_bar_chart(stats: DatasetStats, path: str | os.PathLike[str]) -> Path:
    """A PNG with two bar charts: instances and pixels per class (background left out)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from semgrasp.core.atomic import atomic_path

    rows = [row for row in stats.rows() if row["class_id"] not in (0, IGNORE_INDEX)]
    names = [row["class"] for row in rows]
    figure, axes = plt.subplots(1, 2, figsize=(max(8, 0.5 * len(rows) + 4), 4.5))
    for axis, key, title in (
        (axes[0], "instances", "instances per class"),
        (axes[1], "pixels", "pixels per class"),
    ):
        axis.bar(range(len(rows)), [row[key] for row in rows], color="tab:blue")
        axis.set_xticks(range(len(rows)), names, rotation=60, ha="right", fontsize=8)
        axis.set_title(title)
    figure.suptitle(f"{stats.dataset} ({stats.images} images)")
    figure.tight_layout()
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=100, format="png")
    plt.close(figure)
    return Path(path)
