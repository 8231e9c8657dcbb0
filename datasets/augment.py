"""Augmentation: one transform moves the image and everything annotated on it.

A geometric augmentation is one 3×3 affine matrix (the convention of `semgrasp.grasps.geometry`:
homogeneous pixel coordinates, pixel centres at integers). The same matrix warps the image
(bilinear), the depth map (nearest: depth is never blended across an object's edge), the
semantic label map (nearest, padded with 255 = ignore), the instance masks and the instance
map (nearest, padded with 0), and the grasps (`transform_grasps`). Boxes are derived from the
warped masks. Instances whose mask leaves the image are dropped, and so are grasp rectangles
that no longer lie wholly inside it. Photometric augmentation (noise, colour jitter) touches
the image only.

Recipes come from the seeds: the main paper's rotation and noise (section IV-B: "image
rotation and noise addition"; it gives no magnitudes, the ones here are ours), YOLO–GG's
scaling of 640×480 samples to 320×320 with padding so nothing is distorted, translation and
rotation (seed 001, section 3.2), and colour jitter. Magnitudes are in docs/augmentation.md.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, replace
from typing import Any

import cv2
import numpy as np

from semgrasp.core.errors import SemgraspError
from semgrasp.datasets.sample import IGNORE_INDEX, Instance, Sample, as_grasps
from semgrasp.grasps.geometry import (
    inside_image,
    rotation_matrix,
    scale_matrix,
    transform_grasps,
    translation_matrix,
)


@dataclass(frozen=True)
class Recipe:
    """An augmentation recipe; zero means "off" for every field.

    `rotation_deg`: rotation drawn uniformly from ±that, about the image centre (degrees,
    counter-clockwise on screen). `translate`: shift drawn from ±that fraction of the output
    width and height. `scale`: range of an extra zoom factor. `letterbox`: output (width,
    height); the image is scaled to fit without distortion and padded. `noise_std`: std of
    Gaussian pixel noise (0–255 units), applied with probability `noise_prob`.
    `brightness`, `contrast`, `saturation`: jitter factors drawn from 1 ± that; `hue_deg`:
    hue shift from ± that. `pad_value`: the image's padding grey level.
    """

    name: str
    summary: str
    rotation_deg: float = 0.0
    translate: float = 0.0
    scale: tuple[float, float] = (1.0, 1.0)
    letterbox: tuple[int, int] | None = None
    noise_std: float = 0.0
    noise_prob: float = 1.0
    brightness: float = 0.0
    contrast: float = 0.0
    saturation: float = 0.0
    hue_deg: float = 0.0
    pad_value: int = 0


RECIPES: dict[str, Recipe] = {
    recipe.name: recipe
    for recipe in (
        Recipe(
            "paper",
            "the main paper: rotation (any angle) and Gaussian noise",
            rotation_deg=180.0,
            noise_std=8.0,
            noise_prob=0.5,
        ),
        Recipe(
            "yolo-gg",
            "YOLO-GG: 640x480 -> 320x320 letterbox, translation, rotation",
            rotation_deg=30.0,
            translate=0.1,
            letterbox=(320, 320),
            pad_value=114,
        ),
        Recipe(
            "colour",
            "colour jitter: brightness, contrast, saturation, hue",
            brightness=0.25,
            contrast=0.25,
            saturation=0.3,
            hue_deg=6.0,
        ),
    )
}


def get_recipes(names: list[str] | tuple[str, ...]) -> list[Recipe]:
    unknown = [name for name in names if name not in RECIPES]
    if unknown:
        raise SemgraspError(f"unknown recipe(s) {', '.join(unknown)} (known: {', '.join(RECIPES)})")
    return [RECIPES[name] for name in names]


def sample_rng(seed: int, stem: str, copy: int) -> np.random.Generator:
    """The generator of one augmented copy: depends only on (seed, stem, copy), so results do
    not depend on worker count or processing order."""
    return np.random.default_rng([seed, zlib.crc32(stem.encode("utf-8")), copy])


def random_geometry(
    recipes: list[Recipe], size: tuple[int, int], rng: np.random.Generator
) -> tuple[np.ndarray, tuple[int, int]]:
    """The affine matrix (3×3) and output size (height, width) for an image of `size`
    (height, width) under `recipes` (letterbox of the last recipe that has one)."""
    height, width = size
    out_w, out_h = width, height
    zoom = 1.0
    angle = 0.0
    shift = np.zeros(2)
    for recipe in recipes:
        if recipe.letterbox is not None:
            out_w, out_h = recipe.letterbox
        if recipe.rotation_deg:
            angle += math.radians(rng.uniform(-recipe.rotation_deg, recipe.rotation_deg))
        if recipe.scale != (1.0, 1.0):
            zoom *= rng.uniform(*recipe.scale)
        if recipe.translate:
            shift += rng.uniform(-recipe.translate, recipe.translate, 2)
    fit = min(out_w / width, out_h / height)
    centre_in = ((width - 1) / 2, (height - 1) / 2)
    centre_out = ((out_w - 1) / 2, (out_h - 1) / 2)
    matrix = (
        translation_matrix(shift[0] * out_w, shift[1] * out_h)
        @ translation_matrix(centre_out[0] - centre_in[0], centre_out[1] - centre_in[1])
        @ rotation_matrix(angle, centre_in)
        @ scale_matrix(fit * zoom, centre=centre_in)
    )
    return matrix, (out_h, out_w)


def _warp(
    array: np.ndarray,
    matrix: np.ndarray,
    size: tuple[int, int],
    *,
    nearest: bool,
    border: float | int,
) -> np.ndarray:
    height, width = size
    flags = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
    return cv2.warpAffine(
        array,
        matrix[:2],
        (width, height),
        flags=flags,
        borderMode=cv2.BORDER_CONSTANT,
        borderValue=border,
    )


def warp_sample(
    sample: Sample,
    matrix: np.ndarray,
    size: tuple[int, int],
    *,
    pad_value: int = 0,
    stem: str | None = None,
) -> Sample:
    """`sample` moved by `matrix` into an image of `size` (height, width)."""
    image = sample.load_image()
    warped_image = _warp(image, matrix, size, nearest=False, border=(pad_value,) * 3)
    depth = (
        None
        if sample.depth is None
        else _warp(sample.depth.astype(np.float32), matrix, size, nearest=True, border=0.0)
    )
    semantic = (
        None
        if sample.semantic is None
        else _warp(sample.semantic, matrix, size, nearest=True, border=IGNORE_INDEX)
    )
    instance_map = (
        None
        if sample.instance_map is None
        else _warp(sample.instance_map, matrix, size, nearest=True, border=0)
    )

    def kept(grasps: np.ndarray) -> np.ndarray:
        moved = transform_grasps(as_grasps(grasps), matrix)
        return moved[inside_image(moved, size, centre_only=False)]

    instances = []
    for instance in sample.instances:
        mask = _warp(instance.mask.astype(np.uint8), matrix, size, nearest=True, border=0) > 0
        if not mask.any():
            continue
        instances.append(
            Instance(
                mask=mask,
                class_id=instance.class_id,
                instance_id=instance.instance_id,
                bbox=None,
                grasps=kept(instance.grasps),
                attributes=dict(instance.attributes),
            )
        )
    meta = dict(sample.meta)
    meta["augment_matrix"] = np.asarray(matrix, dtype=np.float64).round(12).tolist()
    return replace(
        sample,
        stem=stem or sample.stem,
        image=warped_image,
        image_file=None,
        image_data=None,
        image_size=size,
        depth=depth,
        semantic=semantic,
        instances=instances,
        grasps=kept(sample.grasps),
        negative_grasps=kept(sample.negative_grasps),
        instance_map=instance_map,
        meta=meta,
        warnings=[],
    )


def photometric(image: np.ndarray, recipes: list[Recipe], rng: np.random.Generator) -> np.ndarray:
    """Colour jitter then Gaussian noise of `recipes` applied to an RGB uint8 image."""
    result = image.astype(np.float32)
    for recipe in recipes:
        if recipe.brightness or recipe.contrast:
            gain = 1.0 + rng.uniform(-recipe.contrast, recipe.contrast)
            mean = result.mean()
            result = (result - mean) * gain + mean
            result *= 1.0 + rng.uniform(-recipe.brightness, recipe.brightness)
        if recipe.saturation or recipe.hue_deg:
            hsv = cv2.cvtColor(np.clip(result, 0, 255).astype(np.uint8), cv2.COLOR_RGB2HSV)
            hsv = hsv.astype(np.float32)
            hsv[..., 0] = (hsv[..., 0] + rng.uniform(-recipe.hue_deg, recipe.hue_deg) / 2) % 180
            hsv[..., 1] *= 1.0 + rng.uniform(-recipe.saturation, recipe.saturation)
            hsv = np.clip(hsv, 0, [179, 255, 255]).astype(np.uint8)
            result = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB).astype(np.float32)
        if recipe.noise_std and rng.uniform() < recipe.noise_prob:
            result += rng.normal(0.0, recipe.noise_std, result.shape).astype(np.float32)
    return np.clip(np.round(result), 0, 255).astype(np.uint8)


def augment_sample(
    sample: Sample, recipes: list[Recipe], rng: np.random.Generator, *, stem: str | None = None
) -> Sample:
    """One augmented copy of `sample` under `recipes` (geometry first, then photometric)."""
    matrix, size = random_geometry(recipes, sample.size, rng)
    pad = next(
        (r.pad_value for r in reversed(recipes) if r.letterbox is not None or r.pad_value), 0
    )
    moved = warp_sample(sample, matrix, size, pad_value=pad, stem=stem)
    moved.image = photometric(moved.image, recipes, rng)
    moved.meta["augment_recipes"] = [recipe.name for recipe in recipes]
    return moved


class AugmentedReader:
    """A reader that yields `copies` augmented copies of each item of another reader.

    Items are ``"<item>\\x1f<copy>"``; copy ``-1`` is the original, kept unchanged when
    `keep_original`. Stems are ``<stem>_aug<copy:03d>`` (originals keep their stem). It
    follows the `semgrasp.datasets.formats.Reader` contract, so the conversion engine writes
    augmented datasets with its workers, resume and summary.
    """

    SEPARATOR = "\x1f"

    def __init__(
        self,
        base: Any,
        recipes: list[Recipe],
        *,
        copies: int,
        seed: int,
        keep_original: bool = True,
    ) -> None:
        if copies < 1:
            raise SemgraspError("--copies: at least 1")
        self.base, self.recipes, self.copies, self.seed = base, recipes, copies, seed
        self.keep_original = keep_original
        self.format_name = base.format_name

    def _split(self, item: str) -> tuple[str, int]:
        base_item, _, copy = item.rpartition(self.SEPARATOR)
        return base_item, int(copy)

    def items(self) -> list[str]:
        first = -1 if self.keep_original else 0
        return [
            f"{item}{self.SEPARATOR}{copy}"
            for item in self.base.items()
            for copy in range(first, self.copies)
        ]

    def stem(self, item: str) -> str:
        base_item, copy = self._split(item)
        stem = self.base.stem(base_item)
        return stem if copy < 0 else f"{stem}_aug{copy:03d}"

    def class_names(self) -> list[str]:
        return self.base.class_names()

    def read(self, item: str) -> Sample:
        base_item, copy = self._split(item)
        sample = self.base.read(base_item)
        if copy < 0:
            return sample
        stem = self.base.stem(base_item)
        return augment_sample(
            sample, self.recipes, sample_rng(self.seed, stem, copy), stem=self.stem(item)
        )

    def dataset_problems(self, stems: list[str]) -> list:
        return []
