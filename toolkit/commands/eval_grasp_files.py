"""`semgrasp eval grasp-files PRED GT`: score grasp prediction files with the rectangle metric."""

from __future__ import annotations

import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "Score grasp predictions given as files (JSON, Cornell or Jacquard text) against a "
        "dataset and split with the rectangle metric; writes a JSON record."
    )
    parser.add_argument("pred", help="predictions: a JSON file or a folder of text files")
    parser.add_argument("gt", help="ground-truth dataset folder")
    parser.add_argument(
        "--pred-format", choices=("json", "cornell", "jacquard"), default="json", help="(json)"
    )
    parser.add_argument("--gt-format", default="cornell", metavar="FORMAT", help="(cornell)")
    parser.add_argument("--split", metavar="FILE", help="split file from 'semgrasp split'")
    parser.add_argument("--fold", type=int, default=0, help="fold of the split (0)")
    parser.add_argument("--subset", choices=("val", "train"), default="val", help="(val)")
    parser.add_argument("--angle-threshold", type=float, default=30.0, help="degrees, strict <")
    parser.add_argument("--iou-threshold", type=float, default=0.25, help="strict >")
    parser.add_argument("--top-k", type=int, default=1)
    parser.add_argument(
        "--rule",
        choices=("iou", "cornell"),
        default="iou",
        help="iou, or cornell: overlap / predicted area > --overlap-threshold",
    )
    parser.add_argument("--overlap-threshold", type=float, default=0.5)
    parser.add_argument("--out", default="eval-grasps.json", metavar="PATH")
    parser.add_argument("--max-pixels", type=int)
    parser.add_argument("--allow-outside-root", action="store_true")


def run(args: argparse.Namespace) -> int:
    import sys

    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import write_record
    from semgrasp.datasets.formats import reader_class
    from semgrasp.datasets.splits import read_split
    from semgrasp.eval.grasp_files import read_predictions, score_predictions
    from semgrasp.eval.rectangle_metric import RectangleMetric

    options = {"depth": "none"} if args.gt_format in ("cornell", "jacquard") else {}
    reader = reader_class(args.gt_format)(
        args.gt,
        max_pixels=args.max_pixels,
        allow_outside_root=args.allow_outside_root,
        **options,
    )
    items = {reader.stem(item): item for item in reader.items()}
    if args.split:
        folds = read_split(args.split)
        if not 0 <= args.fold < len(folds):
            raise SemgraspError(f"{args.split}: fold {args.fold} of {len(folds)} does not exist")
        wanted = folds[args.fold][1 if args.subset == "val" else 0]
        absent = [stem for stem in wanted if stem not in items]
        if absent:
            raise SemgraspError(
                f"{args.split}: {len(absent)} images of the split are not in {args.gt} "
                f"(first: {absent[0]})"
            )
    else:
        wanted = sorted(items)
    predictions = read_predictions(args.pred, args.pred_format)
    metric = RectangleMetric(
        args.angle_threshold,
        args.iou_threshold,
        args.top_k,
        rule=args.rule,
        overlap_threshold=args.overlap_threshold,
    )
    ground_truth = ((stem, reader.read(items[stem]).all_grasps()) for stem in wanted)
    extra = score_predictions(predictions, ground_truth, metric)
    record = metric.record(
        predictions=str(args.pred),
        prediction_format=args.pred_format,
        dataset=str(args.gt),
        dataset_format=args.gt_format,
        split=args.split,
        fold=args.fold if args.split else None,
        subset=args.subset if args.split else "all",
        **extra,
    )
    path = write_record(args.out, record)
    if extra["missing"]:
        print(
            f"warning: {len(extra['missing'])} images have no prediction (scored wrong)",
            file=sys.stderr,
        )
    if extra["unmatched"]:
        print(
            f"warning: {len(extra['unmatched'])} predictions match no image of the subset",
            file=sys.stderr,
        )
    accuracy = record["accuracy"]
    shown = "n/a" if accuracy is None else f"{100 * accuracy:.2f} %"
    print(f"rectangle metric: {shown} of {record['n']} images ({record['correct']} correct)")
    print(f"record: {path}")
    return 0
