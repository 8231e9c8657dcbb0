"""semgrasp predict grasp: the target's best grasp in an RGB-D image, as JSON and a figure."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument("image", help="RGB image")
    parser.add_argument("--depth", required=True, help="depth TIFF (float32, metres)")
    parser.add_argument("--target", help="target class name (needs --seg unless --mask-mode none)")
    parser.add_argument("--grasp", required=True, help="train grasp checkpoint")
    parser.add_argument("--seg", help="train seg checkpoint (the segmenter)")
    parser.add_argument("--mask-mode", default="blank", choices=("none", "blank", "channel"))
    add_device_argument(parser)
    parser.add_argument("--out", help="grasp JSON (default: <image stem>.grasp.json)")
    parser.add_argument("--figure", help="four-panel PNG (default: beside the JSON)")
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")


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
    from semgrasp.distributed import pick_device
    from semgrasp.image_io import read_depth, read_image
    from semgrasp.task_grasp_pipeline import TaskGraspPipeline

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one

    rgb = read_image(args.image, max_pixels=args.max_pixels)
    depth = read_depth(args.depth, max_pixels=args.max_pixels)
    seg = args.seg if args.mask_mode != "none" else None
    pipeline = TaskGraspPipeline.from_checkpoints(
        seg, args.grasp, args.mask_mode, device=args.device, segmenter_option="--seg"
    )
    result = pipeline.predict(rgb, depth, args.target)
    out = Path(args.out) if args.out else Path(args.image).with_suffix(".grasp.json")
    figure = Path(args.figure) if args.figure else out.with_suffix(".png")
    atomic_write_json(
        out,
        {
            "image": str(args.image),
            "target": args.target,
            "mask_mode": args.mask_mode,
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
    write_figure(figure, rgb, result)
    print(
        ("no grasp: " + str(result.reason))
        if result.grasp is None
        else f"grasp {[round(float(v), 2) for v in result.grasp]} quality {result.quality:.3f}"
    )
    print(f"json: {out}\nfigure: {figure}")
    return 0
