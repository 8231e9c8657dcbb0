"""semgrasp predict grasp: the target's best grasp in an RGB-D image, as JSON and a figure."""

from __future__ import annotations

import argparse
import textwrap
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
    from semgrasp.core.errors import SemgraspError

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

    from semgrasp.core.errors import DataError
    from semgrasp.core.image_io import read_depth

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


def write_figure(path: Path, rgb, result, *, width_scale: float | None = None) -> None:
    """Write `grasp_figure` to `path` (PNG)."""
    from semgrasp.datasets.visualise import save_figure

    save_figure(grasp_figure(rgb, result, width_scale=width_scale), path)


def _extend(data, low: float, high: float) -> str:
    """The colour bar's arrows: which ends the data runs past."""
    below, above = bool((data < low).any()), bool((data > high).any())
    return {(False, False): "neither", (True, False): "min", (False, True): "max"}.get(
        (below, above), "both"
    )


def grasp_figure(rgb, result, *, width_scale: float | None = None):
    """The paper's Fig. 10 panels: quality, angle and width maps, and the grasp drawn.

    The maps are the pipeline's (`GraspResult.maps`), in the network's S×S view: quality
    (0–1, the network's output; the bar's arrows mark values past an end), the closing angle
    θ in degrees (−90°..90°, conventions.md's [−π/2, π/2), on a cyclic colour map since θ is
    taken modulo 180°) and the gripper opening in pixels of the view as the pipeline decodes
    it (the width output × `width_scale`). The network's width head is a plain convolution,
    so an undertrained network can output negative widths: the opening's bar runs from 0 px
    to the map's maximum, never reversed, and pixels below 0 are drawn magenta with the bar's
    arrow and title saying so. The last panel is the image with the best grasp (rectangle,
    jaw edges), the pixels kept (the target's mask) and the network's view outlined.
    Panels whose map the network does not make (an anchor network has none) are left out.
    """
    import matplotlib as mpl
    import numpy as np
    from matplotlib.lines import Line2D

    from semgrasp.datasets.visualise import (
        JAW_COLOUR,
        fit_figure,
        grasp_legend_handles,
        new_figure,
    )
    from semgrasp.grasps.geometry import to_corners

    names = [name for name in ("quality", "angle", "width") if name in result.maps]
    figure = new_figure(3.3 * len(names) + 3.9, 3.6)
    axes = np.atleast_1d(figure.subplots(1, len(names) + 1))
    for axis, name in zip(axes, names, strict=False):
        data = np.asarray(result.maps[name], dtype=np.float64)
        view = f"{data.shape[1]}×{data.shape[0]} network view"
        ticks = None
        if name == "quality":
            cmap, low, high = "magma", 0.0, 1.0
            title, label = f"grasp quality\n{view}", "quality (0 to 1)"
        elif name == "angle":
            data = np.degrees(data)
            cmap, low, high, ticks = "twilight", -90.0, 90.0, [-90, -45, 0, 45, 90]
            title, label = f"closing angle θ\n{view}", "θ (degrees, counter-clockwise from +x)"
        else:
            top = float(np.nanmax(data)) if np.isfinite(data).any() else 0.0
            low = 0.0
            high = top if top > 0 else float(width_scale or 150.0)
            cmap = mpl.colormaps["viridis"].with_extremes(under="magenta")
            label = (
                f"opening (px) = width output × {width_scale:g}" if width_scale else "opening (px)"
            )
            negative = float((data < 0).mean())
            title = f"gripper opening\n{view}"
            if negative:
                share = f"{negative:.0%}" if negative >= 0.01 else "< 1%"
                title = f"gripper opening, {view}\nmagenta: decoded < 0 ({share} of pixels)"
        shown = axis.imshow(data, cmap=cmap, vmin=low, vmax=high, interpolation="nearest")
        bar = figure.colorbar(
            shown, ax=axis, fraction=0.046, pad=0.03, extend=_extend(data, low, high)
        )
        bar.set_label(label, fontsize=8)
        bar.ax.tick_params(labelsize=8)
        if ticks is not None:
            bar.set_ticks(ticks)
        axis.set_title(title, fontsize=10)
    image_axis = axes[-1]
    image_axis.imshow(rgb)
    handles = []
    if result.mask is not None and result.mask.any():
        image_axis.contour(result.mask, levels=[0.5], colors="yellow", linewidths=0.8)
        handles.append(Line2D([], [], color="yellow", linewidth=1, label="pixels kept (mask)"))
    matrix = result.maps.get("matrix")
    if matrix is not None and names:
        side_y, side_x = np.shape(result.maps[names[0]])
        corners = np.array(
            [[-0.5, -0.5, 1], [side_x - 0.5, -0.5, 1], [side_x - 0.5, side_y - 0.5, 1]]
            + [[-0.5, side_y - 0.5, 1], [-0.5, -0.5, 1]]
        )
        outline = corners @ np.linalg.inv(np.asarray(matrix, dtype=np.float64)).T
        image_axis.plot(outline[:, 0], outline[:, 1], color="black", linestyle="--", lw=0.8)
        handles.append(
            Line2D([], [], color="black", linestyle="--", lw=0.8, label="network view (maps)")
        )
    if result.grasp is not None:
        corners = to_corners(result.grasp[None])[0]
        closed = np.vstack([corners, corners[:1]])
        rectangle, jaws = grasp_legend_handles()
        image_axis.plot(closed[:, 0], closed[:, 1], color=rectangle.get_color(), lw=1.5)
        for start, end in ((1, 2), (3, 0)):
            image_axis.plot(*corners[[start, end]].T, color=np.divide(JAW_COLOUR, 255), lw=2.5)
        rectangle.set_label(f"best grasp (quality {result.quality:.2f})")
        handles = [rectangle, jaws, *handles]
        image_axis.set_title("best grasp on the image", fontsize=10)
    else:
        image_axis.set_title(textwrap.fill(str(result.reason or "no grasp"), 40), fontsize=9)
    height, width = np.shape(rgb)[:2]
    image_axis.set_xlim(-0.5, width - 0.5)
    image_axis.set_ylim(height - 0.5, -0.5)
    if handles:
        image_axis.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.01),
            ncol=2,
            frameon=False,
            fontsize=8,
            handlelength=1.5,
            columnspacing=0.8,
        )
    for axis in axes:
        axis.set_axis_off()
    return fit_figure(figure)


def run(args: argparse.Namespace) -> int:
    from semgrasp.core.atomic import atomic_write_json
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.image_io import read_image
    from semgrasp.models.checkpoint import load_checkpoint
    from semgrasp.pipelines.task_grasp import TaskGraspPipeline
    from semgrasp.training.distributed import pick_device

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
        write_figure(
            target.with_suffix(".png"), rgb, result, width_scale=pipeline.grasp_net.view.width_scale
        )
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
