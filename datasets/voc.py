"""PASCAL VOC segmentation: reader and writer.

Layout (what `torchvision.datasets.VOCSegmentation` reads, with this folder as its
``VOCdevkit/VOC2012``)::

    JPEGImages/<stem>.jpg
    SegmentationClass/<stem>.png     mode P, VOC palette; 0 background, 1..N classes, 255 void
    SegmentationObject/<stem>.png    mode P; 0 none, 1..K instance ids
    ImageSets/Segmentation/{train,val,trainval}.txt   one stem a line
    class_names.txt                  _background_ then the classes, one a line
    SegmentationClassVisualization/<stem>.jpg         optional overlays (``viz=true``)

Reading (the API other parts use, e.g. training)::

    reader = VOCReader(root, split="train")   # split: None = every labelled image
    for stem in reader.items():
        sample = reader.read(stem)             # Sample: image_file, semantic, instances

Instances come from SegmentationObject: one per object id and class (an object whose pixels
carry two classes becomes two instances); class pixels in no object, or every class when
SegmentationObject is absent, become one instance per class (``attributes["from"] =
"semantic"``), so the instances always reproduce the class map. Written SegmentationObject
maps hold 0 (not 255) on void pixels, as the labelme app writes them.
"""

from __future__ import annotations

import zlib
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.atomic import atomic_path, atomic_write_text
from semgrasp.core.errors import DataError
from semgrasp.core.image_io import read_image_size, write_image
from semgrasp.core.paths import check_name
from semgrasp.datasets.formats import Option, Reader, Writer, parse_bool, read_labels_file
from semgrasp.datasets.image_output import write_sample_image
from semgrasp.datasets.sample import BACKGROUND, IGNORE_INDEX, DataWarning, Instance, Sample

VOC_CLASSES = (
    BACKGROUND,
    "aeroplane",
    "bicycle",
    "bird",
    "boat",
    "bottle",
    "bus",
    "car",
    "cat",
    "chair",
    "cow",
    "diningtable",
    "dog",
    "horse",
    "motorbike",
    "person",
    "pottedplant",
    "sheep",
    "sofa",
    "train",
    "tvmonitor",
)
SPLITS = ("train", "val", "trainval")


def voc_colormap(count: int = 256) -> np.ndarray:
    """The VOC palette: (count, 3) uint8, colour bits of the label index interleaved.

    Index 0 is black, 1 dark red, 255 [224, 224, 192] (the void colour of VOC's PNGs).
    """
    colours = np.zeros((count, 3), dtype=np.uint8)
    for index in range(count):
        value, r, g, b = index, 0, 0, 0
        for bit in range(8):
            r |= ((value >> 0) & 1) << (7 - bit)
            g |= ((value >> 1) & 1) << (7 - bit)
            b |= ((value >> 2) & 1) << (7 - bit)
            value >>= 3
        colours[index] = (r, g, b)
    return colours


_PALETTE = voc_colormap().flatten().tolist()


# zlib settings of the label PNGs. Label maps are long runs of one value: zlib's run-length
# strategy (Z_RLE) encodes them faster and smaller than Pillow's default (level 6, default
# strategy) or level 3 alone (the 240 label maps of `semgrasp bench convert`'s 120 LabelMe
# images: 0.16 s / 415 kB vs 0.31 s / 432 kB and 0.26 s / 513 kB; docs/convert.md).
LABEL_PNG_OPTIONS = {"compress_level": 3, "compress_type": zlib.Z_RLE}


def write_palette_png(path: Path, label: np.ndarray) -> None:
    """Write an HxW uint8 map as a mode-P PNG with the VOC palette, atomically."""
    from PIL import Image

    image = Image.fromarray(np.ascontiguousarray(label, dtype=np.uint8), mode="P")
    image.putpalette(_PALETTE)
    with atomic_path(path) as temporary:
        image.save(temporary, format="PNG", **LABEL_PNG_OPTIONS)


def read_label_png(path: Path, *, max_pixels: int | None = None) -> np.ndarray:
    """An HxW uint8 label map from a palette or greyscale PNG (indices, not colours)."""
    from PIL import Image

    read_image_size(path, max_pixels=max_pixels)  # existence, readability and pixel guard
    try:
        with Image.open(path) as image:
            if image.mode not in ("P", "L"):
                raise DataError(
                    path,
                    None,
                    f"a label PNG must be palette (P) or greyscale (L), not {image.mode}",
                )
            return np.asarray(image, dtype=np.uint8).copy()
    except (OSError, ValueError) as error:
        raise DataError(path, None, f"not a readable label PNG ({error})") from None


def overlay(image: np.ndarray, label: np.ndarray, alpha: float = 0.5) -> np.ndarray:
    """The image with labelled pixels tinted by their VOC palette colour (void in grey)."""
    colours = voc_colormap()[label]
    blended = image.astype(np.float32) * (1 - alpha) + colours.astype(np.float32) * alpha
    out = np.where((label > 0)[..., None], blended, image.astype(np.float32))
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


class VOCReader(Reader):
    """A VOC segmentation folder; items are stems (of one split, or of every labelled image)."""

    format_name = "voc"
    OPTIONS = (Option("split", "read only the stems of ImageSets/Segmentation/<split>.txt"),)

    def split_file(self, split: str) -> Path:
        check_name(split, field="split")
        return self.source / "ImageSets" / "Segmentation" / f"{split}.txt"

    def split_stems(self, split: str) -> list[str]:
        """The stems listed in ``ImageSets/Segmentation/<split>.txt``, in file order."""
        path = self.confined(self.split_file(split))
        try:
            lines = path.read_text(encoding="utf-8").split()
        except (OSError, UnicodeDecodeError) as error:
            raise DataError(path, None, f"cannot read the split file ({error})") from None
        return list(dict.fromkeys(lines))

    def items(self) -> list[str]:
        if not (self.source / "SegmentationClass").is_dir():
            raise DataError(self.source, "SegmentationClass", "not a VOC folder (no such folder)")
        split = self.options["split"]
        if split:
            return self.split_stems(split)
        return sorted(p.stem for p in (self.source / "SegmentationClass").glob("*.png"))

    def stem(self, item: str) -> str:
        return item

    def _find_class_names(self) -> list[str]:
        if self.labels is not None:
            return read_labels_file(self.labels)
        names_file = self.source / "class_names.txt"
        if names_file.is_file():
            return read_labels_file(names_file)
        return list(VOC_CLASSES)

    def read(self, item: str) -> Sample:
        split = self.options["split"]
        stem = check_name(item, file=self.split_file(split) if split else None, field="stem")
        image_file = self.confined(self.source / "JPEGImages" / f"{stem}.jpg")
        class_file = self.confined(self.source / "SegmentationClass" / f"{stem}.png")
        if not image_file.is_file():
            raise DataError(image_file, None, "image file not found")
        if not class_file.is_file():
            raise DataError(class_file, None, "label file not found")
        size = read_image_size(image_file, max_pixels=self.max_pixels)
        semantic = read_label_png(class_file, max_pixels=self.max_pixels)
        if semantic.shape != size:
            raise DataError(
                class_file,
                None,
                f"label map {semantic.shape[1]}x{semantic.shape[0]} does not match the image "
                f"{size[1]}x{size[0]}",
            )
        class_names = self.class_names()
        values = np.unique(semantic)
        unknown = [int(v) for v in values if v != IGNORE_INDEX and v >= len(class_names)]
        if unknown:
            raise DataError(
                class_file,
                None,
                f"label value(s) {unknown} are not classes of class_names.txt "
                f"(0..{len(class_names) - 1}, 255 void)",
            )
        object_file = self.confined(self.source / "SegmentationObject" / f"{stem}.png")
        objects = None
        if object_file.is_file():
            objects = read_label_png(object_file, max_pixels=self.max_pixels)
            if objects.shape != size:
                raise DataError(object_file, None, "size does not match the image")
        sample = Sample(
            stem=stem,
            image_file=image_file,
            image_size=size,
            semantic=semantic,
            instances=_instances(semantic, objects),
            class_names=list(class_names),
            source=str(class_file),
        )
        for index, instance in enumerate(sample.instances):
            if not instance.mask.any():
                sample.warnings.append(
                    DataWarning(str(class_file), f"instances[{index}]", "empty mask", "empty_mask")
                )
        return sample

    def dataset_problems(self, stems: list[str]) -> list[DataWarning]:
        problems = []
        known = set(stems)
        for split in SPLITS:
            path = self.split_file(split)
            if not path.is_file():
                continue
            missing = [s for s in self.split_stems(split) if s not in known]
            if missing:
                shown = ", ".join(missing[:5]) + (" …" if len(missing) > 5 else "")
                problems.append(
                    DataWarning(
                        str(path),
                        None,
                        f"{len(missing)} stem(s) with no labelled image: {shown}",
                        "missing_stem",
                    )
                )
        return problems


def _instances(semantic: np.ndarray, objects: np.ndarray | None) -> list[Instance]:
    """Instances reproducing `semantic` (see the module docstring), ids from `objects`."""
    labelled = (semantic != 0) & (semantic != IGNORE_INDEX)
    instances: list[Instance] = []
    covered = np.zeros(semantic.shape, dtype=bool)
    next_id = 1
    if objects is not None:
        for object_id in np.unique(objects[labelled]):
            if object_id in (0, IGNORE_INDEX):
                continue
            inside = (objects == object_id) & labelled
            for n, class_id in enumerate(np.unique(semantic[inside])):
                mask = inside & (semantic == class_id)
                number = int(object_id) if n == 0 else 0  # split-off parts are numbered below
                instances.append(Instance(mask=mask, class_id=int(class_id), instance_id=number))
                covered |= mask
        next_id = int(objects[objects != IGNORE_INDEX].max(initial=0)) + 1
    rest = labelled & ~covered
    for class_id in np.unique(semantic[rest]):
        instances.append(
            Instance(
                mask=rest & (semantic == class_id),
                class_id=int(class_id),
                instance_id=0,
                attributes={"from": "semantic"},
            )
        )
    for instance in instances:
        if instance.instance_id == 0:
            instance.instance_id = next_id
            next_id += 1
    return instances


class VOCWriter(Writer):
    """Writes the layout of the module docstring; splits from `val_fraction` and `seed`."""

    format_name = "voc"
    OPTIONS = (
        Option("val_fraction", "fraction of images in val.txt (0: all in train)", 0.1, float),
        Option("seed", "seed of the image-wise split", 0, int),
        Option("viz", "also write SegmentationClassVisualization overlays", False, parse_bool),
    )

    def __init__(self, dest: str | Path, class_names: list[str], **options: Any) -> None:
        super().__init__(dest, class_names, **options)
        if len(self.class_names) > IGNORE_INDEX:
            raise DataError(
                None,
                "class_names",
                f"{len(self.class_names) - 1} classes do not fit VOC's 8-bit PNGs "
                f"(at most {IGNORE_INDEX - 1} besides the background; 255 is void)",
            )
        if not 0.0 <= self.options["val_fraction"] < 1.0:
            raise DataError(None, "val_fraction", "must lie in [0, 1)")

    def write(self, sample: Sample) -> dict[str, Any]:
        stem = sample.stem
        files = [f"JPEGImages/{stem}.jpg", f"SegmentationClass/{stem}.png"]
        semantic = (
            sample.semantic if sample.semantic is not None else sample.semantic_from_instances()
        )
        objects = None
        if sample.instances or sample.instance_map is not None:
            painted = sample.painted_instance_map()
            if painted.max(initial=0) >= IGNORE_INDEX:
                raise DataError(
                    sample.source,
                    "instances",
                    f"instance id {int(painted.max())} does not fit SegmentationObject's 8-bit "
                    f"PNG (at most {IGNORE_INDEX - 1} instances)",
                )
            objects = painted.astype(np.uint8)
            objects[semantic == IGNORE_INDEX] = 0
            files.append(f"SegmentationObject/{stem}.png")
        if sample.all_grasps().size or sample.negative_grasps.size:
            sample.warnings.append(
                DataWarning(sample.source, "grasps", "VOC cannot hold grasps; dropped", "lost")
            )
        write_sample_image(sample, self.dest / files[0], max_pixels=self.max_pixels)
        write_palette_png(self.dest / files[1], semantic)
        if objects is not None:
            write_palette_png(self.dest / files[2], objects)
        if self.options["viz"]:
            files.append(f"SegmentationClassVisualization/{stem}.jpg")
            image = sample.load_image(max_pixels=self.max_pixels)
            write_image(self.dest / files[-1], overlay(image, semantic))
        return {"files": files}

    def finish(self, parts: list[tuple[str, dict[str, Any]]]) -> list[Path]:
        from semgrasp.datasets.splits import image_wise_split

        stems = [stem for stem, _ in parts]
        fraction = self.options["val_fraction"]
        if fraction > 0 and len(stems) >= 2:
            train, val = image_wise_split(stems, fraction, self.options["seed"])
        else:
            train, val = sorted(stems), []
        folder = self.dest / "ImageSets" / "Segmentation"
        written = []
        for name, members in (("train", train), ("val", val), ("trainval", sorted(stems))):
            path = folder / f"{name}.txt"
            atomic_write_text(path, "".join(f"{stem}\n" for stem in members))
            written.append(path)
        names = self.dest / "class_names.txt"
        atomic_write_text(names, "\n".join(self.class_names) + "\n")
        written.append(names)
        return written
