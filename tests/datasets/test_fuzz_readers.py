"""Property-based fuzzing of every dataset reader (hypothesis; harness: tests/helpers/fuzzing.py).

Each strategy writes a small valid dataset of its format (images 8–32 px) and breaks up to
two of its files: JSON values of the wrong type, special numbers, missing keys, duplicate
entries, hostile paths, bad encodings, cut or random image bytes, images of the wrong mode
or size. Whatever the input, `items()` / `class_names()` / `read()` must give a sane `Sample`
or a `DataError` (a `SemgraspError` for the whole dataset), within the memory and time
limits of `fuzzing.Limits`. Budget: ``--fuzz-examples N`` (docs/development.md, Fuzzing).
"""

from __future__ import annotations

import base64
import functools
import json
import math
from collections.abc import Callable
from pathlib import PurePosixPath
from typing import Any

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from semgrasp.datasets.coco import COCOReader, encode_rle
from semgrasp.datasets.cornell import CornellReader
from semgrasp.datasets.jacquard import JacquardReader
from semgrasp.datasets.labelme import SHAPE_TYPES, LabelMeReader
from semgrasp.datasets.voc import VOCReader
from tests.helpers.fuzzing import (
    ROOT,
    WORLD,
    Case,
    Json,
    Limits,
    Lines,
    Picture,
    Spec,
    base64_blobs,
    broken_pictures,
    check_reader,
    declare_png_size,
    encode_picture,
    fuzz,
    gradient,
    mutated_case,
    nasty_numbers,
    nasty_paths,
    number_tokens,
    run_forked,
)

pytestmark = pytest.mark.fuzz

SIZES = st.tuples(st.integers(8, 32), st.integers(8, 32))  # (width, height)
IDS = st.one_of(
    st.integers(-2, 4), st.sampled_from(("1", 1.0, 1.5, math.nan, None, True, [1], {"id": 1}))
)
GRASP_VALUES = st.one_of(
    st.lists(st.lists(nasty_numbers(), max_size=6), max_size=3),
    st.sampled_from(
        ("a", [["1", "2", "3", "4", "5"]], {"cx": 1}, [1, 2, 3], [[1, 2, 3, 4, 5], [1]])
    ),
)


@st.composite
def box(draw: st.DrawFn, width: int, height: int) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` inside a `width` x `height` image, x0 < x1 and y0 < y1."""
    x0, y0 = draw(st.integers(0, width - 2)), draw(st.integers(0, height - 2))
    return x0, y0, draw(st.integers(x0 + 1, width - 1)), draw(st.integers(y0 + 1, height - 1))


def box_mask(width: int, height: int, corners: tuple[int, int, int, int]) -> np.ndarray:
    x0, y0, x1, y1 = corners
    mask = np.zeros((height, width), dtype=bool)
    mask[y0 : y1 + 1, x0 : x1 + 1] = True
    return mask


def grasp_row(corners: tuple[int, int, int, int]) -> list[float]:
    """A grasp ``[cx, cy, theta, opening, jaw]`` of a box."""
    x0, y0, x1, y1 = corners
    return [(x0 + x1) / 2, (y0 + y1) / 2, 0.3, float(x1 - x0), float(y1 - y0)]


# -- LabelMe -----------------------------------------------------------------------------------

LABELME_KINDS = (*[t for t in SHAPE_TYPES if t != "points"], "grasp", "bad")


@st.composite
def labelme_shape(draw: st.DrawFn, width: int, height: int) -> dict[str, Any]:
    """A valid shape of any type (``grasp`` / ``bad``: 4-point polygons of those labels)."""
    kind = draw(st.sampled_from(LABELME_KINDS))
    label = draw(st.sampled_from(("cup", "knife", "__ignore__", "_background_")))
    x0, y0, x1, y1 = draw(box(width, height))
    points: list[list[float]] = {
        "rectangle": [[x0, y0], [x1, y1]],
        "circle": [[x0, y0], [x1, y1]],
        "line": [[x0, y0], [x1, y1]],
        "mask": [[x0, y0], [x1, y1]],
        "linestrip": [[x0, y0], [x1, y0], [x1, y1]],
        "point": [[x0, y0]],
        "polygon": [[x0, y0], [x1, y0], [x0, y1]],
    }.get(kind, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    shape_type = "polygon" if kind in ("grasp", "bad") else kind
    shape = {
        "label": kind if kind in ("grasp", "bad") else label,
        "points": points,
        "group_id": draw(st.one_of(st.none(), st.integers(1, 3))),
        "description": "",
        "shape_type": shape_type,
        "flags": {},
    }
    if kind == "mask":
        patch = np.full((y1 - y0 + 1, x1 - x0 + 1), 255, dtype=np.uint8)
        shape["mask"] = base64.b64encode(encode_picture(patch, "L", "PNG")).decode("ascii")
    return shape


@st.composite
def labelme_cases(draw: st.DrawFn, broken: int = 2) -> Case:
    """A folder of one or two LabelMe JSONs (one in a subfolder), images beside them or
    embedded, an optional labels file; up to `broken` files broken."""
    specs: dict[str, Spec] = {}
    for stem in ("a", "sub/b")[: draw(st.integers(1, 2))]:
        width, height = draw(SIZES)
        fmt = draw(st.sampled_from(("PNG", "JPEG")))
        picture = Picture(gradient(width, height), "RGB", fmt)
        image = PurePosixPath("root", stem).with_suffix(f".{fmt.lower()}")
        image_name = image.name
        document = {
            "version": "5.5.0",
            "flags": {},
            "shapes": draw(st.lists(labelme_shape(width, height), max_size=4)),
            "imagePath": image_name,
            "imageData": None,
            "imageHeight": height,
            "imageWidth": width,
        }
        if draw(st.booleans()):
            document["imageData"] = base64.b64encode(picture.encode()).decode("ascii")
        else:
            specs[str(image)] = picture
        patch = Picture(np.full((4, 4), 255, dtype=np.uint8), "L")
        hints = (
            (("imagePath",), nasty_paths()),
            (("imageData",), base64_blobs(broken_pictures(picture))),
            (("shapes", "*", "mask"), base64_blobs(broken_pictures(patch))),
            (("shapes", "*", "points", "*", "*"), nasty_numbers()),
            (("shapes", "*", "points"), st.lists(st.lists(st.integers(-5, 40), max_size=3))),
            (("shapes", "*", "shape_type"), st.sampled_from((*SHAPE_TYPES, "Polygon", ""))),
            (("shapes", "*", "label"), st.sampled_from(("grasp", "bad", "__ignore__", "new"))),
            (("imageHeight",), st.sampled_from((height + 1, width, 0, float(height)))),
            (("imageWidth",), st.sampled_from((width + 1, height, 0, float(width)))),
        )
        specs[f"root/{stem}.json"] = Json(document, hints)
    labels = None
    if draw(st.booleans()):
        names = ("__ignore__", "_background_", "cup", "knife")
        specs["labels.txt"] = Lines(
            names, line_hint=st.sampled_from(("cup", "grasp", "_background_"))
        )
        labels = "labels.txt"
    options = {
        "grasp_labels": ("grasp",),
        "negative_grasp_labels": ("bad",),
        "oriented_rectangle_grasps": draw(st.booleans()),
    }
    return draw(mutated_case(specs, options, labels, broken=broken))


# -- COCO --------------------------------------------------------------------------------------


def uncompressed_counts(mask: np.ndarray) -> list[int]:
    """COCO's uncompressed RLE counts of a mask (column-major runs, starting with zeros)."""
    flat = mask.flatten(order="F").astype(np.int8)
    changes = np.flatnonzero(np.diff(np.concatenate([[0], flat, [1 - flat[-1]]])))
    return np.diff(np.concatenate([[0], changes])).tolist()


@st.composite
def coco_segmentation(draw: st.DrawFn, mask: np.ndarray, corners: tuple[int, ...]) -> Any:
    """The mask as a polygon, a compressed RLE or an uncompressed RLE."""
    kind = draw(st.sampled_from(("polygon", "rle", "counts")))
    x0, y0, x1, y1 = corners
    if kind == "polygon":
        return [[x0, y0, x1, y0, x1, y1, x0, y1]]
    if kind == "rle":
        return encode_rle(mask)
    return {"size": list(mask.shape), "counts": uncompressed_counts(mask)}


RLE_COUNTS = st.one_of(
    st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=30),
    st.text(max_size=8),
    st.lists(st.integers(-5, 2000), max_size=8),
    st.lists(nasty_numbers(), max_size=4),
    st.sampled_from(([2**32 + 1], [-1, 1000], "0", "ZZZZZZZZ", "\x7f\x7f")),
)
POLYGONS = st.lists(
    st.lists(st.one_of(st.integers(-40, 40), nasty_numbers()), max_size=8), max_size=2
)


@st.composite
def coco_cases(draw: st.DrawFn, broken: int = 2) -> Case:
    """``annotations.json`` with one or two images (polygon, RLE and uncompressed-RLE
    annotations, crowds, grasps, ignore masks) and ``JPEGImages/``."""
    names = draw(st.lists(st.sampled_from(("cup", "knife", "fork")), min_size=1, unique=True))
    categories: list[dict[str, Any]] = [
        {"id": k, "name": name, "supercategory": ""} for k, name in enumerate(names, 1)
    ]
    if draw(st.booleans()):
        categories.append({"id": 0, "name": "_background_", "supercategory": ""})
    specs: dict[str, Spec] = {}
    images: list[dict[str, Any]] = []
    annotations: list[dict[str, Any]] = []
    for index in range(draw(st.integers(1, 2))):
        width, height = draw(SIZES)
        fmt = draw(st.sampled_from(("JPEG", "PNG")))
        file_name = f"JPEGImages/img{index}.{fmt.lower()}"
        specs[f"root/{file_name}"] = Picture(gradient(width, height), "RGB", fmt)
        image: dict[str, Any] = {
            "id": index + 1,
            "file_name": file_name,
            "height": height,
            "width": width,
        }
        corners = draw(box(width, height))
        if draw(st.booleans()):
            image["grasps"] = [grasp_row(corners)]
        if draw(st.booleans()):
            image["ignore_mask"] = encode_rle(box_mask(width, height, corners))
        images.append(image)
        for _ in range(draw(st.integers(0, 3))):
            corners = draw(box(width, height))
            mask = box_mask(width, height, corners)
            annotation = {
                "id": len(annotations) + 1,
                "image_id": index + 1,
                "category_id": draw(st.integers(1, len(names))),
                "segmentation": draw(coco_segmentation(mask, corners)),
                "area": float(mask.sum()),
                "bbox": [corners[0], corners[1], corners[2] - corners[0], corners[3] - corners[1]],
                "iscrowd": int(draw(st.integers(0, 4)) == 4),
            }
            if draw(st.booleans()):
                annotation["grasps"] = [grasp_row(corners)]
            annotations.append(annotation)
    document = {"images": images, "annotations": annotations, "categories": categories}
    hints = (
        (("images", "*", "file_name"), st.one_of(nasty_paths(), st.just("JPEGImages/../link.jpg"))),
        (("images", "*", "id"), IDS),
        (("annotations", "*", "image_id"), IDS),
        (("annotations", "*", "category_id"), IDS),
        (("categories", "*", "id"), IDS),
        (("annotations", "*", "segmentation"), POLYGONS),
        (("annotations", "*", "segmentation", "*", "*"), nasty_numbers()),
        (("annotations", "*", "segmentation", "counts"), RLE_COUNTS),
        (("annotations", "*", "segmentation", "size"), st.lists(nasty_numbers(), max_size=3)),
        (("images", "*", "ignore_mask", "counts"), RLE_COUNTS),
        (("annotations", "*", "grasps"), GRASP_VALUES),
        (("annotations", "*", "grasps", "*", "*"), nasty_numbers()),
        (("images", "*", "grasps"), GRASP_VALUES),
        (("images", "*", "negative_grasps"), GRASP_VALUES),
    )
    specs["root/annotations.json"] = Json(document, hints)
    return draw(mutated_case(specs, broken=broken))


# -- VOC ---------------------------------------------------------------------------------------

VOC_STEMS = st.one_of(
    st.sampled_from(
        (
            "../../outside",
            "../link",
            f"{WORLD}/outside",
            "../JPEGImages/2007_000001",
            "2007_000001/../2007_000001",
            "a\x00b",
            "\ud800",
            ".",
            "..",
            "a" * 300,
        )
    ),
    st.text(max_size=12),
)


@st.composite
def voc_cases(draw: st.DrawFn, broken: int = 2) -> Case:
    """A VOC folder of one or two stems (class map, optional object map), the three split
    files and an optional ``class_names.txt``; read whole or one split."""
    own_names = draw(st.booleans())
    stems = ("2007_000001", "2007_000002")[: draw(st.integers(1, 2))]
    specs: dict[str, Spec] = {}
    for stem in stems:
        width, height = draw(SIZES)
        specs[f"root/JPEGImages/{stem}.jpg"] = Picture(gradient(width, height), "RGB", "JPEG")
        label = np.zeros((height, width), dtype=np.uint8)
        objects = np.zeros((height, width), dtype=np.uint8)
        for number in range(1, draw(st.integers(1, 3))):
            x0, y0, x1, y1 = draw(box(width, height))
            label[y0 : y1 + 1, x0 : x1 + 1] = draw(st.sampled_from((1, 2, 255)))
            objects[y0 : y1 + 1, x0 : x1 + 1] = number
        specs[f"root/SegmentationClass/{stem}.png"] = Picture(label, "P")
        if draw(st.booleans()):
            specs[f"root/SegmentationObject/{stem}.png"] = Picture(objects, "P")
    for split, members in (("train", stems[:1]), ("val", stems[1:]), ("trainval", stems)):
        specs[f"root/ImageSets/Segmentation/{split}.txt"] = Lines(members, line_hint=VOC_STEMS)
    if own_names:
        names = ("_background_", "cup", "knife")
        hint = st.sampled_from(("cup", "__ignore__", *(f"c{n}" for n in range(300))))
        specs["root/class_names.txt"] = Lines(names, line_hint=hint)
    split = draw(st.sampled_from((None, "train", "val", "trainval")))
    return draw(mutated_case(specs, {"split": split} if split else {}, broken=broken))


# -- Cornell -----------------------------------------------------------------------------------


def depth_map(width: int, height: int) -> np.ndarray:
    """HxW float32 metres, 0.5 to 1.0."""
    return (0.5 + gradient(width, height)[..., 0] / 510.0).astype(np.float32)


@st.composite
def rectangle_lines(draw: st.DrawFn, width: int, height: int) -> tuple[str, ...]:
    """Four ``x y`` corner lines per rectangle, with two decimals."""
    lines: list[str] = []
    for _ in range(draw(st.integers(0, 3))):
        x0, y0, x1, y1 = draw(box(width, height))
        lines += [f"{x:.2f} {y:.2f}" for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    return tuple(lines)


@st.composite
def point_cloud_lines(draw: st.DrawFn, width: int, height: int) -> tuple[str, ...]:
    """A PCD v0.7 ASCII cloud (``x y z rgb index``, millimetres) of a few pixels."""
    index = draw(st.lists(st.integers(0, width * height - 1), max_size=6, unique=True))
    header = ("FIELDS x y z rgb index", "SIZE 4 4 4 4 4", "TYPE F F F F U", "COUNT 1 1 1 1 1")
    rows = tuple(f"{i % width} {i // width} {700 + i} 0 {i}" for i in index)
    return (*header, f"WIDTH {len(index)}", "HEIGHT 1", f"POINTS {len(index)}", "DATA ascii", *rows)


@st.composite
def cornell_cases(draw: st.DrawFn, broken: int = 2) -> Case:
    """One or two Cornell images (flat or in a subfolder) with depth TIFF, rectangle files,
    point cloud and a z.txt; depth read from the TIFF, the point cloud or not at all."""
    folder = draw(st.sampled_from(("", "01/")))
    specs: dict[str, Spec] = {}
    image_ids = (100, 101)[: draw(st.integers(1, 2))]
    for image_id in image_ids:
        width, height = draw(SIZES)
        base = f"root/{folder}pcd{image_id:04d}"
        specs[f"{base}r.png"] = Picture(gradient(width, height))
        specs[f"{base}d.tiff"] = Picture(depth_map(width, height), "F", "TIFF")
        for suffix in ("cpos.txt", "cneg.txt"):
            lines = draw(rectangle_lines(width, height))
            specs[f"{base}{suffix}"] = Lines(lines, token_hint=number_tokens())
        specs[f"{base}.txt"] = Lines(draw(point_cloud_lines(width, height)))
    z_name = draw(st.sampled_from(("processedData/z.txt", "z.txt")))
    z_lines = tuple(f"{image_id} {image_id % 7} cup" for image_id in image_ids)
    specs[f"root/{z_name}"] = Lines(z_lines, token_hint=number_tokens())
    depth = draw(st.sampled_from(("tiff", "pcd", "none")))
    return draw(mutated_case(specs, {"depth": depth}, broken=broken))


# -- Jacquard ----------------------------------------------------------------------------------


@st.composite
def jacquard_cases(draw: st.DrawFn, broken: int = 2) -> Case:
    """One or two views of an object: RGB, mask, grasp lines, perfect and stereo depth."""
    specs: dict[str, Spec] = {}
    for view in range(draw(st.integers(1, 2))):
        width, height = draw(SIZES)
        base = f"root/1a2b3c/{view}_1a2b3c"
        corners = draw(box(width, height))
        specs[f"{base}_RGB.png"] = Picture(gradient(width, height))
        mask = box_mask(width, height, corners).astype(np.uint8) * 255
        specs[f"{base}_mask.png"] = Picture(mask, "L")
        grasps = []
        for _ in range(draw(st.integers(0, 3))):
            cx, cy, _, opening, jaw = grasp_row(draw(box(width, height)))
            theta = draw(st.integers(-90, 90))
            grasps.append(f"{cx};{cy};{theta};{opening};{jaw}")
        specs[f"{base}_grasps.txt"] = Lines(tuple(grasps), token_hint=number_tokens())
        for kind in ("perfect", "stereo"):
            specs[f"{base}_{kind}_depth.tiff"] = Picture(depth_map(width, height), "F", "TIFF")
    depth = draw(st.sampled_from(("perfect", "stereo", "none")))
    return draw(mutated_case(specs, {"depth": depth}, broken=broken))


# -- the tests ---------------------------------------------------------------------------------

READERS: dict[str, tuple[type, Callable[..., st.SearchStrategy[Any]]]] = {
    "labelme": (LabelMeReader, labelme_cases),
    "coco": (COCOReader, coco_cases),
    "voc": (VOCReader, voc_cases),
    "cornell": (CornellReader, cornell_cases),
    "jacquard": (JacquardReader, jacquard_cases),
}


@pytest.mark.parametrize("name", sorted(READERS))
def test_reader_gives_a_sample_or_a_data_error(name, fuzz_settings, tmp_path):
    reader, cases = READERS[name]
    fuzz(cases(), functools.partial(check_reader, reader), settings=fuzz_settings, workdir=tmp_path)


@pytest.mark.parametrize("name", sorted(READERS))
def test_valid_datasets_read(name, fuzz_settings, tmp_path):
    """The strategies' unbroken datasets read without any error, so the fuzzing above starts
    from valid data (and every reader reads what its format allows)."""
    reader, cases = READERS[name]
    check = functools.partial(check_reader, reader, strict=True)
    few = settings(fuzz_settings, max_examples=max(5, fuzz_settings.max_examples // 5))
    fuzz(cases(broken=0), check, settings=few, workdir=tmp_path)


# -- inputs that broke a reader (regression tests) -------------------------------------------------


def _png(width: int = 8, height: int = 8) -> bytes:
    return encode_picture(gradient(width, height), "RGB", "PNG")


def _labelme(*drop: str, **changes: Any) -> Case:
    """``root/a.json`` (no shapes, imagePath a.png) with `changes`, keys in `drop` left out,
    beside a valid 8x8 ``a.png``."""
    document = {"version": "5.5.0", "flags": {}, "shapes": [], "imagePath": "a.png"}
    document.update(imageData=None, imageHeight=8, imageWidth=8, **changes)
    document = {key: value for key, value in document.items() if key not in drop}
    return Case({f"{ROOT}/a.json": json.dumps(document).encode(), f"{ROOT}/a.png": _png()})


def _coco(image: dict[str, Any] | None = None, annotation: dict[str, Any] | None = None) -> Case:
    """One 8x8 image ``a.png`` with `image` keys changed and `annotation` (of image 1,
    category 1 ``cup``) if given."""
    images = [{"id": 1, "file_name": "a.png", "height": 8, "width": 8, **(image or {})}]
    annotations = [{"id": 1, "image_id": 1, "category_id": 1, **annotation}] if annotation else []
    categories = [{"id": 1, "name": "cup"}]
    document = {"images": images, "annotations": annotations, "categories": categories}
    return Case(
        {f"{ROOT}/annotations.json": json.dumps(document).encode(), f"{ROOT}/a.png": _png()}
    )


def _cornell(files: dict[str, bytes], options: dict[str, Any] | None = None) -> Case:
    """A valid 8x8 ``pcd0100r.png`` and `files` (name in the root → bytes)."""
    contents = {f"{ROOT}/pcd0100r.png": _png(), **{f"{ROOT}/{n}": d for n, d in files.items()}}
    return Case(contents, options or {})


_BOMB_PATCH = declare_png_size(
    encode_picture(np.full((4, 4), 255, np.uint8), "L", "PNG"), 20_000, 20_000
)
_BIG_IDAT = bytearray(_png())
_BIG_IDAT[33] = 0x7F  # the IDAT chunk's length: 2 GB

KNOWN: dict[str, tuple[str, Case]] = {
    "labelme-no-shapes-key": ("labelme", _labelme("shapes")),
    "labelme-no-shapes-key-with-labels": (
        "labelme",
        Case({**_labelme("shapes").files, "labels.txt": b"cup\n"}, labels="labels.txt"),
    ),
    "labelme-nul-in-imagePath": ("labelme", _labelme(imagePath="a\x00b.png")),
    "labelme-surrogate-in-imagePath": ("labelme", _labelme(imagePath="\ud800.png")),
    "labelme-imagePath-too-long": ("labelme", _labelme(imagePath="a" * 300 + ".png")),
    "labelme-mask-patch-claims-20000x20000": (
        "labelme",
        _labelme(
            shapes=[
                {
                    "label": "cup",
                    "points": [[1, 1], [4, 4]],
                    "shape_type": "mask",
                    "mask": base64.b64encode(_BOMB_PATCH).decode("ascii"),
                }
            ]
        ),
    ),
    "labelme-png-idat-length-2gb": (
        "labelme",
        Case({**_labelme().files, f"{ROOT}/a.png": bytes(_BIG_IDAT)}),
    ),
    "coco-category-id-list": (
        "coco",
        _coco(annotation={"category_id": [1], "segmentation": [[0, 0, 4, 0, 4, 4]]}),
    ),
    "coco-ragged-grasps": (
        "coco",
        _coco(annotation={"segmentation": [[0, 0, 4, 0, 4, 4]], "grasps": [[[0.5], 1, 1, 1, 1]]}),
    ),
    "coco-ragged-grasp-rows": (  # found by the 10 000-example run after the first fixes
        "coco",
        _coco(annotation={"segmentation": [[0, 0, 4, 0, 4, 4]], "grasps": [[1, 2, 3, 4, 5], [1]]}),
    ),
    "coco-nul-in-file_name": ("coco", _coco({"file_name": "a\x00.png"})),
    "coco-surrogate-in-file_name": ("coco", _coco({"file_name": "\ud800.png"})),
    "cornell-superscript-image-id-in-z": ("cornell", _cornell({"z.txt": "² 1 cup\n".encode()})),
    "cornell-point-index-1e300": (
        "cornell",
        _cornell(
            {"pcd0100.txt": b"FIELDS x y z index\nDATA ascii\n1 2 3 1e300\n"}, {"depth": "pcd"}
        ),
    ),
    "cornell-pcd-depth-of-a-png-claiming-10000x10000": (
        "cornell",
        Case(
            {
                f"{ROOT}/pcd0100r.png": declare_png_size(_png(), 10_000, 10_000),
                f"{ROOT}/pcd0100.txt": b"FIELDS x y z index\nDATA ascii\n",
            },
            {"depth": "pcd"},
        ),
    ),
}


@pytest.mark.parametrize("name", sorted(KNOWN))
def test_known_bad_inputs(name, tmp_path):
    """Minimal inputs that broke a reader (found by the fuzz test above, or while tuning its
    strategies), each checked as the fuzz test checks its examples."""
    reader_name, case = KNOWN[name]
    folder, scratch = tmp_path / "case", tmp_path / "scratch"
    folder.mkdir()
    scratch.mkdir()
    case.write(folder)
    check = functools.partial(check_reader, READERS[reader_name][0], case, folder)
    run_forked(check, Limits(), scratch)
