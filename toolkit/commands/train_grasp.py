"""semgrasp train grasp: train GR-ConvNet / GG-CNN / REM on clutter or Cornell data."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_init_option, add_tensorboard_option

    add_init_option(parser)
    add_tensorboard_option(parser)
    parser.add_argument("--data", help="clutter folder (semgrasp synth) or Cornell folder")
    parser.add_argument("--format", choices=("clutter", "cornell"), help="default: the recipe's")
    parser.add_argument(
        "--split-file",
        help="a split JSON from semgrasp split (Cornell: needed; clutter: instead of the lists)",
    )
    parser.add_argument("--fold", type=int, help="the fold of --split-file to train")
    parser.add_argument(
        "--model", help="grconvnet (default), ggcnn, ggcnn2, rem, rem_multitask (recipe rem-quick)"
    )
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
    from semgrasp.commands.arguments import (
        batch_progress,
        check_training_config,
        print_epoch,
        run_directory,
        training_config,
    )
    from semgrasp.training.engine import Engine
    from semgrasp.training.grasp_task import GraspTask, grasp_config

    config = training_config(args, grasp_config)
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
    if args.model and args.model != config["model"]["name"]:
        # the recipe's builder options belong to its own model (channel_size is GR-ConvNet's):
        # keep only those the overrides set
        recipe = grasp_config(args.recipe, [])["model"]["options"]
        options = config["model"]["options"]
        kept = {k: v for k, v in options.items() if k not in recipe or recipe[k] != v}
        config["model"] = {"name": args.model, "options": kept}
    if args.device:
        config["train"]["device"] = args.device
    check_training_config(config, "grasp", "train grasp")
    run_dir = run_directory(args, config)
    engine = Engine(
        config, GraspTask(config), run_dir, on_epoch=print_epoch, batches=batch_progress
    )
    engine.fit(resume=args.resume)
    if data["legacy_gt_crop"]:
        print("note: validation used the legacy crop centred on the labels (--legacy-gt-crop)")
    board = ", tensorboard/" if config["train"]["tensorboard"] else ""
    print(f"run: {run_dir}  (checkpoints/last.pt, checkpoints/best.pt, metrics.jsonl{board})")
    return 0
