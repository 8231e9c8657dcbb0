"""semgrasp predict grasp: the target's best grasp in an RGB-D image, as JSON and a figure."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument("image", help="an RGB image, or a folder of them")
    parser.add_argument(
        "--depth",
        required=True,
        help="its depth TIFF (float32, metres); for a folder of images, the folder of their "
        "<stem>.tiff depth maps (synth's depth/)",
    )
    parser.add_argument("--target", help="target class name (needs --seg unless --mask-mode none)")
    parser.add_argument("--grasp", required=True, help="train grasp checkpoint (or zoo:NAME)")
    parser.add_argument("--seg", help="train seg checkpoint (the segmenter)")
    parser.add_argument(
        "--mask-mode",
        choices=("none", "blank", "channel"),
        help="default: the mode the grasp network was trained with (from its checkpoint)",
    )
    add_device_argument(parser)
    parser.add_argument(
        "--out",
        default="predictions",
        help="folder for <stem>.grasp.json and <stem>.grasp.png (default ./predictions)",
    )
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")


def _pairs(image: Path, depth: Path) -> list[tuple[Path, Path]]:
    """(image, depth) files: one pair, or every image of a folder with ``<stem>.tiff``."""
    from semgrasp.commands.arguments import folder_images
    from semgrasp.errors import SemgraspError

    if not image.exists():
        raise SemgraspError(f"{image}: no such file or folder")
    if not image.is_dir():
        return [(image, depth)]
    if not depth.is_dir():
        raise SemgraspError(f"--depth {depth}: for a folder of images, give the depth folder")
    return [(path, depth / f"{path.stem}.tiff") for path in folder_images(image)]


def read_depth_map(path: Path, max_pixels: int | None):
    """A depth map (float or 16-bit image); an 8-bit or colour image is refused by name."""
    from PIL import Image

    from semgrasp.errors import DataError
    from semgrasp.image_io import read_depth

    try:
        with Image.open(path) as image:
            mode = image.mode
    except OSError as error:
        raise DataError(path, None, f"not a readable depth image ({error})") from None
    if mode not in ("F", "I", "I;16", "I;16B"):
        raise DataError(
            path, None, f"a {mode} image, not a depth map (a float32 TIFF in metres, --depth)"
        )
    return read_depth(path, max_pixels=max_pixels)


def write_figure(path: Path, rgb, result) -> None:
    """The paper's Fig. 10 panels: quality, angle, width (network view) and the grasp drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from semgrasp.atomic import atomic_path
    from semgrasp.geometry import to_corners

    figure, axes = plt.subplots(1, 4, figsize=(13, 3.4))
    panels = (
        ("quality", "magma", (0, 1)),
        ("angle", "hsv", (-np.pi / 2, np.pi / 2)),
        ("width", "viridis", (0, None)),
    )
    for axis, (name, cmap, (low, high)) in zip(axes, panels, strict=False):
        if name in result.maps:
            shown = axis.imshow(result.maps[name], cmap=cmap, vmin=low, vmax=high)
            figure.colorbar(shown, ax=axis, fraction=0.046)
        axis.set_title({"angle": "angle (rad)", "width": "width (px)"}.get(name, name))
    axes[3].imshow(rgb)
    if result.grasp is not None:
        corners = to_corners(result.grasp[None])[0]
        closed = np.vstack([corners, corners[:1]])
        axes[3].plot(closed[:, 0], closed[:, 1], "r-", linewidth=1.5)
        axes[3].set_title(f"grasp (quality {result.quality:.2f})")
    else:
        axes[3].set_title("no grasp")
    for axis in axes:
        axis.axis("off")
    figure.tight_layout()
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=100)
    plt.close(figure)


def run(args: argparse.Namespace) -> int:
    from semgrasp.atomic import atomic_write_json
    from semgrasp.checkpoint import load_checkpoint
    from semgrasp.distributed import pick_device
    from semgrasp.errors import SemgraspError
    from semgrasp.image_io import read_image
    from semgrasp.task_grasp_pipeline import TaskGraspPipeline

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one
    pairs = _pairs(Path(args.image), Path(args.depth))
    trained = load_checkpoint(args.grasp).get("grasp_view", {}).get("mask_mode", "none")
    mask_mode = args.mask_mode or trained
    if mask_mode != "none" and not args.seg:
        raise SemgraspError(
            f"--grasp {args.grasp} predicts with mask mode {mask_mode!r} (how it was trained): "
            "it needs the target's mask; pass --seg SEG_CHECKPOINT and --target CLASS, or "
            "--mask-mode none"
        )
    if mask_mode != "none" and not args.target:
        raise SemgraspError(f"mask mode {mask_mode!r} grasps a target: pass --target CLASS")
    pipeline = TaskGraspPipeline.from_checkpoints(
        args.seg,  # loaded (and checked) even where mask mode none leaves it unused
        args.grasp,
        mask_mode,
        device=args.device,
        segmenter_option="--seg",
    )
    out = Path(args.out)
    failed = 0
    for image_path, depth_path in pairs:
        try:
            rgb = read_image(image_path, max_pixels=args.max_pixels)
            depth = read_depth_map(depth_path, args.max_pixels)
            result = pipeline.predict(rgb, depth, args.target)
        except SemgraspError as error:  # this image: the others are still predicted
            print(f"skipped: {error}")
            failed += 1
            continue
        target = out / f"{image_path.stem}.grasp.json"
        atomic_write_json(
            target,
            {
                "image": str(image_path),
                "depth": str(depth_path),
                "target": args.target,
                "mask_mode": mask_mode,
                "grasp": None if result.grasp is None else [float(v) for v in result.grasp],
                "grasp_columns": ["cx", "cy", "theta", "opening", "jaw"],
                "units": "pixels of the input image; theta in radians, [-pi/2, pi/2)",
                "quality": result.quality,
                "reason": result.reason,
                "mask_pixels": None if result.mask is None else int(result.mask.sum()),
                "times_s": result.times,
                "legacy_gt_crop": pipeline.grasp_net.legacy_gt_crop,
            },
        )
        write_figure(target.with_suffix(".png"), rgb, result)
        found = (
            str(result.reason)
            if result.grasp is None
            else f"grasp {[round(float(v), 2) for v in result.grasp]} quality {result.quality:.3f}"
        )
        print(f"{image_path.name}: {found}")
    print(f"{len(pairs) - failed} prediction(s) in {out} (<stem>.grasp.json and .png)")
    if failed == len(pairs):
        raise SemgraspError("no image could be read: nothing was predicted")
    return 0
