"""The Jacquard dataset: ``x;y;theta;w;h`` grasp files, RGB, object mask, depth.

Files of one view ``<stem>`` = ``<view>_<object hash>``, anywhere below the dataset folder
(Jacquard keeps one folder per object): ``<stem>_RGB.png`` (1024×1024), ``<stem>_mask.png``
(the object), ``<stem>_perfect_depth.tiff`` / ``<stem>_stereo_depth.tiff`` (float32 metres),
``<stem>_grasps.txt``: one grasp a line ``x;y;theta;w;h`` — centre in pixels, ``theta`` in
**degrees, clockwise on screen** (the GG-CNN / GR-ConvNet loaders negate it), ``w`` the
opening, ``h`` the jaw size. So ``theta_semgrasp = wrap(−radians(theta))``.

The mask becomes one instance of the class ``object`` holding the grasps; the object hash is
``meta["object_id"]`` (what object-wise splits group by).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.atomic import atomic_write_text
from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_depth, read_image, read_image_size, write_depth, write_image
from semgrasp.datasets.coordinates import check_grasps
from semgrasp.datasets.formats import Option, Reader, Writer
from semgrasp.datasets.sample import BACKGROUND, DataWarning, Instance, Sample, as_grasps

RGB_SUFFIX = "_RGB.png"
MASK_SUFFIX = "_mask.png"
GRASPS_SUFFIX = "_grasps.txt"
DEPTH_SUFFIXES = {"perfect": "_perfect_depth.tiff", "stereo": "_stereo_depth.tiff"}
OBJECT_CLASS = "object"


def read_jacquard_grasps(path: str | os.PathLike[str]) -> np.ndarray:
    """(N, 5) grasps from a Jacquard ``_grasps.txt`` (``x;y;theta;w;h`` a line, degrees).

    Blank lines are skipped; a line that is not five finite numbers is a `DataError`.
    """
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise DataError(path, None, f"cannot read the grasp file ({error})") from None
    rows = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        fields = line.strip().rstrip(";").split(";")
        try:
            values = [float(field) for field in fields]
        except ValueError:
            values = []
        if len(values) != 5 or not all(math.isfinite(v) for v in values):
            raise DataError(path, f"line {number}", f"expected 'x;y;theta;w;h', got {line!r}")
        rows.append(values)
    if not rows:
        return as_grasps(None)
    array = np.asarray(rows, dtype=np.float64)
    from semgrasp.grasps.geometry import wrap_angle

    array[:, 2] = wrap_angle(-np.radians(array[:, 2]))
    return array


def _format(value: float) -> str:
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def write_jacquard_grasps(path: str | os.PathLike[str], grasps: np.ndarray) -> None:
    """Write (N, 5) grasps as ``x;y;theta;w;h`` lines (theta in degrees, Jacquard's sign)."""
    g = as_grasps(grasps, file=str(path))
    lines = [
        ";".join(_format(v) for v in (cx, cy, -math.degrees(theta), opening, jaw))
        for cx, cy, theta, opening, jaw in g
    ]
    atomic_write_text(path, "".join(line + "\n" for line in lines))


class JacquardReader(Reader):
    """Reads a Jacquard folder (module docstring): one item per ``<stem>_RGB.png``."""

    format_name = "jacquard"
    OPTIONS = (Option("depth", "depth image: perfect, stereo or none", "perfect"),)

    def __init__(self, source: str | Path, **kwargs: Any) -> None:
        super().__init__(source, **kwargs)
        if self.options["depth"] not in ("perfect", "stereo", "none"):
            raise DataError(
                None, "depth", f"must be perfect, stereo or none, got {self.options['depth']!r}"
            )

    def items(self) -> list[str]:
        return sorted(
            path.relative_to(self.source).as_posix()[: -len(RGB_SUFFIX)]
            for path in self.source.rglob(f"*{RGB_SUFFIX}")
            if path.is_file() and len(path.name) > len(RGB_SUFFIX)
        )

    def stem(self, item: str) -> str:
        return item.rsplit("/", 1)[-1]

    def _find_class_names(self) -> list[str]:
        return [BACKGROUND, OBJECT_CLASS]

    def objects(self) -> dict[str, tuple[str, str]]:
        """{stem: (object hash, "")} from the file names, for object-wise splits."""
        return {
            stem: (stem.partition("_")[2], "")
            for stem in (self.stem(item) for item in self.items())
            if stem.partition("_")[2]
        }

    def read(self, item: str) -> Sample:
        base = self.source / item
        image_path = self.confined(f"{base}{RGB_SUFFIX}")
        stem = self.stem(item)
        height, width = read_image_size(image_path, max_pixels=self.max_pixels)
        sample = Sample(
            stem=stem,
            image_file=image_path,
            image_size=(height, width),
            class_names=list(self.class_names()),
            source=str(image_path),
        )
        view, _, object_hash = stem.partition("_")
        if object_hash:
            sample.meta["object_id"] = object_hash
            sample.meta["view"] = view
        grasps_path = self.confined(f"{base}{GRASPS_SUFFIX}")
        grasps = as_grasps(None)
        if grasps_path.is_file():
            grasps = read_jacquard_grasps(grasps_path)
            check_grasps(grasps, size=(height, width), file=grasps_path, field="grasps")
        else:
            sample.warnings.append(DataWarning(str(grasps_path), None, "no grasp file", "other"))
        mask_path = self.confined(f"{base}{MASK_SUFFIX}")
        if mask_path.is_file():
            pixels = read_image(mask_path, max_pixels=self.max_pixels)
            mask = pixels.max(axis=2) > 127
            if mask.shape != (height, width):
                raise DataError(mask_path, None, f"mask {mask.shape} differs from the image")
            sample.instances.append(Instance(mask=mask, class_id=1, grasps=grasps))
        else:
            sample.grasps = grasps
        if self.options["depth"] != "none":
            depth_path = self.confined(f"{base}{DEPTH_SUFFIXES[self.options['depth']]}")
            if depth_path.is_file():
                sample.depth = read_depth(depth_path, max_pixels=self.max_pixels)
        sample.validate()
        return sample


class JacquardWriter(Writer):
    """Writes ``<stem>_RGB.png``, ``<stem>_mask.png`` (the union of the instances, 0 / 255),
    ``<stem>_perfect_depth.tiff`` (when there is depth) and ``<stem>_grasps.txt`` (every
    positive grasp) per sample, flat in the destination. Negatives, classes and separate
    instances cannot be kept (reported as lost)."""

    format_name = "jacquard"

    def write(self, sample: Sample) -> dict[str, Any]:
        stem = sample.stem
        image = sample.load_image(max_pixels=self.max_pixels)
        files = [f"{stem}{RGB_SUFFIX}", f"{stem}{GRASPS_SUFFIX}"]
        write_image(self.dest / files[0], image)
        write_jacquard_grasps(self.dest / files[1], sample.all_grasps())
        if sample.instances:
            mask = np.zeros(image.shape[:2], dtype=bool)
            for instance in sample.instances:
                mask |= instance.mask
            write_image(self.dest / f"{stem}{MASK_SUFFIX}", mask.astype(np.uint8) * 255)
            files.append(f"{stem}{MASK_SUFFIX}")
        if sample.depth is not None:
            write_depth(self.dest / f"{stem}{DEPTH_SUFFIXES['perfect']}", sample.depth)
            files.append(f"{stem}{DEPTH_SUFFIXES['perfect']}")
        lost = []
        if len(sample.negative_grasps):
            lost.append(f"{len(sample.negative_grasps)} negative grasps")
        if len(sample.instances) > 1 or len(sample.class_names) > 2:
            lost.append("separate instances and classes (one object mask is written)")
        if lost:
            sample.warnings.append(
                DataWarning(sample.source, None, "Jacquard cannot hold " + "; ".join(lost), "lost")
            )
        return {"files": files}
