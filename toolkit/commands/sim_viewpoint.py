"""`semgrasp sim viewpoint`: semantic-guided viewpoint adjustment trials (Fig. 8)."""

from __future__ import annotations

import argparse

from semgrasp.commands.sim_options import add_run_options


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--segmenter",
        nargs="?",
        const="zoo:improved-deeplabv3plus",
        default=None,
        help="segmentation checkpoint for the semantic images; alone: the zoo's improved "
        "DeepLabV3+ (default: the simulator's ground-truth semantics)",
    )
    parser.add_argument(
        "--segmenter-size", type=int, default=None, help="its input size (default: its own)"
    )
    parser.add_argument(
        "--min-region",
        type=int,
        default=0,
        metavar="PX",
        help="ignore segmented regions smaller than PX pixels (default 0: the paper's rule, "
        "every object pixel counts)",
    )
    parser.add_argument(
        "--rule",
        choices=("bounded", "paper"),
        default="bounded",
        help="the centring move: bounded (default) stops short of pushing an object in view "
        "onto the border; paper: the paper's rule (its centring and border moves can "
        "alternate without end)",
    )
    parser.add_argument(
        "--margin",
        type=float,
        default=None,
        metavar="PX",
        help="the bounded rule's border margin in pixels (default 2 %% of the shorter side)",
    )
    parser.add_argument("--max-steps", type=int, default=25, help="moves per trial (default 25)")
    parser.add_argument("--step", type=float, default=0.03, help="metres per move (default 0.03)")
    parser.add_argument(
        "--tolerance",
        type=float,
        default=None,
        metavar="PX",
        help="centring tolerance in pixels (default 5 %% of the shorter image side)",
    )
    parser.add_argument(
        "--figures",
        type=int,
        default=10,
        metavar="N",
        help="draw first | middle | final views of the first N trials (default 10)",
    )
    parser.add_argument(
        "--scenes",
        default=None,
        metavar="FILE",
        help="start every trial from the stored scenes of FILE (`semgrasp sim scenes --kind "
        "viewpoint`), or of a shipped benchmark's set NAME:SET (clutter-v2:viewpoint-s0, "
        "hash-checked): its size, seed, centring tolerance and hand-eye estimate replace "
        "those options",
    )
    add_run_options(parser, trials=20, out="runs/sim/viewpoint.json")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from semgrasp.commands.arguments import backend_of, progress_bar
    from semgrasp.commands.console import SafeConsole
    from semgrasp.commands.sim_options import (
        calibration_options,
        check_run_options,
        refuse_given,
    )
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.image_io import write_image
    from semgrasp.core.records import device_facts, make_record, write_record
    from semgrasp.sim.viewpoint_trials import ViewpointSettings, run_viewpoint_trials

    shard, size = check_run_options(args)
    if args.scenes:
        refuse_given(
            args,
            {"seed": 0, "size": "160x120", "tolerance": None},
            "with --scenes the scene file says these",
        )
    if args.max_steps < 1 or args.step <= 0:
        raise SemgraspError("--max-steps: at least 1; --step: positive")
    if args.min_region < 0:
        raise SemgraspError("--min-region: pixels, at least 0")
    if args.margin is not None and (args.margin < 0 or args.rule != "bounded"):
        raise SemgraspError("--margin: pixels, at least 0, with --rule bounded")
    settings = ViewpointSettings(
        size=size,
        step=args.step,
        max_steps=args.max_steps,
        tolerance_px=args.tolerance,
        min_region_px=args.min_region,
        rule=args.rule,
        margin_px=args.margin,
        shader=args.shader,
    )
    scene_set, scenes_from = None, None
    if args.scenes:
        from semgrasp.sim.benchmark import scene_file
        from semgrasp.sim.trial_scenes import read_scene_set

        scene_set = read_scene_set(*scene_file(args.scenes), kind="viewpoint")
        scenes_from = {"file": str(args.scenes), "sha256": scene_set.sha256}
    with progress_bar("sim viewpoint", quiet=args.quiet) as progress:
        record, figures = run_viewpoint_trials(
            settings=settings,
            trials=args.trials,
            seed=args.seed,
            workers=args.workers,
            backend=backend_of(args),
            shard=shard,
            segmenter=args.segmenter,
            segmenter_size=args.segmenter_size,
            figure_trials=args.figures,
            progress=progress,
            scene_set=scene_set,
            scenes_from=scenes_from,
            **calibration_options(args),
        )
    out = Path(args.out)
    folder = out.with_name(f"{out.stem}_views")
    for index, figure in figures.items():
        write_image(folder / f"trial_{index:05d}.png", figure)
    record["figures"] = {str(i): str(folder / f"trial_{i:05d}.png") for i in figures}
    write_record(out, make_record("sim.viewpoint", device=device_facts("cpu"), **record))
    low, high = record["success_rate_ci95"]
    steps = record["steps"]["mean"]
    SafeConsole().print(
        f"viewpoint{f' (scenes {args.scenes})' if args.scenes else ''}: "
        f"{record['successes']}/{record['trials_scored']} "
        f"({100 * record['success_rate']:.1f} %, 95 % CI {100 * low:.1f}–{100 * high:.1f} %), "
        f"{'n/a' if steps is None else f'{steps:.1f}'} moves on average when successful; "
        f"{record['trials_per_minute']:.1f} trials/min; record {out}",
        highlight=False,
    )
    return 0
