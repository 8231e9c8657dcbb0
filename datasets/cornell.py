"""The Cornell grasping dataset: rectangle text files, images, depth, point clouds, z.txt.

Files of one image ``<stem>`` (``pcd0100``), anywhere below the dataset folder:

* ``<stem>r.png``: the RGB image (640×480);
* ``<stem>d.tiff``: depth, float32 metres — Cornell's usual depth image, the Euclidean distance
  ``sqrt(x² + y² + z²) / 1000`` of each point with holes inpainted (what the GG-CNN /
  GR-ConvNet tools make and read; note it is distance along the ray, not along the axis);
* ``<stem>.txt``: the point cloud (PCD v0.7 ASCII; fields include ``x y z index``, millimetres;
  pixel row = ``index // width``, column = ``index % width``; not every pixel present);
* ``<stem>cpos.txt`` / ``<stem>cneg.txt``: positive / negative rectangles, four ``x y`` lines
  each (pixels), ``p0 → p1`` the opening edge (`semgrasp.grasps.geometry.from_corners`);
* ``processedData/z.txt`` (or ``z.txt``) in the dataset folder: image id, object id, category.

Formats in the registry: ``cornell`` (depth from the TIFF when present), ``cornell-pcd`` (depth
made from the point cloud; convert it ``--to cornell`` to write the TIFFs). A rectangle with a
NaN coordinate is dropped whole and reported; the other rectangles of the file are kept.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.atomic import atomic_write_text
from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_depth, read_image_size, write_depth, write_image
from semgrasp.datasets.coordinates import absurd_points
from semgrasp.datasets.formats import Option, Reader, Writer
from semgrasp.datasets.sample import BACKGROUND, DataWarning, Sample, as_grasps

IMAGE_SUFFIX = "r.png"
DEPTH_SUFFIX = "d.tiff"
POSITIVE_SUFFIX = "cpos.txt"
NEGATIVE_SUFFIX = "cneg.txt"
Z_FILES = ("processedData/z.txt", "z.txt")
_BACKGROUND = re.compile(r"^pcdb\d+r\.png$")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf)$", re.IGNORECASE)


def read_rectangles(
    path: str | os.PathLike[str],
    *,
    problems: list[DataWarning] | None = None,
    size: tuple[int, int] | None = None,
) -> np.ndarray:
    """(N, 5) grasps from a Cornell rectangle file (four ``x y`` lines per rectangle).

    A rectangle with a NaN (or infinite) coordinate is dropped whole; each drop is reported as
    a `DataWarning` appended to `problems`, or as a Python warning when `problems` is None.
    Blank lines are ignored; a line that is not two numbers, or a count of lines that is not a
    multiple of four, is a `DataError` naming the line. With the image `size` (height,
    width), a corner absurdly far outside the image (`semgrasp.datasets.coordinates`) is a
    `DataError` naming its line.
    """
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise DataError(path, None, f"cannot read the rectangle file ({error})") from None
    points: list[tuple[float, float]] = []
    lines: list[int] = []
    for number, line in enumerate(text.splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) != 2 or not all(_NUMBER.match(f) for f in fields):
            raise DataError(path, f"line {number}", f"expected 'x y', got {line.strip()!r}")
        points.append((float(fields[0]), float(fields[1])))
        lines.append(number)
    if len(points) % 4:
        raise DataError(
            path, None, f"{len(points)} corner lines is not a whole number of rectangles (4 each)"
        )
    corners = np.asarray(points, dtype=np.float64).reshape(-1, 4, 2)
    finite = np.isfinite(corners).all(axis=(1, 2))
    for index in np.flatnonzero(~finite):
        first = lines[4 * index]
        reason = f"rectangle {index} (lines {first}-{lines[4 * index + 3]}) has a NaN; dropped"
        if problems is None:
            warnings.warn(f"{path}: {reason}", UserWarning, stacklevel=2)
        else:
            problems.append(DataWarning(str(path), f"line {first}", reason, "degenerate"))
    if size is not None:
        from semgrasp.datasets.coordinates import check_points

        absurd = absurd_points(corners, size).any(axis=1) & finite
        if absurd.any():
            index = int(np.flatnonzero(absurd)[0])
            check_points(corners[index], size=size, file=path, field=f"line {lines[4 * index]}")
    from semgrasp.grasps.geometry import from_corners

    return from_corners(corners[finite], file=str(path))


def _format_number(value: float) -> str:
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def write_rectangles(path: str | os.PathLike[str], grasps: np.ndarray) -> None:
    """Write (N, 5) grasps as a Cornell rectangle file (four ``x y`` lines each, atomically).

    Coordinates are written with 6 decimals (trailing zeros dropped), so a file written twice
    is byte-identical and a read gives the grasps back to 1e-6 pixels.
    """
    from semgrasp.grasps.geometry import to_corners

    corners = to_corners(as_grasps(grasps, file=str(path)))
    lines = [f"{_format_number(x)} {_format_number(y)}" for x, y in corners.reshape(-1, 2)]
    atomic_write_text(path, "".join(line + "\n" for line in lines))


# --- point clouds ---------------------------------------------------------------------------


def read_point_cloud(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """``(xyz (P, 3) millimetres, index (P,) int)`` from a Cornell PCD v0.7 ASCII file."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="strict")
    except (OSError, UnicodeDecodeError) as error:
        raise DataError(path, None, f"cannot read the point cloud ({error})") from None
    fields: list[str] | None = None
    body_start = None
    position = 0
    while position < len(text) and body_start is None:  # the header, line by line
        end = text.find("\n", position)
        end = len(text) if end < 0 else end + 1
        line, position = text[position:end], end
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        key = words[0].upper()
        if key == "FIELDS":
            fields = [w.lower() for w in words[1:]]
        elif key == "DATA":
            if len(words) < 2 or words[1].lower() != "ascii":
                raise DataError(path, "DATA", "only ASCII point clouds are supported")
            body_start = position
    if fields is None or body_start is None:
        raise DataError(path, None, "not a PCD file (no FIELDS / DATA header)")
    missing = [name for name in ("x", "y", "z", "index") if name not in fields]
    if missing:
        raise DataError(path, "FIELDS", f"needs x y z index, missing {', '.join(missing)}")
    try:
        values = np.array(text[body_start:].split(), dtype=np.float64)
    except ValueError:
        raise DataError(path, "DATA", "the point data holds a value that is not a number") from None
    if values.size % len(fields):
        raise DataError(path, "DATA", f"point data is not a whole number of {len(fields)}-tuples")
    table = values.reshape(-1, len(fields))
    xyz = table[:, [fields.index("x"), fields.index("y"), fields.index("z")]]
    index = table[:, fields.index("index")]
    if not np.all(np.isfinite(index)) or np.any(index < 0) or np.any(index != np.rint(index)):
        raise DataError(path, "index", "pixel indices must be non-negative integers")
    if index.size and index.max() >= 2**53:
        raise DataError(path, "index", f"pixel index {index.max():.4g} is absurd")
    return xyz, index.astype(np.int64)


def inpaint_depth(depth: np.ndarray) -> np.ndarray:
    """Fill holes (0 or NaN) of an HxW float32 depth map with OpenCV's Navier–Stokes inpainting.

    As the GG-CNN tools do: pad by one pixel (reflect), normalise by the largest value,
    inpaint with radius 1, crop, scale back.
    """
    import cv2

    depth = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    padded = cv2.copyMakeBorder(depth, 1, 1, 1, 1, cv2.BORDER_DEFAULT)
    mask = (padded == 0).astype(np.uint8)
    if not mask.any():
        return depth
    scale = float(np.abs(padded).max())
    if scale == 0:
        return depth
    filled = cv2.inpaint(padded / scale, mask, 1, cv2.INPAINT_NS)
    return (filled[1:-1, 1:-1] * scale).astype(np.float32)


def depth_from_point_cloud(
    path: str | os.PathLike[str], shape: tuple[int, int], *, measure: str = "distance"
) -> np.ndarray:
    """HxW float32 depth in metres from a Cornell point cloud, holes inpainted.

    `measure` ``"distance"`` (default, Cornell's usual depth) is ``sqrt(x² + y² + z²)/1000``
    per point; ``"z"`` is ``z/1000`` (distance along the optical axis). `shape` is (H, W);
    indices beyond it are an error.
    """
    xyz, index = read_point_cloud(path)
    height, width = shape
    if index.size and index.max() >= height * width:
        raise DataError(
            path, "index", f"pixel index {index.max()} is outside a {width}x{height} image"
        )
    if measure == "distance":
        values = np.sqrt((xyz**2).sum(axis=1)) / 1000.0
    elif measure == "z":
        values = xyz[:, 2] / 1000.0
    else:
        raise DataError(None, "pcd_depth", f"must be 'distance' or 'z', got {measure!r}")
    try:
        depth = np.zeros(height * width, dtype=np.float32)
        depth[index] = np.where(np.isfinite(values), values, 0.0)
        return inpaint_depth(depth.reshape(height, width))
    except MemoryError:
        raise DataError(
            path, None, f"not enough memory to make a {width}x{height} depth map from it"
        ) from None


# --- the dataset ---------------------------------------------------------------------------


def _sibling(image_path: Path, suffix: str) -> Path:
    return image_path.with_name(image_path.name[: -len(IMAGE_SUFFIX)] + suffix)


class CornellReader(Reader):
    """Reads a Cornell folder (module docstring): one item per ``<stem>r.png`` below it.

    Positives go to ``Sample.grasps``, negatives to ``Sample.negative_grasps``; the object id
    and category from z.txt to ``meta["object_id"]`` / ``meta["category"]``. An image without a
    ``cpos.txt`` is read with no grasps and a warning.
    """

    format_name = "cornell"
    OPTIONS = (
        Option("z_file", "the z.txt of object ids (default: processedData/z.txt if present)"),
        Option(
            "depth",
            "depth source: tiff (the <stem>d.tiff), pcd (from the point cloud) or none",
            "tiff",
        ),
        Option("pcd_depth", "point-cloud depth: distance (sqrt(x²+y²+z²)) or z", "distance"),
    )

    def __init__(self, source: str | Path, **kwargs: Any) -> None:
        super().__init__(source, **kwargs)
        if self.options["depth"] not in ("tiff", "pcd", "none"):
            raise DataError(
                None, "depth", f"must be tiff, pcd or none, got {self.options['depth']!r}"
            )
        self._objects: dict[str, tuple[str, str]] | None = None

    def items(self) -> list[str]:
        """Every ``<stem>r.png`` below the folder, except Cornell's background images
        (``pcdbXXXXr.png``, in ``backgrounds/``) and hidden folders."""
        root = self.source
        if not root.is_dir():
            raise DataError(root, None, "a Cornell dataset is a folder")
        found = []
        for path in root.rglob(f"*{IMAGE_SUFFIX}"):
            relative = path.relative_to(root)
            if (
                path.is_file()
                and len(path.name) > len(IMAGE_SUFFIX)
                and not _BACKGROUND.match(path.name)
                and not any(part.startswith(".") for part in relative.parts)
            ):
                found.append(relative.as_posix()[: -len(IMAGE_SUFFIX)])
        return sorted(found)

    def stem(self, item: str) -> str:
        return item.rsplit("/", 1)[-1]

    def _find_class_names(self) -> list[str]:
        return [BACKGROUND]

    def objects(self) -> dict[str, tuple[str, str]]:
        """{stem: (object id, category)} from z.txt, or {} when there is none."""
        if self._objects is None:
            named = self.options["z_file"]
            candidates = [Path(named)] if named else [self.source / name for name in Z_FILES]
            found = next((path for path in candidates if path.is_file()), None)
            if named and found is None:
                raise DataError(named, None, "z.txt not found")
            from semgrasp.datasets.splits import read_z_table

            self._objects = read_z_table(found) if found else {}
        return self._objects

    def read(self, item: str) -> Sample:
        listed = self.source / f"{item}{IMAGE_SUFFIX}"
        image_path = self.confined(listed)
        stem = self.stem(item)
        height, width = read_image_size(image_path, max_pixels=self.max_pixels)
        sample = Sample(
            stem=stem,
            image_file=image_path,
            image_size=(height, width),
            source=str(image_path),
        )
        depth_mode = self.options["depth"]
        if depth_mode == "tiff":
            depth_path = self.confined(_sibling(listed, DEPTH_SUFFIX))
            if depth_path.is_file():
                sample.depth = read_depth(depth_path, max_pixels=self.max_pixels)
        elif depth_mode == "pcd":
            cloud = self.confined(_sibling(listed, ".txt"))
            if not cloud.is_file():
                raise DataError(cloud, None, "point cloud not found (needed by --from cornell-pcd)")
            sample.depth = depth_from_point_cloud(
                cloud, (height, width), measure=self.options["pcd_depth"]
            )
        positives = self.confined(_sibling(listed, POSITIVE_SUFFIX))
        if positives.is_file():
            sample.grasps = read_rectangles(
                positives, problems=sample.warnings, size=(height, width)
            )
        else:
            sample.warnings.append(
                DataWarning(str(positives), None, "no positive rectangle file", "other")
            )
        negatives = self.confined(_sibling(listed, NEGATIVE_SUFFIX))
        if negatives.is_file():
            sample.negative_grasps = read_rectangles(
                negatives, problems=sample.warnings, size=(height, width)
            )
        known = self.objects().get(stem)
        if known is not None:
            sample.meta["object_id"], sample.meta["category"] = known
        sample.validate()
        return sample


class CornellPcdReader(CornellReader):
    """`CornellReader` with depth made from each image's point cloud (``depth=pcd``)."""

    format_name = "cornell-pcd"
    OPTIONS = tuple(
        Option(o.name, o.help, "pcd") if o.name == "depth" else o for o in CornellReader.OPTIONS
    )


class CornellWriter(Writer):
    """Writes ``<stem>r.png``, ``<stem>d.tiff`` (when there is depth), ``<stem>cpos.txt`` and
    ``<stem>cneg.txt`` per sample, flat in the destination, and ``z.txt`` when the samples
    carry object ids. Instance grasps join the image's positives; masks are not kept."""

    format_name = "cornell"

    def write(self, sample: Sample) -> dict[str, Any]:
        stem = sample.stem
        image_path = self.dest / f"{stem}{IMAGE_SUFFIX}"
        write_image(image_path, sample.load_image(max_pixels=self.max_pixels))
        files = [image_path.name]
        if sample.depth is not None:
            write_depth(self.dest / f"{stem}{DEPTH_SUFFIX}", sample.depth)
            files.append(f"{stem}{DEPTH_SUFFIX}")
        write_rectangles(self.dest / f"{stem}{POSITIVE_SUFFIX}", sample.all_grasps())
        write_rectangles(self.dest / f"{stem}{NEGATIVE_SUFFIX}", sample.negative_grasps)
        files += [f"{stem}{POSITIVE_SUFFIX}", f"{stem}{NEGATIVE_SUFFIX}"]
        if sample.instances or (sample.semantic is not None and sample.semantic.any()):
            sample.warnings.append(
                DataWarning(
                    sample.source,
                    "instances",
                    "Cornell keeps no masks or classes; only the grasps and image are written",
                    "lost",
                )
            )
        part: dict[str, Any] = {"files": files}
        if "object_id" in sample.meta:
            part["object"] = [str(sample.meta["object_id"]), str(sample.meta.get("category", ""))]
        return part

    def finish(self, parts: list[tuple[str, dict[str, Any]]]) -> list[Path]:
        rows = [(stem, part["object"]) for stem, part in parts if "object" in part]
        if not rows:
            return []
        target = self.dest / "z.txt"
        lines = []
        for stem, (object_id, category) in rows:
            image_id = stem[3:] if re.fullmatch(r"pcd\d{4}", stem) else stem
            lines.append(" ".join(field for field in (image_id, object_id, category) if field))
        atomic_write_text(target, "\n".join(lines) + "\n")
        return [target]
