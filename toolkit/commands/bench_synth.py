"""`semgrasp bench synth`: scenes per second of synthetic clutter generation."""

from __future__ import annotations

import argparse

from semgrasp.commands.arguments import seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenes", type=int, default=24, help="scenes per run (default 24)")
    parser.add_argument("--objects", type=int, default=10, help="objects per scene (default 10)")
    parser.add_argument(
        "--views",
        type=int,
        default=1,
        help="images per scene: top-down plus views-1 oblique (default 1)",
    )
    parser.add_argument("--size", default="320x240", help="image size WxH (default 320x240)")
    parser.add_argument(
        "--workers", type=int, nargs="+", default=[1, 2], help="worker counts to run (default 1 2)"
    )
    parser.add_argument("--seed", type=seed_value, default=0)
    parser.add_argument(
        "--out",
        metavar="PATH",
        default="runs/bench/synth.json",
        help="where to write the record (default runs/bench/synth.json)",
    )


def run(args: argparse.Namespace) -> int:
    from rich.table import Table

    from semgrasp.commands.arguments import parse_size
    from semgrasp.commands.console import SafeConsole
    from semgrasp.core.records import make_record, write_record
    from semgrasp.sim.synth_benchmark import run_synth_benchmark

    height, width = parse_size(args.size)
    result = run_synth_benchmark(
        scenes=args.scenes,
        objects=args.objects,
        views=args.views,
        size=(width, height),
        workers=tuple(args.workers),
        seed=args.seed,
    )
    table = Table(title=f"synth: {args.objects} objects, {args.views} view(s), {args.size}")
    for column in ("workers", "scenes", "wall s", "first scene s", "scenes/s", "steady scenes/s"):
        table.add_column(column, justify="right")
    for run_ in result["runs"]:
        table.add_row(
            str(run_["workers"]),
            str(run_["scenes"]),
            f"{run_['wall_s']:.2f}",
            f"{run_['first_scene_s']:.2f}",
            f"{run_['scenes_per_s']:.2f}",
            f"{run_['steady_scenes_per_s']:.2f}",
        )
    console = SafeConsole()
    console.print(table)
    labels = {
        "first_ever": "forward shaders, empty cache",
        "cached": "forward shaders, cached",
        "sapien_default": "SAPIEN's default shaders",
    }
    for name, start in result["renderer_start"].items():
        if start["ok"]:
            console.print(
                f"renderer start, {labels.get(name, name)}: first frame "
                f"{start['first_frame_s']:.2f} s (process {start['process_s']:.2f} s)"
            )
        else:
            console.print(f"renderer start, {name}: failed ({start['error']})")
    met = result["meets_targets"]
    if met is not None:
        targets = result["targets"]
        console.print(
            f"targets (1 worker): first scene ≤ {targets['first_scene_s']} s "
            f"{'met' if met['first_scene_s'] else 'not met'}, ≥ {targets['scenes_per_s']} "
            f"scenes/s {'met' if met['scenes_per_s'] else 'not met'}, first picture ≤ "
            f"{targets['first_picture_s']} s {'met' if met['first_picture_s'] else 'not met'}"
        )
    path = write_record(args.out, make_record("bench.synth", **result))
    console.print(f"record written to {path}")
    return 0
