"""`semgrasp synth`: generate densely cluttered scenes with SAPIEN as a VOC + COCO dataset."""

from __future__ import annotations

import argparse
import dataclasses

from semgrasp.commands.arguments import add_backend_arguments, backend_of, seed_value, worker_count

PRESET_NAMES = ("dense", "stacked", "discrete", "demo")  # sim.synth.PRESETS, not imported here


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("out", metavar="OUT", help="output folder (must be empty or absent)")
    parser.add_argument(
        "--preset",
        choices=PRESET_NAMES,
        default="demo",
        help="dense (touching, partly stacked), stacked (on one another), discrete (apart) — "
        "the layouts of sim grasp --preset — or demo (small, dense and discrete; the demo's "
        "and CI's data)",
    )
    parser.add_argument(
        "--benchmark",
        default=None,
        metavar="NAME",
        help="make a named, versioned benchmark (clutter-v1) bit for bit: its preset, seed, "
        "size, scenes and splits; --preset/--scenes/--objects/--seed/--size/--val-fraction "
        "do not apply",
    )
    parser.add_argument(
        "--splits",
        default=None,
        metavar="A,B",
        help="with --benchmark: only these splits (e.g. test)",
    )
    parser.add_argument(
        "--limit",
        type=int,
        default=None,
        metavar="N",
        help="with --benchmark: the first N scenes of each split (a byte-identical slice)",
    )
    parser.add_argument("--scenes", type=int, default=10, help="number of scenes (default 10)")
    parser.add_argument(
        "--objects",
        default=None,
        metavar="N or MIN-MAX",
        help="objects dropped per scene, e.g. 3 or 2-4 (default: the preset's range)",
    )
    parser.add_argument(
        "--seed", type=seed_value, default=0, help="the same seed gives the same bytes"
    )
    parser.add_argument(
        "--size", default=None, help="image size WxH (default: the preset's, 640x480 or 160x120)"
    )
    parser.add_argument(
        "--shader",
        choices=("forward", "default"),
        default=None,
        help="camera shaders: semgrasp's forward pack (the presets'; a first picture in "
        "under a second) or SAPIEN's default (clutter-v1's images; ~6 s to the first picture on a "
        "software Vulkan driver)",
    )
    parser.add_argument(
        "--val-fraction",
        type=float,
        default=0.2,
        help="share of scenes in ImageSets val.txt (split by scene)",
    )
    parser.add_argument(
        "--workers",
        type=worker_count,
        default=1,
        metavar="N",
        help="processes, each rendering (default 1; auto: the usable cores, one per 8 scenes)",
    )
    add_backend_arguments(parser)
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
    parser.add_argument(
        "--resume",
        action="store_true",
        help="finish an interrupted run into OUT with the same arguments: the scenes it made "
        "are kept, the rest made (the result equals an uninterrupted run)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.arguments import parse_size, progress_bar
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.synth import PRESETS, generate

    if args.benchmark is not None:
        return _run_benchmark(args)
    if args.splits is not None or args.limit is not None:
        raise SemgraspError("--splits and --limit go with --benchmark NAME")
    if args.scenes < 1:
        raise SemgraspError("--scenes: at least 1")
    preset = PRESETS[args.preset]
    if args.objects:
        preset = dataclasses.replace(preset, objects=_object_range(args.objects))
    if args.shader:
        preset = dataclasses.replace(preset, shader=args.shader)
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
            backend=backend_of(args),
            val_fraction=args.val_fraction,
            catalogue=args.catalogue,
            overwrite=args.overwrite,
            resume=args.resume,
            preview=args.preview,
            validate_grasps=args.validate_grasps,
            progress=progress,
        )
    _print_summary(summary)
    return 0


def _run_benchmark(args: argparse.Namespace) -> int:
    from semgrasp.commands.arguments import progress_bar
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.benchmark import make_benchmark

    if args.limit is not None and args.limit < 1:
        raise SemgraspError("--limit: at least 1")
    if args.validate_grasps or args.catalogue or args.shader:
        raise SemgraspError(
            "--benchmark fixes the catalogue, labels and shaders; drop those options"
        )
    splits = None if args.splits is None else [s for s in args.splits.split(",") if s]
    with progress_bar(f"synth {args.benchmark}", quiet=args.quiet) as progress:
        summary = make_benchmark(
            args.benchmark,
            args.out,
            splits=splits,
            limit=args.limit,
            workers=args.workers,
            backend=backend_of(args),
            overwrite=args.overwrite,
            resume=args.resume,
            progress=progress,
        )
    _print_summary(summary)
    return 0


def _print_summary(summary) -> None:
    from semgrasp.commands.console import SafeConsole
    from semgrasp.sim.grasp_validation import MAX_LABELS_PER_OBJECT

    validated = (
        f" ({summary.grasp_trials} trials, {summary.negative_grasps} failed → negative_grasps, "
        f"{summary.grasps_dropped} past {MAX_LABELS_PER_OBJECT} per object dropped)"
        if summary.validate_grasps
        else ""
    )
    SafeConsole().print(
        f"{summary.scenes} scenes → {summary.images} images, {summary.instances} instances, "
        f"{summary.grasps} grasps{validated} in {summary.seconds:.1f} s"
        f"{f' ({summary.resumed} scenes kept from the interrupted run)' if summary.resumed else ''}"
        f"; wrote {summary.out} "
        "(VOC + annotations.json + depth/ + cameras/ + synth.json)",
        highlight=False,
    )


def _object_range(text: str) -> tuple[int, int]:
    """``"3"`` → (3, 3), ``"2-4"`` → (2, 4); at least one object."""
    from semgrasp.core.errors import SemgraspError

    low, _, high = text.partition("-")
    try:
        bounds = (int(low), int(high or low))
    except ValueError:
        raise SemgraspError(f"--objects: {text!r} is not N or MIN-MAX") from None
    if not 1 <= bounds[0] <= bounds[1]:
        raise SemgraspError(f"--objects: {text!r} needs 1 ≤ MIN ≤ MAX")
    return bounds
