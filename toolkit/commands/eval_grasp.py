"""semgrasp eval grasp: rectangle-metric accuracy of grasp checkpoints per fold, with latency."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from semgrasp.commands.arguments import seed_value


def configure(parser: argparse.ArgumentParser) -> None:
    from semgrasp.commands.arguments import add_device_argument

    parser.add_argument(
        "--checkpoint",
        required=True,
        nargs="+",
        help="one train grasp checkpoint per fold (fold order), or one for every fold",
    )
    parser.add_argument("--data", required=True, help="clutter folder or Cornell folder")
    parser.add_argument(
        "--format", choices=("clutter", "cornell"), help="default: the checkpoint's"
    )
    parser.add_argument(
        "--split",
        default="image",
        help="image | object (k-fold, object-disjoint) | a clutter ImageSets list name (one fold)",
    )
    parser.add_argument("--folds", type=int, default=5, help="folds for image / object (5)")
    parser.add_argument("--split-file", help="use the folds of this semgrasp split file")
    parser.add_argument("--seed", type=seed_value, default=0, help="seed of the split (0)")
    parser.add_argument("--top-k", type=int, default=1, help="predictions tried per image (1)")
    parser.add_argument(
        "--legacy-gt-crop",
        action="store_true",
        help="centre crops on the labels, as the reference code does (marked in the record)",
    )
    add_device_argument(parser)
    parser.add_argument("--out", help="JSON record (default: beside the first checkpoint)")
    parser.add_argument(
        "--save-predictions",
        metavar="DIR",
        help="also draw every item here: ground truth | top prediction (fold<k>/ for folds)",
    )
    parser.add_argument("--max-pixels", type=int, help="refuse images larger than this")


def folds_for(args: argparse.Namespace, fmt: str) -> tuple[list, dict]:
    """The (train, val) folds to score and how they were made."""
    from semgrasp.core.errors import SemgraspError
    from semgrasp.datasets import splits
    from semgrasp.datasets.grasp_dataset import ClutterSource, CornellSource

    if args.split_file:
        folds = splits.read_split(args.split_file)
        return folds, {
            "split_file": str(args.split_file),
            "split": splits.split_file_kind(args.split_file),
        }
    if fmt == "clutter" and args.split not in ("image", "object"):
        from semgrasp.sim.benchmark import split_kind

        how = {"split_list": args.split}
        kind = split_kind(args.data, args.split)  # a benchmark's image- / object-wise test
        return [([], ClutterSource(args.data, args.split).stems)], how | (
            {"split": kind} if kind else {}
        )
    if args.split not in ("image", "object"):
        raise SemgraspError(f"--split {args.split!r}: image or object for Cornell data")
    if fmt == "clutter":
        stems = ClutterSource(args.data).stems
        # the views of one scene show the same objects; a stem of another form is its own
        objects = {
            stem: (re.match(splits.CLUTTER_SCENE_RULE, stem) or [stem, stem])[1] for stem in stems
        }
    else:
        source = CornellSource(args.data)
        stems = source.stems
        objects = splits.object_ids_from_samples(source.reader)
    kind = "kfold" if args.folds > 1 else args.split
    folds, how = splits.make_split(
        stems,
        kind,
        folds=args.folds,
        seed=args.seed,
        object_ids=objects if args.split == "object" else None,
    )
    return folds, {**how, "split": args.split}


def run(args: argparse.Namespace) -> int:
    import dataclasses

    import numpy as np

    from semgrasp.core.errors import SemgraspError
    from semgrasp.core.records import device_facts, make_record, write_record
    from semgrasp.datasets.grasp_dataset import ClutterSource, CornellSource
    from semgrasp.eval.grasp_eval import evaluate_grasp_net
    from semgrasp.models.checkpoint import load_checkpoint, record_dir
    from semgrasp.pipelines.task_grasp import GraspNet
    from semgrasp.training.distributed import pick_device

    args.device = str(pick_device(args.device))  # auto: a GPU when there is one

    checkpoints = [Path(c) for c in args.checkpoint]
    first = GraspNet.from_checkpoint(checkpoints[0], args.device)
    saved = load_checkpoint(checkpoints[0])
    fmt = args.format or saved["config"]["data"]["format"]
    folds, how = folds_for(args, fmt)
    if len(checkpoints) not in (1, len(folds)):
        raise SemgraspError(
            f"{len(checkpoints)} checkpoints for {len(folds)} folds (give 1 or {len(folds)})"
        )
    results = []
    for k, (_, val_stems) in enumerate(folds):
        net = (
            first
            if len(checkpoints) == 1 or k == 0
            else GraspNet.from_checkpoint(checkpoints[k], args.device)
        )
        if args.legacy_gt_crop:
            net.view = dataclasses.replace(net.view, legacy_gt_crop=True)
        source = (
            ClutterSource(args.data, val_stems, max_pixels=args.max_pixels)
            if fmt == "clutter"
            else CornellSource(args.data, val_stems, max_pixels=args.max_pixels)
        )
        saver = None
        if args.save_predictions:
            folder = Path(args.save_predictions) / (f"fold{k}" if len(folds) > 1 else "")
            saver = _prediction_saver(folder)
        result = evaluate_grasp_net(net, source, top_k=args.top_k, on_prediction=saver)
        results.append(
            {
                "fold": k,
                "checkpoint": str(checkpoints[min(k, len(checkpoints) - 1)]),
                "legacy_gt_crop": bool(net.view.legacy_gt_crop),
                **{
                    key: result[key]
                    for key in (
                        "accuracy",
                        "n",
                        "correct",
                        "mean_best_iou",
                        "opening_error_mean",
                        "opening_ratio_median",
                        "latency",
                    )
                },
                "per_image": {str(k2): v for k2, v in result["per_image"].items()},
            }
        )
        print(
            f"fold {k}: {result['accuracy']:.4f} ({result['correct']}/{result['n']})  "
            f"opening error {result['opening_error_mean']:.3f} "
            f"(median ratio {result['opening_ratio_median']:.2f})  "
            f"network {result['latency']['network']['median_ms']:.1f} ms  "
            f"end-to-end {result['latency']['end_to_end']['median_ms']:.1f} ms"
        )
    if not any(r["n"] for r in results):
        raise SemgraspError(
            f"{args.data}: no image of the split has a usable grasp: nothing to score "
            "(does the data carry grasps: semgrasp stats?)"
        )
    accuracies = np.array([r["accuracy"] for r in results], dtype=np.float64)
    legacy = any(r["legacy_gt_crop"] for r in results)
    record = make_record(
        "eval.grasp",
        device=device_facts(args.device),
        checkpoints=[str(c) for c in checkpoints],
        same_checkpoint_all_folds=len(checkpoints) == 1 and len(folds) > 1,
        model=saved["builder"],
        model_options=saved.get("model_options", {}),
        view=dataclasses.asdict(first.view),
        data=str(args.data),
        format=fmt,
        split=how,
        legacy_gt_crop=legacy,
        protocol="window about the image centre (never the labels unless legacy_gt_crop), "
        f"top-{args.top_k} by quality, angle < 30°, IoU > 0.25; latency median over images, "
        "network = forward pass, end_to_end = view + normalisation + forward + decoding",
        folds=results,
        accuracy_mean=float(np.nanmean(accuracies)),
        accuracy_std=float(np.nanstd(accuracies)),
    )
    out = (
        Path(args.out) if args.out else record_dir(checkpoints[0]) / f"eval-grasp-{args.split}.json"
    )
    write_record(out, record)
    if record["same_checkpoint_all_folds"]:
        print("note: one checkpoint scored on every fold: only meaningful if it saw none of them")
    if legacy:
        print("note: LEGACY crops centred on the ground truth (not possible on a robot)")
    print(
        f"accuracy {record['accuracy_mean']:.4f} ± {record['accuracy_std']:.4f} over "
        f"{len(results)} fold(s)\nrecord: {out}"
    )
    return 0


def _prediction_saver(folder: Path):
    """`on_prediction` for `evaluate_grasp_net`: ``<stem>_<item>.png`` = the image with its
    ground-truth grasps | with the top prediction (rectangles with thick jaw edges)."""
    import numpy as np

    from semgrasp.core.image_io import write_image
    from semgrasp.datasets.visualise import draw_grasps

    def save(image_id: str, image, predicted, truth) -> None:
        stem, _, item = image_id.rpartition("#")
        panel = np.concatenate([draw_grasps(image, truth), draw_grasps(image, predicted[:1])], 1)
        write_image(folder / f"{stem}_{item}.png", panel)

    return save
