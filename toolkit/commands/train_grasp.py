"""semgrasp train grasp: train GR-ConvNet / GG-CNN on clutter or Cornell data with the engine."""

from __future__ import annotations

import argparse
import datetime as dt
import os
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", help="clutter folder (semgrasp synth) or Cornell folder")
    parser.add_argument("--format", choices=("clutter", "cornell"), help="default: the recipe's")
    parser.add_argument("--split-file", help="Cornell: a split JSON from semgrasp split")
    parser.add_argument("--fold", type=int, help="Cornell: the fold of --split-file to train")
    parser.add_argument("--model", help="grconvnet (default), ggcnn, ggcnn2")
    parser.add_argument("--mask-mode", choices=("none", "blank", "channel"), help="see docs")
    parser.add_argument("--recipe", default="quick", help="shipped recipe (quick, cornell) or YAML")
    parser.add_argument("--name", help="run name: runs/<name>/ (default: model and UTC time)")
    parser.add_argument("--runs-dir", default="runs", help="folder holding the runs")
    parser.add_argument("--resume", action="store_true", help="continue runs/<name>/ from last.pt")
    parser.add_argument("--device", help="auto (default), cpu, cuda, cuda:1 …")
    parser.add_argument(
        "--legacy-gt-crop",
        action="store_true",
        help="centre validation crops on the labels, as the reference code does (recorded)",
    )
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")
    parser.add_argument(
        "overrides", nargs="*", metavar="KEY=VALUE", help="config overrides, e.g. data.size=128"
    )


def run(args: argparse.Namespace) -> int:
    from semgrasp.engine import Engine
    from semgrasp.errors import SemgraspError
    from semgrasp.grasp_task import GraspTask, grasp_config

    if args.resume:
        if not args.name:
            raise SemgraspError("--resume needs the --name of the run to continue")
        config = grasp_config(
            saved=Path(args.runs_dir) / args.name / "config.yaml", overrides=args.overrides
        )
    else:
        config = grasp_config(args.recipe, args.overrides)
    data = config["data"]
    # Flags are set directly (not as override strings), so no path is ever parsed as YAML.
    for key, value in (
        ("root", args.data and str(Path(args.data))),
        ("format", args.format),
        ("split_file", args.split_file and str(Path(args.split_file))),
        ("fold", args.fold),
        ("mask_mode", args.mask_mode),
        ("max_pixels", args.max_pixels),
    ):
        if value is not None:
            data[key] = value
    if args.mask_mode == "channel":
        data["inputs"] = "rgbd-mask"
    if args.legacy_gt_crop:
        data["legacy_gt_crop"] = True
    if args.model:
        config["model"]["name"] = args.model
    if args.device:
        config["train"]["device"] = args.device
    if not (args.name or config.get("name")) and int(os.environ.get("WORLD_SIZE", "1")) > 1:
        raise SemgraspError("under torchrun, give the run a --name (every process must agree)")
    name = (
        args.name
        or config.get("name")
        or f"{config['model']['name']}-{dt.datetime.now(dt.timezone.utc):%Y%m%d-%H%M%S}"
    )
    config["name"] = name
    run_dir = Path(args.runs_dir) / name
    Engine(config, GraspTask(config), run_dir).fit(resume=args.resume)
    if data["legacy_gt_crop"]:
        print("note: validation used the legacy crop centred on the labels (--legacy-gt-crop)")
    print(f"run: {run_dir}  (checkpoints/last.pt, checkpoints/best.pt, metrics.jsonl)")
    return 0
