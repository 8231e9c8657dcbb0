"""`semgrasp synth`: generate densely cluttered scenes with SAPIEN as a VOC + COCO dataset."""

from __future__ import annotations

import argparse
import dataclasses

PRESET_NAMES = ("dense", "discrete", "demo")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("out", metavar="OUT", help="output folder (must be empty or absent)")
    parser.add_argument(
        "--preset",
        choices=PRESET_NAMES,
        default="demo",
        help="dense (touching, partly stacked), discrete (apart) or demo "
        "(small, both layouts; the demo's and CI's data)",
    )
    parser.add_argument("--scenes", type=int, default=10, help="number of scenes (default 10)")
    parser.add_argument(
        "--objects",
        default=None,
        metavar="N or MIN-MAX",
        help="objects dropped per scene, e.g. 3 or 2-4 (default: the preset's range)",
    )
    parser.add_argument("--seed", type=int, default=0, help="the same seed gives the same bytes")
    parser.add_argument(
        "--size", default=None, help="image size WxH (default: the preset's, 640x480 or 160x120)"
    )
    parser.add_argument(
        "--val-fraction",
        type=float,
        default=0.2,
        help="share of scenes in ImageSets val.txt (split by scene)",
    )
    parser.add_argument("--workers", type=int, default=1, help="processes, each rendering")
    parser.add_argument("--catalogue", default=None, help="an object catalogue YAML of yours")
    parser.add_argument(
        "--preview",
        type=int,
        default=0,
        metavar="N",
        help="draw the first N scenes to OUT/preview/ (image | classes | grasps)",
    )
    parser.add_argument(
        "--validate-grasps",
        action="store_true",
        help="execute every grasp label with a simulated gripper: successes stay grasps, "
        "failures become the images' negative_grasps (costs physics time per label)",
    )
    parser.add_argument("--overwrite", action="store_true", help="replace a non-empty OUT")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from semgrasp.commands.arguments import parse_size, progress_bar
    from semgrasp.errors import SemgraspError
    from semgrasp.sim.synth import PRESETS, generate

    if args.scenes < 1:
        raise SemgraspError("--scenes: at least 1")
    preset = PRESETS[args.preset]
    if args.objects:
        preset = dataclasses.replace(preset, objects=_object_range(args.objects))
    size = None
    if args.size:
        height, width = parse_size(args.size)
        size = (width, height)
    with progress_bar(f"synth {args.preset}", quiet=args.quiet) as progress:
        summary = generate(
            args.out,
            preset,
            scenes=args.scenes,
            seed=args.seed,
            size=size,
            workers=args.workers,
            val_fraction=args.val_fraction,
            catalogue=args.catalogue,
            overwrite=args.overwrite,
            preview=args.preview,
            validate_grasps=args.validate_grasps,
            progress=progress,
        )
    validated = (
        f" ({summary.grasp_trials} trials, {summary.negative_grasps} failed → negative_grasps)"
        if summary.validate_grasps
        else ""
    )
    Console().print(
        f"{summary.scenes} scenes → {summary.images} images, {summary.instances} instances, "
        f"{summary.grasps} grasps{validated} in {summary.seconds:.1f} s; wrote {summary.out} "
        "(VOC + annotations.json + depth/ + cameras/ + synth.json)",
        highlight=False,
    )
    return 0


def _object_range(text: str) -> tuple[int, int]:
    """``"3"`` → (3, 3), ``"2-4"`` → (2, 4); at least one object."""
    from semgrasp.errors import SemgraspError

    low, _, high = text.partition("-")
    try:
        bounds = (int(low), int(high or low))
    except ValueError:
        raise SemgraspError(f"--objects: {text!r} is not N or MIN-MAX") from None
    if not 1 <= bounds[0] <= bounds[1]:
        raise SemgraspError(f"--objects: {text!r} needs 1 ≤ MIN ≤ MAX")
    return bounds
