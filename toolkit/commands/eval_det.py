"""semgrasp eval det: COCO mAP, precision, recall, misdetections, omissions and detection time."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument("--checkpoint", required=True, help="a semgrasp train det checkpoint")
    parser.add_argument("--data", required=True, help="clutter folder (semgrasp synth)")
    parser.add_argument("--split", default="val", help="ImageSets/Segmentation/<split>.txt")
    parser.add_argument(
        "--score-threshold",
        type=float,
        default=0.5,
        help="confidence for precision, recall, misdetections and omissions (default 0.5)",
    )
    add_device_argument(parser)
    parser.add_argument("--out", help="JSON record (default: beside the checkpoint's run)")


def run(args: argparse.Namespace) -> int:
    import numpy as np
    import torch

    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import device_facts, make_record, write_record
    from semgrasp.datasets.grasp_dataset import ClutterSource
    from semgrasp.models.checkpoint import record_dir
    from semgrasp.models.detector import Detector
    from semgrasp.training.detection_task import score_detector
    from semgrasp.training.distributed import pick_device

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one

    if not 0.0 <= args.score_threshold <= 1.0:
        raise SemgraspError("--score-threshold: between 0 and 1")
    detector = Detector.from_checkpoint(args.checkpoint, args.device)
    source = ClutterSource(args.data, args.split)
    if not len(source):
        raise SemgraspError(f"{args.data}: split {args.split!r} has no images")
    metric, seconds = score_detector(
        detector,
        source,
        score_threshold=args.score_threshold,
        model_from=f"the checkpoint {args.checkpoint}",
        data_from=f"the data {args.data}",
    )
    result = metric.compute()
    times = np.asarray(seconds) * 1000.0
    timing = {
        "median_ms": float(np.median(times)),
        "p90_ms": float(np.percentile(times, 90)),
        "batch": 1,
        "device": str(detector.device),
        "threads": torch.get_num_threads(),
        "includes": "resize to the input size, network, NMS, boxes back to image pixels",
    }
    out = (
        Path(args.out) if args.out else record_dir(args.checkpoint) / f"eval-det-{args.split}.json"
    )
    record = make_record(
        "eval.det",
        device=device_facts(args.device),
        checkpoint=str(args.checkpoint),
        data=str(args.data),
        split=args.split,
        input_size=detector.size,
        metrics=result,
        detection_time=timing,
    )
    write_record(out, record)
    print(
        f"mAP@[.5:.95] {result['map']:.3f}  mAP@.5 {result['map50']:.3f}  "
        f"precision {result['precision']:.3f}  recall {result['recall']:.3f} "
        f"(score ≥ {args.score_threshold})\n"
        f"misdetections {result['misdetections']} (wrong class {result['wrong_class']}, "
        f"false box {result['false_box']})  omissions {result['omissions']} of "
        f"{result['objects']} objects in {result['images']} images\n"
        f"detection time {timing['median_ms']:.1f} ms median (batch 1, {timing['device']}, "
        f"{timing['threads']} threads)\nrecord: {out}"
    )
    return 0
