"""`semgrasp sim grasp`: task-oriented grasp trials in the SAPIEN eye-in-hand scene."""

from __future__ import annotations

import argparse

from semgrasp.commands.sim_options import add_perturb_option, add_run_options

PRESETS = ("dense", "stacked", "discrete", "demo")  # sim.grasp_trials.PRESETS, not imported here


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--method",
        default="oracle",
        help="the grasping method: oracle (ground truth), mask-grcnn, grcnn, box-grcnn "
        "(when their models are available; `--method list` prints what is registered)",
    )
    parser.add_argument(
        "--preset",
        choices=PRESETS,
        default=None,
        help="scene layout, as synth --preset: dense (default), stacked, discrete, or demo "
        "(even trials dense, odd discrete)",
    )
    parser.add_argument("--objects", type=int, default=None, help="objects per scene (default 10)")
    parser.add_argument("--segmenter", default=None, help="segmentation checkpoint (methods)")
    parser.add_argument("--grasp-net", default=None, help="grasp network checkpoint (methods)")
    parser.add_argument("--detector", default=None, help="detector checkpoint (ssd-grcnn, yolo-gg)")
    parser.add_argument(
        "--mask-dilation",
        type=int,
        default=0,
        metavar="PX",
        help="mask-grcnn: grow the predicted mask by PX pixels (default 0: as segmented)",
    )
    parser.add_argument(
        "--opening",
        choices=("predicted", "margin", "full"),
        default="margin",
        help="how far the gripper opens before it descends: the predicted width, the "
        "predicted width + --opening-margin (default), or its full stroke",
    )
    parser.add_argument(
        "--opening-margin",
        type=float,
        default=0.02,
        metavar="M",
        help="metres added to the predicted width with --opening margin (default 0.02)",
    )
    parser.add_argument(
        "--targets",
        choices=("executable", "seen"),
        default=None,
        help="which seen objects may be the target: those with a geometric grasp label that "
        "succeeds in rehearsal (default), or any (clutter-v1's trials)",
    )
    parser.add_argument(
        "--scenes",
        default=None,
        metavar="FILE",
        help="start every trial from the stored scenes of FILE (`semgrasp sim scenes`), or of "
        "a shipped benchmark's trial set NAME:SET (clutter-v2:dense-s0, hash-checked): its "
        "preset, objects, size, seed, targets and hand-eye estimate replace those options, "
        "so every machine runs the same trials from the same states",
    )
    add_perturb_option(
        parser,
        default=0.0,
        what="before the trial (default 0): run twice, with and without, to measure how many "
        "outcomes floating-point detail decides (docs/benchmarks.md)",
    )
    parser.add_argument(
        "--figures",
        type=int,
        default=6,
        metavar="N",
        help="draw the first N trials in the figure (default 6; as sim viewpoint --figures)",
    )
    add_run_options(parser, trials=100, out="runs/sim/grasp.json")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from semgrasp.commands.arguments import backend_of, progress_bar
    from semgrasp.commands.console import SafeConsole
    from semgrasp.commands.sim_options import (
        calibration_options,
        check_perturb,
        check_run_options,
        refuse_given,
    )
    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.image_io import write_image
    from semgrasp.core.records import device_facts, make_record, write_record
    from semgrasp.pipelines.methods import METHODS, option_flag
    from semgrasp.sim.grasp_trials import GraspSettings, run_grasp_trials

    console = SafeConsole()
    if args.method == "list":
        for spec in METHODS.values():
            needs = (
                f" (needs {', '.join(option_flag(n) for n in spec.needs)})" if spec.needs else ""
            )
            console.print(f"{spec.name}: {spec.description}{needs}", highlight=False)
        return 0
    shard, size = check_run_options(args)
    if args.scenes:
        refuse_given(
            args,
            {"preset": None, "objects": None, "targets": None, "seed": 0, "size": "160x120"},
            "with --scenes the scene file says these",
        )
    if args.objects is not None and args.objects < 1:
        raise SemgraspError("--objects: at least 1")
    if args.opening_margin < 0:
        raise SemgraspError("--opening-margin: metres, at least 0")
    settings = GraspSettings(
        preset=args.preset or "dense",
        objects=args.objects or 10,
        size=size,
        opening=args.opening,
        opening_margin=args.opening_margin,
        targets=args.targets or "executable",
        shader=args.shader,
        perturbation=check_perturb(args.perturb),
    )
    options = {
        "segmenter": args.segmenter,
        "grasp_net": args.grasp_net,
        "detector": args.detector,
        "mask_dilation": args.mask_dilation,
    }
    scene_set, scenes_from = None, None
    if args.scenes:
        from semgrasp.sim.benchmark import scene_file
        from semgrasp.sim.trial_scenes import read_scene_set

        path, expected = scene_file(args.scenes)
        scene_set = read_scene_set(path, expected)
        scenes_from = {"file": str(args.scenes), "sha256": scene_set.sha256}
    with progress_bar(f"sim grasp {args.method}", quiet=args.quiet) as progress:
        record, figure = run_grasp_trials(
            args.method,
            settings=settings,
            trials=args.trials,
            seed=args.seed,
            workers=args.workers,
            backend=backend_of(args),
            shard=shard,
            method_options={k: v for k, v in options.items() if v},
            figure_trials=args.figures,
            progress=progress,
            scene_set=scene_set,
            scenes_from=scenes_from,
            **calibration_options(args),
        )
    out = Path(args.out)
    write_record(out, make_record("sim.grasp", device=device_facts("cpu"), **record))
    if figure is not None:
        write_image(out.with_name(f"{out.stem}_grasps.png"), figure)
    low, high = record["success_rate_ci95"]
    failures = ", ".join(f"{k} {v}" for k, v in record["failures"].items() if v) or "none"
    rate = record["success_rate"]
    console.print(
        f"{args.method} on {record['settings']['preset']}"
        f"{f' (scenes {args.scenes})' if args.scenes else ''}: "
        f"{record['successes']}/{record['trials_scored']} "
        f"({'n/a' if rate is None else f'{100 * rate:.1f} %'}, 95 % CI "
        f"{100 * low:.1f}–{100 * high:.1f} %); failures: {failures}; "
        f"{record['trials_per_minute']:.1f} trials/min; record {out}",
        highlight=False,
    )
    return 0
