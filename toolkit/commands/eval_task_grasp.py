"""semgrasp eval task-grasp: target-object grasp accuracy in clutter, method against method."""

from __future__ import annotations

import argparse
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, help="clutter folder (semgrasp synth)")
    parser.add_argument("--split", default="val", help="ImageSets/Segmentation/<split>.txt")
    parser.add_argument("--grasp", required=True, help="GR-ConvNet checkpoint (mask_mode none)")
    parser.add_argument("--seg", help="segmentation checkpoint (rows with a predicted mask)")
    parser.add_argument(
        "--blank-grasp",
        help="checkpoint trained with --mask-mode blank: an extra 'blank-trained' row (the "
        "'blank' rows feed the --grasp network, as the paper feeds a plain GR-ConvNet)",
    )
    parser.add_argument("--channel-grasp", help="checkpoint trained with --mask-mode channel")
    parser.add_argument("--device", default="cpu", help="cpu (default), cuda …")
    parser.add_argument("--out", help="JSON record (default: beside --grasp)")
    parser.add_argument("--table", help="Markdown table (default: beside the record)")


def run(args: argparse.Namespace) -> int:
    from semgrasp.atomic import atomic_write_text
    from semgrasp.datasets.grasp_dataset import ClutterSource
    from semgrasp.eval.task_grasp import evaluate_task_grasp
    from semgrasp.records import write_record
    from semgrasp.task_grasp_pipeline import GraspNet, TaskGraspPipeline, load_segmenter

    source = ClutterSource(args.data, args.split)
    alone = TaskGraspPipeline(None, GraspNet.from_checkpoint(args.grasp, args.device), "none")
    # "blank": the paper's structure, the plain network on the blanked image; "blank-trained":
    # a network trained on blanked images (--blank-grasp)
    pipelines = {"blank": (alone.grasp_net, "blank")}
    if args.blank_grasp:
        pipelines["blank-trained"] = (
            GraspNet.from_checkpoint(args.blank_grasp, args.device),
            "blank",
        )
    if args.channel_grasp:
        pipelines["channel"] = (
            GraspNet.from_checkpoint(args.channel_grasp, args.device),
            "channel",
        )
    segmenter, classes = load_segmenter(args.seg, args.device) if args.seg else (None, None)

    def background(sample):
        return None if sample.semantic is None else sample.semantic == 0

    methods = {
        "GR-ConvNet alone": lambda s, t, m, b: alone.predict(s.image, s.depth, t),
        "GR-ConvNet on the ground-truth box": lambda s, t, m, b: alone.predict(
            s.image, s.depth, t, box=b
        ),
    }
    for mode, (net, mask_mode) in pipelines.items():
        oracle = TaskGraspPipeline(None, net, mask_mode)
        if segmenter is not None:
            guided = TaskGraspPipeline(segmenter, net, mask_mode, class_names=classes)
            methods[f"mask-guided ({mode}, predicted mask)"] = lambda s, t, m, b, p=guided: (
                p.predict(s.image, s.depth, t)
            )
        methods[f"mask-guided ({mode}, ground-truth mask: oracle)"] = lambda s, t, m, b, p=oracle: (
            p.predict(s.image, s.depth, t, mask=m, background=background(s))
        )
    metric = evaluate_task_grasp(source, methods)
    results = metric.compute()
    lines = [
        "| method | target-object accuracy | queries | no grasp | median ms |",
        "|---|---|---|---|---|",
    ]
    for name, r in results.items():
        lines.append(
            f"| {name} | {r['accuracy']:.3f} ({r['correct']}/{r['n']}) | {r['n']} | "
            f"{r['no_grasp']} | {r['median_ms']:.1f} |"
        )
    table = "\n".join(lines) + "\n"
    out = (
        Path(args.out)
        if args.out
        else Path(args.grasp).parent.parent / f"eval-task-grasp-{args.split}.json"
    )
    table_path = Path(args.table) if args.table else out.with_suffix(".md")
    record = metric.record(
        data=str(args.data),
        split=args.split,
        images=len(source),
        checkpoints={
            "grasp": args.grasp,
            "seg": args.seg,
            "blank": args.blank_grasp,
            "channel": args.channel_grasp,
        },
        legacy_gt_crop=False,  # queries are never cropped about the labels here
        trained_with_legacy_gt_crop=sorted(
            name
            for name, net in (("grasp", alone.grasp_net),)
            + tuple((mode, net) for mode, (net, _) in pipelines.items())
            if net.legacy_gt_crop
        ),
        protocol="one query per (image, class present with grasps); correct when the top-1 "
        "grasp matches a rectangle of an instance of the target class (30°, IoU > 0.25)",
        table=str(table_path),
    )
    write_record(out, record)
    atomic_write_text(table_path, table)
    print(table + f"record: {out}\ntable: {table_path}")
    return 0
