"""semgrasp train seg: train a segmentation model on a VOC folder with the shared engine."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_init_option, add_tensorboard_option

    add_init_option(parser)
    add_tensorboard_option(parser)
    parser.add_argument("--data", help="VOC segmentation folder (JPEGImages, SegmentationClass…)")
    parser.add_argument("--model", help="registered model name (default: the recipe's)")
    parser.add_argument(
        "--recipe", default="quick", help="shipped recipe (quick, paper, finetune) or a YAML file"
    )
    parser.add_argument("--name", help="run name: runs/<name>/ (default: model and UTC time)")
    parser.add_argument("--runs-dir", default="runs", help="folder holding the runs")
    parser.add_argument("--resume", action="store_true", help="continue runs/<name>/ from last.pt")
    parser.add_argument(
        "--backbone-weights", help="a torchvision/timm state-dict file for the backbone"
    )
    parser.add_argument("--device", help="auto (default), cpu, cuda, cuda:1 …")
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")
    parser.add_argument(
        "overrides", nargs="*", metavar="KEY=VALUE", help="config overrides, e.g. train.seed=1"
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
    from semgrasp.training.segmentation_task import SegmentationTask, segmentation_config

    config = training_config(args, segmentation_config)
    # Flags are set directly (not as override strings), so no path is ever parsed as YAML.
    if args.data:
        config["data"]["root"] = str(Path(args.data))
    if args.model:
        config["model"]["name"] = args.model
    if args.backbone_weights:
        config["model"]["options"]["backbone_weights"] = str(Path(args.backbone_weights))
    if args.device:
        config["train"]["device"] = args.device
    if args.max_pixels:
        config["data"]["max_pixels"] = args.max_pixels
    check_training_config(config, "segmentation", "train seg")
    run_dir = run_directory(args, config)
    task = SegmentationTask(config)
    Engine(config, task, run_dir, on_epoch=print_epoch, batches=batch_progress).fit(
        resume=args.resume
    )
    board = ", tensorboard/" if config["train"]["tensorboard"] else ""
    print(f"run: {run_dir}  (checkpoints/last.pt, checkpoints/best.pt, metrics.jsonl{board})")
    return 0
