"""Grasp-network data: sources, the network's view of an RGB-D image, masking, torch datasets.

**Sources** are sequences of `Sample`s with depth: `CornellSource` (a Cornell folder through
`semgrasp.datasets.cornell`, one item per image, its positive rectangles) and `ClutterSource`
(our COCO-with-grasps clutter: ``annotations.json`` through `semgrasp.datasets.coco`, depth
from ``depth/<stem>.tiff``, the split from ``ImageSets/Segmentation/<split>.txt``).

**The view** (`view_matrix`): a square window of side `crop_size` input pixels (default the
image's longer side, so the whole image is seen, padded) centred on the image centre, scaled
to `size`² network pixels. The window never looks at the ground truth at test time; the
reference code's crop centred on the labels' mean centre is kept only as
``legacy_gt_crop=True``, recorded in every record that uses it. Training adds a rotation
(uniform ±`rotation_deg` about the window centre), a zoom (uniform in `zoom`, > 1 magnifies)
and a shift of the window (uniform ±`translate` of its side), moving image, depth, masks and
grasps with one matrix (`semgrasp.datasets.augment.warp_sample`).

**Network input** (`network_input`, channels in this order, chosen by `inputs`): depth as
``clip((median − d) / depth_scale, −1, 1)`` where the median is over the window's valid depth
(finite, > 0) and invalid or padded pixels are 0 (so: height above the median surface in units
of `depth_scale`, 0.1 m by default); RGB as ``x / 255 − 0.5``; the target mask as 0 / 1.
Padding is neutral grey (128) and invalid depth.

**Masking** (`blank_outside`, the main paper's structure): pixels outside the target's mask
become neutral grey and their depth the support plane (`support_plane`: ``1/d = a·u + b·v + c``
fitted by trimmed least squares to the background pixels — exact for a plane seen by a pinhole
camera). With ``mask_mode="channel"`` the mask is an extra input channel instead.

**Items**: with ``mask_mode="none"`` one per image, targets all its grasps; with ``blank`` or
``channel`` one per instance that has grasps, targets that instance's grasps, masked by its
ground-truth mask. Targets are `semgrasp.grasps.grasp_maps.grasp_maps` at the network size with the
view's width normalisation `ViewSettings.width_scale` (network pixels per unit of the width
map), stored in the checkpoint and used again to decode.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from semgrasp.core.errors import DataError, SemgraspError
from semgrasp.datasets.sample import Sample, as_grasps
from semgrasp.grasps.geometry import rotation_matrix, scale_matrix, translation_matrix
from semgrasp.grasps.grasp_maps import DEFAULT_WIDTH_SCALE

INPUT_CHANNELS = {"depth": 1, "rgb": 3, "rgbd": 4, "rgbd-mask": 5}
MASK_MODES = ("none", "blank", "channel")
NEUTRAL_GREY = 128
DEFAULT_DEPTH_SCALE = 0.1  # metres per unit of the normalised depth channel
MAX_GRASPS = 512  # ground-truth rectangles per item a batch can carry (NaN-padded)


def check_inputs(inputs: str, mask_mode: str) -> int:
    """Channel count of `inputs`; refuses unknown names and a mask channel without
    ``mask_mode="channel"`` (and vice versa)."""
    if inputs not in INPUT_CHANNELS:
        raise SemgraspError(f"data.inputs: {inputs!r} is not one of {', '.join(INPUT_CHANNELS)}")
    if mask_mode not in MASK_MODES:
        raise SemgraspError(f"data.mask_mode: {mask_mode!r} is not one of {', '.join(MASK_MODES)}")
    if (inputs == "rgbd-mask") != (mask_mode == "channel"):
        raise SemgraspError(
            "data.inputs 'rgbd-mask' goes with data.mask_mode 'channel' (and only with it)"
        )
    return INPUT_CHANNELS[inputs]


# --- geometry of the view -------------------------------------------------------------------


def view_matrix(
    image_size: tuple[int, int],
    size: int,
    *,
    crop_size: float | None = None,
    centre: tuple[float, float] | None = None,
    rotation: float = 0.0,
    zoom: float = 1.0,
    shift: tuple[float, float] = (0.0, 0.0),
) -> np.ndarray:
    """The 3×3 affine matrix from image pixels to the `size`² network input.

    The window is `crop_size` pixels square (default: the longer image side) about `centre`
    (default: the image centre) moved by `shift` (pixels), rotated by `rotation` (radians,
    counter-clockwise on screen) and magnified by `zoom`.
    """
    height, width = image_size
    side = float(crop_size or max(height, width))
    cx, cy = centre if centre is not None else ((width - 1) / 2, (height - 1) / 2)
    cx, cy = cx + shift[0], cy + shift[1]
    out = (size - 1) / 2
    return (
        translation_matrix(out - cx, out - cy)
        @ rotation_matrix(rotation, (cx, cy))
        @ scale_matrix(zoom * size / side, centre=(cx, cy))
    )


def grasps_to_image(grasps: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """Grasps from network pixels back to image pixels (`matrix` = image → network)."""
    from semgrasp.grasps.geometry import transform_grasps

    return transform_grasps(as_grasps(grasps), np.linalg.inv(matrix))


def legacy_gt_centre(grasps: np.ndarray) -> tuple[float, float] | None:
    """The reference code's crop centre: the mean centre of the ground-truth rectangles."""
    g = as_grasps(grasps)
    return None if not len(g) else (float(g[:, 0].mean()), float(g[:, 1].mean()))


# --- masking --------------------------------------------------------------------------------


def valid_depth(depth: np.ndarray) -> np.ndarray:
    return np.isfinite(depth) & (depth > 0)


def support_plane(depth: np.ndarray, background: np.ndarray | None = None) -> np.ndarray:
    """H×W depth (metres) of the plane fitted to the `background` pixels' depth.

    Fits ``1/d = a·u + b·v + c`` (exact for a plane and a pinhole camera) by least squares,
    twice dropping pixels whose residual exceeds 3 × the median absolute residual. With too
    few valid background pixels (< 3, or no `background` given) every valid pixel is used; with
    none at all the result is a constant 0 (invalid).
    """
    depth = np.asarray(depth, dtype=np.float64)
    valid = valid_depth(depth)
    use = valid if background is None else valid & background
    if use.sum() < 3:
        use = valid
    if use.sum() < 3:
        return np.zeros(depth.shape, np.float32)
    rows, cols = np.nonzero(use)
    if len(rows) > 20000:  # a fit of a plane needs no more; the stride keeps it deterministic
        step = len(rows) // 20000 + 1
        rows, cols = rows[::step], cols[::step]
    design = np.column_stack([cols, rows, np.ones(len(rows))]).astype(np.float64)
    target = 1.0 / depth[rows, cols]
    keep = np.ones(len(rows), bool)
    for _ in range(3):
        coef, *_ = np.linalg.lstsq(design[keep], target[keep], rcond=None)
        residual = np.abs(design @ coef - target)
        spread = np.median(residual[keep])
        keep = residual <= 3 * spread + 1e-12
    v, u = np.mgrid[0 : depth.shape[0], 0 : depth.shape[1]]
    inverse = coef[0] * u + coef[1] * v + coef[2]
    with np.errstate(divide="ignore"):
        plane = np.where(inverse > 0, 1.0 / inverse, 0.0)
    return plane.astype(np.float32)


def blank_outside(
    image: np.ndarray,
    depth: np.ndarray | None,
    keep: np.ndarray,
    background: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """`image` and `depth` with the pixels outside `keep` removed: grey 128 and the support
    plane fitted to `background` (the pixels known to be the table)."""
    image = image.copy()
    image[~keep] = NEUTRAL_GREY
    if depth is None:
        return image, None
    plane = support_plane(depth, background)
    return image, np.where(keep, depth, plane).astype(np.float32)


def network_input(
    image: np.ndarray,
    depth: np.ndarray | None,
    mask: np.ndarray | None,
    inputs: str,
    depth_scale: float = DEFAULT_DEPTH_SCALE,
) -> np.ndarray:
    """C×S×S float32 network input of a view (module docstring for the normalisation)."""
    channels = []
    if inputs in ("depth", "rgbd", "rgbd-mask"):
        if depth is None:
            raise SemgraspError(f"inputs {inputs!r} need depth, and this image has none")
        ok = valid_depth(depth)
        median = float(np.median(depth[ok])) if ok.any() else 0.0
        normalised = np.where(ok, (median - np.nan_to_num(depth)) / depth_scale, 0.0)
        channels.append(np.clip(normalised, -1.0, 1.0)[None])
    if "rgb" in inputs:
        channels.append(image.transpose(2, 0, 1) / 255.0 - 0.5)
    if inputs.endswith("mask"):
        if mask is None:
            raise SemgraspError("inputs 'rgbd-mask' need the target's mask")
        channels.append(mask[None].astype(np.float32))
    return np.concatenate(channels).astype(np.float32)


def prepare_view(
    sample: Sample,
    matrix: np.ndarray,
    size: int,
    inputs: str,
    *,
    mask: np.ndarray | None = None,
    depth_scale: float = DEFAULT_DEPTH_SCALE,
) -> tuple[np.ndarray, Sample]:
    """Warp `sample` (image, depth, grasps, `mask` as its only instance) by `matrix` into the
    network view; returns ``(input C×S×S, warped sample)``. The warped sample's ``grasps``
    are the grasps that stay wholly inside the view."""
    from semgrasp.datasets.augment import warp_sample
    from semgrasp.datasets.sample import Instance

    instances = [] if mask is None else [Instance(mask=mask, class_id=1, instance_id=1)]
    moved = warp_sample(
        replace(sample, instances=instances, semantic=None, instance_map=None),
        matrix,
        (size, size),
        pad_value=NEUTRAL_GREY,
    )
    view_mask = None
    if mask is not None:
        view_mask = moved.instances[0].mask if moved.instances else np.zeros((size, size), bool)
    return network_input(moved.image, moved.depth, view_mask, inputs, depth_scale), moved


# --- sources --------------------------------------------------------------------------------


def _read_split(file: Path) -> list[str]:
    if not file.is_file():
        raise DataError(file, None, "split file not found")
    return [line.strip() for line in file.read_text(encoding="utf-8").splitlines() if line.strip()]


class ClutterSource:
    """Samples of our clutter data (COCO with grasps + ``depth/<stem>.tiff``), one split.

    `split` names ``ImageSets/Segmentation/<split>.txt``; None takes every image; a list
    takes those stems.
    """

    def __init__(
        self,
        root: str | os.PathLike[str],
        split: str | Sequence[str] | None = None,
        *,
        max_pixels: int | None = None,
    ) -> None:
        from semgrasp.datasets.coco import COCOReader

        self.root = Path(root)
        self.reader = COCOReader(self.root, max_pixels=max_pixels)
        self.max_pixels = max_pixels
        by_stem = {self.reader.stem(item): item for item in self.reader.items()}
        if split is None:
            stems = sorted(by_stem)
        elif isinstance(split, str):
            stems = _read_split(self.root / "ImageSets" / "Segmentation" / f"{split}.txt")
        else:
            stems = list(split)
        missing = [stem for stem in stems if stem not in by_stem]
        if missing:
            raise DataError(self.reader.json_file, "images", f"no image for stems {missing[:5]}")
        self.items = [by_stem[stem] for stem in stems]
        self.stems = stems

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> Sample:
        from semgrasp.core.image_io import read_depth
        from semgrasp.core.paths import resolve_data_path

        sample = self.reader.read(self.items[index])
        depth_file = resolve_data_path(
            f"depth/{sample.stem}.tiff", base=self.root, root=self.root, file=self.root
        )
        if not depth_file.is_file():
            raise DataError(depth_file, None, "depth image not found (clutter data need depth/)")
        sample.depth = read_depth(depth_file, max_pixels=self.max_pixels)
        return sample

    def class_names(self) -> list[str]:
        return list(self.reader.class_names())


class CornellSource:
    """Samples of a Cornell folder (`semgrasp.datasets.cornell`), optionally some stems."""

    def __init__(
        self,
        root: str | os.PathLike[str],
        stems: Sequence[str] | None = None,
        *,
        max_pixels: int | None = None,
        **options: Any,
    ) -> None:
        from semgrasp.datasets.cornell import CornellReader

        self.root = Path(root)
        self.reader = CornellReader(self.root, max_pixels=max_pixels, **options)
        by_stem = {self.reader.stem(item): item for item in self.reader.items()}
        stems = sorted(by_stem) if stems is None else list(stems)
        missing = [stem for stem in stems if stem not in by_stem]
        if missing:
            raise DataError(self.root, "stems", f"not in the Cornell folder: {missing[:5]}")
        self.items = [by_stem[stem] for stem in stems]
        self.stems = stems

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> Sample:
        sample = self.reader.read(self.items[index])
        if sample.depth is None:
            raise DataError(sample.source, "depth", "no depth image (pcdXXXXd.tiff)")
        return sample

    def class_names(self) -> list[str]:
        return list(self.reader.class_names())


# --- the torch dataset ----------------------------------------------------------------------


@dataclass(frozen=True)
class ViewSettings:
    """How images become network inputs (module docstring). Lengths in pixels, angles in
    degrees; `zoom` > 1 magnifies; `translate` is a fraction of the window side."""

    size: int = 224
    inputs: str = "rgbd"
    mask_mode: str = "none"
    crop_size: int | None = None
    depth_scale: float = DEFAULT_DEPTH_SCALE
    legacy_gt_crop: bool = False
    rotation_deg: float = 0.0
    zoom: tuple[float, float] = (1.0, 1.0)
    translate: float = 0.0
    width_scale: float = DEFAULT_WIDTH_SCALE
    centre_on_mask: bool = False

    def matrix(
        self,
        image_size: tuple[int, int],
        grasps: np.ndarray | None = None,
        rng: np.random.Generator | None = None,
        mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """The view of an image; random augmentation when `rng` is given; the labels are
        looked at only with `legacy_gt_crop`. With `centre_on_mask` the window is centred on
        the centroid of the target's `mask` (the segmented one at test time) instead of the
        image centre, so a `crop_size` window keeps the target at full resolution."""
        centre = legacy_gt_centre(grasps) if self.legacy_gt_crop and grasps is not None else None
        if self.centre_on_mask and mask is not None and np.any(mask):
            rows, cols = np.nonzero(mask)
            centre = (float(cols.mean()), float(rows.mean()))
        rotation, zoom, shift = 0.0, 1.0, (0.0, 0.0)
        if rng is not None:
            rotation = math.radians(rng.uniform(-self.rotation_deg, self.rotation_deg))
            zoom = float(rng.uniform(*self.zoom))
            side = self.crop_size or max(image_size)
            shift = tuple(rng.uniform(-self.translate, self.translate, 2) * side)
        return view_matrix(
            image_size,
            self.size,
            crop_size=self.crop_size,
            centre=centre,
            rotation=rotation,
            zoom=zoom,
            shift=shift,
        )


class GraspDataset:
    """Items of a source for a grasp network: a dict of ``input`` (C×S×S float32), ``targets``
    (the codec's: ``{"maps": 4×S×S quality, cos 2θ, sin 2θ, width}`` for grasp maps),
    ``grasps`` (MAX_GRASPS×5, the item's ground truth in *image* pixels, NaN-padded),
    ``count``, ``matrix`` (image → network, 3×3 float64) and ``index``. Training items are
    augmented from (seed, epoch, index).

    The targets are the `codec`'s (`semgrasp.grasps.codecs`; default: grasp maps of the view's
    `width_scale`), made from the grasps wholly inside the view, each with its instance's class
    id (`grasp_class_ids`; 0 in a per-object item): ``maps`` for grasp maps, ``anchors`` (the
    `encode_grasps` arrays) for an anchor detector, which takes whole images only."""

    def __init__(
        self,
        source: Sequence[Sample],
        view: ViewSettings,
        *,
        train: bool,
        seed: int = 0,
        codec: Any | None = None,
    ) -> None:
        from semgrasp.grasps.codecs import MapsCodec

        check_inputs(view.inputs, view.mask_mode)
        codec = MapsCodec(view.width_scale) if codec is None else codec
        if codec.whole_images and view.mask_mode != "none":
            raise SemgraspError(
                f"{codec.kind} targets take every grasp of an image (mask_mode none), "
                f"not mask_mode {view.mask_mode!r}"
            )
        self.source, self.view, self.train, self.seed = source, view, train, seed
        self.codec = codec
        self.epoch = 0
        self.entries: list[tuple[int, int | None]] = []
        if view.mask_mode == "none":
            self.entries = [(index, None) for index in range(len(source))]
        else:
            for index in range(len(source)):
                sample = source[index]
                self.entries += [
                    (index, k) for k, inst in enumerate(sample.instances) if len(inst.grasps)
                ]
        if not self.entries:
            raise SemgraspError("the grasp data hold no item with grasps")

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return len(self.entries)

    def item_sample(self, index: int) -> tuple[Sample, np.ndarray, np.ndarray | None]:
        """(sample as the network sees it before the view: blanked for ``blank``, ground
        truth grasps of the item (image pixels), the item's mask or None)."""
        sample_index, instance = self.entries[index]
        sample = self.source[sample_index]
        sample.load_image()
        if instance is None:
            return sample, sample.all_grasps(), None
        target = sample.instances[instance]
        if self.view.mask_mode == "blank":
            background = None if sample.semantic is None else sample.semantic == 0
            image, depth = blank_outside(sample.image, sample.depth, target.mask, background)
            sample = replace(sample, image=image, depth=depth)
        return sample, as_grasps(target.grasps), target.mask

    def __getitem__(self, index: int) -> dict[str, Any]:
        return self.build_item(index, *self.item_sample(index))

    def build_item(
        self, index: int, sample: Sample, grasps: np.ndarray, mask: np.ndarray | None
    ) -> dict[str, Any]:
        """The item of `index` from its `item_sample` parts (no file reading)."""
        import torch

        from semgrasp.grasps.geometry import inside_image, transform_grasps

        if len(grasps) > MAX_GRASPS:
            raise DataError(sample.source, "grasps", f"more than {MAX_GRASPS} grasps in one item")
        rng = None
        if self.train:
            rng = np.random.default_rng([self.seed, self.epoch, index])
        matrix = self.view.matrix(sample.size, grasps, rng, mask)
        inputs, moved = prepare_view(
            replace(sample, grasps=grasps, negative_grasps=np.zeros((0, 5))),
            matrix,
            self.view.size,
            self.view.inputs,
            mask=mask if self.view.mask_mode == "channel" else None,
            depth_scale=self.view.depth_scale,
        )
        size = self.view.size
        view_grasps = transform_grasps(as_grasps(grasps), matrix)
        inside = inside_image(view_grasps, (size, size), centre_only=False)
        classes = grasp_class_ids(sample) if mask is None else np.zeros(len(grasps), np.int64)
        targets = _tensors(self.codec.targets(view_grasps[inside], classes[inside], size))
        padded = np.full((MAX_GRASPS, 5), np.nan)
        padded[: len(grasps)] = grasps
        return {
            "input": torch.from_numpy(inputs),
            "targets": targets,
            "grasps": torch.from_numpy(padded),
            "count": len(grasps),
            "matrix": torch.from_numpy(matrix),
            "index": index,
        }


def _tensors(value: Any) -> Any:
    """Numpy arrays (in nested dicts) as torch tensors."""
    import torch

    if isinstance(value, dict):
        return {key: _tensors(item) for key, item in value.items()}
    return torch.from_numpy(np.ascontiguousarray(value))


def decode_outputs(
    codec: Any,
    outputs: Any,
    matrices: Any,
    *,
    top_k: int = 1,
    keep: Sequence[np.ndarray | None] | None = None,
    target_class: int | None = None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per item of a batch of raw network `outputs`, ``(grasps (K, 5) in image pixels,
    scores)``: decoded by `codec` (`semgrasp.grasps.codecs`) in the view, then taken back to
    the image by each item's image → view `matrices` (N×3×3)."""
    import torch

    matrices = np.asarray(matrices.cpu() if torch.is_tensor(matrices) else matrices, np.float64)
    decoded = codec.decode(outputs, top_k=top_k, keep=keep, target_class=target_class)
    return [
        (grasps_to_image(grasps, matrix), scores)
        for (grasps, scores), matrix in zip(decoded, matrices, strict=True)
    ]


def grasp_class_ids(sample: Sample) -> np.ndarray:
    """(N,) int64 class id of each grasp of ``sample.all_grasps()``, in its order: 0 for the
    per-image grasps (no object), the instance's class id for an instance's grasps."""
    parts = [np.zeros(len(as_grasps(sample.grasps)), np.int64)]
    parts += [np.full(len(as_grasps(i.grasps)), i.class_id, np.int64) for i in sample.instances]
    return np.concatenate(parts)
