"""`semgrasp sim scenes`: draw the start states of grasp trials once and store them."""

from __future__ import annotations

import argparse

from semgrasp.commands.sim_options import add_run_options


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--preset",
        choices=("dense", "stacked", "discrete", "demo"),
        default="dense",
        help="scene layout, as sim grasp --preset (default dense)",
    )
    parser.add_argument("--objects", type=int, default=10, help="objects per scene (default 10)")
    parser.add_argument(
        "--targets",
        choices=("executable", "seen"),
        default="executable",
        help="the target rule, as sim grasp --targets (default executable)",
    )
    add_run_options(parser, trials=200, out="runs/sim/scenes.json")


def run(args: argparse.Namespace) -> int:
    from rich.console import Console

    from semgrasp.commands.arguments import backend_of, progress_bar
    from semgrasp.commands.sim_options import calibration_options, check_run_options
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.grasp_scenes import write_scene_set
    from semgrasp.sim.grasp_trials import GraspSettings, draw_scene_set

    shard, size = check_run_options(args)
    if shard != (0, 1):
        raise SemgraspError("--shard: a scene file holds every trial; use --workers")
    if args.objects < 1:
        raise SemgraspError("--objects: at least 1")
    settings = GraspSettings(
        preset=args.preset,
        objects=args.objects,
        size=size,
        targets=args.targets,
        shader=args.shader,
    )
    with progress_bar("sim scenes", quiet=args.quiet) as progress:
        scene_set = draw_scene_set(
            settings=settings,
            trials=args.trials,
            seed=args.seed,
            workers=args.workers,
            backend=backend_of(args),
            progress=progress,
            **calibration_options(args),
        )
    digest = write_scene_set(args.out, scene_set)
    scenes = scene_set.scenes.values()
    targets = sum(scene.target_object is not None for scene in scenes)
    rejected = sum(scene.rejected_targets for scene in scenes)
    Console().print(
        f"{len(scene_set.scenes)} {args.preset} scenes (seed {args.seed}): {targets} with a "
        f"target, {rejected} target draws rejected; {args.out} sha256 {digest}",
        highlight=False,
    )
    return 0
