"""`semgrasp sim scenes`: draw the start states of grasp or viewpoint trials (or a benchmark's
settled scenes) once and store them."""

from __future__ import annotations

import argparse

from semgrasp.commands.sim_options import add_run_options


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--kind",
        choices=("grasp", "viewpoint", "images"),
        default="grasp",
        help="the trials the scenes are for: sim grasp (default) or sim viewpoint; images: "
        "every scene of --benchmark settled, the file its definition's `scenes` names",
    )
    parser.add_argument(
        "--benchmark",
        default=None,
        metavar="NAME",
        help="images: the benchmark (clutter-v2) whose scenes to settle",
    )
    parser.add_argument(
        "--preset",
        choices=("dense", "stacked", "discrete", "demo"),
        default=None,
        help="grasp: scene layout, as sim grasp --preset (default dense)",
    )
    parser.add_argument(
        "--objects", type=int, default=None, help="grasp: objects per scene (default 10)"
    )
    parser.add_argument(
        "--targets",
        choices=("executable", "seen"),
        default=None,
        help="grasp: the target rule, as sim grasp --targets (default executable)",
    )
    add_run_options(parser, trials=200, out="runs/sim/scenes.json")


def run(args: argparse.Namespace) -> int:
    from semgrasp.commands.arguments import backend_of, progress_bar
    from semgrasp.commands.console import SafeConsole
    from semgrasp.commands.sim_options import calibration_options, check_run_options, refuse_given
    from semgrasp.core.errors import SemgraspError
    from semgrasp.sim.trial_runner import draw_scene_set
    from semgrasp.sim.trial_scenes import write_scene_set

    shard, size = check_run_options(args)
    if shard != (0, 1):
        raise SemgraspError("--shard: a scene file holds every trial; use --workers")
    if args.objects is not None and args.objects < 1:
        raise SemgraspError("--objects: at least 1")
    if (args.kind == "images") != (args.benchmark is not None):
        raise SemgraspError("--benchmark NAME goes with --kind images, and only with it")
    if args.kind == "images":
        return _benchmark_scenes(args)
    if args.kind == "grasp":
        from semgrasp.sim.grasp_trials import GraspSettings, draw_grasp_scene

        draw = draw_grasp_scene
        settings = GraspSettings(
            preset=args.preset or "dense",
            objects=args.objects or 10,
            size=size,
            targets=args.targets or "executable",
            shader=args.shader,
        )
        what = f"{settings.preset} scenes"
    else:
        from semgrasp.sim.viewpoint_trials import ViewpointSettings, draw_viewpoint_scene

        refuse_given(
            args,
            {"preset": None, "objects": None, "targets": None},
            "grasp trials' options, not --kind viewpoint's",
        )
        draw = draw_viewpoint_scene
        settings = ViewpointSettings(size=size, shader=args.shader)
        what = "viewpoint scenes"
    with progress_bar("sim scenes", quiet=args.quiet) as progress:
        scene_set = draw_scene_set(
            args.kind,
            draw,
            settings,
            trials=args.trials,
            seed=args.seed,
            workers=args.workers,
            backend=backend_of(args),
            progress=progress,
            **calibration_options(args),
        )
    digest = write_scene_set(args.out, scene_set)
    scenes = scene_set.scenes.values()
    rejected = sum(scene.rejected_targets for scene in scenes)
    if args.kind == "grasp":
        targets = sum(scene.target_object is not None for scene in scenes)
        facts = f"{targets} with a target, {rejected} target draws rejected"
    else:
        facts = f"{rejected} scene draws rejected (no goal view)"
    SafeConsole().print(
        f"{len(scene_set.scenes)} {what} (seed {args.seed}): {facts}; {args.out} sha256 {digest}",
        highlight=False,
    )
    return 0


def _benchmark_scenes(args: argparse.Namespace) -> int:
    from semgrasp.commands.arguments import backend_of, progress_bar
    from semgrasp.commands.console import SafeConsole
    from semgrasp.commands.sim_options import refuse_given
    from semgrasp.sim.benchmark import draw_benchmark_scenes
    from semgrasp.sim.trial_scenes import write_scene_set

    refuse_given(
        args,
        {
            "preset": None,
            "objects": None,
            "targets": None,
            "seed": 0,
            "size": "160x120",
            "trials": 200,
            "shader": "forward",
            "catalogue": None,
            "calibration_views": 15,
            "calibration_noise": 0.2,
            "hand_eye_method": "tsai",
        },
        "the benchmark's definition says these (every scene of it, settled, no camera)",
    )
    with progress_bar("sim scenes", quiet=args.quiet) as progress:
        scene_set = draw_benchmark_scenes(
            args.benchmark, workers=args.workers, backend=backend_of(args), progress=progress
        )
    digest = write_scene_set(args.out, scene_set)
    SafeConsole().print(
        f"{len(scene_set.scenes)} settled scenes of {args.benchmark}; {args.out} sha256 {digest}",
        highlight=False,
    )
    return 0
